//! Sliding, rolling and sticking of one sphere on a floor through the full World (SPEC §3).

mod common;
use common::*;
use tilth_dem::{
    DVec3, Domain, Interaction, Material, MaterialTable, Plane, Wall, World, WorldConfig,
};

const R: f64 = 0.002;

/// Equilibrium Hertz overlap under weight W: W = (4/3) E* √R δ^{3/2} (m).
fn rest_overlap(m: &Material, weight: f64) -> f64 {
    (weight / ((4.0 / 3.0) * e_star(m, m) * R.sqrt())).powf(2.0 / 3.0)
}

/// A sphere resting on a floor z = 0 at its equilibrium overlap, with gravity `g`.
fn on_floor(inter: Interaction, g: DVec3) -> World {
    let table = MaterialTable::single(STIFF, inter).unwrap();
    let d = Domain::new(
        DVec3::new(-2.0, -2.0, -0.01),
        DVec3::new(2.0, 2.0, 0.05),
        [false; 3],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    c.gravity = g;
    let mut w = World::new(c, table).unwrap();
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
        0,
    ))
    .unwrap();
    let weight = mass(&STIFF, R) * (-g.z);
    w.add_particle(DVec3::new(0.0, 0.0, R - rest_overlap(&STIFF, weight)), R, 0)
        .unwrap();
    w
}

fn dt(w: &mut World) -> f64 {
    w.time_step(0.1).unwrap().dt
}

#[test]
fn sliding_sphere_reaches_pure_rolling_at_five_sevenths() {
    let v0 = 0.5;
    let mut w = on_floor(hertz(0.5, 0.3, 0.0), DVec3::new(0.0, 0.0, -9.81));
    w.particles_mut().vel[0] = DVec3::new(v0, 0.0, 0.0);
    let dt = dt(&mut w);
    // Slip ends after t = 2 v0 / (7 μ g) ≈ 0.049 s; run 0.1 s and average the last 0.02 s,
    // where only the (damped) tangential spring oscillation remains.
    let steps = (0.1 / dt) as u64;
    let (mut sum, mut n) = (0.0, 0.0);
    for s in 0..steps {
        w.step(dt).unwrap();
        if s > steps * 4 / 5 {
            sum += w.particles().vel[0].x;
            n += 1.0;
        }
    }
    let v = sum / n;
    let p = w.particles();
    let arm = p.pos[0].z; // contact point on the floor: arm = R − δ
    let rolling_mismatch = (p.vel[0].x + p.omega[0].y * -arm).abs() / v;
    let rel = (v / v0 - 5.0 / 7.0).abs() / (5.0 / 7.0);
    eprintln!(
        "v/v0 = {:.6} (5/7 = {:.6}), error {:.4} %, v − ω×arm mismatch {:.2e}",
        v / v0,
        5.0 / 7.0,
        100.0 * rel,
        rolling_mismatch
    );
    assert!(rel < 0.005, "v/v0 = {}", v / v0);
    assert!(rolling_mismatch < 1e-3);
}

