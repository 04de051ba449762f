//! JKR adhesive elastic contact (Johnson, Kendall & Roberts 1971; SPEC §3; paper Eqs. 1–2;
//! EDEM "Hertz-Mindlin with JKR"):
//!
//! δ = a²/R* − √(4πγa/E*),  F = 4E*a³/(3R*) − 4√(πγE*) a^{3/2}  (repulsive positive),
//!
//! with a the contact radius (m), γ the surface energy (J/m²). The attraction reaches out to the
//! separation δc (`critical_separation`), where a = a_c = [(9πγR*²/(2E*))(3/4 − 1/√2)]^{1/3}.
//! Every length scale is a power of R*: a_c ∝ R*^{2/3}, δc ∝ R*^{1/3}, so the constants are
//! precomputed once per material pair and only a cube root remains per contact (the engine
//! memoises it per R*, [`crate::RadiusCache`]).
//!
//! Solver: the root a(δ) of a quartic. The contact law reads it from the universal JKR curve
//! ([`super::jkr_curve`]: one table for all pairs and radii, then one Newton step), which agrees
//! with Newton's method iterated to convergence ([`largest_quartic_root`], from the safe start
//! p^{1/3} + |q|^{1/4}, or [`largest_quartic_root_from`] from a warm start) to machine
//! precision and needs no history. The iterated solver remains for γ = 0 and as the reference.
//!
//! Branches: with s = a (πγR*²/E*)^{-1/3}, δ(a) has its minimum at s³ = 0.25, and a_c
//! (s³ ≈ 0.193) lies left of it, on the unstable branch. The law always uses the stable
//! (largest) root a(δ), so just inside the cut-off (δ → −δc⁺) the force is F ≈ −1.83 πγR*
//! (the stable root at −δc, s³ ≈ 0.32), and it jumps to 0 below −δc. F(a_c) = −1.5πγR* is the
//! value EDEM quotes; the most tensile force on the stable branch is −3πγR* at s³ = 2.25.

/// The JKR constants of one material pair (everything independent of R*).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jkr {
    /// The universal curve (shared table), or `None` for γ = 0.
    curve: Option<&'static super::jkr_curve::JkrCurve>,
    /// 1/c² with c = a₀/R*^{2/3} = (πγ/E*)^{1/3} (m^{−2/3}): X = δR*/a₀² = δ/(c² R*^{1/3}).
    inv_a0_coeff2: f64,
    /// √c (m^{1/6}): √a = S √a₀ = S √c R*^{1/3}.
    sqrt_a0_coeff: f64,
    /// Surface energy γ (J/m²).
    pub surface_energy: f64,
    /// Effective Young's modulus E* (Pa).
    pub e_star: f64,
    /// √(4πγ/E*) (m^{1/2}); p = R*·this in the quartic for √a.
    sqrt_4pi_gamma_over_e: f64,
    /// 4√(πγE*) (N m^{-3/2}), the adhesive force coefficient.
    adhesion_coeff: f64,
    /// a_c / R*^{2/3} = [(9πγ/(2E*))(3/4 − 1/√2)]^{1/3} (m^{1/3}).
    ac_coeff: f64,
    /// δc / R*^{1/3} = √(4πγ·ac_coeff/E*) − ac_coeff² (m^{2/3}).
    dc_coeff: f64,
    /// p^{1/3} / R*^{1/3} = (4πγ/E*)^{1/6}, for the solver's starting point.
    p_cbrt_coeff: f64,
    /// W(a_c) / R*^{4/3} (J m^{-4/3}): every term of W(a_c) scales as R*^{4/3}.
    work_c_coeff: f64,
}

/// The per-pair constants [`Jkr::new`] precomputes (the fields of [`Jkr`] of the same names,
/// SI units as documented there), for a backend that evaluates the law elsewhere (a GPU kernel
/// that has no reliable f64 cube root).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JkrCoefficients {
    /// 1/c² with c = (πγ/E*)^{1/3} (m^{−2/3}).
    pub inv_a0_coeff2: f64,
    /// √c (m^{1/6}).
    pub sqrt_a0_coeff: f64,
    /// √(4πγ/E*) (m^{1/2}).
    pub sqrt_4pi_gamma_over_e: f64,
    /// 4√(πγE*) (N m^{-3/2}).
    pub adhesion_coeff: f64,
    /// a_c / R*^{2/3} (m^{1/3}).
    pub ac_coeff: f64,
    /// δc / R*^{1/3} (m^{2/3}).
    pub dc_coeff: f64,
    /// (4πγ/E*)^{1/6}.
    pub p_cbrt_coeff: f64,
    /// W(a_c) / R*^{4/3} (J m^{-4/3}).
    pub work_c_coeff: f64,
}

