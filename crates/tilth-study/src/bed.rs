//! The soil bed (SPEC §5): fill the bin to a target bulk density by random non-overlapping
//! insertion, settle under gravity, trim to the bed height, report what was achieved, and save the
//! settled bed so that many runs start from one bed with their own contact parameters.
//!
//! Making a bed at a friction μ ([`settle`]):
//! 1. particles are inserted on a loose jittered lattice (spacing 2.2 R_max, no overlaps by
//!    construction) filling the bin from the floor up, with a mass of
//!    1.08 · max(φ_target, 0.645) · ρ_s · L_x · L_y · h, so that the settled pack overfills the bed
//!    height even at the densest settling;
//! 2. the pack settles under gravity with a *packing* law — Hertz, e = 0.3, sliding friction μ,
//!    no rolling friction, no cohesion — between bed particles and between the bed particles and
//!    the bin's floor and walls, for at least half of `settle_time` and then until its kinetic
//!    energy per particle falls below that of a fall through 1 % of a radius (at rest), for at
//!    most [`SETTLE_TIME_CAP`] × `settle_time` (a warning if it is not at rest by then);
//! 3. particles whose centre lies above the bed height are removed (the paper levelled the bin
//!    with a roller), and the achieved bulk density ρ_b = m / (L_x L_y h) (kg/m³), solid fraction
//!    φ = V_s / (L_x L_y h) and coordination number are reported.
//!
//! Hitting the target bulk density ([`make`] with [`SettleFriction::Auto`]): the settled solid
//! fraction falls monotonically with the friction used while settling (frictionless spheres pack
//! densely, φ ≈ 0.64; μ ≳ 0.5 gives random loose packing, φ ≈ 0.58–0.60). So μ is calibrated on
//! a *trial column* — the bed's height, periodic along x over 12 particle diameters and, where
//! the bin has side walls, walled along y at the width w = 2 / κ that has the bin's wall area per
//! unit floor area κ = Σ_walled axes 2 / L (m⁻¹), so that the loosening next to walls is
//! represented — by bracketing and false position (Illinois) on φ(μ) − φ_target, all trials with
//! the same seed; the full bed is then made with that μ. If the full bed misses the target by
//! more than [`DENSITY_TOLERANCE`], one corrective step shifts the trial target by the measured
//! full-bed − trial offset, re-reads μ from the trial curve and re-makes the bed (the closer of
//! the two is kept). For a bin whose footprint is small (trial column ≥ 1/4 of it), the trials
//! are made in the bin itself and the best one is the bed. A target out of reach of settling
//! (denser than frictionless settling gives, or looser than μ = [`MAX_SETTLE_FRICTION`] gives) is
//! an error naming `bed.bulk_density` and the achievable range; a compaction lid, the remedy
//! for a denser target, is not implemented.
//!
//! A bed is saved as JSON with the positions and radii at full precision (round-trip exact), so
//! a run that loads it starts from bit-identical positions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tilth_dem::world::Other;
use tilth_dem::{DVec3, DemError, Diagnosis, Particles, SizeDistribution, World};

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
    /// Sliding friction of the packing law the bed was settled with (dimensionless). Beds saved
    /// before it was recorded load with 0 (they were settled frictionless).
    #[serde(default)]
    pub settle_friction: f64,
    /// Whether `settle_friction` was calibrated to the target ([`SettleFriction::Auto`]) or
    /// given. Older beds load with `false`.
    #[serde(default)]
    pub calibrated: bool,
    /// The settlings tried while calibrating, in order (trial columns and full beds).
    #[serde(default)]
    pub trials: Vec<BedTrial>,
    /// Inner size of the trial column (m), when one was used.
    #[serde(default)]
    pub trial_bin: Option<[f64; 3]>,
    /// Why the bed may not be what was asked for (e.g. the achieved bulk density is outside the
    /// tolerance of the target).
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// One settling tried while calibrating the settle friction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedTrial {
    /// `"trial"` (trial column), `"bin"` (the bin itself, as trial or as the bed).
    pub kind: String,
    /// Sliding friction of the packing law (dimensionless).
    pub settle_friction: f64,
    /// Particles after trimming.
    pub particles: usize,
    /// Achieved solid fraction.
    pub solid_fraction: f64,
    /// Achieved bulk density (kg/m³).
    pub bulk_density: f64,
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
    /// The target bulk density cannot be reached by settling in this bin.
    #[error(
        "bed.bulk_density = {target:.1} kg/m³ cannot be reached by settling in this bin: \
         settling gives {lo:.1} to {hi:.1} kg/m³ (settle friction {max_friction} to 0, measured \
         on {on}){hint}"
    )]
    Unreachable {
        /// Target bulk density (kg/m³).
        target: f64,
        /// Loosest (μ = max_friction) and densest (μ = 0) bulk density measured (kg/m³).
        lo: f64,
        hi: f64,
        max_friction: f64,
        /// What the range was measured on ("a trial column …" or "the bin").
        on: String,
        hint: String,
    },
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

