//! CDT rolling resistance (SPEC §3): torque opposes ω with magnitude μr Fₙ,rep R, and the
//! per-contact clamp never lets it reverse ω.

mod common;

use common::*;
use glam::DVec3;
use tilth_contact::equivalent::effective_youngs_modulus;
use tilth_contact::rolling::cdt_torque;
use tilth_contact::{ContactGeometry, ContactHistory, Interaction, PairLaw, RollingModel};

fn static_contact(
    delta: f64,
    omega_i: DVec3,
    omega_j: DVec3,
    inertia: f64,
    dt: f64,
) -> ContactGeometry {
    ContactGeometry {
        delta,
        normal: DVec3::Z,
        r_star: R / 2.0,
        m_star: 2.5e-4,
        rel_vel: DVec3::ZERO,
        arm_i: R - 0.5 * delta,
        arm_j: R - 0.5 * delta,
        omega_i,
        omega_j,
        inertia_i: inertia,
        inertia_j: inertia,
        dt,
    }
}

#[test]
fn torque_opposes_omega_with_magnitude_mu_r_f_r() {
    let mu_r = 0.21;
    let law = PairLaw::new(&SOIL, &SOIL, &hertz(0.45, 0.5, mu_r)).unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let delta = 1e-4;
    let wi = DVec3::new(3.0, -1.0, 2.0);
    let wj = DVec3::new(-0.5, 4.0, 0.0);
    let c = static_contact(delta, wi, wj, 1.0, 1e-6);
    let f = law.compute(&c, &mut ContactHistory::default()).unwrap();
    let f_rep = 4.0 / 3.0 * e_star * (R / 2.0f64).sqrt() * delta.powf(1.5);
    for (tau, w, arm) in [(f.rolling_i, wi, c.arm_i), (f.rolling_j, wj, c.arm_j)] {
        assert!((tau.length() / (mu_r * f_rep * arm) - 1.0).abs() < 1e-12);
        assert!(
            (tau.normalize() + w.normalize()).length() < 1e-12,
            "opposes ω"
        );
    }
    // Zero ω: zero torque, no NaN; model None: zero torque.
    let f = law
        .compute(
            &static_contact(delta, DVec3::ZERO, DVec3::ZERO, 1.0, 1e-6),
            &mut ContactHistory::default(),
        )
        .unwrap();
    assert_eq!(f.rolling_i, DVec3::ZERO);
    assert_eq!(f.rolling_j, DVec3::ZERO);
    let none = PairLaw::new(
        &SOIL,
        &SOIL,
        &Interaction {
            rolling: RollingModel::None,
            ..hertz(0.45, 0.5, mu_r)
        },
    )
    .unwrap();
    let f = none.compute(&c, &mut ContactHistory::default()).unwrap();
    assert_eq!(f.rolling_i, DVec3::ZERO);
    // Clamp: with a tiny inertia, |τ| = I|ω|/dt.
    let c = static_contact(delta, wi, wj, 1e-15, 1e-6);
    let f = law.compute(&c, &mut ContactHistory::default()).unwrap();
    assert!((f.rolling_i.length() / (1e-15 * wi.length() / 1e-6) - 1.0).abs() < 1e-12);
    assert!(
        (wi + f.rolling_i / 1e-15 * 1e-6).length() < 1e-12 * wi.length(),
        "stops, does not reverse"
    );
    // Geometry: infinite inertia, zero arm → no torque on the wall, no NaN.
    let t = cdt_torque(0.0, DVec3::new(0.0, 1.0, 0.0), f64::INFINITY, 1e-6);
    assert_eq!(t, DVec3::ZERO);
}

#[test]
fn spinning_sphere_on_floor_stops_linearly_and_never_reverses() {
    // Spin about the vertical: no sliding at the contact point, so only rolling resistance acts:
    // I dω/dt = −μr m g R_c until ω = 0 at t = I ω₀ / (μr m g R_c); then it stays at rest.
    let mu_r = 0.25;
    let law = PairLaw::new(&SOIL, &STEEL, &hertz(0.5, 0.6, mu_r)).unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &STEEL);
    let mut s = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::ZERO);
    let d_static = (s.m * 9.81 / (4.0 / 3.0 * e_star * R.sqrt())).powf(2.0 / 3.0);
    s.x.z = R - d_static;
    let w0 = 20.0;
    s.w = DVec3::new(0.0, 0.0, w0);
    let dt = 1e-5;
    let mut f = OnFloor::new(&law, s, 9.81, dt);
    let rc = R - d_static;
    let t_stop = s.inertia * w0 / (mu_r * s.m * 9.81 * rc);
    let mut t = 0.0;
    let mut stopped_at = None;
    while t < 2.0 * t_stop {
        f.step(&law, dt);
        t += dt;
        assert!(f.s.w.z >= 0.0, "reversed at t = {t}: ω = {}", f.s.w.z);
        if (t - 0.5 * t_stop).abs() < 0.5 * dt {
            assert!(
                (f.s.w.z / (0.5 * w0) - 1.0).abs() < 1e-3,
                "linear decay: {}",
                f.s.w.z
            );
        }
        if stopped_at.is_none() && f.s.w.z < 1e-3 * w0 {
            stopped_at = Some(t);
        }
    }
    let ts = stopped_at.expect("never stopped");
    // With kick-drift-kick the clamped torque halves the remaining ω each step near zero: ω
    // reaches 1e-3 ω₀ within a step or two of the analytic stop and then decays to nothing.
    assert!(
        (ts - t_stop).abs() < 1e-3 * t_stop + 3.0 * dt,
        "stopped at {ts}, theory {t_stop}"
    );
    assert!(f.s.w.z < 1e-12 * w0, "ω = {}", f.s.w.z);
    println!("CDT spin-down: stop at {ts:.6e} s, theory {t_stop:.6e} s");
}
