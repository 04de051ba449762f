//! Blow-ups stop `step` with a diagnosis naming the particle and the cause (SPEC §8).

mod common;
use common::*;
use tilth_dem::{DVec3, Plane, Wall};

fn two_spheres() -> tilth_dem::World {
    let mut w = world(SOIL, hertz(0.5, 0.5, 0.1), 0.05, [false; 3]);
    w.add_particle(DVec3::new(-0.005, 0.0, 0.0), 0.004, 0)
        .unwrap();
    w.add_particle(DVec3::new(0.005, 0.0, 0.0), 0.003, 0)
        .unwrap();
    w
}

#[test]
fn injected_nan_is_diagnosed_with_the_particle() {
    let mut w = two_spheres();
    let dt = w.time_step(0.05).unwrap().dt;
    w.run(dt, 10).unwrap();
    let id = w.particles().id[1];
    w.particles_mut().vel[1].y = f64::NAN;
    let d = w.step(dt).unwrap_err();
    assert_eq!(d.particle_id, Some(id));
    assert!(d.cause.contains("NaN"), "{d}");
    assert!(d.advice.contains("time step"), "{d}");
    assert!(d.time > 0.0 && d.step == 10);
}

#[test]
fn time_step_above_rayleigh_is_refused_naming_the_smallest_particle() {
    let mut w = two_spheres();
    let (tr, smallest) = w.rayleigh_time_step().unwrap();
    assert_eq!(smallest, 1, "the 3 mm sphere has the smaller Rayleigh step");
    let d = w.step(10.0 * tr).unwrap_err();
    assert_eq!(d.particle_id, Some(1));
    assert!(d.cause.contains("Rayleigh"), "{d}");
    assert!(w
        .time_step(1.5)
        .unwrap_err()
        .to_string()
        .contains("time_step_fraction"));
    let d = w.step(-1.0).unwrap_err();
    assert!(d.cause.contains("not a positive"), "{d}");
}

#[test]
fn absurd_overlap_is_diagnosed() {
    // A fast soft sphere hits a wall with a step at 90 % of Rayleigh: the overlap in one step
    // exceeds 0.3 R.
    let mut w = world(SOIL, hertz(0.5, 0.5, 0.1), 0.05, [false; 3]);
    w.add_wall(Wall::plane(
        "floor",
        Plane::new(DVec3::new(0.0, 0.0, -0.04), DVec3::Z).unwrap(),
        0,
    ))
    .unwrap();
    let id = w
        .add_particle(DVec3::new(0.0, 0.0, -0.035), 0.004, 0)
        .unwrap();
    w.particles_mut().vel[0] = DVec3::new(0.0, 0.0, -20.0);
    let dt = w.time_step(0.9).unwrap().dt;
    let d = w.run(dt, 1000).unwrap_err();
    assert_eq!(d.particle_id, Some(id));
    assert!(
        d.cause.contains("overlap") && d.cause.contains("floor"),
        "{d}"
    );
}

#[test]
fn particle_leaving_the_domain_is_diagnosed() {
    let mut w = two_spheres();
    w.particles_mut().vel[0] = DVec3::new(0.0, 0.0, 30.0);
    let dt = w.time_step(0.2).unwrap().dt;
    let d = w.run(dt, 100_000).unwrap_err();
    assert_eq!(d.particle_id, Some(0));
    assert!(d.cause.contains("left the domain"), "{d}");
}
