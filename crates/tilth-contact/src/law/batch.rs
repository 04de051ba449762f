//! The pair law on [`LANES`] contacts of one material pair at once.
//!
//! [`PairLaw::compute_cached`] is a chain of about six square roots and eight divisions, each
//! waiting for the one before: one contact at a time, the core spends most of the law waiting
//! on their latency. [`PairLaw::compute_lanes`] runs the same law on four independent contacts
//! in the lanes of `wide::f64x4` (two SSE2 registers on the x86-64 baseline, one AVX register
//! where enabled), so that four chains overlap.
//!
//! **The same bits as the scalar law, lane by lane.** Every lane performs exactly the scalar
//! operations in the scalar order (IEEE addition, multiplication, division and square root are
//! correctly rounded in SIMD as in scalar code; no fused multiply-add is used), a branch becomes
//! a lane mask that selects between both sides, and the JKR root is read from the universal
//! curve per lane by the scalar code itself. Negation is a sign flip (`wide`'s `-x` is `0 − x`,
//! which differs from IEEE negation at zero). `tests` checks bit equality with the scalar law
//! over random contacts that cross every branch edge.

use glam::DVec3;
use wide::f64x4;

use super::lane::Lane;

use crate::normal::jkr_curve::{JkrCurve, H, INV_H, N, X_FOLD};

use super::{ContactForces, ContactGeometry, ContactHistory, Normal, PairLaw, RadiusCache};

/// Contacts evaluated together by [`PairLaw::compute_lanes`].
pub const LANES: usize = 4;

/// IEEE negation (a sign flip), lane by lane.
#[inline(always)]
fn neg<F: Lane>(x: F) -> F {
    x ^ F::splat(-0.0)
}

/// A 3-vector of lanes, with glam's `DVec3` operations in glam's order of operations.
#[derive(Clone, Copy)]
struct V3<F> {
    x: F,
    y: F,
    z: F,
}

impl<F: Lane> V3<F> {
    #[inline(always)]
    fn zero() -> V3<F> {
        V3 {
            x: F::zero(),
            y: F::zero(),
            z: F::zero(),
        }
    }

