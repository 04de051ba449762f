//! Relaxing a saved bed under the run's own contact law before tillage starts.
//!
//! A bed is settled once with a cohesionless packing law, consolidated under the scenario's
//! own law ([`crate::bed::consolidation`]) and shared by runs with different contact
//! parameters (SPEC §5). When a run's law differs from the one the bed was consolidated with —
//! another surface energy in a campaign, or a bed made with `bed.consolidate = false` — its
//! contacts move from their old overlap to the new JKR equilibrium δ₀ = a₀²/(3R*),
//! a₀³ = 9πγR*²/E* (≈ 0.12 R at γ = 61.55 J/m², 0.16 R at 100 J/m²), all at once. Near the
//! JKR cut-off −δc the force–overlap curve is very steep (on the stable branch a is just above
//! the turning point of δ(a)), so this synchronous snap-in needs a shorter step than the
//! Rayleigh step suggests: at 10 % of Δt_R and γ = 100 J/m² a 500-particle bed gains energy
//! (the run stops on the energy check), at 5 % and 2.5 % it settles to the same state.
//!
//! So a fresh run first integrates the bed alone (no tools) under its own law, at
//! min(run step, 5 % Δt_R), for `time.relax_time`, then starts tillage at t = 0 from the
//! relaxed positions at rest. Deterministic (same bed, scenario and thread count → same
//! positions).
//!
//! Replicates from one bed: the particles start the relaxation with random velocities of
//! speed `time.relax_jitter` (directions uniform on the sphere, drawn from `seed`), so runs of
//! one saved bed with different seeds settle into different microstates of the same packing —
//! what a new soil preparation is in the soil bin. Without it, a campaign's replicated centre
//! points on a shared bed would be bit-identical and the pure error zero.

use crate::bed::Bed;
use crate::build;
use crate::run::{Observer, RunError};
use crate::scenario::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::DVec3;

/// Largest step fraction of the Rayleigh step used while relaxing.
pub const RELAX_STEP_FRACTION: f64 = 0.05;

/// Times the relaxation halves its step after a stop before it gives up (5 % → 2.5 % → 1.25 %
/// → 0.625 % of the Rayleigh step).
pub const RELAX_RETRIES: u32 = 3;

/// The bed after `s.time.relax_time` seconds under the scenario's contact law, at rest.
/// Returns the bed unchanged when the relax time is zero.
///
/// The snap-in of every bed contact at once is the hardest moment of a run: with strong
/// damping (soil–soil restitution 0.1) and strong rolling friction (μr 0.41, whose torque
/// scales with the large repulsive JKR force) a 23,000-particle bed gains energy at 5 % of the
/// Rayleigh step while the same bed relaxes at 2.5 %. So a relaxation stopped by a diagnosis
/// starts again from the saved bed at half the step, up to [`RELAX_RETRIES`] times, and says
/// so; the run itself keeps the scenario's step.
pub fn relax(s: &Scenario, bed: &Bed, obs: &mut dyn Observer) -> Result<Bed, RunError> {
    let t = s.time.relax_time;
    if t <= 0.0 || bed.positions.is_empty() {
        return Ok(bed.clone());
    }
    let mut fraction = s.time.step_fraction.min(RELAX_STEP_FRACTION);
    let mut attempt = 0;
    loop {
        match relax_at(s, bed, fraction, obs) {
            Ok(out) => return Ok(out),
            Err(RunError::Stopped(d)) if attempt < RELAX_RETRIES => {
                obs.message(&format!(
                    "warning: the bed's relaxation stopped at {:.4} × the Rayleigh step ({d}); \
                     relaxing again at half the step",
                    fraction
                ));
                fraction *= 0.5;
                attempt += 1;
            }
            Err(e) => return Err(e),
        }
    }
}

fn relax_at(
    s: &Scenario,
    bed: &Bed,
    fraction: f64,
    obs: &mut dyn Observer,
) -> Result<Bed, RunError> {
    let t = s.time.relax_time;
    let (world, ts) = relax_world(s, bed, fraction)?;
    let steps = (t / ts.dt).ceil() as u64;
    obs.message(&format!(
        "relaxing the bed under the run's contact law: {steps} steps of {:.3e} s ({:.3} × Rayleigh step) …",
        ts.dt, ts.fraction
    ));
    let stopped = |e: tilth_dem::EngineError| match e {
        tilth_dem::EngineError::Diagnosis(d) => RunError::Stopped(d),
        other => RunError::Invalid(other.to_string()),
    };
    let mut engine = crate::backend::engine(world, s.performance.backend, "relaxing the bed")
        .map_err(stopped)?;
    engine.run(ts.dt, steps).map_err(stopped)?;
    let world = engine.into_world().map_err(stopped)?;
    let (positions, _) = crate::bed::in_id_order(world.particles());
    if positions.len() != bed.positions.len() {
        return Err(RunError::Invalid(format!(
            "relaxing the bed lost particles ({} of {})",
            bed.positions.len() - positions.len(),
            bed.positions.len()
        )));
    }
    let mut out = bed.clone();
    out.positions = positions;
    Ok(out)
}

/// The world a relaxation steps: the scenario's bin and walls without its tools, the bed's
/// particles stirred by `time.relax_jitter` from `seed`, and its step at `fraction` × the
/// Rayleigh step (also the `paper-relax` bench case).
pub fn relax_world(
    s: &Scenario,
    bed: &Bed,
    fraction: f64,
) -> Result<(tilth_dem::World, tilth_dem::TimeStep), RunError> {
    let mut alone = s.clone();
    alone.particles.clear();
    // the exact engine: sleeping particles are validated for tillage runs, not for relaxing
    alone.performance.sleep = None;
    let mut world = build::world(&alone)?;
    let material = build::material_index(s, &bed.material);
    bed.add_to(&mut world, material)?;
    stir(&mut world, s.time.relax_jitter, s.seed);
    let ts = world.time_step(fraction)?;
    Ok((world, ts))
}

/// Give every particle a velocity of magnitude `speed` (m/s) in a direction drawn uniformly on
/// the unit sphere (z uniform in [−1, 1], azimuth uniform), from a generator seeded by `seed`,
/// in slot order.
fn stir(world: &mut tilth_dem::World, speed: f64, seed: u64) {
    if speed <= 0.0 {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5717_BED5);
    for v in world.particles_mut().vel.iter_mut() {
        let z: f64 = rng.gen_range(-1.0..=1.0);
        let phi: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let s = (1.0 - z * z).max(0.0).sqrt();
        *v = speed * DVec3::new(s * phi.cos(), s * phi.sin(), z);
    }
}
