//! Head-on Hertz-Mindlin impacts run with a velocity-Verlet two-body integrator (dt = 1 % of the
//! Hertz contact time): restitution, contact duration, momentum.

mod common;

use common::*;
use glam::DVec3;
use tilth_contact::equivalent::effective_youngs_modulus;
use tilth_contact::PairLaw;

const RESTITUTIONS: [f64; 8] = [0.1, 0.2, 0.35, 0.5, 0.7, 0.9, 0.99, 1.0];
/// Time step as a fraction of the elastic Hertz contact time.
const DT_FRACTION: f64 = 0.01;
const SPEEDS: [f64; 5] = [0.05, 0.2, 0.5, 1.0, 2.0];

struct Impact {
    /// v_out / v_in.
    restitution: f64,
    /// Time from first to last δ = 0 crossing (s), linearly interpolated between steps.
    duration: f64,
}

/// Soil sphere i hits soil sphere j head-on at relative speed `v` (m/s), equal and opposite.
fn impact_pp(e: f64, v: f64, oblique: DVec3) -> (Impact, f64) {
    impact_pp_with(e, v, oblique, DT_FRACTION, Velocity::Predicted)
}

fn impact_pp_with(e: f64, v: f64, oblique: DVec3, frac: f64, vel: Velocity) -> (Impact, f64) {
    let law = PairLaw::new(&SOIL, &SOIL, &hertz(e, 0.5, 0.0)).unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let probe = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO);
    let m_star = probe.m / 2.0;
    let tc = hertz_contact_time(m_star, R / 2.0, e_star, v);
    let dt = frac * tc;
    let dir = oblique.normalize();
    let gap = 2.5 * v * dt;
    let a = Sphere::new(&SOIL, R, dir * (2.0 * R + gap), -0.5 * v * dir);
    let b = Sphere::new(&SOIL, R, DVec3::ZERO, 0.5 * v * dir);
    let mut p = Pair::new(&law, a, b, dt);
    p.velocity = vel;
    let p0 = p.a.m * p.a.v + p.b.m * p.b.v;
    let imp = run(
        || {
            p.step(&law, dt);
            p.delta()
        },
        dt,
    );
    let v_out = (p.a.v - p.b.v).dot(dir);
    let p1 = p.a.m * p.a.v + p.b.m * p.b.v;
    let momentum_error = (p1 - p0).length() / (p.a.m * v);
    (
        Impact {
            restitution: v_out / v,
            duration: imp,
        },
        momentum_error,
    )
}

/// Soil sphere falls (no gravity) onto a steel floor at speed `v` (m/s).
fn impact_wall(e: f64, v: f64) -> Impact {
    impact_wall_with(e, v, DT_FRACTION, Velocity::Predicted)
}

fn impact_wall_with(e: f64, v: f64, frac: f64, vel: Velocity) -> Impact {
    let law = PairLaw::new(&SOIL, &STEEL, &hertz(e, 0.5, 0.0)).unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &STEEL);
    let probe = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO);
    let tc = hertz_contact_time(probe.m, R, e_star, v);
    let dt = frac * tc;
    let s = Sphere::new(
        &SOIL,
        R,
        DVec3::new(0.0, 0.0, R + 2.5 * v * dt),
        DVec3::new(0.0, 0.0, -v),
    );
    let mut f = OnFloor::new(&law, s, 0.0, dt);
    f.velocity = vel;
    let duration = run(
        || {
            f.step(&law, dt);
            f.s.r - f.s.x.z
        },
        dt,
    );
    Impact {
        restitution: f.s.v.z / v,
        duration,
    }
}

/// Steps until the contact has opened and closed; returns the interpolated contact duration.
fn run(mut step: impl FnMut() -> f64, dt: f64) -> f64 {
    let mut t = 0.0;
    let mut prev = -1.0;
    let mut t_in = None;
    for _ in 0..100_000 {
        let d = step();
        t += dt;
        if prev < 0.0 && d >= 0.0 && t_in.is_none() {
            t_in = Some(t - dt * d / (d - prev));
        }
        if let Some(t0) = t_in {
            if prev >= 0.0 && d < 0.0 {
                let t_out = t - dt * d / (d - prev);
                // Two more steps so the final half-kick is done with zero force.
                step();
                step();
                return t_out - t0;
            }
        }
        prev = d;
    }
    panic!("contact did not end");
}

#[test]
fn particle_particle_restitution_equals_input_over_grid() {
    let mut worst: f64 = 0.0;
    for &e in &RESTITUTIONS {
        for &v in &SPEEDS {
            let (imp, dp) = impact_pp(e, v, DVec3::X);
            let err = imp.restitution / e - 1.0;
            worst = worst.max(err.abs());
            assert!(
                err.abs() < 0.005,
                "pp e = {e}, v = {v}: measured {}",
                imp.restitution
            );
            assert!(dp < 1e-12, "momentum not conserved: {dp}");
        }
    }
    println!("particle-particle restitution: max relative error {worst:.3e}");
}

