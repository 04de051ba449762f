//! The pair law: Hertz | JKR normal force, linear cohesion, restitution damping, Mindlin
//! tangential spring with Coulomb limit and CDT rolling, composed like LAMMPS `pair granular`
//! (SPEC §3). One [`PairLaw`] per material pair; [`PairLaw::compute`] is the engine's hot loop:
//! a `match` on a small enum, no allocation, everything radius-independent precomputed; JKR
//! reads its root from the universal JKR curve and takes R*^{1/3} from the caller's [`RadiusCache`].

use glam::DVec3;

mod batch;
mod lane;
pub use batch::LANES;

use crate::cohesion::{CohesionArea, LinearCohesion};
use crate::damping;
use crate::equivalent::{effective_shear_modulus, effective_youngs_modulus};
use crate::error::{check, ContactError};
use crate::material::Material;
use crate::normal::hertz;
use crate::normal::jkr::Jkr;
use crate::normal::{JkrVariant, NormalModel};
use crate::rolling::{cdt_torque, RollingModel};
use crate::tangential::{coulomb_spring, rotate_into_plane};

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

impl Interaction {
    /// Checks e in (0, 1], μs ≥ 0, μr ≥ 0, γ ≥ 0, k ≥ 0 (all finite). NaN is out of range.
    pub fn validate(&self) -> Result<(), ContactError> {
        check(
            self.restitution > 0.0 && self.restitution <= 1.0,
            "restitution",
            self.restitution,
            "(0, 1]",
        )?;
        check(
            self.static_friction >= 0.0 && self.static_friction.is_finite(),
            "static_friction",
            self.static_friction,
            "[0, ∞)",
        )?;
        check(
            self.rolling_friction >= 0.0 && self.rolling_friction.is_finite(),
            "rolling_friction",
            self.rolling_friction,
            "[0, ∞)",
        )?;
        if let NormalModel::Jkr { surface_energy, .. } = self.normal {
            check(
                surface_energy >= 0.0 && surface_energy.is_finite(),
                "surface_energy",
                surface_energy,
                "[0, ∞) J/m²",
            )?;
        }
        if let Some(c) = self.cohesion {
            check(
                c.energy_density >= 0.0 && c.energy_density.is_finite(),
                "cohesion.energy_density",
                c.energy_density,
                "[0, ∞) J/m³",
            )?;
        }
        Ok(())
    }
}

/// Everything the law needs about one contact at this instant. Body j may be geometry
/// (then `r_star` = Rᵢ, `m_star` = mᵢ, `arm_j` = 0, `omega_j` = the wall's ω, `inertia_j` = ∞).
///
/// `inertia_j = f64::INFINITY` is how the law knows the contact is against geometry (see
/// [`ContactGeometry::is_geometry`]); the linear cohesion V1 area depends on it.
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
    /// Angular velocity of i (rad/s).
    pub omega_i: DVec3,
    /// Angular velocity of j (rad/s).
    pub omega_j: DVec3,
    /// Moments of inertia (kg m²), used by the rolling no-reversal clamp; `f64::INFINITY` for geometry.
    pub inertia_i: f64,
    pub inertia_j: f64,
    /// Time step (s).
    pub dt: f64,
}

impl ContactGeometry {
    /// True when body j is geometry, signalled by `inertia_j = f64::INFINITY`.
    #[inline]
    pub fn is_geometry(&self) -> bool {
        self.inertia_j == f64::INFINITY
    }
}

/// Per-contact state that outlives a step, kept by the engine in its neighbour structure.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactHistory {
    /// Tangential spring displacement ξ (m), in the current tangent plane.
    pub shear: [f64; 3],
    /// Hysteretic JKR: the pair has touched (δ ≥ 0) and not yet broken (δ < −δc).
    pub bonded: bool,
}

/// A one-entry memo of R* ↦ R*^{1/3} for the JKR law's hot loop: in a monodisperse (or
/// few-size) system consecutive contacts share R*, and the cube root is then looked up.
/// Returns exactly `r.cbrt()`, so results do not depend on the order of the calls.
#[derive(Clone, Copy, Debug)]
pub struct RadiusCache {
    r: f64,
    cbrt: f64,
    inv_cbrt: f64,
}

impl Default for RadiusCache {
    fn default() -> Self {
        // NaN never compares equal: the first call computes.
        RadiusCache {
            r: f64::NAN,
            cbrt: f64::NAN,
            inv_cbrt: f64::NAN,
        }
    }
}

impl RadiusCache {
    /// R*^{1/3} for R* = `r` (m).
    #[inline]
    pub fn cbrt(&mut self, r: f64) -> f64 {
        self.cbrt_and_inverse(r).0
    }