/// How the friction of the packing law is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SettleFriction {
    /// Calibrated so that the bed reaches `bed.bulk_density` within [`DENSITY_TOLERANCE`].
    Auto,
    /// This friction (dimensionless, ≥ 0); the achieved density is only reported.
    Fixed(f64),
}

impl From<f64> for SettleFriction {
    fn from(mu: f64) -> Self {
        SettleFriction::Fixed(mu)
    }
}

/// Allowed relative deviation of the achieved bulk density from the target (1.5 %).
pub const DENSITY_TOLERANCE: f64 = 0.015;

/// Largest settle friction tried (dimensionless): above it a frictional random pack hardly
/// loosens further (random loose packing).
pub const MAX_SETTLE_FRICTION: f64 = 1.0;

/// Relative deviation at which a trial is accepted (a third of the tolerance, leaving room for
/// the difference between trial column and bin).
const TRIAL_TOLERANCE: f64 = DENSITY_TOLERANCE / 3.0;

/// Settling runs until at rest, for at most this many times `bed.settle_time`.
pub const SETTLE_TIME_CAP: f64 = 3.0;

/// Most settlings while calibrating (trials, not counting the full bed and its correction).
const MAX_TRIALS: usize = 7;

/// First friction tried after the frictionless settling (then doubled until the pack is looser
/// than the target): the solid fraction falls steeply with small friction (φ ≈ 0.64 at μ = 0,
/// ≈ 0.60 at μ ≈ 0.05–0.1) and flattens towards random loose packing for μ ≳ 0.5.
const FIRST_FRICTION: f64 = 0.05;

/// Densest solid fraction the insertion provides for (the fill overfills the bed height by 8 %
/// at this φ).
const FILL_SOLID_FRACTION: f64 = 0.645;

/// Make the bed of `scenario.bed` (its `file` is ignored here), with the settle friction
/// calibrated to the target bulk density ([`SettleFriction::Auto`]) or given
/// (`SettleFriction::Fixed(μ)`, or just `μ`).
pub fn make(scenario: &Scenario, friction: impl Into<SettleFriction>) -> Result<Bed, BedError> {
    let spec: &BedSpec = scenario
        .bed
        .as_ref()
        .ok_or_else(|| BedError::Invalid("the scenario has no [bed]".into()))?;
    match friction.into() {
        SettleFriction::Fixed(mu) => {
            if !(mu.is_finite() && mu >= 0.0) {
                return Err(BedError::Invalid(format!(
                    "settle friction = {mu}: allowed >= 0"
                )));
            }
            let mut bed = settle(scenario, mu)?;
            bed.report.trials = vec![trial_of("bin", &bed)];
            check_tolerance(&mut bed.report);
            Ok(bed)
        }
        SettleFriction::Auto => calibrated(scenario, spec),
    }
}

fn trial_of(kind: &str, bed: &Bed) -> BedTrial {
    BedTrial {
        kind: kind.into(),
        settle_friction: bed.report.settle_friction,
        particles: bed.report.particles,
        solid_fraction: bed.report.solid_fraction,
        bulk_density: bed.report.bulk_density,
    }
}

fn relative_error(r: &BedReport) -> f64 {
    (r.bulk_density - r.target_bulk_density) / r.target_bulk_density
}

fn check_tolerance(r: &mut BedReport) {
    let e = relative_error(r);
    if e.abs() > DENSITY_TOLERANCE {
        r.warnings.push(format!(
            "achieved bulk density {:.1} kg/m³ is {:+.2} % off bed.bulk_density = {:.1} kg/m³ \
             (tolerance ±{:.1} %)",
            r.bulk_density,
            100.0 * e,
            r.target_bulk_density,
            100.0 * DENSITY_TOLERANCE
        ));
    }
}