impl Jkr {
    /// The precomputed constants, bit for bit those the law uses.
    pub fn coefficients(&self) -> JkrCoefficients {
        JkrCoefficients {
            inv_a0_coeff2: self.inv_a0_coeff2,
            sqrt_a0_coeff: self.sqrt_a0_coeff,
            sqrt_4pi_gamma_over_e: self.sqrt_4pi_gamma_over_e,
            adhesion_coeff: self.adhesion_coeff,
            ac_coeff: self.ac_coeff,
            dc_coeff: self.dc_coeff,
            p_cbrt_coeff: self.p_cbrt_coeff,
            work_c_coeff: self.work_c_coeff,
        }
    }

    /// The universal curve the hot path reads its root from (`None` for γ = 0).
    #[inline]
    pub(crate) fn curve(&self) -> Option<&'static super::jkr_curve::JkrCurve> {
        self.curve
    }

    /// Precomputes the constants for surface energy γ ≥ 0 (J/m²) and E* > 0 (Pa).
    pub fn new(surface_energy: f64, e_star: f64) -> Self {
        use std::f64::consts::PI;
        let g = surface_energy;
        let ac_coeff =
            ((9.0 * PI * g / (2.0 * e_star)) * (0.75 - std::f64::consts::FRAC_1_SQRT_2)).cbrt();
        let dc_coeff = (4.0 * PI * g * ac_coeff / e_star).sqrt() - ac_coeff * ac_coeff;
        let sqrt_4pi_gamma_over_e = (4.0 * PI * g / e_star).sqrt();
        let a0_coeff = (PI * g / e_star).cbrt();
        let mut jkr = Jkr {
            curve: (g > 0.0).then(super::jkr_curve::JkrCurve::get),
            inv_a0_coeff2: 1.0 / (a0_coeff * a0_coeff),
            sqrt_a0_coeff: a0_coeff.sqrt(),
            surface_energy: g,
            e_star,
            sqrt_4pi_gamma_over_e,
            adhesion_coeff: 4.0 * (PI * g * e_star).sqrt(),
            ac_coeff,
            dc_coeff,
            p_cbrt_coeff: sqrt_4pi_gamma_over_e.cbrt(),
            work_c_coeff: 0.0,
        };
        jkr.work_c_coeff = jkr.work(ac_coeff, 1.0);
        jkr
    }

    /// Contact radius at the cut-off a_c = [(9πγR*²/(2E*))(3/4 − 1/√2)]^{1/3} (m).
    #[inline]
    pub fn critical_contact_radius(&self, r_star: f64) -> f64 {
        let c = r_star.cbrt();
        self.ac_coeff * c * c
    }

    /// The range δc = −(a_c²/R* − √(4πγa_c/E*)) (m), ≥ 0: attraction acts for δ ≥ −δc.
    #[inline]
    pub fn critical_separation(&self, r_star: f64) -> f64 {
        self.dc_coeff * r_star.cbrt()
    }

    /// Slope dF/dδ (N/m) of the stable branch just inside the cut-off, δ → −δc⁺:
    /// (dF/da)/(dδ/da) with dF/da = 4E*a²/R* − 6√(πγE*)√a and dδ/da = 2a/R* − ½√(4πγ/(E*a)),
    /// at the stable root a(−δc). It is negative (the attraction grows as the pair closes) and
    /// large: that root lies just past the turning point of δ(a), where dδ/da → 0. `None` for
    /// γ = 0 (no cut-off).
    pub fn cutoff_stiffness(&self, r_star: f64) -> Option<f64> {
        if self.surface_energy <= 0.0 {
            return None;
        }
        let x = self.sqrt_contact_radius(-self.critical_separation(r_star), r_star);
        let a = x * x;
        let df_da = 4.0 * self.e_star * a * a / r_star - 1.5 * self.adhesion_coeff * x;
        let dd_da = 2.0 * a / r_star - 0.5 * self.sqrt_4pi_gamma_over_e / x;
        Some(df_da / dd_da)
    }

    /// The snap-in time scale τ = √(m* / |dF/dδ|) (s) at the cut-off (see
    /// [`Jkr::cutoff_stiffness`]) for a pair of equivalent mass `m_star` (kg): the e-folding
    /// time of the separation while a pair snaps together. The Rayleigh step does not see it;
    /// for the paper's soil (G = 1 MPa, R = 4 mm, γ = 50–100 J/m²) τ ≈ 0.16–0.18 Δt_R, and an
    /// explicit step must stay well below τ (at 0.6 τ a cohesive bed gains energy, at 0.3 τ it
    /// does not). `None` for γ = 0.
    pub fn snap_time(&self, r_star: f64, m_star: f64) -> Option<f64> {
        self.cutoff_stiffness(r_star)
            .map(|k| (m_star / k.abs()).sqrt())
    }

    /// Overlap δ(a) = a²/R* − √(4πγa/E*) (m) for contact radius `a` (m).
    #[inline]
    pub fn overlap(&self, a: f64, r_star: f64) -> f64 {
        a * a / r_star - self.sqrt_4pi_gamma_over_e * a.sqrt()
    }

    /// √a (m^{1/2}) for overlap δ (m): the largest positive root x of x⁴ − p x − q = 0 with
    /// p = R*√(4πγ/E*), q = δR* (see [`largest_quartic_root`]). Valid for δ ≥ −δc (a root
    /// exists for every δ above the minimum of δ(a), which lies below −δc).
    #[inline]
    pub fn sqrt_contact_radius(&self, delta: f64, r_star: f64) -> f64 {
        self.sqrt_contact_radius_with(delta, r_star, r_star.cbrt())
    }

    /// As [`Jkr::sqrt_contact_radius`], given `r_cbrt` = R*^{1/3} (the hot path shares it).
    #[inline]
    pub(crate) fn sqrt_contact_radius_with(&self, delta: f64, r_star: f64, r_cbrt: f64) -> f64 {
        let p = r_star * self.sqrt_4pi_gamma_over_e;
        let q = delta * r_star;
        newton_from(p, q, self.p_cbrt_coeff * r_cbrt + q.abs().sqrt().sqrt())
    }

    /// As [`Jkr::sqrt_contact_radius`] (the same root to machine precision), read from the
    /// universal curve given `r_cbrt` = R*^{1/3} and `inv_r_cbrt` = 1/R*^{1/3}; the hot path.
    #[inline]
    pub fn sqrt_contact_radius_curve(
        &self,
        delta: f64,
        r_star: f64,
        r_cbrt: f64,
        inv_r_cbrt: f64,
    ) -> f64 {
        match self.curve {
            Some(curve) => {
                curve.root(delta * self.inv_a0_coeff2 * inv_r_cbrt) * self.sqrt_a0_coeff * r_cbrt
            }
            None => self.sqrt_contact_radius_with(delta, r_star, r_cbrt),
        }
    }

    /// δc (m) given `r_cbrt` = R*^{1/3} (the same value as [`Jkr::critical_separation`]).
    #[inline]
    pub(crate) fn critical_separation_with(&self, r_cbrt: f64) -> f64 {
        self.dc_coeff * r_cbrt
    }

    /// U(a) = W(a) − W(a_c) (J) given x = √a (m^{1/2}), R* (m), 1/R* (1/m) and
    /// `r_cbrt` = R*^{1/3}: the same terms as [`Jkr::work`] without a square root, and
    /// W(a_c) = work_c_coeff · R*·R*^{1/3}.
    #[inline]
    pub(crate) fn energy_from_sqrt(&self, x: f64, r_star: f64, inv_r: f64, r_cbrt: f64) -> f64 {
        let a = x * x;
        let a2 = a * a;
        (8.0 / 15.0) * self.e_star * a2 * a2 * a * inv_r * inv_r
            - (2.0 / 3.0) * self.adhesion_coeff * a2 * a * x * inv_r
            + 2.0 * std::f64::consts::PI * self.surface_energy * a2
            - self.work_c_coeff * r_star * r_cbrt
    }

    /// U(a) = W(a) − W(a_c) (J) given `r_cbrt` = R*^{1/3}.
    #[inline]
    pub(crate) fn energy_with(&self, a: f64, r_star: f64, r_cbrt: f64) -> f64 {
        let c2 = r_cbrt * r_cbrt;
        self.work(a, r_star) - self.work_c_coeff * c2 * c2
    }

    /// Contact radius a(δ) (m), the stable (largest) branch.
    #[inline]
    pub fn contact_radius(&self, delta: f64, r_star: f64) -> f64 {
        let x = self.sqrt_contact_radius(delta, r_star);
        x * x
    }

    /// Repulsive (Hertzian) part Fₙ,rep = 4E*a³/(3R*) (N), used by friction and rolling.
    #[inline]
    pub fn repulsive_force(&self, a: f64, r_star: f64) -> f64 {
        (4.0 / 3.0) * self.e_star * a * a * a / r_star
    }

    /// As [`Jkr::repulsive_force`] given 1/R* (1/m).
    #[inline]
    pub(crate) fn repulsive_force_inv(&self, a: f64, inv_r: f64) -> f64 {
        (4.0 / 3.0) * self.e_star * a * a * a * inv_r
    }

    /// As [`Jkr::adhesion`] given x = √a (m^{1/2}).
    #[inline]
    pub(crate) fn adhesion_from_sqrt(&self, a: f64, x: f64) -> f64 {
        self.adhesion_coeff * a * x
    }

    /// Adhesive part 4√(πγE*) a^{3/2} (N), ≥ 0.
    #[inline]
    pub fn adhesion(&self, a: f64) -> f64 {
        self.adhesion_coeff * a * a.sqrt()
    }

    /// JKR force F(a) = 4E*a³/(3R*) − 4√(πγE*) a^{3/2} (N), repulsive positive.
    #[inline]
    pub fn force(&self, a: f64, r_star: f64) -> f64 {
        self.repulsive_force(a, r_star) - self.adhesion(a)
    }

    /// Work W(a) = ∫ F dδ along the JKR curve from a = 0 (J), done analytically with
    /// dδ/da = 2a/R* − √(πγ/E*) a^{−1/2}:
    /// W(a) = 8E*a⁵/(15R*²) − (8/3)√(πγE*) a^{7/2}/R* + 2πγ a².
    #[inline]
    pub fn work(&self, a: f64, r_star: f64) -> f64 {
        let a2 = a * a;
        let a7_2 = a2 * a * a.sqrt();
        (8.0 / 15.0) * self.e_star * a2 * a2 * a / (r_star * r_star)
            - (2.0 / 3.0) * self.adhesion_coeff * a7_2 / r_star
            + 2.0 * std::f64::consts::PI * self.surface_energy * a2
    }

    /// Elastic (potential) energy of the contact U(a) = W(a) − W(a_c) (J): zero at the cut-off,
    /// so that U(δ) is continuous where the pair stops interacting and dU/dδ = F(δ) on the stable
    /// branch. With γ = 0 it is the Hertz energy (8/15)E*√R*δ^{5/2}.
    #[inline]
    pub fn energy(&self, a: f64, r_star: f64) -> f64 {
        self.energy_with(a, r_star, r_star.cbrt())
    }
}