    /// (R*^{1/3}, 1/R*^{1/3}) for R* = `r` (m).
    #[inline]
    pub fn cbrt_and_inverse(&mut self, r: f64) -> (f64, f64) {
        if r != self.r {
            self.r = r;
            self.cbrt = r.cbrt();
            self.inv_cbrt = 1.0 / self.cbrt;
        }
        (self.cbrt, self.inv_cbrt)
    }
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
    /// It is the whole normal component of `force`: elastic (Hertz or JKR) − cohesion + damping.
    pub normal_force: f64,
    /// Elastic energy stored in the contact (J), for energy bookkeeping: normal potential
    /// (Hertz (8/15)E*√R*δ^{5/2}, or JKR U(a) − U(a_c), zero at the cut-off) + cohesion
    /// potential (−½ k A δ) + tangential spring ½ Sₜ |ξ|².
    pub elastic_energy: f64,
}

/// The normal sub-model with its precomputed constants.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Normal {
    Hertz,
    Jkr { jkr: Jkr, hysteretic: bool },
}

/// The law of one material pair with everything that does not depend on the radii precomputed.
///
/// Choices where the spec is silent (see the module docs of each part):
/// - The total normal force is **not** clamped at zero (EDEM): near separation the damping may
///   pull. This keeps the measured restitution equal to e for Hertz.
/// - Tangential: ξ is rotated by projection + rescale, then incremented by vₜ dt; on slip the
///   total tangential force sits on μs Fₙ,rep and the damping is not added on top.
/// - Out of overlap (JKR at δ ≤ 0) Sₜ = 0: no tangential force and ξ is reset to zero.
/// - A non-interacting call (returns `None`) resets `history` to its default.
/// - `history.bonded` is set whenever δ ≥ 0 for both JKR variants (only `Hysteretic` reads it).
/// - Geometry contacts are recognised by `inertia_j = ∞` (linear cohesion V1 uses R_eq = R* then).
///
/// Velocity: the damping uses `rel_vel` as given. With the half-step velocity of plain
/// kick-drift-kick, the damping lags by half a step and the measured restitution is low by an
/// error of first order in dt (≈ 2 % at e = 0.1 with dt = 0.8 % of the contact time, 0.5 % at
/// 0.2 %; see `tests/hertz_impact.rs`); passing the predicted full-step velocity
/// v(t+½dt) + ½a(t)dt makes it second order (≤ 0.25 % at dt = 1 %).
#[derive(Clone, Copy, Debug)]
pub struct PairLaw {
    interaction: Interaction,
    /// E* (Pa).
    e_star: f64,
    /// G* (Pa).
    g_star: f64,
    /// −2√(5/6) β ≥ 0, damping coefficient = this · √(S m*).
    damping: f64,
    /// √(Sₜ/Sₙ) = √(4G*/E*), dimensionless.
    st_over_sn_sqrt: f64,
    /// μs.
    mu_s: f64,
    /// μr, zero when rolling resistance is off.
    mu_r: f64,
    normal: Normal,
    /// Linear cohesion k (J/m³), zero when absent.
    cohesion_k: f64,
    cohesion_area: CohesionArea,
}

impl PairLaw {
    /// Build from two materials and their interaction; validates ranges. The same law serves
    /// particle–particle and particle–geometry contacts (geometry is told apart per contact by
    /// `ContactGeometry::inertia_j = ∞`).
    pub fn new(
        m1: &Material,
        m2: &Material,
        interaction: &Interaction,
    ) -> Result<Self, ContactError> {
        m1.validate()?;
        m2.validate()?;
        interaction.validate()?;
        let e_star = effective_youngs_modulus(m1, m2);
        let normal = match interaction.normal {
            NormalModel::Hertz => Normal::Hertz,
            NormalModel::Jkr {
                surface_energy,
                variant,
            } => Normal::Jkr {
                jkr: Jkr::new(surface_energy, e_star),
                hysteretic: variant == JkrVariant::Hysteretic,
            },
        };
        let (cohesion_k, cohesion_area) = match interaction.cohesion {
            Some(c) => (c.energy_density, c.area),
            None => (0.0, CohesionArea::V1),
        };
        let g_star = effective_shear_modulus(m1, m2);
        Ok(PairLaw {
            interaction: *interaction,
            e_star,
            g_star,
            st_over_sn_sqrt: (4.0 * g_star / e_star).sqrt(),
            damping: damping::damping_factor(interaction.restitution),
            mu_s: interaction.static_friction,
            mu_r: match interaction.rolling {
                RollingModel::None => 0.0,
                RollingModel::Cdt => interaction.rolling_friction,
            },
            normal,
            cohesion_k,
            cohesion_area,
        })
    }

    /// The interaction this law was built from.
    pub fn interaction(&self) -> &Interaction {
        &self.interaction
    }