/// The trial column for calibrating the settle friction of `s`'s bed (SPEC §5): the bed's
/// height, periodic along x over 12 R_max-diameters and, where the bin has side walls, walled
/// along y at the width w = 2 / κ with κ = Σ_walled axes 2 / L (m⁻¹) the bin's wall area per
/// unit floor area (periodic along y over 12 diameters for a bin with no side walls). `None`
/// when the column would cover a quarter of the bin's footprint or more: then the bin itself is
/// the trial.
pub fn trial_column(s: &Scenario) -> Option<Scenario> {
    let spec = s.bed.as_ref()?;
    let d = 2.0 * size_distribution(&spec.radius).max_radius();
    let [lx, ly, lz] = s.bin.size;
    let walled = |axis: &str| !s.bin.periodic.iter().any(|a| a == axis);
    let kappa = if walled("x") { 2.0 / lx } else { 0.0 } + if walled("y") { 2.0 / ly } else { 0.0 };
    let a = 12.0 * d;
    let (w, periodic) = if kappa > 0.0 {
        (2.0 / kappa, vec!["x".to_string()])
    } else {
        (12.0 * d, vec!["x".to_string(), "y".to_string()])
    };
    if a * w >= 0.25 * lx * ly {
        return None;
    }
    let mut t = s.clone();
    t.bin.size = [a, w, lz];
    t.bin.periodic = periodic;
    t.particles.clear();
    t.tools.clear();
    Some(t)
}

/// Piecewise-linear interpolation of y(x) through points sorted by x (extrapolating linearly
/// beyond the ends).
fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    match points.len() {
        0 => f64::NAN,
        1 => points[0].1,
        n => {
            let k = points.windows(2).position(|w| x <= w[1].0).unwrap_or(n - 2);
            let ((x0, y0), (x1, y1)) = (points[k], points[k + 1]);
            if x1 == x0 {
                y0
            } else {
                y0 + (y1 - y0) * (x - x0) / (x1 - x0)
            }
        }
    }
}

/// Friction μ at which the trial curve φ(μ) (points (μ, φ)) meets `phi`: the root inside the
/// bracketing pair of neighbouring points (φ decreasing with μ), clamped to
/// [0, MAX_SETTLE_FRICTION].
fn friction_for(points: &[(f64, f64)], phi: f64) -> f64 {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.dedup_by(|a, b| a.0 == b.0);
    if p.len() < 2 {
        return p.first().map_or(0.0, |q| q.0);
    }
    for w in p.windows(2) {
        let ((m0, f0), (m1, f1)) = (w[0], w[1]);
        if (f0 - phi) * (f1 - phi) <= 0.0 && f0 != f1 {
            return (m0 + (phi - f0) * (m1 - m0) / (f1 - f0)).clamp(0.0, MAX_SETTLE_FRICTION);
        }
    }
    // outside the sampled range: the nearer end
    let first = p[0];
    let last = p[p.len() - 1];
    if (first.1 - phi).abs() < (last.1 - phi).abs() {
        first.0
    } else {
        last.0
    }
}