/// The largest real root x of f(x) = x⁴ − p x − q = 0, for p ≥ 0 (m^{3/2}) and q (m²) not below
/// the minimum of x⁴ − p x (else no root exists; the value returned is then meaningless).
///
/// Newton's method from x₀ = p^{1/3} + |q|^{1/4}, which converges monotonically from above:
/// 1. x₀ lies at or right of the largest root x_r. Since (u+v)³ ≥ u³ + v³ for u, v ≥ 0,
///    x₀³ ≥ p + |q|^{3/4}, hence x₀⁴ ≥ p x₀ + x₀|q|^{3/4} ≥ p x₀ + |q|, i.e. f(x₀) ≥ |q| − q ≥ 0.
/// 2. f is convex (f'' = 12x² ≥ 0) and increasing right of its minimum at (p/4)^{1/3} < x₀
///    (f' = 4x³ − p > 0 there); the largest root lies in that increasing part.
/// 3. For a convex increasing function, a Newton step from a point with f ≥ 0 lands between the
///    root and the point (the tangent lies below the graph), so the iterates decrease
///    monotonically to x_r and the steps f/f′ are positive and decreasing.
///
/// The loop therefore stops when a step is no longer positive and smaller than the previous one
/// (then rounding dominates), or earlier once quadratic convergence makes the next step
/// negligible ([`NEWTON_REL_TOL`]): either way x is the root to machine precision. The convergence is quadratic
/// except near a double root (δ at the minimum of δ(a), beyond the cut-off), where it is at worst
/// linear with rate ½ — well under the 200-step guard, which a debug build asserts is never hit.
#[inline]
pub fn largest_quartic_root(p: f64, q: f64) -> f64 {
    newton_from(p, q, p.cbrt() + q.abs().sqrt().sqrt())
}

