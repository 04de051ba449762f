//! JKR: the static F(δ) curve against the analytic points of SPEC §3, the a(δ) solver, the
//! cut-off, the two variants, the γ = 0 limit and the adhesion hysteresis in an impact.

mod common;

use common::*;
use glam::DVec3;
use std::f64::consts::PI;
use tilth_contact::equivalent::effective_youngs_modulus;
use tilth_contact::normal::jkr::{largest_quartic_root, largest_quartic_root_from};
use tilth_contact::{
    ContactGeometry, ContactHistory, Interaction, Jkr, JkrVariant, NormalModel, PairLaw,
    RollingModel,
};

const GAMMA: f64 = 75.0;
const R_STAR: f64 = 0.002;

fn jkr_interaction(gamma: f64, variant: JkrVariant, e: f64) -> Interaction {
    Interaction {
        restitution: e,
        static_friction: 0.5,
        rolling_friction: 0.2,
        normal: NormalModel::Jkr {
            surface_energy: gamma,
            variant,
        },
        cohesion: None,
        rolling: RollingModel::Cdt,
    }
}

fn law(gamma: f64, variant: JkrVariant) -> PairLaw {
    PairLaw::new(&SOIL, &SOIL, &jkr_interaction(gamma, variant, 0.5)).unwrap()
}

/// A quasi-static particle–particle contact at overlap δ (no relative motion).
fn at_rest(delta: f64) -> ContactGeometry {
    ContactGeometry {
        delta,
        normal: DVec3::X,
        r_star: R_STAR,
        m_star: 2.5e-4,
        rel_vel: DVec3::ZERO,
        arm_i: 2.0 * R_STAR,
        arm_j: 2.0 * R_STAR,
        omega_i: DVec3::ZERO,
        omega_j: DVec3::ZERO,
        inertia_i: 1e-9,
        inertia_j: 1e-9,
        dt: 1e-6,
    }
}

/// The JKR force on the stable branch at overlap δ, from the formulas written out here: a by
/// bisection of δ(a) on [a(s³ = 0.25), a(s³ = 64)], where δ(a) increases.
fn stable_force(delta: f64) -> f64 {
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let (g, r) = (GAMMA, R_STAR);
    let scale = (PI * g * r * r / e_star).cbrt();
    let d = |a: f64| a * a / r - (4.0 * PI * g * a / e_star).sqrt();
    let (mut lo, mut hi) = (0.25f64.cbrt() * scale, 4.0 * scale);
    assert!(d(lo) <= delta && d(hi) >= delta);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if d(mid) < delta {
            lo = mid
        } else {
            hi = mid
        }
    }
    let a = 0.5 * (lo + hi);
    4.0 * e_star * a.powi(3) / (3.0 * r) - 4.0 * (PI * g * e_star).sqrt() * a.powf(1.5)
}

fn rel(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs()
}

