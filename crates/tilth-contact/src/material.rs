//! Bulk materials (SPEC §2): density, Poisson's ratio, shear modulus; E = 2G(1+ν).

use crate::error::{check, ContactError};

/// A bulk material. SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Particle (solid) density ρ, kg/m³.
    pub density: f64,
    /// Poisson's ratio ν, dimensionless, in (−1, 0.5).
    pub poisson: f64,
    /// Shear modulus G, Pa. Young's modulus E = 2G(1+ν).
    pub shear_modulus: f64,
}

impl Material {
    /// The paper's soil (SPEC §2): ρ = 1850 kg/m³, ν = 0.38, G = 1 MPa.
    pub const SOIL: Material = Material {
        density: 1850.0,
        poisson: 0.38,
        shear_modulus: 1.0e6,
    };
    /// The paper's steel 65Mn (SPEC §2): ρ = 7865 kg/m³, ν = 0.3, G = 79 GPa.
    pub const STEEL: Material = Material {
        density: 7865.0,
        poisson: 0.3,
        shear_modulus: 7.9e10,
    };

    /// Young's modulus E = 2G(1+ν) (Pa), the isotropic-elasticity identity.
    #[inline]
    pub fn youngs_modulus(&self) -> f64 {
        2.0 * self.shear_modulus * (1.0 + self.poisson)
    }

    /// Checks ρ > 0 (finite), G > 0 (finite), ν in (−1, 0.5). NaN is out of every range.
    pub fn validate(&self) -> Result<(), ContactError> {
        check(
            self.density > 0.0 && self.density.is_finite(),
            "density",
            self.density,
            "(0, ∞) kg/m³",
        )?;
        check(
            self.poisson > -1.0 && self.poisson < 0.5,
            "poisson",
            self.poisson,
            "(-1, 0.5)",
        )?;
        check(
            self.shear_modulus > 0.0 && self.shear_modulus.is_finite(),
            "shear_modulus",
            self.shear_modulus,
            "(0, ∞) Pa",
        )
    }
}
