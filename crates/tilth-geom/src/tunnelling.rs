//! The skin / time-step rule that keeps thin parts (8 mm blade, 3 mm shield) from being
//! tunnelled through.
//!
//! Sphere–mesh contacts are found by closest point; the normal flips, and the particle is
//! pushed out on the wrong side, only if its centre crosses the part's mid-surface. Let
//! Δ = (v_tool + v_particle)·Δt be the largest relative displacement in one step (m), with
//! v_tool the largest speed of any tool point (|V| + |Ω| r_max) and v_particle the largest
//! particle speed. The rule has two parts:
//!
//! 1. **Per step**: Δ ≤ h_min, the thinnest half-thickness. Even a contact first seen at the
//!    face cannot carry the centre past the mid-surface in one step.
//! 2. **Between neighbour rebuilds**: candidate particle–triangle pairs are gathered within
//!    radius + skin in the tool's body frame and rebuilt once any particle has moved skin/2
//!    *relative to the tool* (displacement measured in the body frame). The check runs every
//!    step, so the relative travel since a rebuild is below skin/2 + Δ; it stays below the skin
//!    iff Δ ≤ skin/2. At least ⌊skin/(2Δ)⌋ steps then pass between rebuilds.

use crate::error::{positive, GeomError};

/// Result of [`check_tunnelling`]. Lengths in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TunnellingReport {
    /// Δ = (v_tool + v_particle)·Δt (m).
    pub step_displacement: f64,
    /// Thinnest half-thickness h_min (m): limit of rule 1.
    pub half_thickness: f64,
    /// skin/2 (m): limit of rule 2.
    pub half_skin: f64,
    /// Rule 1 holds: Δ ≤ h_min.
    pub step_ok: bool,
    /// Rule 2 holds: Δ ≤ skin/2.
    pub rebuild_ok: bool,
    /// Steps that must pass before a rebuild can be due, ⌊skin/(2Δ)⌋.
    pub min_steps_between_rebuilds: u64,
}

impl TunnellingReport {
    /// Both rules hold.
    pub fn satisfied(&self) -> bool {
        self.step_ok && self.rebuild_ok
    }
}

/// Applies the rule of the module docs. Speeds in m/s, time step in s, skin and the thinnest
/// half-thickness in m.
pub fn check_tunnelling(
    max_tool_speed: f64,
    max_particle_speed: f64,
    time_step: f64,
    skin: f64,
    min_half_thickness: f64,
) -> Result<TunnellingReport, GeomError> {
    if !(max_tool_speed.is_finite() && max_tool_speed >= 0.0) {
        return Err(GeomError::param(
            "max_tool_speed",
            max_tool_speed,
            "a finite value ≥ 0 m/s",
        ));
    }
    if !(max_particle_speed.is_finite() && max_particle_speed >= 0.0) {
        return Err(GeomError::param(
            "max_particle_speed",
            max_particle_speed,
            "a finite value ≥ 0 m/s",
        ));
    }
    positive("time_step", time_step)?;
    positive("skin", skin)?;
    positive("min_half_thickness", min_half_thickness)?;
    let step = (max_tool_speed + max_particle_speed) * time_step;
    let half_skin = skin / 2.0;
    Ok(TunnellingReport {
        step_displacement: step,
        half_thickness: min_half_thickness,
        half_skin,
        step_ok: step <= min_half_thickness,
        rebuild_ok: step <= half_skin,
        min_steps_between_rebuilds: if step > 0.0 {
            (half_skin / step).floor().min(u64::MAX as f64) as u64
        } else {
            u64::MAX
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rayleigh step of SPEC §3 for the paper's soil, R = 4 mm.
    fn rayleigh() -> f64 {
        let (r, rho, g, nu): (f64, f64, f64, f64) = (0.004, 1850.0, 1e6, 0.38);
        std::f64::consts::PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766)
    }

    #[test]
    fn paper_set_up_is_safe_and_large_steps_are_not() {
        let dt_r = rayleigh();
        assert!((dt_r - 5.77e-4).abs() < 1e-5, "{dt_r}");
        // tool: descent 0.775 m/s plus tip 15.708 rad/s × 0.245 m; particles thrown at up to 5 m/s
        let v_tool = 0.775 + 15.708 * 0.245;
        let skin = 0.1 * 0.008;
        let h = 0.0015; // 3 mm shield
        let r = check_tunnelling(v_tool, 5.0, 0.05 * dt_r, skin, h).unwrap();
        assert!(r.satisfied(), "{r:?}");
        assert!((r.step_displacement - (v_tool + 5.0) * 0.05 * dt_r).abs() < 1e-15);
        assert_eq!(
            r.min_steps_between_rebuilds,
            (0.0004 / r.step_displacement).floor() as u64
        );
        assert!(r.min_steps_between_rebuilds >= 1);
        // EDEM's usual 20 %: the shield is still safe per step, but the skin is outrun
        let r = check_tunnelling(v_tool, 5.0, 0.2 * dt_r, skin, h).unwrap();
        assert!(r.step_ok && !r.rebuild_ok, "{r:?}");
        assert_eq!(r.min_steps_between_rebuilds, 0);
        // a full Rayleigh step moves 5.5 mm: tunnels through the 3 mm shield
        let r = check_tunnelling(v_tool, 5.0, dt_r, 0.02, h).unwrap();
        assert!(!r.step_ok && !r.satisfied());
        // boundary: exactly at the limits is allowed
        let r = check_tunnelling(1.0, 0.0, 1e-3, 2e-3, 1e-3).unwrap();
        assert!(r.step_ok && r.rebuild_ok);
        let e = check_tunnelling(1.0, -1.0, 1e-3, 1e-3, 1e-3).unwrap_err();
        assert!(e.to_string().contains("max_particle_speed = -1"), "{e}");
    }
}