#[test]
fn static_curve_hits_the_known_points() {
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let jkr = Jkr::new(GAMMA, e_star);
    let r = R_STAR;
    let scale = (PI * GAMMA * r * r / e_star).cbrt(); // a = s · scale
    let a_of_s3 = |s3: f64| s3.cbrt() * scale;
    let pgr = PI * GAMMA * r;
    // F = 0 at s³ = 9.
    assert!(jkr.force(a_of_s3(9.0), r).abs() < 1e-9 * pgr);
    // Most tensile force −3πγR* at s³ = 2.25, and it is a minimum of F(a).
    let f_min = jkr.force(a_of_s3(2.25), r);
    assert!(rel(f_min, -3.0 * pgr) < 1e-9, "{f_min}");
    for s3 in [2.2, 2.3] {
        assert!(jkr.force(a_of_s3(s3), r) > f_min);
    }
    // LAMMPS: 3πγR* = 1.41372 N for γ = 75 J/m², R* = 2 mm.
    assert!((-f_min - 1.41372).abs() < 5e-6, "{f_min}");
    // F(δ = 0) = −(8/3)πγR*, with a from the solver.
    let a0 = jkr.contact_radius(0.0, r);
    assert!(rel(jkr.force(a0, r), -8.0 / 3.0 * pgr) < 1e-9);
    assert!(rel(a0, a_of_s3(4.0)) < 1e-9, "δ = 0 is at s³ = 4");
    // δ(a) has its minimum at s³ = 0.25 where F = −(5/3)πγR*.
    let am = a_of_s3(0.25);
    assert!(rel(jkr.force(am, r), -5.0 / 3.0 * pgr) < 1e-9);
    let h = 1e-4 * am;
    let d_m = jkr.overlap(am, r);
    let slope = (jkr.overlap(am + h, r) - jkr.overlap(am - h, r)) / (2.0 * h);
    assert!(slope.abs() < 1e-7 * (d_m.abs() / am), "dδ/da = {slope}");
    assert!(jkr.overlap(am * 1.01, r) > d_m && jkr.overlap(am * 0.99, r) > d_m);
    // F(a_c) = −1.5πγR*, a_c at s³ ≈ 0.193.
    let ac = jkr.critical_contact_radius(r);
    let ac_formula = ((9.0 * PI * GAMMA * r * r / (2.0 * e_star)) * (0.75 - 0.5f64.sqrt())).cbrt();
    assert!(rel(ac, ac_formula) < 1e-12);
    assert!(((ac / scale).powi(3) - 0.193).abs() < 5e-4);
    assert!(
        rel(jkr.force(ac, r), -1.5 * pgr) < 1e-9,
        "{}",
        jkr.force(ac, r)
    );
    // δc = −(a_c²/R* − √(4πγa_c/E*)) ≈ 0.41 mm ≈ 0.1 R.
    let dc_formula =
        -(ac_formula * ac_formula / r - (4.0 * PI * GAMMA * ac_formula / e_star).sqrt());
    let dc = jkr.critical_separation(r);
    assert!(rel(dc, dc_formula) < 1e-9);
    assert!((dc - 0.41e-3).abs() < 0.01e-3, "δc = {dc}");
    assert_eq!(law(GAMMA, JkrVariant::Edem).range(r), dc);
    println!(
        "JKR γ = 75, R* = 2 mm, E* = {e_star:.6e} Pa: F_min = {f_min:.6} N (−3πγR* = {:.6}), \
         F(δ=0) = {:.6} N, F(a_c) = {:.6} N, a_c = {ac:.6e} m (s³ = {:.4}), δc = {dc:.6e} m",
        -3.0 * pgr,
        jkr.force(a0, r),
        jkr.force(ac, r),
        (ac / scale).powi(3)
    );
}

#[test]
fn law_pull_off_force_is_three_pi_gamma_r() {
    // Scan the law itself over δ (displacement control): the most tensile force on the stable
    // branch is −3πγR*, reached inside the range.
    let l = law(GAMMA, JkrVariant::Edem);
    let dc = l.range(R_STAR);
    let n = 40_000;
    let mut f_min = f64::INFINITY;
    for k in 0..=n {
        let d = -dc + (dc + 1e-4) * k as f64 / n as f64;
        let f = l
            .compute(&at_rest(d), &mut ContactHistory::default())
            .unwrap();
        f_min = f_min.min(f.normal_force);
        assert!(
            f.force.x == f.normal_force,
            "no tangential or damping force at rest"
        );
    }
    assert!(rel(f_min, -3.0 * PI * GAMMA * R_STAR) < 1e-6, "{f_min}");
}

