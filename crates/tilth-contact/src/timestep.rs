//! Rayleigh time step (SPEC §3; EDEM's critical step after Ning & Thornton / Li et al. 2005):
//! Δt_R = π R √(ρ/G) / (0.1631ν + 0.8766).

use crate::error::{check, ContactError};
use crate::material::Material;

/// Rayleigh time step Δt_R = π R √(ρ/G) / (0.1631ν + 0.8766) (s) for radius `radius` (m).
/// Use the smallest particle radius of the system.
#[inline]
pub fn rayleigh_time_step(material: &Material, radius: f64) -> f64 {
    std::f64::consts::PI * radius * (material.density / material.shear_modulus).sqrt()
        / (0.1631 * material.poisson + 0.8766)
}

/// Above this fraction of Δt_R a step is allowed but warned about (SPEC §3).
pub const STEP_FRACTION_WARN: f64 = 0.4;

/// Result of [`check_step_fraction`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFraction {
    /// The fraction of Δt_R, in (0, 1].
    pub fraction: f64,
    /// True when the fraction exceeds [`STEP_FRACTION_WARN`] (0.4): the caller should warn.
    pub warn: bool,
}

/// Validates a time-step fraction of Δt_R: an error outside (0, 1] (field `time_step_fraction`),
/// a warning flag above 0.4.
pub fn check_step_fraction(fraction: f64) -> Result<StepFraction, ContactError> {
    check(
        fraction > 0.0 && fraction <= 1.0,
        "time_step_fraction",
        fraction,
        "(0, 1] of the Rayleigh step",
    )?;
    Ok(StepFraction {
        fraction,
        warn: fraction > STEP_FRACTION_WARN,
    })
}
