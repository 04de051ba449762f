//! Mindlin tangential spring with history (rotation into the new tangent plane, elastic
//! sticking with stiffness Sₜ, Coulomb limit), torque signs, and a sliding sphere that spins up.

mod common;

use common::*;
use glam::{DMat3, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_contact::equivalent::{effective_shear_modulus, effective_youngs_modulus};
use tilth_contact::tangential::rotate_into_plane;
use tilth_contact::{ContactGeometry, ContactHistory, PairLaw, RollingModel};

fn contact(delta: f64, n: DVec3, rel_vel: DVec3, dt: f64) -> ContactGeometry {
    ContactGeometry {
        delta,
        normal: n,
        r_star: R / 2.0,
        m_star: 2.5e-4,
        rel_vel,
        arm_i: R - 0.5 * delta,
        arm_j: R - 0.5 * delta,
        omega_i: DVec3::ZERO,
        omega_j: DVec3::ZERO,
        inertia_i: 1e-9,
        inertia_j: 1e-9,
        dt,
    }
}

fn unit(rng: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
            return v.normalize();
        }
    }
}

#[test]
fn rotated_spring_keeps_length_and_stays_in_the_tangent_plane() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..1000 {
        let n0 = unit(&mut rng);
        let xi0 = {
            let t = unit(&mut rng);
            (t - t.dot(n0) * n0) * rng.gen_range(1e-9..1e-3)
        };
        let angle = rng.gen_range(0.0..1.2);
        let n1 = DMat3::from_axis_angle(unit(&mut rng), angle) * n0;
        let xi1 = rotate_into_plane(xi0, n1);
        assert!((xi1.length() / xi0.length() - 1.0).abs() < 1e-12);
        assert!(xi1.dot(n1).abs() < 1e-12 * xi0.length());
    }
    // Through the law: load, then turn the normal by 30° with no further sliding.
    let law = PairLaw::new(&SOIL, &SOIL, &hertz(1.0, 10.0, 0.0)).unwrap();
    let mut h = ContactHistory::default();
    let dt = 1e-6;
    for _ in 0..100 {
        law.compute(
            &contact(1e-4, DVec3::Z, DVec3::new(0.01, 0.0, 0.0), dt),
            &mut h,
        )
        .unwrap();
    }
    let len = DVec3::from_array(h.shear).length();
    assert!((len - 100.0 * 0.01 * dt).abs() < 1e-15);
    let n1 = DMat3::from_rotation_y(30f64.to_radians()) * DVec3::Z;
    let f = law
        .compute(&contact(1e-4, n1, DVec3::ZERO, dt), &mut h)
        .unwrap();
    let xi = DVec3::from_array(h.shear);
    assert!((xi.length() / len - 1.0).abs() < 1e-12);
    assert!(xi.dot(n1).abs() < 1e-15 * len);
    let ft = f.force - f.force.dot(n1) * n1;
    let st = 8.0 * effective_shear_modulus(&SOIL, &SOIL) * (R / 2.0 * 1e-4f64).sqrt();
    assert!(
        ((ft + st * xi).length()) < 1e-12 * ft.length(),
        "Fₜ = −Sₜ ξ after rotation"
    );
}

#[test]
fn sticking_is_elastic_with_stiffness_st_and_damping_as_specified() {
    let delta = 5e-5;
    let dt = 1e-6;
    let st = 8.0 * effective_shear_modulus(&SOIL, &SOIL) * (R / 2.0 * delta).sqrt();
    for e in [1.0, 0.4] {
        let law = PairLaw::new(&SOIL, &SOIL, &hertz(e, 1.0, 0.0)).unwrap();
        let mut h = ContactHistory::default();
        let vt = DVec3::new(0.0, 0.003, -0.001);
        let mut f = None;
        for _ in 0..50 {
            f = law.compute(
                &contact(delta, DVec3::X, vt + DVec3::new(-0.02, 0.0, 0.0), dt),
                &mut h,
            );
        }
        let f = f.unwrap();
        let ft = f.force - f.force.x * DVec3::X;
        let xi = 50.0 * dt * vt;
        let ln = e.ln();
        let beta = ln / (ln * ln + std::f64::consts::PI.powi(2)).sqrt();
        let ct = -2.0 * (5.0f64 / 6.0).sqrt() * beta * (st * 2.5e-4f64).sqrt();
        let expected = -st * xi - ct * vt;
        assert!(
            (ft - expected).length() < 1e-12 * expected.length(),
            "e = {e}: {ft} vs {expected}"
        );
        assert!((DVec3::from_array(h.shear) - xi).length() < 1e-12 * xi.length());
        // The elastic energy includes ½ Sₜ |ξ|².
        if e == 1.0 {
            let e_star = effective_youngs_modulus(&SOIL, &SOIL);
            let u_n = 8.0 / 15.0 * e_star * (R / 2.0f64).sqrt() * delta.powf(2.5);
            assert!(
                (f.elastic_energy / (u_n + 0.5 * st * xi.length_squared()) - 1.0).abs() < 1e-12
            );
        }
    }
}

