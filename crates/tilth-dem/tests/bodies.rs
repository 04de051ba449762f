//! Moving triangle-mesh bodies (SPEC §4): a mesh plane acts exactly like an analytic plane,
//! loads balance the particles' weight, a moving plate does the work it should, and a thin blade
//! at the paper's tip speed is never tunnelled through.

mod common;

use common::{hertz, mass, SOIL};
use tilth_dem::bodies::{Body, BodyPart};
use tilth_dem::{
    DVec3, Domain, Interaction, Material, MaterialTable, Plane, Wall, World, WorldConfig,
};
use tilth_geom::shapes::{plate, slab};
use tilth_geom::{MotionSchedule, MotionSegment};

const STEEL: Material = Material {
    density: 7865.0,
    poisson: 0.3,
    shear_modulus: 7.9e10,
};
const R: f64 = 0.004;

/// Soil particles and a steel floor, either an analytic plane at z = 0 or a plate mesh of
/// `max_edge` triangles at z = 0 carried by a static body.
fn floor_world(inter_ps: Interaction, mesh_floor: Option<f64>, gravity: DVec3) -> World {
    let table = MaterialTable::new(
        &[SOIL, STEEL],
        &[
            ((0, 0), hertz(0.5, 0.5, 0.0)),
            ((0, 1), inter_ps),
            ((1, 1), hertz(0.5, 0.3, 0.0)),
        ],
    )
    .unwrap();
    let d = Domain::new(
        DVec3::new(-0.1, -0.1, -0.01),
        DVec3::new(0.1, 0.1, 0.1),
        [false; 3],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    c.gravity = gravity;
    let mut w = World::new(c, table).unwrap();
    match mesh_floor {
        None => {
            w.add_wall(Wall::plane(
                "floor",
                Plane::new(DVec3::ZERO, DVec3::Z).unwrap(),
                1,
            ))
            .unwrap();
        }
        Some(edge) => {
            let m = plate(
                "floor",
                DVec3::new(-0.09, -0.09, 0.0),
                DVec3::X,
                DVec3::Y,
                0.18,
                0.18,
                edge,
            )
            .unwrap();
            assert!(m.triangle_count() > 100);
            let body = Body::new(
                "floor",
                vec![BodyPart::new("floor", m, 1)],
                MotionSchedule::stationary(),
                DVec3::ZERO,
            );
            w.add_body(body).unwrap();
        }
    }
    w
}

fn state(w: &World) -> (DVec3, DVec3, DVec3) {
    let p = w.particles();
    (p.pos[0], p.vel[0], p.omega[0])
}

#[test]
fn sphere_on_a_triangulated_plane_moves_exactly_as_on_an_analytic_plane() {
    // dropped with spin and sideways speed: it bounces, slides, rolls across many triangle
    // edges and vertices (4 mm triangles under an 8 mm sphere)
    let g = DVec3::new(0.0, 0.0, -9.81);
    let (mut a, mut b) = (
        floor_world(hertz(0.4, 0.5, 0.1), None, g),
        floor_world(hertz(0.4, 0.5, 0.1), Some(0.004), g),
    );
    for w in [&mut a, &mut b] {
        w.add_particle(DVec3::new(-0.05, 0.013, 0.006), R, 0)
            .unwrap();
        let p = w.particles_mut();
        p.vel[0] = DVec3::new(0.4, 0.13, -0.3);
        p.omega[0] = DVec3::new(5.0, -20.0, 3.0);
    }
    let dt = 0.1 * a.time_step(1.0).unwrap().dt;
    let mut max_dev: f64 = 0.0;
    for _ in 0..400 {
        a.run(dt, 20).unwrap();
        b.run(dt, 20).unwrap();
        let (sa, sb) = (state(&a), state(&b));
        max_dev = max_dev.max((sa.0 - sb.0).length() / R);
        max_dev = max_dev.max((sa.1 - sb.1).length() / 0.5);
        max_dev = max_dev.max((sa.2 - sb.2).length() * R / 0.5);
    }
    // it really travelled over many triangles
    assert!((state(&a).0.x + 0.05).abs() > 0.02, "{:?}", state(&a).0);
    assert!(
        max_dev < 1e-9,
        "mesh floor deviates from the analytic floor by {max_dev:e}"
    );
}

#[test]
fn resting_sphere_loads_the_mesh_with_its_weight() {
    let g = DVec3::new(0.0, 0.0, -9.81);
    let mut w = floor_world(hertz(0.3, 0.5, 0.0), Some(0.005), g);
    w.add_particle(DVec3::new(0.0123, -0.007, R * 0.999), R, 0)
        .unwrap();
    let dt = 0.1 * w.time_step(1.0).unwrap().dt;
    w.run(dt, 20_000).unwrap();
    let f = w.bodies()[0].force();
    let weight = mass(&SOIL, R) * 9.81;
    assert!(
        (f.z + weight).abs() < 1e-6 * weight,
        "{f} vs weight {weight}"
    );
    assert!(f.x.abs() < 1e-9 && f.y.abs() < 1e-9, "{f}");
    // torque about the body origin = r × F at the contact point below the sphere
    let x = w.particles().pos[0];
    let expect = DVec3::new(x.x, x.y, 0.0).cross(f);
    assert!((w.bodies()[0].torque() - expect).length() < 1e-6 * weight * 0.02);
    assert_eq!(w.body_contacts().count(), 1);
}

#[test]
fn rebound_from_a_mesh_keeps_the_restitution() {
    for e in [0.2, 0.5, 0.9] {
        let mut w = floor_world(hertz(e, 0.0, 0.0), Some(0.003), DVec3::ZERO);
        w.add_particle(DVec3::new(0.001, 0.002, R + 0.0005), R, 0)
            .unwrap();
        w.particles_mut().vel[0] = DVec3::new(0.0, 0.0, -1.0);
        let dt = 0.02 * w.time_step(1.0).unwrap().dt;
        w.run(dt, 2_000).unwrap();
        let v = w.particles().vel[0].z;
        assert!((v - e).abs() < 0.005 * e, "e = {e}: rebound {v}");
    }
}

#[test]
fn moving_plate_does_the_work_of_an_elastic_kick() {
    // a frictionless elastic plate moving at V into a resting sphere (no gravity) leaves it at
    // 2V; the plate's integrated power equals the kinetic energy given, ½ m (2V)²
    let v_plate = 0.5;
    let mut w = floor_world(hertz(1.0, 0.0, 0.0), None, DVec3::ZERO);
    let m = plate(
        "pusher",
        DVec3::new(-0.03, -0.03, 0.0),
        DVec3::X,
        DVec3::Y,
        0.06,
        0.06,
        0.006,
    )
    .unwrap();
    let sched = MotionSchedule::new(vec![MotionSegment::translation(
        0.0,
        1.0,
        DVec3::new(0.0, 0.0, v_plate),
    )])
    .unwrap();
    w.add_body(Body::new(
        "pusher",
        vec![BodyPart::new("pusher", m, 1)],
        sched,
        DVec3::new(0.0, 0.0, 0.01),
    ))
    .unwrap();
    w.add_particle(DVec3::new(0.0, 0.0, 0.0101 + R + 0.002), R, 0)
        .unwrap();
    let dt = 0.02 * w.time_step(1.0).unwrap().dt;
    let n = (0.012 / v_plate / dt) as u64;
    w.run(dt, n).unwrap();
    let vz = w.particles().vel[0].z;
    assert!((vz - 2.0 * v_plate).abs() < 2e-3 * v_plate, "{vz}");
    let work: f64 = w.bodies()[0].parts[0].work;
    let ke = 0.5 * mass(&SOIL, R) * vz * vz;
    assert!(
        (work - ke).abs() < 5e-3 * ke,
        "work {work} vs kinetic energy {ke}"
    );
}

#[test]
fn thin_blade_at_tip_speed_is_not_tunnelled_through() {
    // an 8 mm blade swept at 3.85 m/s (the IT245 tip speed at 150 rpm) through a row of
    // particles resting in its path, at 5 % of the Rayleigh step: every particle ends in front
    let mut w = floor_world(hertz(0.3, 0.5, 0.0), None, DVec3::new(0.0, 0.0, -9.81));
    let blade = slab(
        "blade",
        DVec3::new(0.0, -0.03, 0.0),
        DVec3::Y,
        DVec3::Z,
        0.06,
        0.05,
        0.008,
        0.004,
    )
    .unwrap();
    let sched = MotionSchedule::new(vec![MotionSegment::translation(
        0.0,
        1.0,
        DVec3::new(3.85, 0.0, 0.0),
    )])
    .unwrap();
    w.add_body(Body::new(
        "blade",
        vec![BodyPart::new("blade", blade, 1)],
        sched,
        DVec3::new(-0.08, 0.0, 0.0),
    ))
    .unwrap();
    for k in 0..5 {
        w.add_particle(DVec3::new(-0.04 + 0.0, -0.02 + 0.01 * k as f64, R), R, 0)
            .unwrap();
    }
    let dt = 0.05 * w.time_step(1.0).unwrap().dt;
    let n = (0.05 / 3.85 / dt) as u64; // 50 mm of travel: the blade passes the particles' start
    w.run(dt, n).unwrap();
    let front = w.bodies()[0].pose_at(w.time()).translation.x + 0.004;
    for x in &w.particles().pos {
        assert!(
            x.x > front,
            "a particle at x = {} is behind the blade front {front}",
            x.x
        );
    }
}

#[test]
fn per_triangle_forces_add_up_to_the_part_force() {
    // a sphere resting across a triangle edge of a coarse plate: its weight is carried by
    // the triangle of its one contact, and the per-triangle forces sum to the part's force
    let g = DVec3::new(0.0, 0.0, -9.81);
    let mut w = floor_world(hertz(0.3, 0.5, 0.0), None, g);
    let m = plate(
        "plate",
        DVec3::new(-0.05, -0.05, 0.02),
        DVec3::X,
        DVec3::Y,
        0.1,
        0.1,
        0.01,
    )
    .unwrap();
    let mut body = Body::new(
        "plate",
        vec![BodyPart::new("plate", m, 1)],
        MotionSchedule::stationary(),
        DVec3::ZERO,
    );
    body.record_triangle_forces = true;
    w.add_body(body).unwrap();
    for (x, y) in [(0.0, 0.0), (0.0131, -0.0217), (-0.03, 0.011)] {
        w.add_particle(DVec3::new(x, y, 0.02 + R * 0.999), R, 0)
            .unwrap();
    }
    let dt = 0.1 * w.time_step(1.0).unwrap().dt;
    w.run(dt, 20_000).unwrap();
    let part = &w.bodies()[0].parts[0];
    assert_eq!(part.triangle_force.len(), part.mesh.triangle_count());
    let sum: DVec3 = part.triangle_force.iter().copied().sum();
    let weight = 3.0 * mass(&SOIL, R) * 9.81;
    assert!(
        (sum - part.force).length() < 1e-12 * weight,
        "{sum} vs {}",
        part.force
    );
    assert!(
        (part.force.z + weight).abs() < 1e-6 * weight,
        "{}",
        part.force
    );
    let loaded = part
        .triangle_force
        .iter()
        .filter(|f| **f != DVec3::ZERO)
        .count();
    assert!((1..=3).contains(&loaded), "{loaded} triangles loaded");
}

#[test]
fn an_overlap_with_a_tool_is_diagnosed_naming_body_and_part() {
    let mut w = floor_world(hertz(0.3, 0.5, 0.0), Some(0.005), DVec3::ZERO);
    // centre 0.4 R above the plate: overlap 0.6 R, beyond the default limit 0.3 R
    w.add_particle(DVec3::new(0.01, 0.01, 0.4 * R), R, 0)
        .unwrap();
    let dt = 0.1 * w.time_step(1.0).unwrap().dt;
    let d = w.step(dt).unwrap_err();
    assert_eq!(d.particle_id, Some(0));
    assert!(
        d.cause.contains("with body 'floor' part 'floor'"),
        "{}",
        d.cause
    );
    assert!(d.cause.contains("0.600"), "{}", d.cause);
}