/// Relative step size at which [`newton_from`] stops. The iterates converge quadratically: after
/// a step s the error left is e ≈ K s² with K = f''/(2f') = 6x²/(4x³ − p), and on the stable
/// branch inside the cut-off (s³ ≥ 0.32, see the module notes) K·x ≤ 13. A step s ≤ 10⁻⁸ x
/// therefore leaves e/x ≤ 1.3 × 10⁻¹⁵, machine precision, and saves the last Newton step (a
/// division) that would only show that the step no longer shrinks. A warm start from the
/// previous step's √a (f32, ≈ 10⁻⁷) then takes two steps. The stop also asks the step to have
/// shrunk a thousandfold (quadratic convergence): near a double root, where convergence is
/// linear, the loop runs on to the rounding limit as before.
const NEWTON_REL_TOL: f64 = 1e-8;

/// Newton's method for x⁴ − p x − q from `x0` = p^{1/3} + |q|^{1/4} (see [`largest_quartic_root`]).
#[inline]
fn newton_from(p: f64, q: f64, x0: f64) -> f64 {
    let mut x = x0;
    let mut prev = f64::INFINITY;
    let mut iterations = 0;
    while iterations < 200 {
        let x3 = x * x * x;
        let f = x3 * x - p * x - q;
        let df = 4.0 * x3 - p;
        let step = f / df;
        if !(step > 0.0 && step < prev) {
            return x;
        }
        x -= step;
        if step <= NEWTON_REL_TOL * x && step * 1e3 <= prev {
            return x;
        }
        prev = step;
        iterations += 1;
    }
    debug_assert!(false, "JKR root solver did not converge: p = {p}, q = {q}");
    x
}