fn calibrated(scenario: &Scenario, spec: &BedSpec) -> Result<Bed, BedError> {
    let rho_s = scenario
        .materials
        .get(&spec.material)
        .ok_or_else(|| BedError::Invalid(format!("no material {:?}", spec.material)))?
        .density;
    let target = spec.bulk_density / rho_s;
    let trial = trial_column(scenario);
    let (kind, on) = match &trial {
        Some(t) => (
            "trial",
            format!(
                "a trial column {:.3} × {:.3} × {:.3} m",
                t.bin.size[0], t.bin.size[1], t.bin.size[2]
            ),
        ),
        None => ("bin", "the bin".to_string()),
    };
    let trial_s = trial.as_ref().unwrap_or(scenario);
    let mut trials: Vec<BedTrial> = Vec::new();
    let mut points: Vec<(f64, f64)> = Vec::new();
    // beds settled in the bin itself (reused as the bed when the bin is the trial)
    let mut bin_beds: Vec<Bed> = Vec::new();
    let mut run_trial = |mu: f64,
                         trials: &mut Vec<BedTrial>,
                         points: &mut Vec<(f64, f64)>|
     -> Result<f64, BedError> {
        let bed = settle(trial_s, mu)?;
        trials.push(trial_of(kind, &bed));
        let phi = bed.report.solid_fraction;
        points.push((mu, phi));
        if trial.is_none() {
            bin_beds.push(bed);
        }
        Ok(phi)
    };
    let err = |phi: f64| (phi - target) / target;

    // bracket: φ(μ_dense) ≥ φ_target ≥ φ(μ_loose)
    let phi0 = run_trial(0.0, &mut trials, &mut points)?;
    // denser than frictionless settling gives: within tolerance, the frictionless bed
    if err(phi0) < -DENSITY_TOLERANCE {
        let phi_max = run_trial(MAX_SETTLE_FRICTION, &mut trials, &mut points)?;
        return Err(unreachable(spec, rho_s, phi_max, phi0, on, true));
    }
    let mut best_mu = 0.0;
    if err(phi0) > TRIAL_TOLERANCE {
        let (mut dense, mut loose);
        dense = (0.0, phi0);
        let mut mu = FIRST_FRICTION;
        loop {
            let phi = run_trial(mu, &mut trials, &mut points)?;
            if phi > target {
                dense = (mu, phi);
                if err(phi) <= TRIAL_TOLERANCE {
                    loose = (mu, phi);
                    break;
                }
                if mu >= MAX_SETTLE_FRICTION {
                    if err(phi) <= DENSITY_TOLERANCE {
                        loose = (mu, phi);
                        break;
                    }
                    return Err(unreachable(spec, rho_s, phi, phi0, on, false));
                }
                mu = (2.0 * mu).min(MAX_SETTLE_FRICTION);
            } else {
                loose = (mu, phi);
                break;
            }
        }
        // false position with the Illinois modification on φ(μ) − φ_target
        let (mut fd, mut fl) = (dense.1 - target, loose.1 - target);
        let mut side = 0i8;
        while points.len() < MAX_TRIALS
            && err(dense.1).abs() > TRIAL_TOLERANCE
            && err(loose.1).abs() > TRIAL_TOLERANCE
        {
            let mu = (dense.0 - fd * (loose.0 - dense.0) / (fl - fd)).clamp(dense.0, loose.0);
            let phi = run_trial(mu, &mut trials, &mut points)?;
            let f = phi - target;
            if f > 0.0 {
                dense = (mu, phi);
                fd = f;
                if side == 1 {
                    fl *= 0.5;
                }
                side = 1;
            } else {
                loose = (mu, phi);
                fl = f;
                if side == -1 {
                    fd *= 0.5;
                }
                side = -1;
            }
        }
        best_mu = if err(dense.1).abs() <= err(loose.1).abs() {
            dense.0
        } else {
            loose.0
        };
        if err(dense.1).abs().min(err(loose.1).abs()) > TRIAL_TOLERANCE {
            best_mu = friction_for(&points, target);
        }
    }

    // the bed
    let mut bed = match bin_beds
        .iter()
        .position(|b| b.report.settle_friction == best_mu)
    {
        Some(k) => bin_beds.swap_remove(k),
        None => {
            let b = settle(scenario, best_mu)?;
            trials.push(trial_of("bin", &b));
            b
        }
    };
    // made in the bin itself: the closest of all settlings
    for b in bin_beds {
        if relative_error(&b.report).abs() < relative_error(&bed.report).abs() {
            bed = b;
        }
    }
    if trial.is_some() && relative_error(&bed.report).abs() > DENSITY_TOLERANCE {
        // one corrective step: shift the trial target by the bin − trial offset at μ
        let mut sorted = points.clone();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let offset = bed.report.solid_fraction - interpolate(&sorted, best_mu);
        let mu2 = friction_for(&points, target - offset);
        if mu2 != best_mu {
            let b2 = settle(scenario, mu2)?;
            trials.push(trial_of("bin", &b2));
            if relative_error(&b2.report).abs() < relative_error(&bed.report).abs() {
                bed = b2;
            }
        }
    }
    bed.report.calibrated = true;
    bed.report.trials = trials;
    bed.report.trial_bin = trial.map(|t| t.bin.size);
    check_tolerance(&mut bed.report);
    Ok(bed)
}

fn unreachable(
    spec: &BedSpec,
    rho_s: f64,
    phi_loose: f64,
    phi_dense: f64,
    on: String,
    too_dense: bool,
) -> BedError {
    BedError::Unreachable {
        target: spec.bulk_density,
        lo: phi_loose * rho_s,
        hi: phi_dense * rho_s,
        max_friction: MAX_SETTLE_FRICTION,
        on,
        hint: if too_dense {
            "; a denser bed needs compaction (a lid pressing the settled bed), which is not \
             implemented"
                .into()
        } else {
            String::new()
        },
    }
}