    /// Effective Young's modulus E* (Pa).
    pub fn e_star(&self) -> f64 {
        self.e_star
    }

    /// Effective shear modulus G* (Pa).
    pub fn g_star(&self) -> f64 {
        self.g_star
    }

    /// The JKR constants, when the normal model is JKR.
    pub fn jkr(&self) -> Option<&Jkr> {
        match &self.normal {
            Normal::Jkr { jkr, .. } => Some(jkr),
            Normal::Hertz => None,
        }
    }

    /// Largest separation (−δ, m) at which this pair still interacts for equivalent radius `r_star`
    /// (δc for JKR, 0 otherwise). The neighbour cut-off must add this: the `Edem` variant needs
    /// neighbours found out to it, the `Hysteretic` one needs existing bonds kept out to it.
    #[inline]
    pub fn range(&self, r_star: f64) -> f64 {
        match &self.normal {
            Normal::Hertz => 0.0,
            Normal::Jkr { jkr, .. } => jkr.critical_separation(r_star),
        }
    }

    /// Static normal force (N, repulsive positive) at overlap `delta` (m) for equivalent radius
    /// `r_star` (m), at rest: elastic (Hertz | JKR on its stable branch) − linear cohesion,
    /// no damping; 0 where the pair does not interact.
    pub fn static_normal_force(&self, delta: f64, r_star: f64, against_geometry: bool) -> f64 {
        let f_el = match self.normal {
            Normal::Hertz if delta > 0.0 => hertz::force(self.e_star, r_star, delta),
            Normal::Hertz => 0.0,
            Normal::Jkr { jkr, .. } if delta >= -jkr.critical_separation(r_star) => {
                jkr.force(jkr.contact_radius(delta, r_star), r_star)
            }
            Normal::Jkr { .. } => 0.0,
        };
        f_el - self.cohesion_k * self.cohesion_area.area(r_star, delta, against_geometry)
    }