    #[inline(always)]
    fn gather(v: [DVec3; LANES]) -> V3<F> {
        V3 {
            x: F::new([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: F::new([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: F::new([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }

    #[inline(always)]
    fn lanes(self) -> [DVec3; LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|l| DVec3::new(x[l], y[l], z[l]))
    }

    /// `DVec3::dot`: (x·x') + (y·y') + (z·z').
    #[inline(always)]
    fn dot(self, o: V3<F>) -> F {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// `DVec3::cross`.
    #[inline(always)]
    fn cross(self, o: V3<F>) -> V3<F> {
        V3 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }

    /// s · v.
    #[inline(always)]
    fn scale(self, s: F) -> V3<F> {
        V3 {
            x: s * self.x,
            y: s * self.y,
            z: s * self.z,
        }
    }

    /// v / s (component-wise division, as `DVec3 / f64`).
    #[inline(always)]
    fn div(self, s: F) -> V3<F> {
        V3 {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }

    #[inline(always)]
    fn add(self, o: V3<F>) -> V3<F> {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    fn sub(self, o: V3<F>) -> V3<F> {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }

    #[inline(always)]
    fn neg(self) -> V3<F> {
        V3 {
            x: neg(self.x),
            y: neg(self.y),
            z: neg(self.z),
        }
    }

    /// Lanes where `m` is set take `self`, the others `o`.
    #[inline(always)]
    fn select(m: F, t: V3<F>, f: V3<F>) -> V3<F> {
        V3 {
            x: m.blend(t.x, f.x),
            y: m.blend(t.y, f.y),
            z: m.blend(t.z, f.z),
        }
    }
}

/// Gathers one field of the four geometries into lanes.
macro_rules! lanes {
    ($c:expr, $f:ident) => {
        F::new([$c[0].$f, $c[1].$f, $c[2].$f, $c[3].$f])
    };
}

/// [`crate::rolling::cdt_torque`] lane by lane: −min(M, I|ω|/Δt) ω/|ω|, zero where |ω| or M is
/// not positive (or NaN). `min` as Rust's `f64::min` (a NaN limit gives M).
#[inline(always)]
fn cdt_torque<F: Lane>(magnitude: F, omega: V3<F>, inertia: F, dt: F) -> V3<F> {
    let w = omega.dot(omega).sqrt();
    // w > 0 and M > 0 are false for NaN: the scalar's NaN tests are folded into them
    let on = w.cmp_gt(F::zero()) & magnitude.cmp_gt(F::zero());
    let limit = inertia * w / dt;
    let m = limit.cmp_lt(magnitude).blend(limit, magnitude);
    V3::select(on, omega.scale(neg(m) / w), V3::zero())
}

/// [`JkrCurve::root`] lane by lane: the cubic Hermite read of the universal curve and its
/// Newton correction, in the scalar's operations; a lane off the table (rare: an overlap
/// beyond ≈ 6.5 × 10⁴ a₀²/R*) takes the scalar's own root. Lanes not in `live` read node 0.
#[inline(always)]
fn curve_root<F: Lane>(curve: &JkrCurve, x: F, live: F) -> F {
    // (x − x_fold).max(0.0): the sign of a zero does not reach the root
    let v = x - F::splat(X_FOLD);
    let u = v.cmp_gt(F::zero()).blend(v, F::zero()).sqrt();
    let t = u * F::splat(INV_H);
    let (ta, xa, la) = (t.to_array(), x.to_array(), live.to_array());
    let nodes = curve.nodes();
    let mut k = [0usize; LANES];
    let mut off = [false; LANES];
    for l in 0..LANES {
        if la[l].to_bits() == 0 {
            continue;
        }
        if ta[l].is_nan() || ta[l] >= N as f64 {
            off[l] = true;
        } else {
            k[l] = ta[l] as usize;
        }
    }
    let kf = F::new(k.map(|k| k as f64));
    let f = t - kf;
    let a0 = F::new(k.map(|k| nodes[k][0]));
    let a1 = F::new(k.map(|k| nodes[k][1]));
    let b0 = F::new(k.map(|k| nodes[k + 1][0]));
    let b1 = F::new(k.map(|k| nodes[k + 1][1]));
    let one = F::splat(1.0);
    let g = one - f;
    let h00 = (one + F::splat(2.0) * f) * g * g;
    let h10 = f * g * g;
    let h01 = f * f * (F::splat(3.0) - F::splat(2.0) * f);
    let h11 = f * f * (f - one);
    let s = h00 * a0 + h01 * b0 + F::splat(H) * (h10 * a1 + h11 * b1);
    let s3 = s * s * s;
    let slope = F::splat(4.0) * s3 - F::splat(2.0);
    let newton = s - (s3 * s - F::splat(2.0) * s - x) / slope;
    let s = slope.cmp_gt(F::zero()).blend(newton, s);
    if off.iter().any(|&o| o) {
        let mut s = s.to_array();
        for l in 0..LANES {
            if off[l] {
                s[l] = crate::normal::jkr::largest_quartic_root(2.0, xa[l]);
            }
        }
        return F::new(s);
    }
    s
}

impl PairLaw {
    /// True when [`PairLaw::compute_lanes`] evaluates this law in lanes; otherwise (JKR with
    /// γ = 0, whose root has no universal curve) it falls back to the scalar law per lane.
    #[inline]
    pub fn has_lanes(&self) -> bool {
        match &self.normal {
            Normal::Hertz => true,
            Normal::Jkr { jkr, .. } => jkr.curve().is_some(),
        }
    }

    /// [`PairLaw::compute_cached`] on four contacts of this material pair at once: lane `l`
    /// returns exactly what `compute_cached(&c[l], &mut history[l], cache)` returns and leaves
    /// `history[l]` as it would. A caller with fewer contacts fills the spare lanes with copies
    /// and ignores their results.
    pub fn compute_lanes(
        &self,
        c: &[ContactGeometry; LANES],
        history: &mut [ContactHistory; LANES],
        cache: &mut RadiusCache,
    ) -> [Option<ContactForces>; LANES] {
        if !self.has_lanes() {
            return std::array::from_fn(|l| self.compute_cached(&c[l], &mut history[l], cache));
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX
            return unsafe { self.lanes_avx(c, history, cache) };
        }
        self.lanes::<f64x4>(c, history, cache)
    }

    /// [`PairLaw::lanes`] in one AVX register per value.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn lanes_avx(
        &self,
        c: &[ContactGeometry; LANES],
        history: &mut [ContactHistory; LANES],
        cache: &mut RadiusCache,
    ) -> [Option<ContactForces>; LANES] {
        self.lanes::<super::lane::Avx>(c, history, cache)
    }

    /// The body of [`PairLaw::compute_lanes`] for lanes of type `F` (a law with lanes).
    #[inline(always)]
    fn lanes<F: Lane>(
        &self,
        c: &[ContactGeometry; LANES],
        history: &mut [ContactHistory; LANES],
        cache: &mut RadiusCache,
    ) -> [Option<ContactForces>; LANES] {
        let d = lanes!(c, delta);
        let r = lanes!(c, r_star);
        let d_pos = d.cmp_gt(F::zero());
        // d.max(0.0): 0 for d ≤ 0 and for NaN
        let d_plus = d_pos.blend(d, F::zero());
        let sq = (r * d_plus).sqrt();
        let bonded_in = F::new(std::array::from_fn(|l| {
            if history[l].bonded {
                f64::from_bits(u64::MAX)
            } else {
                0.0
            }
        }));
        // the lanes that interact (the scalar's `return None` is the complement), the elastic
        // force, its repulsive part, its energy
        let (live, f_el, f_rep, u_el) = match self.normal {
            Normal::Hertz => {
                let live = d.cmp_ge(F::zero());
                let f = F::splat(4.0 / 3.0) * F::splat(self.e_star) * sq * d;
                (live, f, f, F::splat(0.4) * f * d)
            }
            Normal::Jkr { jkr, hysteretic } => {
                let k = jkr.coefficients();
                let curve = jkr.curve().expect("has_lanes");
                let mut rc = [0.0; LANES];
                let mut irc = [0.0; LANES];
                for l in 0..LANES {
                    (rc[l], irc[l]) = cache.cbrt_and_inverse(c[l].r_star);
                }
                let (r_cbrt, inv_r_cbrt) = (F::new(rc), F::new(irc));
                let touching = d.cmp_ge(F::zero());
                let in_range = d.cmp_ge(neg(F::splat(k.dc_coeff) * r_cbrt));
                let mut live = touching | in_range;
                if hysteretic {
                    live = touching | (in_range & bonded_in);
                }
                // √a from the universal curve, lane by lane by the scalar code (a lane that
                // does not interact reads a finite stand-in and is discarded)
                let xin = (d * F::splat(k.inv_a0_coeff2) * inv_r_cbrt).to_array();
                let root = curve_root(curve, F::new(xin), live);
                let x = root * F::splat(k.sqrt_a0_coeff) * r_cbrt;
                let a = x * x;
                let inv_r = F::splat(1.0) / r;
                let e = F::splat(jkr.e_star);
                let f_rep = F::splat(4.0 / 3.0) * e * a * a * a * inv_r;
                let adhesion = F::splat(k.adhesion_coeff) * a * x;
                // Jkr::energy_from_sqrt
                let a2 = a * a;
                let u = F::splat(8.0 / 15.0) * e * a2 * a2 * a * inv_r * inv_r
                    - F::splat(2.0 / 3.0) * F::splat(k.adhesion_coeff) * a2 * a * x * inv_r
                    + F::splat(2.0 * std::f64::consts::PI) * F::splat(jkr.surface_energy) * a2
                    - F::splat(k.work_c_coeff) * r * r_cbrt;
                (live, f_rep - adhesion, f_rep, u)
            }
        };
        let inertia_j = lanes!(c, inertia_j);
        let geometry = inertia_j.cmp_eq(F::splat(f64::INFINITY));
        let factor = geometry.blend(
            F::splat(self.cohesion_area.factor(true)),
            F::splat(self.cohesion_area.factor(false)),
        );
        let f_coh = d_pos.blend(F::splat(self.cohesion_k) * factor * r * d, F::zero());
        let n = V3::gather([c[0].normal, c[1].normal, c[2].normal, c[3].normal]);
        let rel_vel = V3::gather([c[0].rel_vel, c[1].rel_vel, c[2].rel_vel, c[3].rel_vel]);
        let vn = rel_vel.dot(n);
        let vt = rel_vel.sub(n.scale(vn));
        let sn = F::splat(2.0) * F::splat(self.e_star) * sq;
        let m_star = lanes!(c, m_star);
        let c_n = F::splat(self.damping) * (sn * m_star).sqrt();
        let f_damp = neg(c_n) * vn;
        let f_n = f_el - f_coh + f_damp;

        // tangential, where δ > 0
        let dt = lanes!(c, dt);
        let st = F::splat(8.0) * F::splat(self.g_star) * sq;
        let ct = c_n * F::splat(self.st_over_sn_sqrt);
        let shear = V3 {
            x: F::new(std::array::from_fn(|l| history[l].shear[0])),
            y: F::new(std::array::from_fn(|l| history[l].shear[1])),
            z: F::new(std::array::from_fn(|l| history[l].shear[2])),
        };
        // tangential::rotate_into_plane
        let xn = shear.dot(n);
        let len2 = shear.dot(shear);
        let p = shear.sub(n.scale(xn));
        let p2 = p.dot(p);
        let rotated = V3::select(
            p2.cmp_gt(F::zero()),
            p.scale((len2 / p2).sqrt()),
            V3::zero(),
        );
        let rotated = V3::select(xn.cmp_eq(F::zero()), shear, rotated);
        let xi = rotated.add(vt.scale(dt));
        // tangential::coulomb_spring
        let limit = F::splat(self.mu_s) * f_rep;
        let trial = xi.scale(neg(st)).sub(vt.scale(ct));
        let t2 = trial.dot(trial);
        let slip = t2.cmp_gt(limit * limit);
        let ft_slip = trial.scale(limit / t2.sqrt());
        let xi_slip = V3::select(st.cmp_gt(F::zero()), ft_slip.neg().div(st), V3::zero());
        let f_t = V3::select(slip, ft_slip, trial);
        let xi = V3::select(slip, xi_slip, xi);
        let f_t = V3::select(d_pos, f_t, V3::zero());
        let xi = V3::select(d_pos, xi, V3::zero());
        let u_t = d_pos.blend(F::splat(0.5) * st * xi.dot(xi), F::zero());

        let n_x_ft = n.cross(f_t);
        let (rolling_i, rolling_j) = if self.mu_r > 0.0 {
            let m = F::splat(self.mu_r) * f_rep;
            let omega_i = V3::gather([c[0].omega_i, c[1].omega_i, c[2].omega_i, c[3].omega_i]);
            let omega_j = V3::gather([c[0].omega_j, c[1].omega_j, c[2].omega_j, c[3].omega_j]);
            (
                cdt_torque(m * lanes!(c, arm_i), omega_i, lanes!(c, inertia_i), dt),
                cdt_torque(m * lanes!(c, arm_j), omega_j, inertia_j, dt),
            )
        } else {
            (V3::zero(), V3::zero())
        };
        let u_coh = F::splat(-0.5) * f_coh * d_plus;
        let force = n.scale(f_n).add(f_t);
        let torque_i = n_x_ft.scale(neg(lanes!(c, arm_i)));
        let torque_j = n_x_ft.scale(neg(lanes!(c, arm_j)));
        let elastic = u_el + u_coh + u_t;

        let live = live.to_array();
        let d = d.to_array();
        let xi = xi.lanes();
        let (force, torque_i, torque_j) = (force.lanes(), torque_i.lanes(), torque_j.lanes());
        let (rolling_i, rolling_j) = (rolling_i.lanes(), rolling_j.lanes());
        let sets_bonded = matches!(self.normal, Normal::Jkr { .. });
        let (f_n, elastic) = (f_n.to_array(), elastic.to_array());
        std::array::from_fn(|l| {
            if live[l].to_bits() == 0 {
                history[l] = ContactHistory::default();
                return None;
            }
            if sets_bonded && d[l] >= 0.0 {
                history[l].bonded = true;
            }
            history[l].shear = xi[l].to_array();
            Some(ContactForces {
                force: force[l],
                torque_i: torque_i[l],
                torque_j: torque_j[l],
                rolling_i: rolling_i[l],
                rolling_j: rolling_j[l],
                normal_force: f_n[l],
                elastic_energy: elastic[l],
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        equivalent_mass, equivalent_radius, CohesionArea, Interaction, JkrVariant, LinearCohesion,
        Material, NormalModel, RollingModel,
    };
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn law(normal: NormalModel, cohesion: Option<(f64, CohesionArea)>, mu_s: f64) -> PairLaw {
        let i = Interaction {
            restitution: 0.45,
            static_friction: mu_s,
            rolling_friction: 0.2,
            normal,
            cohesion: cohesion.map(|(k, area)| LinearCohesion {
                energy_density: k,
                area,
            }),
            rolling: RollingModel::Cdt,
        };
        PairLaw::new(&Material::SOIL, &Material::STEEL, &i).unwrap()
    }

    fn jkr(g: f64, variant: JkrVariant) -> NormalModel {
        NormalModel::Jkr {
            surface_energy: g,
            variant,
        }
    }

    /// Every sub-model and branch: Hertz with and without cohesion (V1, V2), both JKR
    /// variants with and without cohesion, no rolling, μs = 0, γ = 0 (the scalar fallback) and
    /// a γ whose overlaps leave the curve's table.
    fn laws() -> Vec<PairLaw> {
        let mut v = vec![
            law(NormalModel::Hertz, None, 0.5),
            law(NormalModel::Hertz, Some((5e5, CohesionArea::V1)), 0.81),
            law(NormalModel::Hertz, Some((6e5, CohesionArea::V2)), 0.0),
            law(jkr(61.55, JkrVariant::Edem), None, 0.505),
            law(jkr(100.0, JkrVariant::Hysteretic), None, 1.0),
            law(
                jkr(50.0, JkrVariant::Hysteretic),
                Some((4e5, CohesionArea::V2)),
                0.1,
            ),
            law(
                jkr(75.0, JkrVariant::Edem),
                Some((4e5, CohesionArea::V1)),
                0.01,
            ),
            law(jkr(0.0, JkrVariant::Edem), None, 0.3),
            // γ so small that most overlaps lie beyond the curve's table (the scalar root)
            law(jkr(1e-4, JkrVariant::Edem), None, 0.3),
        ];
        let mut no_rolling = *v[3].interaction();
        no_rolling.rolling = RollingModel::None;
        v.push(PairLaw::new(&Material::SOIL, &Material::SOIL, &no_rolling).unwrap());
        v
    }

    fn unit(rng: &mut ChaCha8Rng) -> DVec3 {
        loop {
            let v = DVec3::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }

    fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
        (rng.gen_range(lo.ln()..hi.ln())).exp()
    }

    /// A random contact whose overlap is drawn at and around every branch edge of `law`.
    fn contact(rng: &mut ChaCha8Rng, law: &PairLaw) -> (ContactGeometry, ContactHistory) {
        let geometry = rng.gen_bool(0.15);
        let r1: f64 = [2e-3, rng.gen_range(1.5e-3..6e-3)][rng.gen_range(0..2)];
        let m1 = 1850.0 * 4.0 / 3.0 * std::f64::consts::PI * r1.powi(3);
        let (r2, m2) = if geometry {
            (f64::INFINITY, f64::INFINITY)
        } else {
            let r2: f64 = [r1, rng.gen_range(1.5e-3..6e-3)][rng.gen_range(0..2)];
            (r2, 1850.0 * 4.0 / 3.0 * std::f64::consts::PI * r2.powi(3))
        };
        let r_star = equivalent_radius(r1, r2);
        let range = law.range(r_star);
        let delta = match rng.gen_range(0..9) {
            0..=2 => r_star * log_uniform(rng, 1e-5, 0.1),
            3 => r_star * log_uniform(rng, 1e-13, 1e-9),
            4 => [0.0, -0.0][rng.gen_range(0..2)],
            5 if range > 0.0 => -range * rng.gen_range(1e-6..1.0),
            5 => -r_star * log_uniform(rng, 1e-8, 1e-3),
            6 => -range,
            7 => f64::from_bits((-range).to_bits() + 1),
            _ => -(range + r_star * log_uniform(rng, 1e-6, 0.5)),
        };
        let axis = rng.gen_bool(0.15);
        let normal = if axis {
            [DVec3::X, DVec3::Y, DVec3::Z, -DVec3::Z][rng.gen_range(0..4)]
        } else {
            unit(rng)
        };
        let t = unit(rng);
        let t = (t - t.dot(normal) * normal).normalize_or_zero();
        let vt = if rng.gen_bool(0.1) {
            0.0
        } else {
            log_uniform(rng, 1e-6, 2.0)
        };
        let rel_vel = rng.gen_range(-3.0..3.0) * normal + vt * t;
        let omega = |rng: &mut ChaCha8Rng| {
            if rng.gen_bool(0.1) {
                DVec3::ZERO
            } else {
                unit(rng) * log_uniform(rng, 1e-5, 300.0)
            }
        };
        let (omega_i, omega_j) = (omega(rng), omega(rng));
        let c = ContactGeometry {
            delta,
            normal,
            r_star,
            m_star: equivalent_mass(m1, m2),
            rel_vel,
            arm_i: r1 - 0.5 * delta.max(0.0),
            arm_j: if geometry {
                0.0
            } else {
                r2 - 0.5 * delta.max(0.0)
            },
            omega_i,
            omega_j,
            inertia_i: 0.4 * m1 * r1 * r1,
            inertia_j: if geometry {
                f64::INFINITY
            } else {
                0.4 * m2 * r2 * r2
            },
            dt: log_uniform(rng, 3e-7, 3e-5),
        };
        // ξ from far below to far above the slip length, or zero, or along n
        let len = r_star * log_uniform(rng, 1e-9, 1e-2);
        let shear = match rng.gen_range(0..12) {
            0 => DVec3::ZERO,
            1 if axis => normal * len,
            _ => unit(rng) * len,
        };
        let h = ContactHistory {
            shear: shear.to_array(),
            bonded: rng.gen_bool(0.5),
        };
        (c, h)
    }

    fn bits(f: &Option<ContactForces>) -> Option<Vec<u64>> {
        f.map(|f| {
            let mut v = Vec::new();
            for x in [f.force, f.torque_i, f.torque_j, f.rolling_i, f.rolling_j] {
                v.extend(x.to_array().map(f64::to_bits));
            }
            v.push(f.normal_force.to_bits());
            v.push(f.elastic_energy.to_bits());
            v
        })
    }

    fn history_bits(h: &ContactHistory) -> ([u64; 3], bool) {
        (h.shear.map(f64::to_bits), h.bonded)
    }

    #[test]
    fn four_lanes_give_the_scalar_law_bit_for_bit_across_every_branch() {
        let laws = laws();
        let mut rng = ChaCha8Rng::seed_from_u64(15);
        let (mut live, mut slip, mut attract, mut none) = (0, 0, 0, 0);
        for round in 0..30_000 {
            let law = &laws[round % laws.len()];
            let drawn: [(ContactGeometry, ContactHistory); LANES] =
                std::array::from_fn(|_| contact(&mut rng, law));
            let c = drawn.map(|d| d.0);
            // both lane types (SSE2 pairs, and AVX where the CPU has it) and the dispatcher; a
            // fresh cache for the lanes, a used one for the scalar: the result must not care
            let mut runs = Vec::new();
            let mut h_lanes = drawn.map(|d| d.1);
            let got = law.compute_lanes(&c, &mut h_lanes, &mut RadiusCache::default());
            runs.push((got, h_lanes));
            let mut h_lanes = drawn.map(|d| d.1);
            let got = if law.has_lanes() {
                law.lanes::<f64x4>(&c, &mut h_lanes, &mut RadiusCache::default())
            } else {
                law.compute_lanes(&c, &mut h_lanes, &mut RadiusCache::default())
            };
            runs.push((got, h_lanes));
            #[cfg(target_arch = "x86_64")]
            if law.has_lanes() && std::arch::is_x86_feature_detected!("avx") {
                let mut h_lanes = drawn.map(|d| d.1);
                // SAFETY: the CPU has AVX
                let got = unsafe { law.lanes_avx(&c, &mut h_lanes, &mut RadiusCache::default()) };
                runs.push((got, h_lanes));
            }
            let mut cache = RadiusCache::default();
            for l in 0..LANES {
                let mut h = drawn[l].1;
                let want = law.compute_cached(&c[l], &mut h, &mut cache);
                for (got, h_lanes) in &runs {
                    assert_eq!(
                        bits(&got[l]),
                        bits(&want),
                        "law {:?}, lane {l}, contact {:?}, history {:?}",
                        law.interaction(),
                        c[l],
                        drawn[l].1
                    );
                    assert_eq!(
                        history_bits(&h_lanes[l]),
                        history_bits(&h),
                        "history, lane {l}"
                    );
                }
                match want {
                    None => none += 1,
                    Some(f) => {
                        live += 1;
                        if c[l].delta < 0.0 {
                            attract += 1;
                        }
                        let limit = law.interaction().static_friction * f.normal_force.abs();
                        let f_t = f.force - f.normal_force * c[l].normal;
                        if c[l].delta > 0.0 && f_t.length() > 0.99 * limit {
                            slip += 1;
                        }
                    }
                }
            }
        }
        // every branch was drawn often
        for (what, n, least) in [
            ("live", live, 20_000),
            ("slip", slip, 500),
            ("attractive", attract, 5_000),
            ("none", none, 5_000),
        ] {
            assert!(n >= least, "{what}: only {n} contacts");
        }
    }
}