/// Fill, settle (packing law with sliding friction `settle_friction`) and trim the bed of
/// `scenario.bed` in `scenario.bin` (steps 1–3 of the module doc). The report's calibration
/// fields are left empty.
pub fn settle(scenario: &Scenario, settle_friction: f64) -> Result<Bed, BedError> {
    let spec: &BedSpec = scenario
        .bed
        .as_ref()
        .ok_or_else(|| BedError::Invalid("the scenario has no [bed]".into()))?;
    let seed = scenario.seed;
    // A copy of the scenario whose bed-material interactions with itself and with the bin are
    // the packing law, with no explicit particles and no tools.
    let mut packing = scenario.clone();
    packing.particles.clear();
    packing.tools.clear();
    let law = InteractionSpec {
        restitution: 0.3,
        static_friction: settle_friction,
        rolling_friction: 0.0,
        normal: NormalKind::Hertz,
        surface_energy: None,
        jkr_variant: Default::default(),
        cohesion_energy_density: None,
        cohesion_area: Default::default(),
        rolling: RollingSpec::None,
    };
    let self_key = packing
        .interaction_between(&spec.material, &spec.material)
        .map(|(k, _)| k.clone())
        .ok_or_else(|| BedError::Invalid(format!("no interaction {0}-{0}", spec.material)))?;
    let bin_mat = scenario.bin.material.clone();
    let wall_keys: Vec<String> = packing
        .interactions
        .keys()
        .filter(|k| {
            Scenario::interaction_pair(k).is_some_and(|(a, b)| {
                (*a == spec.material && *b == bin_mat) || (*a == bin_mat && *b == spec.material)
            })
        })
        .cloned()
        .collect();
    for key in wall_keys.into_iter().chain([self_key]) {
        packing.interactions.insert(key, law);
    }
    let mut world = build::world(&packing)?;
    let mat = build::material_index(scenario, &spec.material);

    let [lx, ly, _] = scenario.bin.size;
    let m_density = scenario.materials[&spec.material].density;
    let fill_mass = 1.08
        * (spec.bulk_density / m_density).max(FILL_SOLID_FRACTION)
        * m_density
        * lx
        * ly
        * spec.height;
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
    // radii drawn up front (seeded), then placed layer by layer until the fill mass
    let mean_mass_guess = m_density * 4.0 / 3.0 * std::f64::consts::PI * r_max.powi(3);
    let n_guess = ((fill_mass / mean_mass_guess).ceil() as usize).max(1) * 2;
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
                2.0 * spec.height / 0.39 * FILL_SOLID_FRACTION * 1.08
            )));
        }
        for j in 0..ny {
            for i in 0..nx {
                if mass >= fill_mass || k >= radii.len() {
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
    // At least half of `settle_time`, then until at rest, for at most SETTLE_TIME_CAP ×
    // `settle_time`: the density of a pack stopped while it still consolidates depends on when
    // it stopped, which would make trial columns and bins incomparable.
    let max_steps = (SETTLE_TIME_CAP * spec.settle_time / dt).ceil() as u64;
    let min_settle = (0.5 * spec.settle_time / dt) as u64;
    let mut steps = 0u64;
    let n = world.particles().len() as f64;
    let g = scenario.gravity.iter().map(|v| v * v).sum::<f64>().sqrt();
    // "at rest": mean kinetic energy per particle below that of a fall through 1 % of a radius
    let rest = 0.01 * r_max * g * mean_mass_guess;
    let mut at_rest = false;
    while steps < max_steps {
        world.run(dt, 200.min(max_steps - steps))?;
        steps = world.steps();
        if steps >= min_settle && world.energy().kinetic() / n < rest {
            at_rest = true;
            break;
        }
    }
    let mut warnings = Vec::new();
    if !at_rest {
        warnings.push(format!(
            "the bed was not at rest after {:.3} s ({SETTLE_TIME_CAP} × bed.settle_time): mean \
             kinetic energy {:.3e} J per particle, at rest below {rest:.3e} J",
            world.time(),
            world.energy().kinetic() / n
        ));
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
        settle_friction,
        calibrated: false,
        trials: Vec::new(),
        trial_bin: None,
        warnings,
    };
    let (positions, radii) = in_id_order(p);
    Ok(Bed {
        version: 1,
        material: spec.material.clone(),
        bin: scenario.bin.size,
        periodic: world.config().domain.periodic,
        positions,
        radii,
        report,
    })
}

/// Centres (m) and radii (m) of the particles in stable-id order — deterministic whatever
/// spatial sorting the engine did.
pub(crate) fn in_id_order(p: &Particles) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&i| p.id[i]);
    (
        order.iter().map(|&i| p.pos[i].to_array()).collect(),
        order.iter().map(|&i| p.radius[i]).collect(),
    )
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
