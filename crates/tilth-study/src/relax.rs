//! Relaxing a saved bed under the run's own contact law before tillage starts.
//!
//! A bed is settled once with a cohesionless packing law and shared by runs with different
//! contact parameters (SPEC §5). When a run switches JKR cohesion on, every bed contact snaps
//! from its packing overlap (≈ 0.02 R) to the JKR equilibrium δ₀ = a₀²/(3R*),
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

use crate::bed::Bed;
use crate::build;
use crate::run::{Observer, RunError};
use crate::scenario::Scenario;

/// Largest step fraction of the Rayleigh step used while relaxing.
pub const RELAX_STEP_FRACTION: f64 = 0.05;

/// The bed after `s.time.relax_time` seconds under the scenario's contact law, at rest.
/// Returns the bed unchanged when the relax time is zero.
pub fn relax(s: &Scenario, bed: &Bed, obs: &mut dyn Observer) -> Result<Bed, RunError> {
    let t = s.time.relax_time;
    if t <= 0.0 || bed.positions.is_empty() {
        return Ok(bed.clone());
    }
    let mut alone = s.clone();
    alone.particles.clear();
    let mut world = build::world(&alone)?;
    let material = build::material_index(s, &bed.material);
    bed.add_to(&mut world, material)?;
    let ts = world.time_step(s.time.step_fraction.min(RELAX_STEP_FRACTION))?;
    let steps = (t / ts.dt).ceil() as u64;
    obs.message(&format!(
        "relaxing the bed under the run's contact law: {steps} steps of {:.3e} s ({:.3} × Rayleigh step) …",
        ts.dt, ts.fraction
    ));
    world.run(ts.dt, steps).map_err(RunError::Stopped)?;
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