#[test]
fn contact_radius_solver_is_exact_over_a_grid() {
    // Property over γ from 1e-3 to 1e3 J/m², R* from 0.5 to 8 mm, δ from −δc to 10 R*: the root
    // satisfies the quartic to machine precision and is the largest root (f' > 0 there).
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let mut worst: f64 = 0.0;
    for gi in 0..=24 {
        let gamma = 10f64.powf(-3.0 + 0.25 * gi as f64);
        let jkr = Jkr::new(gamma, e_star);
        for r in [0.5e-3, 2e-3, 8e-3] {
            let dc = jkr.critical_separation(r);
            let p = r * (4.0 * PI * gamma / e_star).sqrt();
            let mut deltas: Vec<f64> = (0..=200)
                .map(|k| -dc + (dc + 10.0 * r) * (k as f64 / 200.0).powi(3))
                .collect();
            deltas.extend([0.0, -dc, -0.5 * dc, 1e-12 * r]);
            for d in deltas {
                let q = d * r;
                let x = largest_quartic_root(p, q);
                let res = x.powi(4) - p * x - q;
                let size = x.powi(4) + p * x + q.abs();
                let r_rel = res.abs() / size;
                worst = worst.max(r_rel);
                assert!(
                    r_rel < 4.0 * f64::EPSILON,
                    "γ {gamma} R* {r} δ {d}: residual {r_rel}"
                );
                assert!(4.0 * x.powi(3) > p, "not the largest root: γ {gamma} δ {d}");
                assert!(x > 0.0);
                let a = jkr.contact_radius(d, r);
                let back = jkr.overlap(a, r);
                assert!(
                    (back - d).abs() < 1e-12 * (r + dc),
                    "δ(a(δ)) = {back} vs {d}"
                );
            }
        }
    }
    println!(
        "JKR solver: worst relative residual {worst:.2e} (ε = {:.2e})",
        f64::EPSILON
    );
}

#[test]
fn hysteretic_bond_breaks_exactly_at_minus_delta_c() {
    let l = law(GAMMA, JkrVariant::Hysteretic);
    let dc = l.range(R_STAR);
    let pgr = PI * GAMMA * R_STAR;
    let mut h = ContactHistory::default();
    // Not yet touched: no force at −0.5 δc on approach.
    assert!(l.compute(&at_rest(-0.5 * dc), &mut h).is_none());
    assert!(!h.bonded);
    // Touch, then separate slowly in 10⁴ steps to just past −δc.
    let f0 = l.compute(&at_rest(0.2 * dc), &mut h).unwrap();
    assert!(h.bonded && f0.normal_force < 0.0);
    let steps = 10_000;
    let mut last = f0.normal_force;
    for k in 0..=steps {
        let d = 0.2 * dc - 1.2 * dc * k as f64 / steps as f64;
        let f = l.compute(&at_rest(d), &mut h).unwrap();
        // Continuous: quasi-static steps give small force changes.
        assert!((f.normal_force - last).abs() < 1e-3 * pgr * 3.0);
        last = f.normal_force;
    }
    // The last force before the break is the stable-branch force at −δc (a_c itself, s³ ≈ 0.193,
    // lies on the unstable branch left of the minimum of δ(a) at s³ = 0.25, so the stable root
    // at −δc is larger and the force there is more tensile than F(a_c) = −1.5πγR*).
    let just_in = l.compute(&at_rest(-dc * (1.0 - 1e-12)), &mut h).unwrap();
    let expected = stable_force(-dc);
    assert!(
        rel(just_in.normal_force, expected) < 1e-6,
        "{} vs {expected}",
        just_in.normal_force
    );
    assert!(expected < -5.0 / 3.0 * pgr && expected > -3.0 * pgr);
    println!(
        "JKR force just before the cut-off: {:.6} N = {:.4} πγR*",
        expected,
        expected / pgr
    );
    assert!(
        l.compute(&at_rest(-dc), &mut h).is_some(),
        "still bonded at exactly −δc"
    );
    assert!(
        l.compute(&at_rest(-dc * (1.0 + 1e-12)), &mut h).is_none(),
        "broken past −δc"
    );
    assert!(!h.bonded);
    // Broken: approaching again, no attraction before contact.
    assert!(l.compute(&at_rest(-0.1 * dc), &mut h).is_none());
    assert!(l.compute(&at_rest(0.0), &mut h).is_some());
}

