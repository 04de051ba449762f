//! EDEM's restitution damping for Hertz-Mindlin (SPEC §3; EDEM theory reference, after
//! Tsuji et al. 1992): β = ln e / √(ln²e + π²), Fₙᵈ = −2√(5/6) β √(Sₙ m*) vₙ,
//! Fₜᵈ = −2√(5/6) β √(Sₜ m*) vₜ. Because Sₙ ∝ δ^{1/2}, the damping coefficient scales as
//! δ^{1/4}, which makes the restitution independent of the impact speed (Tsuji 1992).

/// β = ln e / √(ln²e + π²), in (−1, 0]; e = 1 gives exactly 0.
#[inline]
pub fn beta(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// The non-negative factor −2√(5/6) β, so that the damping coefficient (kg/s) of a spring of
/// stiffness S (N/m) is `factor · √(S m*)`.
#[inline]
pub fn damping_factor(restitution: f64) -> f64 {
    -2.0 * (5.0f64 / 6.0).sqrt() * beta(restitution)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_is_the_damping_ratio_of_the_linear_oscillator_with_restitution_e() {
        // A linear spring-dashpot with damping ratio ζ rebounds with e = exp(−πζ/√(1−ζ²));
        // β = −ζ inverts that relation.
        for e in [0.01, 0.1, 0.3, 0.5, 0.8, 0.99] {
            let b = beta(e);
            assert!(b < 0.0 && b > -1.0);
            let e_back = (std::f64::consts::PI * b / (1.0 - b * b).sqrt()).exp();
            assert!((e_back / e - 1.0).abs() < 1e-14, "e = {e}: {e_back}");
        }
        assert_eq!(beta(1.0), 0.0);
        assert_eq!(damping_factor(1.0), 0.0);
    }
}
