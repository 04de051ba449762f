//! The shipped `drop` template (README: the start of drop, collision and incline checks) is
//! stepped finely enough that such a check measures the contact law, not the time step: the
//! sphere's rebound speed over its impact speed (both where the floor's force starts and ends)
//! is within 0.5 % of its value at a 10× finer step, and with gravity off (the sphere thrown at
//! the floor at its drop speed) within 0.5 % of the soil–steel restitution it is given.

use tilth_study::build;
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

/// The first impact of the scenario's sphere at `fraction` of the Rayleigh step: (impact
/// speed, rebound speed, contact duration) in m/s, m/s, s.
fn first_impact(s: &Scenario, fraction: f64) -> (f64, f64, f64) {
    let mut w = build::world(s).unwrap();
    let dt = w.time_step(fraction).unwrap().dt;
    let vz = |w: &tilth_dem::World| w.particles().vel[0].z;
    let touching = |w: &tilth_dem::World| w.particles().force[0].z != 0.0;
    let mut v_in = None;
    let mut start = 0.0;
    loop {
        let before = vz(&w);
        w.run(dt, 1).unwrap();
        assert!(w.time() < s.time.duration, "no rebound within the run");
        if v_in.is_none() && touching(&w) {
            // The contact began during this step: the speed at its start is the one of the
            // step before (plus at most g·dt of fall).
            v_in = Some(-before);
            start = w.time() - dt;
        } else if v_in.is_some() && !touching(&w) {
            return (v_in.unwrap(), vz(&w), w.time() - start);
        }
    }
}

/// Rebound over impact speed.
fn restitution(s: &Scenario, fraction: f64) -> f64 {
    let (v_in, v_out, _) = first_impact(s, fraction);
    v_out / v_in
}

#[test]
fn drop_template_measures_the_restitution_not_the_step() {
    let s = Scenario::from_toml_str(shipped("drop").unwrap(), "drop").unwrap();
    let f = s.time.step_fraction;
    let e_in = s.interactions["soil-steel"].restitution;
    // The drop with gravity: against the same drop at a tenth of the step.
    let converged = restitution(&s, 0.1 * f);
    let step_error = |fraction: f64| restitution(&s, fraction) / converged - 1.0;
    for g in [0.2, 0.1, 0.05, 0.02, 0.01] {
        eprintln!(
            "drop at {g} of the Rayleigh step: restitution {:+.3} % from the converged one, \
             {:+.3} % from the input {e_in}",
            100.0 * step_error(g),
            100.0 * (restitution(&s, g) / e_in - 1.0)
        );
    }
    assert!(step_error(f).abs() < 0.005, "{}", step_error(f));
    // At 20 % of the Rayleigh step (the template's old setting) a drop comes out ≈ 5 % low.
    assert!(step_error(0.2) < -0.03, "{}", step_error(0.2));
    // Gravity off, the sphere thrown down at the drop's impact speed: the input restitution.
    let (v_in, _, _) = first_impact(&s, f);
    let mut thrown = s.clone();
    thrown.gravity = [0.0; 3];
    thrown.particles[0].velocity = [0.0, 0.0, -v_in];
    let e = restitution(&thrown, f);
    eprintln!("thrown, no gravity: restitution {e:.5} for {e_in}");
    assert!((e / e_in - 1.0).abs() < 0.005, "{e} for {e_in}");
}