/// The largest real root of x⁴ − p x − q = 0 (as [`largest_quartic_root`]), Newton-iterated
/// from a warm start `warm` (e.g. the previous step's root), falling back to the safe start
/// p^{1/3} + |q|^{1/4} when the warm start is unusable. Same root, to machine precision.
#[inline]
pub fn largest_quartic_root_from(p: f64, q: f64, warm: f64) -> f64 {
    warm_newton(p, q, warm).unwrap_or_else(|| largest_quartic_root(p, q))
}

/// Newton's method for f(x) = x⁴ − p x − q from a warm start x_w, or `None` when x_w is not
/// usable (then the caller starts from the safe p^{1/3} + |q|^{1/4}). f is convex (f'' = 12x²).
///
/// - f′(x_w) ≤ 0 (this includes x_w = 0 with p > 0 and x_w < 0): x_w may lie left of the
///   minimum of f, where Newton could go to the smaller root → `None`. So do a NaN or infinite
///   x_w and one so large that x_w⁴ overflows.
/// - f′(x_w) > 0 and f(x_w) ≥ 0: f′ is increasing, so f is strictly increasing on [x_w, ∞) and
///   no root lies right of x_w: x_w ≥ x_r, the largest root, with f increasing between them.
///   This is the situation of [`largest_quartic_root`]: the iterates decrease monotonically to x_r.
/// - f′(x_w) > 0 and f(x_w) < 0: the largest root lies right of x_w. One Newton step
///   x₁ = x_w − f/f′ > x_w lands at or right of it, since by convexity
///   f(x₁) ≥ f(x_w) + f′(x_w)(x₁ − x_w) = 0, and f′(x₁) > f′(x_w) > 0; from x₁ on, as above.
///   A step longer than x_w (x₁ > 2x_w: x_w was far below the root or near the minimum of f)
///   → `None`: the safe start is then the better bet.
///
/// Termination is that of [`largest_quartic_root`]: stop at the first step that is not positive
/// and smaller than the previous one (rounding then dominates).
#[inline]
fn warm_newton(p: f64, q: f64, warm: f64) -> Option<f64> {
    let x = warm;
    let x3 = x * x * x;
    let df = 4.0 * x3 - p;
    let f = x3 * x - p * x - q;
    // Rejects NaN, ±∞ and overflow too (the comparisons are false for NaN).
    if !(df > 0.0 && df.is_finite() && f.is_finite()) {
        return None;
    }
    if f >= 0.0 {
        return Some(newton_from(p, q, x));
    }
    let step = f / df;
    if -step > x {
        return None;
    }
    Some(newton_from(p, q, x - step))
}