#[test]
fn coulomb_limit_is_never_exceeded() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let e_star = effective_youngs_modulus(&SOIL, &SOIL);
    let mut slips = 0;
    for _ in 0..200 {
        let mu = rng.gen_range(0.0..1.2);
        let e = rng.gen_range(0.05..1.0);
        let law = PairLaw::new(&SOIL, &SOIL, &hertz(e, mu, 0.0)).unwrap();
        let mut h = ContactHistory::default();
        let mut n = unit(&mut rng);
        for _ in 0..100 {
            let delta = rng.gen_range(1e-7..4e-4);
            n = (n + 0.05 * unit(&mut rng)).normalize();
            let v = unit(&mut rng) * rng.gen_range(0.0..2.0);
            let dt = rng.gen_range(1e-7..1e-5);
            let f = law.compute(&contact(delta, n, v, dt), &mut h).unwrap();
            let ft = f.force - f.force.dot(n) * n;
            let limit = mu * 4.0 / 3.0 * e_star * (R / 2.0f64).sqrt() * delta.powf(1.5);
            assert!(
                ft.length() <= limit * (1.0 + 1e-12),
                "|Fₜ| = {} > {limit}",
                ft.length()
            );
            if ft.length() > limit * (1.0 - 1e-12) {
                slips += 1;
                // On slip the spring alone sits on the limit.
                let st = 8.0 * effective_shear_modulus(&SOIL, &SOIL) * (R / 2.0 * delta).sqrt();
                let spring = st * DVec3::from_array(h.shear).length();
                assert!((spring / limit - 1.0).abs() < 1e-9);
            }
            assert!(
                DVec3::from_array(h.shear).dot(n).abs()
                    <= 1e-12 * DVec3::from_array(h.shear).length() + 1e-300
            );
        }
    }
    assert!(
        slips > 1000,
        "the property test must exercise slip: {slips}"
    );
}

#[test]
fn torques_point_the_right_way() {
    // Sphere i above j (n = +z) sliding in +x: friction on i is −x at its bottom, on j +x at its
    // top: both get a +y torque, |τ| = arm·|Fₜ|.
    let law = PairLaw::new(&SOIL, &SOIL, &hertz(0.5, 0.3, 0.0)).unwrap();
    let mut h = ContactHistory::default();
    let c = contact(1e-4, DVec3::Z, DVec3::new(0.5, 0.0, 0.0), 1e-6);
    let f = law.compute(&c, &mut h).unwrap();
    assert!(f.force.x < 0.0);
    assert!(f.torque_i.y > 0.0 && f.torque_j.y > 0.0);
    assert!((f.torque_i.y - c.arm_i * -f.force.x).abs() < 1e-15);
    assert!(f.torque_i.x == 0.0 && f.torque_i.z == 0.0);
}

#[test]
fn sliding_sphere_on_a_wall_spins_up_and_rolls_at_five_sevenths() {
    // A sphere launched sliding at v₀ along the floor with no spin: friction decelerates it and
    // spins it up in the rolling direction (ω_y > 0 for +x travel) until v = ω R_c. Angular
    // momentum about the contact point is conserved: v = v₀ / (1 + I/(m R_c²)) ≈ 5/7 v₀.
    let law = PairLaw::new(
        &SOIL,
        &STEEL,
        &tilth_contact::Interaction {
            rolling: RollingModel::None,
            ..hertz(0.5, 0.4, 0.0)
        },
    )
    .unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &STEEL);
    let v0 = 0.5;
    let mut s = Sphere::new(&SOIL, R, DVec3::ZERO, DVec3::new(v0, 0.0, 0.0));
    let d_static = (s.m * 9.81 / (4.0 / 3.0 * e_star * R.sqrt())).powf(2.0 / 3.0);
    s.x.z = R - d_static;
    let tc = hertz_contact_time(s.m, R, e_star, 0.01);
    let dt = 0.02 * tc;
    let mut f = OnFloor::new(&law, s, 9.81, dt);
    let t_slide = 2.0 / 7.0 * v0 / (0.4 * 9.81); // analytic sliding time
    let mut spun_up = false;
    for _ in 0..((3.0 * t_slide / dt) as usize) {
        f.step(&law, dt);
        spun_up |= f.s.w.y > 0.0;
        assert!(f.s.w.y >= -1e-9, "spins the wrong way: {}", f.s.w.y);
    }
    assert!(spun_up);
    let rc = f.s.x.z;
    let expected = v0 / (1.0 + 0.4 * R * R / (rc * rc));
    assert!(
        (f.s.v.x / expected - 1.0).abs() < 2e-3,
        "v = {}, expected {expected}",
        f.s.v.x
    );
    assert!(
        (f.s.w.y * rc / f.s.v.x - 1.0).abs() < 2e-3,
        "not rolling: ω R_c = {}",
        f.s.w.y * rc
    );
    println!(
        "sliding → rolling: v = {:.6} m/s, theory {expected:.6} (5/7 v₀ = {:.6})",
        f.s.v.x,
        5.0 / 7.0 * v0
    );
}
