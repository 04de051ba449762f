//! Head-on particle–particle and particle–wall impacts through the full World (SPEC §3):
//! restitution equals the input e; elastic contact duration equals Hertz theory.

mod common;
use common::*;
use tilth_dem::{DVec3, Plane, Wall};

/// Runs a head-on impact of two equal spheres (R = 2 mm) at relative speed `v` and returns
/// (measured restitution, contact duration in s). Step: duration/`per_contact` steps.
fn pair_impact(e: f64, v: f64, per_contact: f64) -> (f64, f64) {
    let r = 0.002;
    let mut w = world(STIFF, hertz(e, 0.0, 0.0), 0.05, [false; 3]);
    let a = w
        .add_particle(DVec3::new(-r - 1e-4, 0.0, 0.0), r, 0)
        .unwrap();
    let b = w
        .add_particle(DVec3::new(r + 1e-4, 0.0, 0.0), r, 0)
        .unwrap();
    {
        let p = w.particles_mut();
        p.vel[0] = DVec3::new(0.5 * v, 0.0, 0.0);
        p.vel[1] = DVec3::new(-0.5 * v, 0.0, 0.0);
    }
    let m = mass(&STIFF, r);
    let tc = hertz_duration(0.5 * m, e_star(&STIFF, &STIFF), 0.5 * r, v);
    let dt = tc / per_contact;
    let (mut t_in, mut t_out) = (None, None);
    let mut prev = false;
    for _ in 0..(20.0 * per_contact + 2e-4 / v / dt) as u64 {
        w.step(dt).unwrap();
        let p = w.particles();
        let (ia, ib) = (p.index_of(a).unwrap(), p.index_of(b).unwrap());
        let gap = (p.pos[ib] - p.pos[ia]).length() - 2.0 * r;
        let touching = gap < 0.0;
        if touching && !prev {
            // Interpolate the crossing of gap = 0 with the relative velocity.
            let vrel = (p.vel[ib] - p.vel[ia]).x;
            t_in = Some(w.time() + gap / vrel);
        }
        if !touching && prev {
            let vrel = (p.vel[ib] - p.vel[ia]).x;
            t_out = Some(w.time() - gap / vrel);
        }
        prev = touching;
        if t_out.is_some() && gap > 1e-5 {
            break;
        }
    }
    let p = w.particles();
    let vrel = (p.vel[p.index_of(b).unwrap()] - p.vel[p.index_of(a).unwrap()]).x;
    (vrel / v, t_out.unwrap() - t_in.unwrap())
}

/// A sphere (R = 2 mm) falling-free (no gravity) onto a floor at speed `v`: restitution.
fn wall_impact(e: f64, v: f64, per_contact: f64) -> f64 {
    let r = 0.002;
    let mut w = world(STIFF, hertz(e, 0.0, 0.0), 0.05, [false; 3]);
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::new(0.0, 0.0, -0.01), DVec3::Z).unwrap(),
        0,
    ))
    .unwrap();
    w.add_particle(DVec3::new(0.0, 0.0, -0.01 + r + 1e-4), r, 0)
        .unwrap();
    w.particles_mut().vel[0] = DVec3::new(0.0, 0.0, -v);
    let tc = hertz_duration(mass(&STIFF, r), e_star(&STIFF, &STIFF), r, v);
    let dt = tc / per_contact;
    for _ in 0..(20.0 * per_contact + 2e-4 / v / dt) as u64 {
        w.step(dt).unwrap();
        if w.particles().pos[0].z > -0.01 + r + 1e-5 && w.particles().vel[0].z > 0.0 {
            break;
        }
    }
    w.particles().vel[0].z / v
}

#[test]
fn particle_particle_restitution_equals_input() {
    let mut worst = 0.0f64;
    for &e in &[0.1, 0.45, 0.8, 0.99] {
        for &v in &[0.05, 0.5, 2.0] {
            let (got, _) = pair_impact(e, v, 200.0);
            let rel = (got - e).abs() / e;
            worst = worst.max(rel);
            assert!(
                rel < 0.005,
                "e = {e}, v = {v}: measured {got} ({:.3} %)",
                100.0 * rel
            );
        }
    }
    eprintln!(
        "particle–particle restitution: worst relative error {:.4} %",
        100.0 * worst
    );
}

#[test]
fn particle_wall_restitution_equals_input() {
    let mut worst = 0.0f64;
    for &e in &[0.1, 0.45, 0.8, 0.99] {
        for &v in &[0.05, 0.5, 2.0] {
            let got = wall_impact(e, v, 200.0);
            let rel = (got - e).abs() / e;
            worst = worst.max(rel);
            assert!(
                rel < 0.005,
                "e = {e}, v = {v}: measured {got} ({:.3} %)",
                100.0 * rel
            );
        }
    }
    eprintln!(
        "particle–wall restitution: worst relative error {:.4} %",
        100.0 * worst
    );
}

#[test]
fn elastic_contact_lasts_the_hertz_time() {
    let r = 0.002;
    for &v in &[0.05, 0.5, 2.0] {
        let (e, t) = pair_impact(1.0, v, 500.0);
        let theory = hertz_duration(0.5 * mass(&STIFF, r), e_star(&STIFF, &STIFF), 0.5 * r, v);
        let rel = (t - theory).abs() / theory;
        eprintln!(
            "v = {v}: duration {t:.6e} s, Hertz {theory:.6e} s, error {:.4} %, e = {e}",
            100.0 * rel
        );
        assert!(rel < 0.01, "v = {v}: duration {t} vs Hertz {theory}");
        assert!(
            (e - 1.0).abs() < 1e-4,
            "elastic impact lost energy: e = {e}"
        );
    }
}

/// `World::prepare` measures the forces of the state before the first step: two spheres
/// pressed together by δ (at rest) then hold the Hertz force F = (4/3) E* √R* δ^{3/2} on each,
/// equal and opposite, where a fresh world reads 0; and the steps that follow are the same, bit
/// for bit, as without it.
#[test]
fn prepare_measures_the_forces_before_the_first_step_and_changes_no_step() {
    let r = 0.002;
    let delta = 2e-5;
    let make = || {
        let mut w = world(STIFF, hertz(0.5, 0.3, 0.0), 0.05, [false; 3]);
        w.add_particle(DVec3::new(-r + 0.5 * delta, 0.0, 0.0), r, 0)
            .unwrap();
        w.add_particle(DVec3::new(r - 0.5 * delta, 0.0, 0.0), r, 0)
            .unwrap();
        w
    };
    let dt = 1e-7;
    let mut a = make();
    assert_eq!(a.particles().force[0], DVec3::ZERO);
    a.prepare(dt).unwrap();
    let f = 4.0 / 3.0 * e_star(&STIFF, &STIFF) * (0.5 * r).sqrt() * delta.powf(1.5);
    let p = a.particles();
    let (f0, f1) = (p.force[0], p.force[1]);
    assert!((f0.x + f).abs() <= 1e-12 * f, "{f0} against −{f} N");
    assert_eq!(f0, -f1);
    assert_eq!(a.time(), 0.0);
    let mut b = make();
    a.run(dt, 50).unwrap();
    b.run(dt, 50).unwrap();
    assert_eq!(a.particles().pos, b.particles().pos);
    assert_eq!(a.particles().vel, b.particles().vel);
}
