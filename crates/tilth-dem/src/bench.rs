//! Standard performance cases (SPEC §9), defined exactly so that another engine can run them:
//!
//! `settle-hertz`: 20,000 soil spheres (R = 4 mm, ρ = 1850 kg/m³, ν = 0.38, G = 1 MPa) on a
//! 25 × 25 × 32 simple-cubic lattice of spacing 2.1 R (centres at (i + ½)·2.1R in x and y,
//! 1.05 R + k·2.1 R in z), each coordinate jittered uniformly by ±0.025 R (ChaCha8, seed 1),
//! periodic in x and y (box 25 · 2.1 R square), a floor plane at z = 0, gravity 9.81 m/s² along
//! −z, Hertz-Mindlin with e = 0.45, μs = 0.5, μr = 0.21 (CDT), Verlet skin 0.1 × diameter,
//! 8,000 steps at 5 % of the Rayleigh step. The floor is a second material with the soil's
//! elastic properties and a Hertz-Mindlin interaction with the same e, μs, μr (no adhesion).
//! `settle-jkr` / `settle-jkr-edem`: the same with JKR γ = 75 J/m² between particles,
//! hysteretic / EDEM (non-hysteretic) variant.

use crate::domain::Domain;
use crate::error::DemError;
use crate::materials::MaterialTable;
use crate::walls::{Plane, Wall};
use crate::world::{World, WorldConfig};
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_contact::{Interaction, JkrVariant, Material, NormalModel, RollingModel};

/// The standard cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchCase {
    SettleHertz,
    SettleJkr,
    SettleJkrEdem,
}

impl BenchCase {
    /// All cases, in the order `all` runs them.
    pub const ALL: [BenchCase; 3] = [
        BenchCase::SettleHertz,
        BenchCase::SettleJkr,
        BenchCase::SettleJkrEdem,
    ];

    /// The case's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            BenchCase::SettleHertz => "settle-hertz",
            BenchCase::SettleJkr => "settle-jkr",
            BenchCase::SettleJkrEdem => "settle-jkr-edem",
        }
    }

    /// Parses a case name.
    pub fn from_name(s: &str) -> Option<BenchCase> {
        BenchCase::ALL.into_iter().find(|c| c.name() == s)
    }

    /// Steps of the standard case.
    pub const STANDARD_STEPS: u64 = 8_000;
}

/// One benchmark result (JSON keys exactly these).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchResult {
    pub case: String,
    pub particles: usize,
    pub steps: u64,
    pub threads: usize,
    /// Wall-clock time of the steps (s), set-up excluded.
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    /// Wall seconds per stage of the timed steps (a device backend's host stages only).
    pub profile: crate::StageProfile,
    /// The engine backend that ran it: "cpu" or a device backend's name (e.g. "gpu").
    #[serde(default = "cpu_backend")]
    pub backend: String,
}

fn cpu_backend() -> String {
    "cpu".into()
}

/// Soil of the paper (SPEC §2): ρ = 1850 kg/m³, ν = 0.38, G = 1 MPa.
pub const SOIL: Material = Material {
    density: 1850.0,
    poisson: 0.38,
    shear_modulus: 1.0e6,
};

/// Radius of the bench spheres (m).
pub const RADIUS: f64 = 0.004;

/// Lattice size of the settle cases (x, y, z).
pub const LATTICE: [usize; 3] = [25, 25, 32];

/// Builds the world of a settle case with `threads` threads, and returns it with its time step (s).
pub fn settle_world(case: BenchCase, threads: usize) -> Result<(World, f64), DemError> {
    let hertz = Interaction {
        restitution: 0.45,
        static_friction: 0.5,
        rolling_friction: 0.21,
        normal: NormalModel::Hertz,
        cohesion: None,
        rolling: RollingModel::Cdt,
    };
    let soil_soil = match case {
        BenchCase::SettleHertz => hertz,
        BenchCase::SettleJkr => Interaction {
            normal: NormalModel::Jkr {
                surface_energy: 75.0,
                variant: JkrVariant::Hysteretic,
            },
            ..hertz
        },
        BenchCase::SettleJkrEdem => Interaction {
            normal: NormalModel::Jkr {
                surface_energy: 75.0,
                variant: JkrVariant::Edem,
            },
            ..hertz
        },
    };
    let materials = MaterialTable::new(
        &[SOIL, SOIL],
        &[((0, 0), soil_soil), ((0, 1), hertz), ((1, 1), hertz)],
    )?;
    let r = RADIUS;
    let a = 2.1 * r;
    let [nx, ny, nz] = LATTICE;
    let lo = DVec3::ZERO;
    let hi = DVec3::new(nx as f64 * a, ny as f64 * a, 2.0 * nz as f64 * a);
    let mut config = WorldConfig::new(Domain::new(lo, hi, [true, true, false])?);
    config.threads = threads;
    config.skin = Some(0.1 * 2.0 * r);
    let mut world = World::new(config, materials)?;
    world.add_wall(Wall::plane("floor", Plane::new(DVec3::ZERO, DVec3::Z)?, 1))?;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let j = 0.025 * r;
    for k in 0..nz {
        for jy in 0..ny {
            for ix in 0..nx {
                let c = DVec3::new(
                    (ix as f64 + 0.5) * a,
                    (jy as f64 + 0.5) * a,
                    0.5 * a + k as f64 * a,
                );
                let jit = DVec3::new(
                    rng.gen_range(-j..=j),
                    rng.gen_range(-j..=j),
                    rng.gen_range(-j..=j),
                );
                world.add_particle(c + jit, r, 0)?;
            }
        }
    }
    let dt = world.time_step(0.05)?.dt;
    Ok((world, dt))
}

/// Runs `steps` steps of `case` with `threads` threads and times them.
pub fn run(
    case: BenchCase,
    threads: usize,
    steps: u64,
) -> Result<BenchResult, Box<dyn std::error::Error + Send + Sync>> {
    let (mut world, dt) = settle_world(case, threads)?;
    // the first step builds the lists and the first forces: part of the set-up
    world.step(dt)?;
    world.reset_profile();
    time_engine(case.name(), &mut world, dt, steps, threads)
}

/// Times `steps` steps of `dt` (s) of the world of the case named `case` on any backend: the engine is given after
/// its set-up (for the CPU, [`settle_world`] and one step; a device backend built from that
/// world also uploads it within the timed steps, and its state is brought back after them).
pub fn time_engine(
    case: &str,
    engine: &mut dyn crate::Engine,
    dt: f64,
    steps: u64,
    threads: usize,
) -> Result<BenchResult, Box<dyn std::error::Error + Send + Sync>> {
    let start = std::time::Instant::now();
    engine.run(dt, steps)?;
    let wall_s = start.elapsed().as_secs_f64();
    let backend = engine.backend().to_string();
    let world = engine.world()?;
    let n = world.particles().len();
    Ok(BenchResult {
        case: case.to_string(),
        particles: n,
        steps,
        threads,
        wall_s,
        particle_steps_per_s: n as f64 * steps as f64 / wall_s,
        profile: *world.profile(),
        backend,
    })
}
