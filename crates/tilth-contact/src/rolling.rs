//! Rolling resistance, EDEM's constant directional torque "CDT" (type A) model (SPEC §3;
//! Ai, Chen, Rotter & Ooi 2011, model A): τᵢ = −μr Fₙ,rep Rᵢ ω̂ᵢ.

use glam::DVec3;

/// Rolling-resistance sub-model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum RollingModel {
    None,
    /// EDEM standard (type A, constant directional torque): τᵢ = −μr Fₙ,rep Rᵢ ω̂ᵢ, clamped.
    #[default]
    Cdt,
}

/// CDT torque (N m) on one sphere: −`magnitude`·ω̂ with `magnitude` = μr Fₙ,rep Rᵢ (N m), ω̂ the
/// unit angular velocity (zero torque when ω = 0). The magnitude is clamped to I|ω|/dt, so this
/// contact alone can at most stop the sphere within one step and never reverse ω. The clamp is
/// per contact: several contacts together can still overshoot by their sum; with the clamp each
/// only removes what it could in a step. `inertia` (kg m²) may be ∞ (geometry; then the arm is 0).
#[inline]
pub fn cdt_torque(magnitude: f64, omega: DVec3, inertia: f64, dt: f64) -> DVec3 {
    let w = omega.length();
    if w.is_nan() || w <= 0.0 || magnitude.is_nan() || magnitude <= 0.0 {
        return DVec3::ZERO;
    }
    let m = magnitude.min(inertia * w / dt);
    omega * (-m / w)
}