#[test]
fn particle_wall_restitution_equals_input_over_grid() {
    let mut worst: f64 = 0.0;
    for &e in &RESTITUTIONS {
        for &v in &SPEEDS {
            let imp = impact_wall(e, v);
            let err = imp.restitution / e - 1.0;
            worst = worst.max(err.abs());
            assert!(
                err.abs() < 0.005,
                "wall e = {e}, v = {v}: measured {}",
                imp.restitution
            );
        }
    }
    println!("particle-wall restitution: max relative error {worst:.3e}");
}

#[test]
fn elastic_contact_duration_matches_hertz_theory() {
    let mut worst: f64 = 0.0;
    let e_pp = effective_youngs_modulus(&SOIL, &SOIL);
    let e_pw = effective_youngs_modulus(&SOIL, &STEEL);
    let m = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO).m;
    for &v in &SPEEDS {
        let (pp, _) = impact_pp(1.0, v, DVec3::new(1.0, 2.0, -0.5));
        let t_pp = hertz_contact_time(m / 2.0, R / 2.0, e_pp, v);
        let pw = impact_wall(1.0, v);
        let t_pw = hertz_contact_time(m, R, e_pw, v);
        for (t, th, what) in [(pp.duration, t_pp, "pp"), (pw.duration, t_pw, "wall")] {
            let err = t / th - 1.0;
            worst = worst.max(err.abs());
            assert!(err.abs() < 0.01, "{what} v = {v}: t = {t}, theory {th}");
        }
    }
    println!("Hertz contact duration: max relative error {worst:.3e}");
}

#[test]
fn oblique_line_of_centres_gives_same_restitution() {
    // The law must not depend on the frame: the same impact along a skew axis.
    let (a, _) = impact_pp(0.45, 0.7, DVec3::X);
    let (b, dp) = impact_pp(0.45, 0.7, DVec3::new(-0.3, 0.8, 0.52));
    assert!(
        (a.restitution - b.restitution).abs() < 1e-9,
        "{} vs {}",
        a.restitution,
        b.restitution
    );
    assert!(dp < 1e-12);
}

#[test]
fn plain_kdk_restitution_error_is_first_order_in_dt() {
    // With the half-step velocity in the damping (plain kick-drift-kick) the measured e is low
    // by O(dt): the error shrinks at least in proportion to dt and goes to zero — the law itself
    // is exact, the drift is the integrator's.
    for &e in &[0.1, 0.2, 0.3, 0.5] {
        let errs: [f64; 3] = [0.008, 0.002, 0.0005]
            .iter()
            .map(|&f| impact_wall_with(e, 0.5, f, Velocity::HalfStep).restitution / e - 1.0)
            .collect::<Vec<_>>()
            .try_into()
            .unwrap();
        println!("plain KDK e = {e}: rel. error at dt = 0.8 %, 0.2 %, 0.05 % of tc: {:.3e} {:.3e} {:.3e}", errs[0], errs[1], errs[2]);
        // 16× smaller dt: first order predicts 16× smaller error; demand at least 10×.
        assert!(
            errs.iter().all(|&x| x < 0.0),
            "KDK damping lag should lose energy"
        );
        assert!(errs[1] > errs[0] && errs[2] > errs[1]);
        assert!(errs[2].abs() < 0.1 * errs[0].abs());
        assert!(errs[2].abs() < 2e-3);
    }
}

#[test]
fn elastic_energy_plus_kinetic_is_conserved_when_e_is_one() {
    // e = 1: no damping, so KE + U (U = (8/15)E*√R*δ^{5/2} as reported by the law) is constant
    // through the contact, to the integrator's O(dt²) energy error.
    let law = PairLaw::new(&SOIL, &SOIL, &hertz(1.0, 0.5, 0.0)).unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let v = 1.0;
    let m = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO).m;
    let dt = 0.01 * hertz_contact_time(m / 2.0, R / 2.0, e_star, v);
    let a = Sphere::new(
        &SOIL,
        R,
        DVec3::new(2.0 * R + 1e-9, 0.0, 0.0),
        DVec3::new(-0.5 * v, 0.0, 0.0),
    );
    let b = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::new(0.5 * v, 0.0, 0.0));
    let mut p = Pair::new(&law, a, b, dt);
    let ke = |p: &Pair| 0.5 * p.a.m * p.a.v.length_squared() + 0.5 * p.b.m * p.b.v.length_squared();
    let e0 = ke(&p);
    let mut u_max: f64 = 0.0;
    for _ in 0..150 {
        p.step(&law, dt);
        let u = p.last.map_or(0.0, |f| f.elastic_energy);
        u_max = u_max.max(u);
        if let Some(f) = p.last {
            let d = p.delta();
            let u_theory = 8.0 / 15.0 * e_star * (R / 2.0f64).sqrt() * d.powf(2.5);
            assert!((f.elastic_energy - u_theory).abs() <= 1e-12 * u_theory);
        }
        assert!(
            ((ke(&p) + u) / e0 - 1.0).abs() < 2e-4,
            "energy drift {}",
            (ke(&p) + u) / e0 - 1.0
        );
    }
    assert!(
        u_max > 0.9 * e0,
        "the contact must store nearly all the energy at peak: {u_max} vs {e0}"
    );
}
