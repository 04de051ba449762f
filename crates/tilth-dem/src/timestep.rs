//! The time step as a fraction of the Rayleigh step of the smallest particle (SPEC §3):
//! Δt_R = π R √(ρ/G) / (0.1631ν + 0.8766) (`tilth_contact::rayleigh_time_step`).
//! A fraction above 1 or ≤ 0 is refused; above 0.4 it is allowed with a warning.

use crate::error::DemError;
use tilth_contact::check_step_fraction;

/// A validated time step.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeStep {
    /// The step (s).
    pub dt: f64,
    /// Rayleigh step of the smallest particle (s).
    pub rayleigh: f64,
    /// dt / Δt_R, in (0, 1].
    pub fraction: f64,
    /// A warning to print when the fraction exceeds 0.4.
    pub warning: Option<String>,
}

impl TimeStep {
    /// dt = `fraction` · `rayleigh` (s); errors name `time_step_fraction` when outside (0, 1].
    pub fn from_fraction(fraction: f64, rayleigh: f64) -> Result<Self, DemError> {
        let f = check_step_fraction(fraction)?;
        if !(rayleigh.is_finite() && rayleigh > 0.0) {
            return Err(DemError::out_of_range(
                "rayleigh time step",
                rayleigh,
                "(0, ∞) s",
            ));
        }
        let warning = f.warn.then(|| {
            format!(
                "time step fraction {fraction} exceeds 0.4 of the Rayleigh step ({rayleigh:.3e} s): \
                 dense packs may be unstable; 0.05–0.2 is usual"
            )
        });
        Ok(TimeStep {
            dt: fraction * rayleigh,
            rayleigh,
            fraction,
            warning,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_outside_zero_one_are_refused_and_above_point_four_warned() {
        assert!(TimeStep::from_fraction(1.2, 1e-4)
            .unwrap_err()
            .to_string()
            .contains("time_step_fraction"));
        assert!(TimeStep::from_fraction(0.0, 1e-4).is_err());
        assert!(TimeStep::from_fraction(f64::NAN, 1e-4).is_err());
        let t = TimeStep::from_fraction(0.5, 1e-4).unwrap();
        assert!(t.warning.is_some());
        assert!((t.dt - 5e-5).abs() < 1e-20);
        assert!(TimeStep::from_fraction(0.05, 1e-4)
            .unwrap()
            .warning
            .is_none());
    }
}