#[test]
fn rolling_sphere_with_cdt_decelerates_at_five_sevenths_mu_r_g() {
    let (v0, mu_r, g) = (0.3, 0.1, 9.81);
    let mut w = on_floor(hertz(0.5, 0.5, mu_r), DVec3::new(0.0, 0.0, -g));
    let arm = w.particles().pos[0].z;
    {
        let p = w.particles_mut();
        p.vel[0] = DVec3::new(v0, 0.0, 0.0);
        p.omega[0] = DVec3::new(0.0, v0 / arm, 0.0); // ω × (−arm ẑ) = v: rolling without slip
    }
    let dt = dt(&mut w);
    // Fit v(t) by least squares over 0.05 … 0.3 s (the sphere stops at 0.3/0.70 ≈ 0.43 s).
    let (mut st, mut sv, mut stt, mut stv, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    while w.time() < 0.3 {
        w.step(dt).unwrap();
        let t = w.time();
        if t > 0.05 {
            let v = w.particles().vel[0].x;
            st += t;
            sv += v;
            stt += t * t;
            stv += t * v;
            n += 1.0;
        }
    }
    let slope = (n * stv - st * sv) / (n * stt - st * st);
    // Torque balance about the contact point: (I + m arm²) α = μr Fₙ arm with I = 2/5 m R²:
    // a = μr g arm² / (2/5 R² + arm²) → (5/7) μr g as δ → 0.
    let theory = 5.0 / 7.0 * mu_r * g;
    let rel = (-slope - theory).abs() / theory;
    eprintln!(
        "deceleration {:.5} m/s², (5/7) μr g = {theory:.5}, error {:.3} %",
        -slope,
        100.0 * rel
    );
    assert!(rel < 0.02);
}

/// A sphere at rest on a floor under gravity tilted by θ about y. Rolling friction μr = 1
/// exceeds tan θ, so CDT forbids rolling (rolling needs tan θ > μr for a sphere held by CDT);
/// it then stays when tan θ < μs and slides at a = g (sin θ − μs cos θ) when tan θ > μs.
///
/// Returns (displacement along x (m), sliding theory ½ g (sin θ − μs cos θ) t² (m), creep bound (m)).
/// CDT (EDEM type A) has no torque at ω = 0; its no-reversal clamp stops ω each step, so a
/// "stuck" sphere still creeps by at most one step's angular acceleration from the friction
/// torque: v ≤ R² Fₜ dt / I = (5/2) g sin θ dt, i.e. x ≤ (5/2) g sin θ dt · t, → 0 with dt.
fn incline_displacement(theta_deg: f64, mu_s: f64, dt_scale: f64) -> (f64, f64, f64) {
    let th = theta_deg.to_radians();
    let g = 9.81 * DVec3::new(th.sin(), 0.0, -th.cos());
    let mut w = on_floor(hertz(0.3, mu_s, 1.0), g);
    let dt = dt_scale * dt(&mut w);
    let t_end = 0.1;
    while w.time() < t_end {
        w.step(dt).unwrap();
    }
    let x = w.particles().pos[0].x;
    let slide = 0.5 * 9.81 * (th.sin() - mu_s * th.cos()) * w.time().powi(2);
    let creep = 2.5 * 9.81 * th.sin() * dt * w.time();
    (x, slide, creep)
}

#[test]
fn sphere_on_incline_sticks_below_and_slides_above_the_friction_angle() {
    let mu_s: f64 = 0.5; // friction angle 26.57°
    let crit = mu_s.atan().to_degrees();
    for dth in [-4.0, -2.0] {
        let (x, _, creep) = incline_displacement(crit + dth, mu_s, 1.0);
        let (x_half, _, _) = incline_displacement(crit + dth, mu_s, 0.5);
        eprintln!(
            "θ = {:.2}°: displacement {x:.3e} m (one-step creep estimate {creep:.3e} m); with dt/2: {x_half:.3e} m",
            crit + dth
        );
        // Within 1.5× the one-step creep estimate, and first order in dt (vanishes as dt → 0).
        assert!(x.abs() <= 1.5 * creep, "θ = {}: moved {x} m", crit + dth);
        assert!(
            (x_half / x - 0.5).abs() < 0.05,
            "creep is not first order in dt: {x} → {x_half}"
        );
    }
    for dth in [2.0, 4.0] {
        let (x, theory, _) = incline_displacement(crit + dth, mu_s, 1.0);
        let rel = (x - theory).abs() / theory;
        eprintln!("θ = {:.2}°: displacement {x:.4e} m, ½ g (sin θ − μ cos θ) t² = {theory:.4e}, error {:.3} %", crit + dth, 100.0 * rel);
        assert!(
            rel < 0.02,
            "θ = {}: slid {x} m, theory {theory}",
            crit + dth
        );
    }
}