#[test]
fn edem_variant_attracts_on_approach_within_range() {
    let l = law(GAMMA, JkrVariant::Edem);
    let dc = l.range(R_STAR);
    let mut h = ContactHistory::default();
    assert!(l.compute(&at_rest(-dc * (1.0 + 1e-12)), &mut h).is_none());
    let f = l.compute(&at_rest(-0.9 * dc), &mut h).unwrap();
    assert!(f.normal_force < 0.0);
    let f = l.compute(&at_rest(-dc * (1.0 - 1e-12)), &mut h).unwrap();
    assert!(rel(f.normal_force, stable_force(-dc)) < 1e-6);
    for frac in [-0.99, -0.5, 0.0, 0.5, 3.0] {
        let f = l.compute(&at_rest(frac * dc), &mut h).unwrap();
        assert!(
            rel(f.normal_force, stable_force(frac * dc)) < 1e-9,
            "δ/δc = {frac}"
        );
    }
    // The same δ gives the same force whatever the history (non-hysteretic).
    let mut fresh = ContactHistory::default();
    let mut bonded = ContactHistory {
        bonded: true,
        ..Default::default()
    };
    let a = l.compute(&at_rest(-0.3 * dc), &mut fresh).unwrap();
    let b = l.compute(&at_rest(-0.3 * dc), &mut bonded).unwrap();
    assert_eq!(a.normal_force, b.normal_force);
}

#[test]
fn zero_surface_energy_is_hertz() {
    let mk = |normal| Interaction {
        normal,
        ..jkr_interaction(0.0, JkrVariant::Edem, 0.3)
    };
    let hertz = PairLaw::new(&SOIL, &STEEL, &mk(NormalModel::Hertz)).unwrap();
    for variant in [JkrVariant::Edem, JkrVariant::Hysteretic] {
        let jkr = PairLaw::new(
            &SOIL,
            &STEEL,
            &mk(NormalModel::Jkr {
                surface_energy: 0.0,
                variant,
            }),
        )
        .unwrap();
        assert_eq!(jkr.range(R_STAR), 0.0);
        let mut hh = ContactHistory::default();
        let mut hj = ContactHistory::default();
        for k in 0..200 {
            let d = 1e-7 * (1.0 + k as f64) * if k % 7 == 3 { -1.0 } else { 1.0 };
            let c = ContactGeometry {
                delta: d,
                normal: DVec3::new(0.3, -0.5, 0.8).normalize(),
                rel_vel: DVec3::new(0.1 * (k as f64).sin(), 0.2, -0.05 * k as f64 / 50.0),
                omega_i: DVec3::new(1.0, -2.0, 3.0),
                omega_j: DVec3::new(-0.5, 0.0, 0.5),
                ..at_rest(d)
            };
            let a = hertz.compute(&c, &mut hh);
            let b = jkr.compute(&c, &mut hj);
            assert_eq!(a.is_some(), b.is_some(), "δ = {d}");
            if let (Some(a), Some(b)) = (a, b) {
                let close = |x: DVec3, y: DVec3| (x - y).length() <= 1e-14 * y.length().max(1e-300);
                assert!(close(a.force, b.force), "{:?} vs {:?}", a.force, b.force);
                assert!(close(a.torque_i, b.torque_i) && close(a.torque_j, b.torque_j));
                assert!(close(a.rolling_i, b.rolling_i) && close(a.rolling_j, b.rolling_j));
                assert!(rel(b.elastic_energy, a.elastic_energy) < 1e-13 || a.elastic_energy == 0.0);
            }
            let (x, y) = (DVec3::from_array(hh.shear), DVec3::from_array(hj.shear));
            assert!((x - y).length() <= 1e-14 * x.length());
        }
    }
}

