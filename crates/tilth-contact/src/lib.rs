//! Contact mechanics of spheres (SPEC §2–3), as pure functions with no notion of particles,
//! neighbour lists or files. The engine (`tilth-dem`) builds one [`PairLaw`] per material pair and
//! calls [`PairLaw::compute`] for every candidate contact in its hot loop.
//!
//! INTERFACE STUB — the shapes below are the contract between `tilth-contact` and `tilth-dem`.
//! Bodies marked `todo!()` are filled in by the contact-law work; field names and signatures may
//! only grow (new optional fields), not change.

use glam::DVec3;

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

/// Variant of the JKR law (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum JkrVariant {
    /// Non-hysteretic: force is a function of δ alone, attraction also on approach for δ ≥ −δc.
    #[default]
    Edem,
    /// A contact forms only at δ ≥ 0 and persists until δ < −δc (EDEM JKR V2 / LAMMPS).
    Hysteretic,
}

/// Normal elastic sub-model.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum NormalModel {
    /// Fₙ = (4/3) E* √R* δ^{3/2}.
    Hertz,
    /// JKR with surface energy γ (J/m²).
    Jkr { surface_energy: f64, variant: JkrVariant },
}

/// Contact-area definition of the linear cohesion law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum CohesionArea {
    /// A = 2π R_eq δ (EDEM original).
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

/// Rolling-resistance sub-model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum RollingModel {
    None,
    /// EDEM standard (type A, constant directional torque): τᵢ = −μr Fₙ,rep Rᵢ ω̂ᵢ, clamped.
    #[default]
    Cdt,
}

/// The interaction of one material pair: what a user writes in a scenario.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Interaction {
    /// Coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Coefficient of static friction μs, ≥ 0.
    pub static_friction: f64,
    /// Coefficient of rolling friction μr, ≥ 0.
    pub rolling_friction: f64,
    pub normal: NormalModel,
    pub cohesion: Option<LinearCohesion>,
    pub rolling: RollingModel,
}

/// Everything the law needs about one contact at this instant. Body j may be geometry
/// (then `r_star` = Rᵢ, `m_star` = mᵢ, `arm_j` = 0, `omega_j` = the wall's ω, `inertia_j` = ∞).
#[derive(Clone, Copy, Debug)]
pub struct ContactGeometry {
    /// Normal overlap δ = Rᵢ + Rⱼ − |xᵢ − xⱼ| (m), positive when overlapping.
    pub delta: f64,
    /// Unit normal pointing from j to i.
    pub normal: DVec3,
    /// Equivalent radius R* (m).
    pub r_star: f64,
    /// Equivalent mass m* (kg).
    pub m_star: f64,
    /// Relative velocity of i with respect to j at the contact point (m/s), including ω × r.
    pub rel_vel: DVec3,
    /// Distance from i's centre to the contact point (m).
    pub arm_i: f64,
    /// Distance from j's centre to the contact point (m); 0 for geometry.
    pub arm_j: f64,
    pub omega_i: DVec3,
    pub omega_j: DVec3,
    /// Moments of inertia (kg m²), used by the rolling no-reversal clamp; `f64::INFINITY` for geometry.
    pub inertia_i: f64,
    pub inertia_j: f64,
    /// Time step (s).
    pub dt: f64,
}

/// Per-contact state that outlives a step, kept by the engine in its neighbour structure.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactHistory {
    /// Tangential spring displacement ξ (m), in the current tangent plane.
    pub shear: [f64; 3],
    /// Hysteretic JKR: the pair has touched (δ ≥ 0) and not yet broken (δ < −δc).
    pub bonded: bool,
}

/// What one contact does to its two bodies this step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForces {
    /// Total force on i (N); j receives −force.
    pub force: DVec3,
    /// Torque on i about its centre from the tangential force (N m).
    pub torque_i: DVec3,
    /// Torque on j about its centre from the tangential force (N m).
    pub torque_j: DVec3,
    /// Rolling-resistance torque on i (N m).
    pub rolling_i: DVec3,
    /// Rolling-resistance torque on j (N m).
    pub rolling_j: DVec3,
    /// Signed normal force magnitude (N), repulsive positive (for sensors / "non-zero force" edges).
    pub normal_force: f64,
    /// Elastic energy stored in the contact (J), for energy bookkeeping.
    pub elastic_energy: f64,
}

/// The law of one material pair with everything that does not depend on the radii precomputed.
#[derive(Clone, Copy, Debug)]
pub struct PairLaw {
    // filled in by the contact-law work
    _private: (),
}

impl PairLaw {
    /// Build from two materials and their interaction; validates ranges.
    pub fn new(_m1: &Material, _m2: &Material, _interaction: &Interaction) -> Result<Self, ContactError> {
        todo!()
    }

    /// Largest separation (−δ, m) at which this pair still interacts for equivalent radius `r_star`
    /// (δc for JKR, 0 otherwise). The neighbour cut-off must add this.
    pub fn range(&self, _r_star: f64) -> f64 {
        todo!()
    }

    /// Forces of one contact; updates `history`. Returns `None` when the pair does not interact
    /// (then the engine may drop the history).
    pub fn compute(&self, _c: &ContactGeometry, _history: &mut ContactHistory) -> Option<ContactForces> {
        todo!()
    }
}

/// Rayleigh time step Δt_R = π R √(ρ/G) / (0.1631ν + 0.8766) (s) for radius `radius` (m).
pub fn rayleigh_time_step(_material: &Material, _radius: f64) -> f64 {
    todo!()
}

#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// Names the field, the value and the allowed range.
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    OutOfRange { field: &'static str, value: f64, allowed: &'static str },
}
