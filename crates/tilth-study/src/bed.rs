//! The soil bed (SPEC §5): fill the bin to a target bulk density by random non-overlapping
//! insertion, settle under gravity, trim to the bed height, report what was achieved, and save the
//! settled bed so that many runs start from one bed with their own contact parameters.
//!
//! Making a bed:
//! 1. the target mass is M = ρ_bulk · L_x · L_y · h; particles are inserted on a loose jittered
//!    lattice (spacing 2.2 R_max, no overlaps by construction) filling the bin from the floor up,
//!    with 8 % more mass than the target so that the settled pack overfills the bed height;
//! 2. the pack settles under gravity with a *packing* law between soil particles — Hertz, e = 0.3,
//!    friction `settle_friction` (default 0: frictionless spheres pack densely, φ ≈ 0.64, close to
//!    the paper's φ = 1150/1850 = 0.62), no rolling friction, no cohesion — until its kinetic
//!    energy per particle falls below a tiny bound or `settle_time` has passed;
//! 3. particles whose centre lies above the bed height are removed (the paper levelled the bin
//!    with a roller), and the achieved bulk density (mass / (L_x L_y h)), solid fraction and
//!    coordination number are reported.
//!
//! A bed is saved as JSON with the positions and radii at full precision (round-trip exact), so
//! a run that loads it starts from bit-identical positions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tilth_dem::world::Other;
use tilth_dem::{DVec3, DemError, Diagnosis, SizeDistribution, World};

use crate::build;
use crate::scenario::{
    BedSpec, InteractionSpec, NormalKind, RadiusDistribution, RadiusSpec, RollingSpec, Scenario,
};

/// A settled bed: particle centres (m), radii (m), and how it was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bed {
    /// Format version of the saved file.
    pub version: u32,
    /// Material name of the bed particles.
    pub material: String,
    /// Inner bin size the bed was made for (m).
    pub bin: [f64; 3],
    /// Periodic axes of the bin when it was made.
    pub periodic: [bool; 3],
    /// Particle centres (m).
    pub positions: Vec<[f64; 3]>,
    /// Particle radii (m).
    pub radii: Vec<f64>,
    pub report: BedReport,
}

/// What a bed achieved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedReport {
    pub particles: usize,
    /// Trim height (m).
    pub height_m: f64,
    /// Target bulk density (kg/m³).
    pub target_bulk_density: f64,
    /// Achieved bulk density: particle mass / (L_x L_y h) (kg/m³).
    pub bulk_density: f64,
    /// Achieved solid fraction: particle volume / (L_x L_y h).
    pub solid_fraction: f64,
    /// Mean number of particle–particle contacts per particle after settling.
    pub coordination_number: f64,
    /// Simulated settling time (s) and steps.
    pub settle_time_s: f64,
    pub settle_steps: u64,
    /// Seed of the insertion.
    pub seed: u64,
}

/// Why a bed could not be made or loaded.
#[derive(Debug, thiserror::Error)]
pub enum BedError {
    #[error("bed: {0}")]
    Engine(#[from] DemError),
    #[error("bed settling stopped: {0}")]
    Diagnosis(#[from] Diagnosis),
    #[error("bed: {0}")]
    Invalid(String),
    #[error("bed file {path}: {message}")]
    File { path: String, message: String },
}

fn size_distribution(r: &RadiusSpec) -> SizeDistribution {
    match *r {
        RadiusSpec::Fixed(radius) => SizeDistribution::Fixed { radius },
        RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
            SizeDistribution::Uniform { min, max }
        }
        RadiusSpec::Distribution(RadiusDistribution::Normal {
            mean,
            std_dev,
            min,
            max,
        }) => SizeDistribution::Normal {
            mean,
            std: std_dev,
            min,
            max,
        },
    }
}

/// Friction of the packing law used while settling (dimensionless).
pub const DEFAULT_SETTLE_FRICTION: f64 = 0.0;

/// Make the bed of `scenario.bed` (its `file` is ignored here).
pub fn make(scenario: &Scenario, settle_friction: f64) -> Result<Bed, BedError> {
    let spec: &BedSpec = scenario
        .bed
        .as_ref()
        .ok_or_else(|| BedError::Invalid("the scenario has no [bed]".into()))?;
    let seed = scenario.seed;
    // A copy of the scenario whose bed-material self-interaction is the packing law, with no
    // explicit particles and no tools.
    let mut packing = scenario.clone();
    packing.particles.clear();
    packing.tools.clear();
    let key = packing
        .interactions
        .keys()
        .find(|k| Scenario::interaction_pair(k) == Some((&spec.material, &spec.material)))
        .cloned()
        .ok_or_else(|| BedError::Invalid(format!("no interaction {0}-{0}", spec.material)))?;
    packing.interactions.insert(
        key,
        InteractionSpec {
            restitution: 0.3,
            static_friction: settle_friction,
            rolling_friction: 0.0,
            normal: NormalKind::Hertz,
            surface_energy: None,
            jkr_variant: Default::default(),
            cohesion_energy_density: None,
            cohesion_area: Default::default(),
            rolling: RollingSpec::None,
        },
    );
    let mut world = build::world(&packing)?;
    let mat = build::material_index(scenario, &spec.material);

    let [lx, ly, _] = spec_bin(scenario);
    let m_density = scenario.materials[&spec.material].density;
    let target_mass = spec.bulk_density * lx * ly * spec.height;
    let dist = size_distribution(&spec.radius);
    let r_max = dist.max_radius();
    let spacing = 2.2 * r_max;
    let nx = (lx / spacing).floor() as usize;
    let ny = (ly / spacing).floor() as usize;
    if nx == 0 || ny == 0 {
        return Err(BedError::Invalid(format!(
            "bin {lx} × {ly} m is narrower than one particle spacing {spacing} m"
        )));
    }
    // radii drawn up front (seeded), then placed layer by layer until 1.08 × the target mass
    let mean_mass_guess = m_density * 4.0 / 3.0 * std::f64::consts::PI * r_max.powi(3);
    let n_guess = ((1.08 * target_mass / mean_mass_guess).ceil() as usize).max(1) * 2;
    let radii = dist.sample(n_guess, seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_BED0);
    let jitter = 0.5 * (spacing - 2.0 * r_max) * 0.9;
    let top = world.config().domain.hi.z;
    let (mut mass, mut k) = (0.0, 0usize);
    'fill: for layer in 0.. {
        let z = r_max * 1.05 + layer as f64 * spacing;
        if z + r_max >= top {
            return Err(BedError::Invalid(format!(
                "the domain (height {top} m) is too low to insert the bed loosely: raise \
                 bin.domain_height to at least {:.3} m",
                2.0 * spec.height / 0.39 * 0.62
            )));
        }
        for j in 0..ny {
            for i in 0..nx {
                if mass >= 1.08 * target_mass || k >= radii.len() {
                    break 'fill;
                }
                let r = radii[k];
                let c = DVec3::new(
                    (i as f64 + 0.5) * lx / nx as f64 + rng.gen_range(-jitter..=jitter),
                    (j as f64 + 0.5) * ly / ny as f64 + rng.gen_range(-jitter..=jitter),
                    z + rng.gen_range(-jitter..=jitter),
                );
                world.add_particle(c, r, mat)?;
                mass += m_density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
                k += 1;
            }
        }
    }