#[test]
fn energy_is_the_potential_of_the_force() {
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let jkr = Jkr::new(GAMMA, e_star);
    let r = R_STAR;
    let dc = jkr.critical_separation(r);
    // U = 0 at the cut-off.
    assert!(jkr.energy(jkr.critical_contact_radius(r), r).abs() < 1e-12 * PI * GAMMA * r * dc);
    // dU/dδ = F on the stable branch (central differences in δ).
    for frac in [-0.9, -0.5, 0.0, 0.5, 2.0, 10.0] {
        let d = frac * dc;
        let h = 1e-5 * dc;
        let u = |d: f64| jkr.energy(jkr.contact_radius(d, r), r);
        let du = (u(d + h) - u(d - h)) / (2.0 * h);
        let f = jkr.force(jkr.contact_radius(d, r), r);
        assert!(
            (du - f).abs() < 1e-6 * PI * GAMMA * r,
            "δ/δc = {frac}: dU/dδ = {du}, F = {f}"
        );
    }
}

/// ∫_{a1}^{a2} F(a) δ'(a) da by Simpson's rule, from the formulas written out here.
fn work_between(e_star: f64, gamma: f64, r: f64, a1: f64, a2: f64) -> f64 {
    let f = |a: f64| {
        4.0 * e_star * a.powi(3) / (3.0 * r) - 4.0 * (PI * gamma * e_star).sqrt() * a.powf(1.5)
    };
    let dd = |a: f64| 2.0 * a / r - 0.5 * (4.0 * PI * gamma / e_star).sqrt() / a.sqrt();
    let n = 20_000;
    let h = (a2 - a1) / n as f64;
    let mut s = 0.0;
    for k in 0..=n {
        let a = a1 + h * k as f64;
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        s += w * f(a) * dd(a);
    }
    s * h / 3.0
}

/// Elastic (e = 1) head-on soil–soil impact at relative speed v; returns v_out / v_in.
fn elastic_impact(variant: JkrVariant, v: f64) -> f64 {
    let law = PairLaw::new(&SOIL, &SOIL, &jkr_interaction(GAMMA, variant, 1.0)).unwrap();
    let dc = law.range(R / 2.0);
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let m = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO).m;
    let dt = 2e-4 * hertz_contact_time(m / 2.0, R / 2.0, e_star, v);
    let a = Sphere::new(
        &SOIL,
        R,
        DVec3::new(2.0 * R + 1.2 * dc, 0.0, 0.0),
        DVec3::new(-0.5 * v, 0.0, 0.0),
    );
    let b = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::new(0.5 * v, 0.0, 0.0));
    let mut p = Pair::new(&law, a, b, dt);
    let mut touched = false;
    for _ in 0..2_000_000 {
        p.step(&law, dt);
        touched |= p.delta() > 0.0;
        if touched && p.delta() < -1.1 * dc {
            return (p.a.v - p.b.v).x / v;
        }
    }
    panic!(
        "no separation: δ = {}, v = {:?} {:?}, touched {touched}",
        p.delta(),
        p.a.v,
        p.b.v
    );
}

#[test]
fn edem_variant_is_conservative_and_hysteretic_loses_the_adhesion_work() {
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let r = R / 2.0;
    let m_star = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO).m / 2.0;
    let v = 4.0;
    // Non-hysteretic: F(δ) is a potential force, so an e = 1 impact is elastic.
    let e_edem = elastic_impact(JkrVariant::Edem, v);
    assert!((e_edem - 1.0).abs() < 1e-3, "{e_edem}");
    // Hysteretic: the pair is pulled in from δ = 0 (a = a₀) but released only at a_c, so it
    // loses W = ∫_{a_c}^{a₀} F dδ (< 0): v_out² = v_in² + 2W/m*.
    let jkr = Jkr::new(GAMMA, e_star);
    let w = work_between(
        e_star,
        GAMMA,
        r,
        jkr.critical_contact_radius(r),
        jkr.contact_radius(0.0, r),
    );
    assert!(w < 0.0);
    let expected = (1.0 + 2.0 * w / (m_star * v * v)).sqrt();
    let e_hyst = elastic_impact(JkrVariant::Hysteretic, v);
    assert!(
        (e_hyst - expected).abs() < 2e-3 * (1.0 - expected),
        "{e_hyst} vs {expected}"
    );
    println!("JKR e = 1 impacts at {v} m/s: edem v_out/v_in = {e_edem:.6}, hysteretic {e_hyst:.6} (theory {expected:.6})");
}

