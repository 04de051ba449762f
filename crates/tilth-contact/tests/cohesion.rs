//! Linear cohesion (SPEC §3): a sphere resting on a steel floor under gravity settles at the
//! analytic equilibrium overlap (4/3)E*√R δ^{3/2} − k·A(δ) = m g.

mod common;

use common::*;
use glam::DVec3;
use tilth_contact::equivalent::effective_youngs_modulus;
use tilth_contact::{CohesionArea, ContactHistory, Interaction, LinearCohesion, PairLaw};

const G: f64 = 9.81;

fn with_cohesion(k: f64, area: CohesionArea) -> Interaction {
    Interaction {
        cohesion: Some(LinearCohesion {
            energy_density: k,
            area,
        }),
        ..hertz(0.3, 0.6, 0.0)
    }
}

/// Root of (4/3)E*√R δ^{3/2} − c δ − m g = 0 (δ > 0) by bisection; c = k·A/δ (N/m).
fn equilibrium(e_star: f64, r: f64, c: f64, mg: f64) -> f64 {
    let f = |d: f64| 4.0 / 3.0 * e_star * r.sqrt() * d.powf(1.5) - c * d - mg;
    let (mut lo, mut hi) = (0.0, r);
    // f < 0 on (0, root) and > 0 beyond (f is convex, f(0) = −mg).
    assert!(f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

fn settle(k: f64, area: CohesionArea) -> (f64, f64, f64) {
    let law = PairLaw::new(&SOIL, &STEEL, &with_cohesion(k, area)).unwrap();
    let e_star = effective_youngs_modulus(&SOIL, &STEEL);
    let s = Sphere::new(&SOIL, R, DVec3::new(0.0, 0.0, R), DVec3::ZERO);
    let a_over_rd = match area {
        CohesionArea::V1 => 2.0 * std::f64::consts::PI, // R_eq = R against geometry
        CohesionArea::V2 => std::f64::consts::PI,       // R* = R against geometry
    };
    let d_eq = equilibrium(e_star, R, k * a_over_rd * R, s.m * G);
    // Step 1 % of the contact oscillation period at the equilibrium stiffness.
    let stiffness = 2.0 * e_star * (R * d_eq).sqrt() - k * a_over_rd * R;
    let period = 2.0 * std::f64::consts::PI * (s.m / stiffness).sqrt();
    let dt = 0.01 * period;
    let mut f = OnFloor::new(&law, s, G, dt);
    for _ in 0..(100.0 * period / dt) as usize {
        f.step(&law, dt);
    }
    (R - f.s.x.z, d_eq, f.s.v.length())
}

#[test]
fn sphere_on_floor_settles_at_the_analytic_overlap() {
    for (k, area) in [
        (0.0, CohesionArea::V1),
        (5e4, CohesionArea::V1),
        (5e5, CohesionArea::V1),
        (5e5, CohesionArea::V2),
        (4e5, CohesionArea::V2),
    ] {
        let (d, d_eq, v) = settle(k, area);
        println!("k = {k:e} J/m³ {area:?}: δ = {d:.6e} m (theory {d_eq:.6e}, δ/R = {:.3}), |v| = {v:.1e}", d_eq / R);
        assert!(
            (d / d_eq - 1.0).abs() < 1e-6,
            "k = {k}: δ = {d}, theory {d_eq}"
        );
        assert!(v < 1e-6);
    }
}

#[test]
fn area_between_particles_uses_twice_r_star() {
    // V1 between particles: A = 2π(2R*)δ; V2: A = πR*δ; against geometry V1: 2πRδ. Measured as
    // the change of the normal force at rest when cohesion is switched on.
    let at = |delta: f64, geometry: bool| tilth_contact::ContactGeometry {
        delta,
        normal: DVec3::Z,
        r_star: 0.002,
        m_star: 1e-4,
        rel_vel: DVec3::ZERO,
        arm_i: 0.004,
        arm_j: if geometry { 0.0 } else { 0.004 },
        omega_i: DVec3::ZERO,
        omega_j: DVec3::ZERO,
        inertia_i: 1e-9,
        inertia_j: if geometry { f64::INFINITY } else { 1e-9 },
        dt: 1e-6,
    };
    let k = 4e5;
    let plain = PairLaw::new(&SOIL, &SOIL, &hertz(0.5, 0.5, 0.1)).unwrap();
    let delta = 1e-4;
    let pi = std::f64::consts::PI;
    for (area, geometry, expected) in [
        (CohesionArea::V1, false, 2.0 * pi * (2.0 * 0.002) * delta),
        (CohesionArea::V1, true, 2.0 * pi * 0.002 * delta),
        (CohesionArea::V2, false, pi * 0.002 * delta),
        (CohesionArea::V2, true, pi * 0.002 * delta),
    ] {
        let coh = PairLaw::new(&SOIL, &SOIL, &with_cohesion(k, area)).unwrap();
        let c = at(delta, geometry);
        let f0 = plain
            .compute(&c, &mut ContactHistory::default())
            .unwrap()
            .normal_force;
        let f1 = coh
            .compute(&c, &mut ContactHistory::default())
            .unwrap()
            .normal_force;
        assert!(
            ((f0 - f1) / (k * expected) - 1.0).abs() < 1e-12,
            "{area:?} geometry {geometry}"
        );
        // No cohesion without overlap.
        assert!(coh
            .compute(&at(-1e-9, geometry), &mut ContactHistory::default())
            .is_none());
    }
}
