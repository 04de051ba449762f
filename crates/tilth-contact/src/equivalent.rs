//! Equivalent (effective) properties of a contact pair (SPEC §3, EDEM / Johnson 1985 §4–5):
//! 1/E* = (1−ν₁²)/E₁ + (1−ν₂²)/E₂; 1/G* = (2−ν₁)/G₁ + (2−ν₂)/G₂; 1/R* = 1/R₁ + 1/R₂;
//! 1/m* = 1/m₁ + 1/m₂. Geometry is R₂ = ∞, m₂ = ∞ (pass `f64::INFINITY`).

use crate::material::Material;

/// Effective Young's modulus E* (Pa).
#[inline]
pub fn effective_youngs_modulus(m1: &Material, m2: &Material) -> f64 {
    let c = |m: &Material| (1.0 - m.poisson * m.poisson) / m.youngs_modulus();
    1.0 / (c(m1) + c(m2))
}

/// Effective shear modulus G* (Pa), EDEM's Mindlin form.
#[inline]
pub fn effective_shear_modulus(m1: &Material, m2: &Material) -> f64 {
    let c = |m: &Material| (2.0 - m.poisson) / m.shear_modulus;
    1.0 / (c(m1) + c(m2))
}

/// Harmonic combination 1/x* = 1/x₁ + 1/x₂, with x₂ = ∞ giving x₁ (geometry). Used for R* (m)
/// and m* (kg).
#[inline]
pub fn harmonic(x1: f64, x2: f64) -> f64 {
    if x2.is_infinite() {
        x1
    } else if x1.is_infinite() {
        x2
    } else {
        x1 * x2 / (x1 + x2)
    }
}

/// Equivalent radius R* (m); `r2 = f64::INFINITY` for geometry.
#[inline]
pub fn equivalent_radius(r1: f64, r2: f64) -> f64 {
    harmonic(r1, r2)
}

/// Equivalent mass m* (kg); `m2 = f64::INFINITY` for geometry.
#[inline]
pub fn equivalent_mass(m1: f64, m2: f64) -> f64 {
    harmonic(m1, m2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equivalent_properties() {
        let s = Material::SOIL;
        // E = 2G(1+ν) = 2.76 MPa; same material: E* = E / (2(1−ν²)), G* = G / (2(2−ν)).
        assert_eq!(s.youngs_modulus(), 2.76e6);
        let e_star = effective_youngs_modulus(&s, &s);
        assert!((e_star / (2.76e6 / (2.0 * (1.0 - 0.38 * 0.38))) - 1.0).abs() < 1e-15);
        let g_star = effective_shear_modulus(&s, &s);
        assert!((g_star / (1e6 / (2.0 * (2.0 - 0.38))) - 1.0).abs() < 1e-15);
        // Against a rigid wall E* → E/(1−ν²).
        let rigid = Material {
            shear_modulus: 1e300,
            ..s
        };
        assert!(
            (effective_youngs_modulus(&s, &rigid) / (2.76e6 / (1.0 - 0.38 * 0.38)) - 1.0).abs()
                < 1e-12
        );
        assert_eq!(equivalent_radius(0.004, 0.004), 0.002);
        assert_eq!(equivalent_radius(0.004, f64::INFINITY), 0.004);
        assert_eq!(equivalent_mass(f64::INFINITY, 2.0), 2.0);
        assert!((equivalent_mass(1.0, 3.0) - 0.75).abs() < 1e-16);
    }
}