#[test]
fn warm_started_solver_finds_the_same_largest_root_from_any_start() {
    // Warm starts above the root, below it, near and left of the minimum of f, at 0, negative,
    // NaN and absurdly large: the result is always the largest root to machine precision
    // (residual < 4ε of the terms, f' > 0) and as close to the cold-started root as two roots
    // with such residuals can be: |x − x_cold| ≤ 8ε (x⁴ + px + |q|) / f'(x) (the root's
    // condition number; a few ulps except near the double root at the minimum of δ(a)).
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let mut worst_res: f64 = 0.0;
    let mut worst_ulps: f64 = 0.0;
    for gi in 0..=12 {
        let gamma = 10f64.powf(-3.0 + 0.5 * gi as f64);
        let jkr = Jkr::new(gamma, e_star);
        for r in [0.5e-3, 4e-3] {
            let dc = jkr.critical_separation(r);
            let p = r * (4.0 * PI * gamma / e_star).sqrt();
            let x_min = (p / 4.0).cbrt();
            for k in 0..=60 {
                let d = -dc + (dc + r) * (k as f64 / 60.0).powi(3);
                let q = d * r;
                let cold = largest_quartic_root(p, q);
                let warms = [
                    cold,
                    cold * (1.0 + 1e-3),
                    cold * (1.0 - 1e-3),
                    cold * 0.5,
                    cold * 3.0,
                    x_min * (1.0 + 1e-9),
                    x_min,
                    0.5 * x_min,
                    0.0,
                    -cold,
                    f64::NAN,
                    1e3,
                    1e80,
                    f64::INFINITY,
                    f64::MAX,
                    (cold as f32) as f64,
                ];
                for w in warms {
                    let x = largest_quartic_root_from(p, q, w);
                    let res = (x.powi(4) - p * x - q).abs() / (x.powi(4) + p * x + q.abs());
                    worst_res = worst_res.max(res);
                    assert!(
                        res < 4.0 * f64::EPSILON,
                        "γ {gamma} δ {d} warm {w}: residual {res}"
                    );
                    assert!(
                        4.0 * x.powi(3) > p,
                        "not the largest root: γ {gamma} δ {d} warm {w}"
                    );
                    let bound =
                        8.0 * f64::EPSILON * (x.powi(4) + p * x + q.abs()) / (4.0 * x.powi(3) - p);
                    assert!(
                        (x - cold).abs() <= bound,
                        "γ {gamma} δ {d} warm {w}: {x} vs cold {cold} (bound {bound})"
                    );
                    worst_ulps = worst_ulps.max((x - cold).abs() / (cold * f64::EPSILON));
                }
            }
        }
    }
    println!("warm-started JKR solver: worst residual {worst_res:.2e}, worst distance from the cold root {worst_ulps:.1} ulp");
}