    // settle
    let ts = world.time_step(0.2)?;
    let dt = ts.dt;
    let max_steps = (spec.settle_time / dt).ceil() as u64;
    let mut steps = 0u64;
    let n = world.particles().len() as f64;
    let g = scenario.gravity.iter().map(|v| v * v).sum::<f64>().sqrt();
    // "at rest": mean kinetic energy per particle below that of a fall through 1 % of a radius
    let rest = 0.01 * r_max * g * mean_mass_guess;
    while steps < max_steps {
        world.run(dt, 200.min(max_steps - steps))?;
        steps = world.steps();
        let min_settle = (0.5 * spec.settle_time / dt) as u64;
        if steps >= min_settle && world.energy().kinetic() / n < rest {
            break;
        }
    }

    // trim
    let h = spec.height;
    world.remove_particles(|i, p| p.pos[i].z > h);
    world.build_neighbours()?;
    let p = world.particles();
    let volume: f64 = p
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let pmass: f64 = p.mass.iter().sum();
    let count = p.len();
    let pp_contacts = world
        .contacts()
        .iter()
        .filter(|c| matches!(c.other, Other::Particle { .. }) && c.normal_force != 0.0)
        .count();
    let bin_volume = lx * ly * h;
    let report = BedReport {
        particles: count,
        height_m: h,
        target_bulk_density: spec.bulk_density,
        bulk_density: pmass / bin_volume,
        solid_fraction: volume / bin_volume,
        coordination_number: 2.0 * pp_contacts as f64 / count.max(1) as f64,
        settle_time_s: world.time(),
        settle_steps: world.steps(),
        seed,
    };
    // deterministic order: by stable id (the engine may have sorted particles spatially)
    let mut order: Vec<usize> = (0..count).collect();
    order.sort_by_key(|&i| p.id[i]);
    Ok(Bed {
        version: 1,
        material: spec.material.clone(),
        bin: scenario.bin.size,
        periodic: world.config().domain.periodic,
        positions: order.iter().map(|&i| p.pos[i].to_array()).collect(),
        radii: order.iter().map(|&i| p.radius[i]).collect(),
        report,
    })
}

fn spec_bin(s: &Scenario) -> [f64; 3] {
    s.bin.size
}

impl Bed {
    /// Add the bed's particles to `world` with material `material` (index).
    pub fn add_to(&self, world: &mut World, material: usize) -> Result<(), DemError> {
        for (p, &r) in self.positions.iter().zip(&self.radii) {
            world.add_particle(DVec3::from_array(*p), r, material)?;
        }
        Ok(())
    }

    /// Check that the bed fits the scenario it is loaded into.
    pub fn check_fits(&self, s: &Scenario) -> Result<(), BedError> {
        let spec = s
            .bed
            .as_ref()
            .ok_or_else(|| BedError::Invalid("no [bed]".into()))?;
        if self.material != spec.material {
            return Err(BedError::Invalid(format!(
                "the saved bed is of material {:?}, the scenario's bed.material is {:?}",
                self.material, spec.material
            )));
        }
        if self.bin != s.bin.size {
            return Err(BedError::Invalid(format!(
                "the saved bed was made for bin.size = {:?} m, the scenario has {:?}",
                self.bin, s.bin.size
            )));
        }
        Ok(())
    }

    /// Save as JSON (atomically).
    pub fn save(&self, path: &std::path::Path) -> Result<(), BedError> {
        let text = serde_json::to_vec(self).map_err(|e| BedError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        crate::output::atomic::write_atomic_bytes(path, &text).map_err(|e| BedError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Load a saved bed.
    pub fn load(path: &std::path::Path) -> Result<Bed, BedError> {
        let err = |message: String| BedError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read(path).map_err(|e| err(e.to_string()))?;
        let bed: Bed = serde_json::from_slice(&text).map_err(|e| err(e.to_string()))?;
        if bed.version != 1 {
            return Err(err(format!("unsupported bed version {}", bed.version)));
        }
        if bed.positions.len() != bed.radii.len() {
            return Err(err("positions and radii differ in length".into()));
        }
        Ok(bed)
    }
}
