//! Time-step checks beyond the Rayleigh step (SPEC §3 "time step").
//!
//! The Rayleigh step bounds the elastic (Hertz) contact, but JKR cohesion adds a stiffer
//! regime: just inside the cut-off −δc the attraction grows with a slope dF/dδ ≈ −2.5×10⁴ N/m
//! for the paper's soil, ten times the Hertz stiffness at rest, so a pair snaps together with
//! an e-folding time τ = √(m*/|dF/dδ|) ≈ 0.17 Δt_R ([`tilth_contact::Jkr::snap_time`]). An
//! explicit step above about 0.4 τ integrates the snap-in badly: cohesive soil gains energy.
//! Measured on a 517-particle bed at γ = 100 J/m²: 10 % of Δt_R (0.63 τ) gains energy and stops
//! on the energy check, 5 % (0.31 τ) and 2.5 % settle to the same state.

use tilth_contact::equivalent::effective_youngs_modulus;
use tilth_contact::Jkr;
use tilth_dem::World;

use crate::scenario::{NormalKind, Scenario};

/// Largest step, as a fraction of the JKR snap time τ, before a warning.
pub const JKR_SNAP_FRACTION_WARN: f64 = 0.4;

/// A warning when `dt` (s) exceeds [`JKR_SNAP_FRACTION_WARN`] × the JKR snap time of the
/// smallest particle's own-material pair, if that pair is JKR-cohesive.
pub fn jkr_step_warning(s: &Scenario, world: &World, dt: f64, rayleigh: f64) -> Option<String> {
    let p = world.particles();
    let slot = (0..p.len()).min_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]))?;
    let name = crate::build::material_names(s)
        .into_iter()
        .nth(p.material[slot] as usize)?;
    let (_, spec) = s.interaction_between(&name, &name)?;
    if spec.normal != NormalKind::Jkr {
        return None;
    }
    let mat = crate::build::material(&s.materials[&name]);
    let jkr = Jkr::new(
        spec.surface_energy.unwrap_or(0.0),
        effective_youngs_modulus(&mat, &mat),
    );
    let r = p.radius[slot];
    let tau = jkr.snap_time(0.5 * r, 0.5 * p.mass[slot])?;
    (dt > JKR_SNAP_FRACTION_WARN * tau).then(|| {
        format!(
            "warning: the time step {dt:.3e} s is {:.2} × the JKR snap-in time τ = {tau:.3e} s of \
             interactions.{name}-{name} (the cut-off stiffness; τ = {:.3} × the Rayleigh step). \
             Above {JKR_SNAP_FRACTION_WARN} τ cohesive contacts gain energy as they snap together: \
             use time.step_fraction ≤ {:.3}",
            dt / tau,
            tau / rayleigh,
            JKR_SNAP_FRACTION_WARN * tau / rayleigh
        )
    })
}
