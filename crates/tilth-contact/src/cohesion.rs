//! Linear cohesion (SPEC §3; EDEM "Linear Cohesion"): an attractive normal force F = k·A added
//! to the normal force while δ > 0, k the cohesion energy density (J/m³), A a contact area (m²).

/// Contact-area definition of the linear cohesion law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum CohesionArea {
    /// A = 2π R_eq δ (EDEM original), R_eq = the particle radius against geometry (= R*), 2R*
    /// between particles.
    #[default]
    V1,
    /// A = π R* δ (EDEM V2).
    V2,
}

/// Linear cohesion F = k·A, attractive, while δ > 0.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearCohesion {
    /// Cohesion energy density k, J/m³.
    pub energy_density: f64,
    pub area: CohesionArea,
}

impl CohesionArea {
    /// A / (R* δ), dimensionless: V1 2π against geometry (R_eq = R* = Rᵢ) and 4π between particles
    /// (R_eq = 2R*); V2 π.
    #[inline]
    pub fn factor(self, against_geometry: bool) -> f64 {
        use std::f64::consts::PI;
        match self {
            CohesionArea::V1 if against_geometry => 2.0 * PI,
            CohesionArea::V1 => 4.0 * PI,
            CohesionArea::V2 => PI,
        }
    }

    /// Contact area A (m²) for R* (m) and δ (m); zero for δ ≤ 0.
    #[inline]
    pub fn area(self, r_star: f64, delta: f64, against_geometry: bool) -> f64 {
        if delta > 0.0 {
            self.factor(against_geometry) * r_star * delta
        } else {
            0.0
        }
    }
}

impl LinearCohesion {
    /// Attractive force magnitude k·A (N), ≥ 0.
    #[inline]
    pub fn force(&self, r_star: f64, delta: f64, against_geometry: bool) -> f64 {
        self.energy_density * self.area.area(r_star, delta, against_geometry)
    }

    /// Potential energy of the cohesion, U = −∫₀^δ k·A dδ' = −½ k·A(δ)·δ (J), ≤ 0.
    #[inline]
    pub fn energy(&self, r_star: f64, delta: f64, against_geometry: bool) -> f64 {
        -0.5 * self.force(r_star, delta, against_geometry) * delta.max(0.0)
    }
}