    /// Overlap at rest (m): the overlap δ₀ ≥ 0 at which the static normal force
    /// ([`PairLaw::static_normal_force`]) of a pair of equivalent radius `r_star` (m) vanishes
    /// on its way from attraction to repulsion, the overlap every contact of a cohesive pack at
    /// rest holds. 0 for a law with no attraction (Hertz without cohesion). Closed forms: JKR
    /// without cohesion δ₀ = a₀²/(3R*), a₀³ = 9πγR*²/E*; Hertz with linear cohesion
    /// δ₀ = (3 k c √R* / (4E*))², c = A/(R*δ) ([`crate::CohesionArea::factor`]); JKR with
    /// cohesion by bisection (to 10⁻¹² R*).
    pub fn rest_overlap(&self, r_star: f64, against_geometry: bool) -> f64 {
        match self.normal {
            Normal::Hertz => {
                let c = self.cohesion_k * self.cohesion_area.factor(against_geometry);
                (3.0 * c * r_star.sqrt() / (4.0 * self.e_star)).powi(2)
            }
            Normal::Jkr { jkr, .. } => {
                let a0 = (9.0 * std::f64::consts::PI * jkr.surface_energy * r_star * r_star
                    / self.e_star)
                    .cbrt();
                let d0 = a0 * a0 / (3.0 * r_star);
                if self.cohesion_k == 0.0 {
                    return d0;
                }
                // the force is negative at δ₀ (the cohesion adds to the attraction) and grows
                // without bound (as a³ ∝ δ^{3/2}) beyond it
                let f = |d: f64| self.static_normal_force(d, r_star, against_geometry);
                let (mut lo, mut hi) = (d0, 2.0 * d0.max(1e-9 * r_star));
                while f(hi) <= 0.0 {
                    lo = hi;
                    hi *= 2.0;
                }
                while hi - lo > 1e-12 * r_star {
                    let mid = 0.5 * (lo + hi);
                    if f(mid) > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                0.5 * (lo + hi)
            }
        }
    }

    /// Forces of one contact; updates `history`. Returns `None` when the pair does not interact
    /// (then the engine may drop the history; it has been reset to default).
    ///
    /// Order (SPEC §3): normal elastic (Hertz | JKR) → cohesion → normal damping → tangential
    /// (rotate ξ, ξ += vₜ dt, spring + damping, Coulomb) → torques → rolling (CDT).
    #[inline]
    pub fn compute(
        &self,
        c: &ContactGeometry,
        history: &mut ContactHistory,
    ) -> Option<ContactForces> {
        self.compute_cached(c, history, &mut RadiusCache::default())
    }

    /// As [`PairLaw::compute`], with a [`RadiusCache`] the caller keeps across contacts (the
    /// engine keeps one per thread). The result is the same as `compute`'s for any cache state.
    #[inline]
    pub fn compute_cached(
        &self,
        c: &ContactGeometry,
        history: &mut ContactHistory,
        cache: &mut RadiusCache,
    ) -> Option<ContactForces> {
        let d = c.delta;
        let r = c.r_star;
        // √(R* δ⁺): Sₙ = 2E*√(R*δ⁺), Sₜ = 8G*√(R*δ⁺) (SPEC §3); Hertz Fₙ = (4/3)E*√(R*δ)·δ.
        let sq = (r * d.max(0.0)).sqrt();
        // Normal elastic force (N), its repulsive part for friction/rolling (N), its energy (J).
        let (f_el, f_rep, u_el) = match self.normal {
            Normal::Hertz => {
                if d.is_nan() || d < 0.0 {
                    *history = ContactHistory::default();
                    return None;
                }
                // Hertz (SPEC §3); U = (8/15)E*√R*δ^{5/2} = (2/5)Fₙδ.
                let f = (4.0 / 3.0) * self.e_star * sq * d;
                (f, f, 0.4 * f * d)
            }
            Normal::Jkr { jkr, hysteretic } => {
                let (r_cbrt, inv_r_cbrt) = cache.cbrt_and_inverse(r);
                if d >= 0.0 {
                    history.bonded = true;
                } else if d.is_nan()
                    || d < -jkr.critical_separation_with(r_cbrt)
                    || (hysteretic && !history.bonded)
                {
                    *history = ContactHistory::default();
                    return None;
                }
                // √a from the universal JKR curve (SPEC §3 JKR; the largest root).
                let x = jkr.sqrt_contact_radius_curve(d, r, r_cbrt, inv_r_cbrt);
                let a = x * x;
                let inv_r = 1.0 / r;
                // 4E*a³/(3R*) and 4√(πγE*) a^{3/2} = coeff·a·√a (N).
                let f_rep = jkr.repulsive_force_inv(a, inv_r);
                (
                    f_rep - jkr.adhesion_from_sqrt(a, x),
                    f_rep,
                    jkr.energy_from_sqrt(x, r, inv_r, r_cbrt),
                )
            }
        };
        let geometry = c.is_geometry();
        // Linear cohesion F = k·A while δ > 0 (SPEC §3).
        let f_coh = if d > 0.0 {
            self.cohesion_k * self.cohesion_area.factor(geometry) * r * d
        } else {
            0.0
        };
        let n = c.normal;
        let vn = c.rel_vel.dot(n);
        let vt = c.rel_vel - vn * n;
        let sn = 2.0 * self.e_star * sq;
        // Normal damping Fₙᵈ = −2√(5/6)β√(Sₙm*)·vₙ, vₙ = v_rel·n (< 0 when approaching).
        let c_n = self.damping * (sn * c.m_star).sqrt();
        let f_damp = -c_n * vn;
        let f_n = f_el - f_coh + f_damp;

        let (f_t, u_t) = if d > 0.0 {
            let st = 8.0 * self.g_star * sq;
            // Fₜᵈ = −2√(5/6)β√(Sₜm*)·vₜ, with √(Sₜm*) = √(Sₜ/Sₙ)·√(Sₙm*) and Sₜ/Sₙ = 4G*/E*.
            let ct = c_n * self.st_over_sn_sqrt;
            let mut xi = rotate_into_plane(DVec3::from_array(history.shear), n) + vt * c.dt;
            let f_t = coulomb_spring(&mut xi, st, ct, vt, self.mu_s * f_rep);
            history.shear = xi.to_array();
            (f_t, 0.5 * st * xi.length_squared())
        } else {
            history.shear = [0.0; 3];
            (DVec3::ZERO, 0.0)
        };
        // Contact points xᵢ − armᵢ n and xⱼ + armⱼ n: τᵢ = (−armᵢ n) × Fₜ, τⱼ = (armⱼ n) × (−Fₜ).
        let n_x_ft = n.cross(f_t);
        let (rolling_i, rolling_j) = if self.mu_r > 0.0 {
            let m = self.mu_r * f_rep;
            (
                cdt_torque(m * c.arm_i, c.omega_i, c.inertia_i, c.dt),
                cdt_torque(m * c.arm_j, c.omega_j, c.inertia_j, c.dt),
            )
        } else {
            (DVec3::ZERO, DVec3::ZERO)
        };
        let u_coh = -0.5 * f_coh * d.max(0.0);
        Some(ContactForces {
            force: f_n * n + f_t,
            torque_i: -c.arm_i * n_x_ft,
            torque_j: -c.arm_j * n_x_ft,
            rolling_i,
            rolling_j,
            normal_force: f_n,
            elastic_energy: u_el + u_coh + u_t,
        })
    }
}
