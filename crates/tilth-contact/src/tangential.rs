//! Mindlin no-slip tangential spring with history and the Coulomb limit (SPEC §3; EDEM
//! "Hertz-Mindlin (no slip)"; LAMMPS `pair granular` tangential `mindlin`).
//!
//! The history ξ (m) is the accumulated tangential displacement at the contact point.

use glam::DVec3;

/// Brings the history ξ into the tangent plane of the current normal `n` (unit): the normal
/// component is projected out and the result rescaled to the old length |ξ|. This is the
/// LAMMPS / EDEM approximation of rotating ξ with the contact frame: it keeps the stored
/// spring length (no energy is created or lost by the frame rotation) and ξ stays ⟂ n.
/// A ξ parallel to n (no tangential direction left) becomes zero.
#[inline]
pub fn rotate_into_plane(xi: DVec3, n: DVec3) -> DVec3 {
    let xn = xi.dot(n);
    if xn == 0.0 {
        return xi;
    }
    let len2 = xi.length_squared();
    let p = xi - xn * n;
    let p2 = p.length_squared();
    if p2 > 0.0 {
        p * (len2 / p2).sqrt()
    } else {
        DVec3::ZERO
    }
}

/// Tangential force (N) of the spring-dashpot Fₜ = −Sₜ ξ − cₜ vₜ with the Coulomb limit
/// |Fₜ| ≤ `limit` = μs Fₙ,rep. `xi` is the already-updated history (m), `st` the stiffness Sₜ
/// (N/m), `ct` the damping coefficient (kg/s), `vt` the tangential relative velocity (m/s).
///
/// On slip (|trial Fₜ| > limit) the total tangential force is set to the limit along the trial
/// force, and ξ is reset to −Fₜ/Sₜ so the *spring* force alone sits on the limit. The damping
/// part is thus not added on top while sliding (friction is the dissipation then, as in
/// Cundall–Strack and EDEM): |Fₜ| never exceeds the limit, and the stored spring energy never
/// exceeds limit²/(2Sₜ). (LAMMPS instead keeps spring + damping on the limit; the two agree
/// when vₜ → 0.) With Sₜ = 0 (no overlap) ξ is reset to zero.
#[inline]
pub fn coulomb_spring(xi: &mut DVec3, st: f64, ct: f64, vt: DVec3, limit: f64) -> DVec3 {
    let trial = -st * *xi - ct * vt;
    let t2 = trial.length_squared();
    if t2 > limit * limit {
        let ft = trial * (limit / t2.sqrt());
        *xi = if st > 0.0 { -ft / st } else { DVec3::ZERO };
        ft
    } else {
        trial
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_along_the_normal_vanishes_and_in_plane_is_untouched() {
        assert_eq!(
            rotate_into_plane(DVec3::new(0.0, 0.0, 2e-6), DVec3::Z),
            DVec3::ZERO
        );
        let xi = DVec3::new(1e-6, -2e-6, 0.0);
        assert_eq!(rotate_into_plane(xi, DVec3::Z), xi);
    }

    #[test]
    fn slip_puts_the_spring_on_the_limit() {
        let mut xi = DVec3::new(1e-3, 0.0, 0.0);
        let f = coulomb_spring(&mut xi, 1e4, 0.5, DVec3::new(1.0, 0.0, 0.0), 2.0);
        assert!((f.length() - 2.0).abs() < 1e-15 && f.x < 0.0);
        assert!((xi.length() * 1e4 - 2.0).abs() < 1e-12);
        // Below the limit: the plain spring-dashpot.
        let mut xi = DVec3::new(1e-5, 0.0, 0.0);
        let f = coulomb_spring(&mut xi, 1e4, 0.5, DVec3::new(0.0, 0.1, 0.0), 2.0);
        assert_eq!(f, DVec3::new(-0.1, -0.05, 0.0));
    }
}