/// ISSUE 13: the law reads √a from the universal JKR curve (one table for every pair and
/// radius, one Newton step). Against Newton's method iterated to convergence from the safe start
/// (the solver it replaced), over 2 × 10⁵ random contacts — γ from 1 to 500 J/m², E* from
/// 10⁵ to 10¹¹ Pa, R* from 0.1 to 50 mm, δ from the cut-off −δc to 0.5 R*, the cut-off itself
/// and δ = 0 included — √a agrees to ≤ 1e-12 relative and the force to ≤ 1e-12 of
/// max(|F|, πγR*) (the force itself crosses zero, where πγR* is its scale).
#[test]
fn the_universal_curve_gives_the_iterated_solvers_root_to_1e12() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let (mut worst_x, mut worst_f): (f64, f64) = (0.0, 0.0);
    for k in 0..200_000 {
        let gamma = 10f64.powf(rng.gen_range(0.0..2.7));
        let e_star = 10f64.powf(rng.gen_range(5.0..11.0));
        let r = 10f64.powf(rng.gen_range(-4.0..-1.3));
        let jkr = Jkr::new(gamma, e_star);
        let dc = jkr.critical_separation(r);
        let d = match k % 50 {
            0 => -dc,
            1 => 0.0,
            _ => rng.gen_range(-dc..0.5 * r),
        };
        let (rc, irc) = (r.cbrt(), 1.0 / r.cbrt());
        let curve = jkr.sqrt_contact_radius_curve(d, r, rc, irc);
        let p = r * (4.0 * PI * gamma / e_star).sqrt();
        let iterated = largest_quartic_root(p, d * r);
        let ex = ((curve - iterated) / iterated).abs();
        let (ac, ai) = (curve * curve, iterated * iterated);
        let fi = jkr.force(ai, r);
        let ef = (jkr.force(ac, r) - fi).abs() / fi.abs().max(PI * gamma * r);
        assert!(
            ex <= 1e-12 && ef <= 1e-12,
            "γ = {gamma}, E* = {e_star}, R* = {r}, δ = {d}: √a {curve} vs {iterated}"
        );
        worst_x = worst_x.max(ex);
        worst_f = worst_f.max(ef);
    }
    // and the law uses it: a load–unload cycle gives the cold solve's force
    let l = law(GAMMA, JkrVariant::Edem);
    let jkr = Jkr::new(GAMMA, effective_youngs_modulus(&SOIL, &SOIL));
    let dc = l.range(R_STAR);
    let mut h = ContactHistory::default();
    for k in 0..=400 {
        let s = k as f64 / 400.0;
        let d = -dc + (dc + 2e-4) * (1.0 - (2.0 * s - 1.0).abs());
        let f = l.compute(&at_rest(d), &mut h).unwrap().normal_force;
        let want = jkr.force(jkr.contact_radius(d, R_STAR), R_STAR);
        assert!(
            (f - want).abs() <= 1e-12 * PI * GAMMA * R_STAR,
            "δ = {d}: {f} vs {want}"
        );
    }
    println!("universal JKR curve: worst √a error {worst_x:.2e}, worst force error {worst_f:.2e}");
}

/// The cut-off stiffness dF/dδ just inside −δc equals the finite-difference slope of the law's
/// own force there, and the snap time √(m*/|k|) of the paper's soil (R = 4 mm, G = 1 MPa) is a
/// sixth of the Rayleigh step across the paper's γ range: what makes 5 % of Δt_R the safe step.
#[test]
fn cutoff_stiffness_is_the_slope_of_the_force_and_sets_the_snap_time() {
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    for gamma in [50.0, 61.55, 75.0, 100.0] {
        let jkr = Jkr::new(gamma, e_star);
        let dc = jkr.critical_separation(R_STAR);
        let law = law(gamma, JkrVariant::Edem);
        let force = |d: f64| {
            let mut h = ContactHistory::default();
            law.compute(&at_rest(d), &mut h).unwrap().normal_force
        };
        let h = 1e-6 * dc;
        let fd = (force(-dc + 2.0 * h) - force(-dc + h)) / h;
        let k = jkr.cutoff_stiffness(R_STAR).unwrap();
        assert!(
            k < 0.0,
            "γ = {gamma}: the attraction grows as the pair closes"
        );
        // the slope changes fast near the turning point of δ(a): a small step, 0.1 %
        assert!(
            (fd - k).abs() < 1e-3 * k.abs(),
            "γ = {gamma}: k = {k}, slope {fd}"
        );
        let m = SOIL.density * 4.0 / 3.0 * PI * 0.004f64.powi(3);
        let tau = jkr.snap_time(R_STAR, 0.5 * m).unwrap();
        let ratio = tau / tilth_contact::rayleigh_time_step(&SOIL, 0.004);
        assert!(
            (0.15..0.19).contains(&ratio),
            "γ = {gamma}: τ/Δt_R = {ratio}"
        );
    }
    assert!(Jkr::new(0.0, e_star).snap_time(R_STAR, 1e-4).is_none());
}
