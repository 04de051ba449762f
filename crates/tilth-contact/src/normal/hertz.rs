//! Hertz-Mindlin elastic contact of two spheres (SPEC §3; Johnson 1985, Contact Mechanics §4.2
//! and §7.2; EDEM theory reference "Hertz-Mindlin (no slip)").

/// Hertz normal force Fₙ = (4/3) E* √R* δ^{3/2} (N), for E* (Pa), R* (m), δ ≥ 0 (m).
#[inline]
pub fn force(e_star: f64, r_star: f64, delta: f64) -> f64 {
    (4.0 / 3.0) * e_star * (r_star * delta).sqrt() * delta
}

/// Elastic energy of a Hertz contact U = ∫Fₙ dδ = (8/15) E* √R* δ^{5/2} (J).
#[inline]
pub fn energy(e_star: f64, r_star: f64, delta: f64) -> f64 {
    (8.0 / 15.0) * e_star * (r_star * delta).sqrt() * delta * delta
}

/// Normal stiffness Sₙ = 2E*√(R*δ) = dFₙ/dδ (N/m), used by the damping (SPEC §3).
#[inline]
pub fn normal_stiffness(e_star: f64, r_star: f64, delta: f64) -> f64 {
    2.0 * e_star * (r_star * delta).sqrt()
}

/// Mindlin tangential stiffness Sₜ = 8G*√(R*δ) (N/m) (SPEC §3; Mindlin 1949).
#[inline]
pub fn tangential_stiffness(g_star: f64, r_star: f64, delta: f64) -> f64 {
    8.0 * g_star * (r_star * delta).sqrt()
}
