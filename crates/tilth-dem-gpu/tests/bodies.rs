//! Moving mesh tools on the GPU against the CPU engine (issue 15, milestone 3): a small, busy
//! bed (two soils, EDEM and hysteretic JKR, soil–steel Hertz with linear cohesion V2 and V1,
//! CDT rolling, a floor and side walls, a periodic axis) cut by a rotor of two subdivided box
//! blades (faces, edges and corners: every rule of the sphere–mesh contact reduction) that
//! turns about a vertical axis and travels; the candidate lists are rebuilt at the neighbour
//! builds and by the rotor's motion. The particle state and the parts' loads and work are
//! compared with the 1-thread CPU engine after 1 and 200 steps; runs, workgroup sizes and a GPU
//! checkpoint/resume are bit-identical. On a machine without an adapter the tests say why and
//! skip, except under `CI=true`, where they fail (`tilth_dem_gpu::context_or_skip`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::bodies::{Body, BodyPart};
use tilth_dem::{
    CohesionArea, DVec3, Domain, Engine, Interaction, JkrVariant, LinearCohesion, Material,
    MaterialTable, NormalModel, RollingModel, Wall, World, WorldConfig,
};
use tilth_dem_gpu::{context_or_skip, CandidateBuilds, GpuWorld};
use tilth_geom::{shapes, MotionSchedule, MotionSegment, Pose};

const SOIL: Material = Material {
    density: 1850.0,
    poisson: 0.38,
    shear_modulus: 1.0e7,
};
const STEEL: Material = Material {
    density: 7850.0,
    poisson: 0.3,
    shear_modulus: 7.0e10,
};

fn interaction(normal: NormalModel, cohesion: Option<LinearCohesion>) -> Interaction {
    Interaction {
        restitution: 0.35,
        static_friction: 0.45,
        rolling_friction: 0.2,
        normal,
        cohesion,
        rolling: RollingModel::Cdt,
    }
}

/// The rotor: two box blades (8 × 3.8 × 16 mm, faces cut into ≤ 2 mm triangles) at 4–12 mm
/// from the axis on either side, the second 5.2 mm thick and turned by 0.4 rad about the axis
/// and tilted by 0.3 rad, in the body frame (origin on the
/// axis, at the floor).
fn blades() -> Vec<BodyPart> {
    let half = DVec3::new(0.004, 0.0019, 0.008);
    let a = shapes::cuboid("blade_a", DVec3::new(0.008, 0.0, 0.012), half, 0.002).unwrap();
    let b = shapes::cuboid(
        "blade_b",
        DVec3::new(-0.008, 0.0, 0.010),
        DVec3::new(0.004, 0.0026, 0.008),
        0.002,
    )
    .unwrap()
    .transformed(&Pose::new(
        tilth_geom::DQuat::from_rotation_z(0.4) * tilth_geom::DQuat::from_rotation_x(0.3),
        DVec3::ZERO,
    ));
    vec![
        BodyPart::new("blade_a", a, 2),
        BodyPart::new("blade_b", b, 2),
    ]
}

/// The rotor as a body: 40 rad/s about the vertical axis through `placement`, travelling at
/// 0.1 m/s along x (so that the candidate lists are rebuilt by its motion several times in
/// 200 steps); the torques are taken about the axis.
fn rotor(placement: DVec3) -> Body {
    let schedule = MotionSchedule::new(vec![
        MotionSegment::rotation(0.0, 1.0, DVec3::new(0.0, 0.0, 40.0), DVec3::ZERO),
        MotionSegment::translation(0.0, 1.0, DVec3::new(0.1, 0.0, 0.0)),
    ])
    .unwrap();
    let mut body = Body::new("rotor", blades(), schedule, placement);
    body.include_rolling_in_loads = true;
    body
}

/// 8 × 5 × 6 soil spheres (R = 2 mm, −10 %, two soils alternating) on a jittered lattice of
/// spacing 1.97 R̄, with random velocities up to 0.15 m/s and spins up to 30 rad/s, in a bin
/// periodic in x with a floor and side walls, less the spheres that would overlap a blade by
/// more than 8 % of their radius; the rotor stands in the middle. Soil–soil EDEM JKR, the two soils hysteretic JKR, soil 0–steel
/// Hertz with linear cohesion V2, soil 1–steel with V1 (a 60 µm skin, sorted every 3 builds).
fn bed() -> (World, f64) {
    bed_recording(false)
}

/// [`bed`], the rotor recording its per-triangle forces when `record`.
fn bed_recording(record: bool) -> (World, f64) {
    let jkr = |variant| NormalModel::Jkr {
        surface_energy: 61.55,
        variant,
    };
    let cohesion = |area| {
        Some(LinearCohesion {
            energy_density: 5.0e5,
            area,
        })
    };
    let table = MaterialTable::new(
        &[SOIL, SOIL, STEEL],
        &[
            ((0, 0), interaction(jkr(JkrVariant::Edem), None)),
            ((1, 1), interaction(jkr(JkrVariant::Edem), None)),
            ((0, 1), interaction(jkr(JkrVariant::Hysteretic), None)),
            (
                (0, 2),
                interaction(NormalModel::Hertz, cohesion(CohesionArea::V2)),
            ),
            (
                (1, 2),
                interaction(NormalModel::Hertz, cohesion(CohesionArea::V1)),
            ),
            ((2, 2), interaction(NormalModel::Hertz, None)),
        ],
    )
    .unwrap();
    let r = 0.002;
    let a = 1.97 * r;
    let n = [8usize, 5, 6];
    let lx = n[0] as f64 * a;
    let ly = n[1] as f64 * a;
    let d = Domain::new(DVec3::ZERO, DVec3::new(lx, ly, 0.06), [true, false, false]).unwrap();
    let mut c = WorldConfig::new(d);
    c.skin = Some(60e-6);
    c.sort_every = 3;
    let mut w = World::new(c, table).unwrap();
    for wall in Wall::bin(DVec3::ZERO, DVec3::new(lx, ly, 0.06), 2, false).unwrap() {
        if wall.name == "floor" || wall.name.starts_with("wall_y") {
            w.add_wall(wall).unwrap();
        }
    }
    let placement = DVec3::new(0.5 * lx, 0.5 * ly, 0.0);
    let mut body = rotor(placement);
    body.record_triangle_forces = record;
    let near_blade = |x: DVec3, radius: f64| {
        body.parts
            .iter()
            .any(|p| p.mesh.nearest(x - placement, 0.92 * radius).is_some())
    };
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let mut k = 0;
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let p = DVec3::new(
                    (x as f64 + 0.5) * a,
                    (y as f64 + 0.5) * a,
                    (z as f64 + 0.5) * a,
                ) + 0.02 * r * DVec3::new(rng.gen(), rng.gen(), rng.gen());
                let radius = r * rng.gen_range(0.9..1.0);
                if near_blade(p, radius) {
                    continue;
                }
                w.add_particle(p, radius, k % 2).unwrap();
                k += 1;
            }
        }
    }
    let p = w.particles_mut();
    for i in 0..p.len() {
        let u = |rng: &mut ChaCha8Rng| DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5;
        p.vel[i] = 0.3 * u(&mut rng);
        p.omega[i] = 60.0 * u(&mut rng);
    }
    w.add_body(body).unwrap();
    let dt = w.time_step(0.05).unwrap().dt;
    (w, dt)
}

/// Per particle (ordered by id): position, velocity, ω, force, torque.
fn state(w: &World) -> Vec<[DVec3; 5]> {
    let p = w.particles();
    let mut v: Vec<(u32, [DVec3; 5])> = (0..p.len())
        .map(|i| {
            (
                p.id[i],
                [p.pos[i], p.vel[i], p.omega[i], p.force[i], p.torque[i]],
            )
        })
        .collect();
    v.sort_by_key(|e| e.0);
    v.into_iter().map(|e| e.1).collect()
}

/// The largest difference of each quantity over the particles, relative to its largest
/// magnitude: [position, velocity, ω, force, torque].
fn relative_errors(a: &World, b: &World) -> [f64; 5] {
    let (sa, sb) = (state(a), state(b));
    assert_eq!(sa.len(), sb.len());
    let mut out = [0.0; 5];
    for (q, o) in out.iter_mut().enumerate() {
        let scale = sb.iter().map(|s| s[q].length()).fold(0.0, f64::max);
        let diff = sa
            .iter()
            .zip(&sb)
            .map(|(x, y)| (x[q] - y[q]).length())
            .fold(0.0, f64::max);
        *o = diff / scale;
    }
    out
}

/// The largest relative difference of each part load over the parts: [force, torque, power,
/// work], relative to the largest magnitude of that load over the parts.
fn load_errors(a: &World, b: &World) -> [f64; 4] {
    let parts = |w: &World| -> Vec<[f64; 8]> {
        w.bodies()
            .iter()
            .flat_map(|b| b.parts.iter())
            .map(|p| {
                [
                    p.force.x, p.force.y, p.force.z, p.torque.x, p.torque.y, p.torque.z, p.power,
                    p.work,
                ]
            })
            .collect()
    };
    let (pa, pb) = (parts(a), parts(b));
    assert_eq!(pa.len(), pb.len());
    let groups: [&[usize]; 4] = [&[0, 1, 2], &[3, 4, 5], &[6], &[7]];
    let mut out = [0.0; 4];
    for (g, o) in groups.iter().zip(out.iter_mut()) {
        let norm = |v: &[f64; 8]| g.iter().map(|&k| v[k] * v[k]).sum::<f64>().sqrt();
        let scale = pb.iter().map(norm).fold(0.0, f64::max);
        let diff = pa
            .iter()
            .zip(&pb)
            .map(|(x, y)| {
                let mut d = [0.0; 8];
                for &k in g.iter() {
                    d[k] = x[k] - y[k];
                }
                norm(&d)
            })
            .fold(0.0, f64::max);
        *o = if scale > 0.0 { diff / scale } else { diff };
    }
    out
}

/// The state's and the loads' bits, for comparisons of whole runs.
fn bits(w: &World) -> Vec<u64> {
    let mut b: Vec<u64> = state(w)
        .iter()
        .flat_map(|s| s.iter().flat_map(|v| v.to_array()))
        .map(f64::to_bits)
        .collect();
    for p in w.bodies().iter().flat_map(|b| b.parts.iter()) {
        b.extend(
            [
                p.force.to_array(),
                p.torque.to_array(),
                [p.power, p.work, 0.0],
            ]
            .iter()
            .flatten()
            .map(|x| x.to_bits()),
        );
    }
    b
}

#[test]
fn a_rotor_cutting_the_bed_agrees_with_the_cpu_engine() {
    let Some(ctx) = context_or_skip("a_rotor_cutting_the_bed_agrees_with_the_cpu_engine") else {
        return;
    };
    let (mut cpu, dt) = bed();
    let (w, _) = bed();
    let mut gpu = GpuWorld::new(ctx, w).unwrap();
    cpu.run(dt, 1).unwrap();
    gpu.run(dt, 1).unwrap();
    let e1 = relative_errors(gpu.world().unwrap(), &cpu);
    let l1 = load_errors(gpu.world().unwrap(), &cpu);
    assert!(e1.iter().all(|&e| e <= 1e-12), "after 1 step: {e1:?}");
    assert!(l1.iter().all(|&e| e <= 1e-12), "loads after 1 step: {l1:?}");

    let mut touching_max = 0;
    let mut part_force_max = [0.0f64; 2];
    for _ in 0..199 {
        cpu.run(dt, 1).unwrap();
        touching_max = touching_max.max(cpu.body_contacts().count());
        for (m, p) in part_force_max.iter_mut().zip(&cpu.bodies()[0].parts) {
            *m = m.max(p.force.length());
        }
    }
    gpu.run(dt, 199).unwrap();
    let touching_gpu = gpu.body_contacts().unwrap();
    let touching_cpu: Vec<_> = cpu.body_contacts().collect();
    let builds = gpu.body_candidate_builds();
    let g = gpu.world().unwrap();
    let e200 = relative_errors(g, &cpu);
    let l200 = load_errors(g, &cpu);
    eprintln!(
        "1 step: state {e1:?}, loads {l1:?}; 200 steps: state {e200:?}, loads {l200:?}; \
         {} particles, up to {touching_max} touching the rotor, part forces up to {part_force_max:?} N, \
         candidate builds gpu {builds}, cpu {}; work {:e} J",
        cpu.particles().len(),
        cpu.profile().body_candidate_builds,
        cpu.body_work()
    );
    assert!(e200.iter().all(|&e| e <= 1e-9), "after 200 steps: {e200:?}");
    assert!(
        l200.iter().all(|&e| e <= 1e-9),
        "loads after 200 steps: {l200:?}"
    );
    // the rotor cut: many contacts, loads on both blades, work done, lists rebuilt
    assert!(
        touching_max >= 10,
        "{touching_max} particles touched the rotor"
    );
    for (p, m) in cpu.bodies()[0].parts.iter().zip(part_force_max) {
        assert!(
            m > 0.0 && p.work != 0.0,
            "{}: at most {m} N, {} J",
            p.name,
            p.work
        );
    }
    assert!(builds >= 5, "{builds} candidate builds");
    // the contacts reported by the device are the CPU's
    assert_eq!(touching_gpu.len(), touching_cpu.len());
    for (a, b) in touching_gpu.iter().zip(&touching_cpu) {
        assert_eq!(
            (a.id, a.body, a.part, a.triangle),
            (b.id, b.body, b.part, b.triangle)
        );
        assert!((a.normal_force - b.normal_force).abs() <= 1e-9 * b.normal_force.abs().max(1e-9));
    }
    assert!((g.body_work() - cpu.body_work()).abs() <= 1e-9 * cpu.body_work().abs());
}

#[test]
fn rotor_runs_are_bit_identical_for_any_workgroup_and_resume_from_a_checkpoint() {
    let Some(ctx) = context_or_skip(
        "rotor_runs_are_bit_identical_for_any_workgroup_and_resume_from_a_checkpoint",
    ) else {
        return;
    };
    let steps = 120;
    let (w, dt) = bed();
    let mut first = GpuWorld::new(ctx, w).unwrap();
    first.run(dt, steps).unwrap();
    let reference = bits(first.world().unwrap());
    drop(first);

    // one thread per workgroup (one other size only: each compiles the kernels afresh, ≈ 20 s
    // on lavapipe without its shader cache)
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let (w, _) = bed();
    let mut other = GpuWorld::with_workgroup(ctx, w, 1).unwrap();
    other.run(dt, steps).unwrap();
    assert_eq!(bits(other.world().unwrap()), reference, "workgroup 1");

    // half, a checkpoint, a new device world from it (the rotor added again), the rest
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let (w, _) = bed();
    let placement = w.bodies()[0].placement;
    let mut half = GpuWorld::new(ctx, w).unwrap();
    half.run(dt, steps / 2).unwrap();
    let saved = half.into_world().unwrap().checkpoint();
    let json = serde_json::to_string(&saved).unwrap();
    let mut restored = World::restore(serde_json::from_str(&json).unwrap(), 1).unwrap();
    restored.add_body(rotor(placement)).unwrap();
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let mut resumed = GpuWorld::new(ctx, restored).unwrap();
    resumed.run(dt, steps / 2).unwrap();
    assert_eq!(bits(resumed.world().unwrap()), reference);

    // and the same checkpoint resumed on the CPU
    let mut cpu = World::restore(serde_json::from_str(&json).unwrap(), 1).unwrap();
    cpu.add_body(rotor(placement)).unwrap();
    cpu.run(dt, steps / 2).unwrap();
    let e = relative_errors(&cpu, resumed.world().unwrap());
    let l = load_errors(&cpu, resumed.world().unwrap());
    assert!(e.iter().all(|&e| e <= 1e-9), "GPU → CPU resume: {e:?}");
    assert!(
        l.iter().all(|&e| e <= 1e-9),
        "GPU → CPU resume, loads: {l:?}"
    );
}

/// The rotor's per-triangle forces (`record_triangle_forces`) and each blade's, as the CPU's.
fn triangle_forces(w: &World) -> Vec<Vec<DVec3>> {
    w.bodies()[0]
        .parts
        .iter()
        .map(|p| p.triangle_force.clone())
        .collect()
}

#[test]
fn per_triangle_forces_on_the_device_are_the_cpus() {
    let Some(ctx) = context_or_skip("per_triangle_forces_on_the_device_are_the_cpus") else {
        return;
    };
    let (mut cpu, dt) = bed_recording(true);
    let mut gpu = GpuWorld::new(ctx, bed_recording(true).0).unwrap();
    let mut loads_cpu = tilth_dem::engine::LoadSum::default();
    let mut loads_gpu = loads_cpu;
    let mut worst = 0.0f64;
    let mut touched = 0;
    for chunk in [1, 40, 40] {
        Engine::run_summing_loads(&mut cpu, dt, chunk, &mut loads_cpu).unwrap();
        gpu.run_summing_loads(dt, chunk, &mut loads_gpu).unwrap();
        let (tc, tg) = (triangle_forces(&cpu), triangle_forces(gpu.world().unwrap()));
        assert_eq!(tc.len(), tg.len());
        let scale = tc.iter().flatten().map(|f| f.length()).fold(0.0, f64::max);
        for (a, b) in tc.iter().zip(&tg) {
            assert_eq!(a.len(), b.len(), "one force per triangle");
            for (x, y) in a.iter().zip(b) {
                worst = worst.max((*x - *y).length() / scale.max(1e-300));
            }
        }
        touched = touched.max(tc.iter().flatten().filter(|f| **f != DVec3::ZERO).count());
        // the loads of the steps summed on the device, as the CPU sums them
        assert_eq!(loads_gpu.steps, loads_cpu.steps);
        let e = (loads_gpu.force - loads_cpu.force).length() / loads_cpu.force.length();
        assert!(
            e <= 1e-9,
            "summed load {} against {}",
            loads_gpu.force,
            loads_cpu.force
        );
    }
    eprintln!(
        "per-triangle forces: {touched} triangles loaded, largest difference {worst:e} of the largest; \
         summed load {} (cpu {})",
        loads_gpu.force, loads_cpu.force
    );
    assert!(touched >= 5, "{touched} triangles loaded");
    assert!(worst <= 1e-9, "per-triangle forces differ by {worst:e}");
}

/// The tool candidate lists built on the device are the host's: every device build over 300
/// steps of the rotor cutting the bed is checked against the host's build of the same state
/// (candidates, order, near triangles, carried histories, each particle's candidates); the
/// runs with the device build (checked or not) and with every build on the host are the same
/// bits; the counters show the builds were the device's, with no host fallback beyond the
/// upload's.
#[test]
fn tool_candidates_built_on_the_device_are_the_hosts() {
    let Some(ctx) = context_or_skip("tool_candidates_built_on_the_device_are_the_hosts") else {
        return;
    };
    let (w, dt) = bed();
    let steps = 300;
    let mut checked = GpuWorld::new(ctx, w).unwrap();
    checked.set_verify_candidates(true);
    checked.run(dt, steps).unwrap();
    let cb = checked.candidate_builds();
    let mut device = GpuWorld::new(tilth_dem_gpu::GpuContext::new().unwrap(), bed().0).unwrap();
    device.run(dt, steps).unwrap();
    let mut host = GpuWorld::new(tilth_dem_gpu::GpuContext::new().unwrap(), bed().0).unwrap();
    host.set_device_candidates(false);
    host.run(dt, steps).unwrap();
    let hb = host.candidate_builds();
    let touching = host.body_contacts().unwrap();
    eprintln!(
        "candidate builds: checked {cb:?}, device {:?}, host {hb:?}; {} touching",
        device.candidate_builds(),
        touching.len()
    );
    assert!(cb.device >= 5, "{cb:?}");
    assert_eq!(cb.verified, cb.device, "every device build checked");
    assert_eq!(
        device.candidate_builds(),
        CandidateBuilds { verified: 0, ..cb }
    );
    assert_eq!(hb.device, 0);
    assert_eq!(
        hb.host,
        cb.host + cb.device,
        "the host made the same builds"
    );
    assert!(!touching.is_empty());
    assert_eq!(device.body_contacts().unwrap(), touching);
    let reference = bits(host.world().unwrap());
    assert_eq!(bits(device.world().unwrap()), reference, "device build");
    assert_eq!(
        bits(checked.world().unwrap()),
        reference,
        "checked device build"
    );
}

/// A wider bed for the parallel sums: 20 × 8 × 5 soil spheres (R = 2 mm, −10 %, Hertz with
/// friction and CDT rolling) on a jittered lattice, slots running along x first, with random
/// velocities, on a floor; two bodies of vertical plates (4.16 mm thick, across the whole bed)
/// that travel along x: the first of two plates (at lattice columns 4 and 13), the second of
/// one (at column 9), the spheres of a plate's column taken out, and those that would overlap
/// a plate by more than 8 % of their radius. A plate can touch a sphere of each of the 40 rows
/// on either side, so that the touching candidates spread over the blocks of `LOAD_CHUNK`
/// slots (the spatial sort keeps the rows apart), and (bodies × particles) exceeds one scan
/// block of the candidate build (1024 entries). Small enough that the particle state stays the
/// CPU engine's bit for bit (checked; in larger beds the CPU's blocked pair pass adds some
/// particles' pair forces in another order than the device, ≈ 1e-16, and the candidates'
/// loads then differ by as much).
fn wide_bed() -> (World, f64) {
    let table = MaterialTable::new(
        &[SOIL, STEEL],
        &[
            ((0, 0), interaction(NormalModel::Hertz, None)),
            ((0, 1), interaction(NormalModel::Hertz, None)),
            ((1, 1), interaction(NormalModel::Hertz, None)),
        ],
    )
    .unwrap();
    let r = 0.002;
    let a = 1.97 * r;
    let n = [20usize, 8, 5];
    let (lx, ly, lz) = (n[0] as f64 * a, n[1] as f64 * a, n[2] as f64 * a);
    let d = Domain::new(
        DVec3::new(-0.01, 0.0, 0.0),
        DVec3::new(lx + 0.01, ly, 0.04),
        [false; 3],
    )
    .unwrap();
    let mut c = WorldConfig::new(d);
    c.skin = Some(60e-6);
    c.sort_every = 4;
    let mut w = World::new(c, table).unwrap();
    for wall in Wall::bin(DVec3::ZERO, DVec3::new(lx, ly, 0.04), 1, false).unwrap() {
        if wall.name == "floor" {
            w.add_wall(wall).unwrap();
        }
    }
    let plate = |name: &str, column: usize| {
        let x = (column as f64 + 0.5) * a;
        let mesh = shapes::cuboid(
            name,
            DVec3::new(x, 0.5 * ly, 0.0),
            DVec3::new(1.04 * r, 0.5 * ly, 0.5 * lz),
            0.004,
        )
        .unwrap();
        BodyPart::new(name, mesh, 1)
    };
    let along_x = |v: f64| {
        MotionSchedule::new(vec![MotionSegment::translation(
            0.0,
            1.0,
            DVec3::new(v, 0.0, 0.0),
        )])
        .unwrap()
    };
    let plates = [4, 13, 9];
    let bodies = [
        Body::new(
            "pair",
            vec![plate("plate_a", plates[0]), plate("plate_b", plates[1])],
            along_x(0.4),
            DVec3::ZERO,
        ),
        Body::new(
            "single",
            vec![plate("plate_c", plates[2])],
            along_x(-0.3),
            DVec3::ZERO,
        ),
    ];
    let near_plate = |x: DVec3, radius: f64| {
        bodies
            .iter()
            .flat_map(|b| b.parts.iter())
            .any(|p| p.mesh.nearest(x, 0.92 * radius).is_some())
    };
    let mut rng = ChaCha8Rng::seed_from_u64(64);
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let p = DVec3::new(
                    (x as f64 + 0.5) * a,
                    (y as f64 + 0.5) * a,
                    (z as f64 + 0.5) * a,
                ) + 0.02 * r * DVec3::new(rng.gen(), rng.gen(), rng.gen());
                let radius = r * rng.gen_range(0.9..1.0);
                if plates.contains(&x) || near_plate(p, radius) {
                    continue;
                }
                w.add_particle(p, radius, 0).unwrap();
            }
        }
    }
    let p = w.particles_mut();
    for i in 0..p.len() {
        let u = |rng: &mut ChaCha8Rng| DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5;
        p.vel[i] = 0.3 * u(&mut rng);
        p.omega[i] = 60.0 * u(&mut rng);
    }
    for b in bodies {
        w.add_body(b).unwrap();
    }
    let dt = w.time_step(0.05).unwrap().dt;
    (w, dt)
}

/// The bits of every part's load and work.
fn load_bits(w: &World) -> Vec<u64> {
    w.bodies()
        .iter()
        .flat_map(|b| b.parts.iter())
        .flat_map(|p| {
            [
                p.force.to_array(),
                p.torque.to_array(),
                [p.power, p.work, 0.0],
            ]
        })
        .flatten()
        .map(f64::to_bits)
        .collect()
}

/// The parallel part-load sums and the multi-workgroup candidate-build scans at a size where
/// they have many blocks: the part loads (force, torque, power, work) of two bodies of three
/// plates are the CPU engine's bit for bit after 1, 21, 41 and 61 steps (with the particle
/// state and the tools' load summed over the steps), with the touching candidates spread over
/// many blocks of `LOAD_CHUNK` slots; every device candidate build, over (bodies × particles)
/// entries beyond one scan block, is checked against the host's and the CPU engine's build of
/// the same state.
#[test]
fn part_loads_over_many_slot_blocks_and_multi_block_candidate_scans_are_the_cpus() {
    let Some(ctx) = context_or_skip(
        "part_loads_over_many_slot_blocks_and_multi_block_candidate_scans_are_the_cpus",
    ) else {
        return;
    };
    let (mut cpu, dt) = wide_bed();
    let n = cpu.particles().len();
    assert!(
        2 * n > 1024,
        "{n} particles: one scan block holds the build"
    );
    let mut gpu = GpuWorld::new(ctx, wide_bed().0).unwrap();
    gpu.set_verify_candidates(true);
    cpu.run(dt, 1).unwrap();
    gpu.run(dt, 1).unwrap();
    assert_eq!(
        load_bits(gpu.world().unwrap()),
        load_bits(&cpu),
        "loads after 1 step"
    );
    let mut blocks_max = 0;
    let mut touching_max = 0;
    let mut sum_cpu = tilth_dem::engine::LoadSum::default();
    let mut sum_gpu = sum_cpu;
    for _ in 0..3 {
        Engine::run_summing_loads(&mut cpu, dt, 20, &mut sum_cpu).unwrap();
        gpu.run_summing_loads(dt, 20, &mut sum_gpu).unwrap();
        assert_eq!(sum_gpu.steps, sum_cpu.steps);
        assert_eq!(
            sum_gpu.force.to_array().map(f64::to_bits),
            sum_cpu.force.to_array().map(f64::to_bits),
            "the tools' summed load"
        );
        let touching: Vec<_> = cpu.body_contacts().collect();
        let mut blocks: Vec<usize> = touching
            .iter()
            .map(|c| c.slot / tilth_dem::bodies::LOAD_CHUNK)
            .collect();
        blocks.sort_unstable();
        blocks.dedup();
        blocks_max = blocks_max.max(blocks.len());
        touching_max = touching_max.max(touching.len());
        let g = gpu.world().unwrap();
        assert_eq!(
            load_bits(g),
            load_bits(&cpu),
            "loads at step {}",
            cpu.steps()
        );
        assert_eq!(bits(g), bits(&cpu), "state at step {}", cpu.steps());
    }
    let cb = gpu.candidate_builds();
    eprintln!(
        "{n} particles; up to {touching_max} touching the plates in up to {blocks_max} blocks of {} slots; \
         candidate builds {cb:?}",
        tilth_dem::bodies::LOAD_CHUNK
    );
    assert!(
        touching_max > tilth_dem::bodies::LOAD_CHUNK,
        "{touching_max} touching"
    );
    assert!(
        blocks_max >= 6,
        "touching candidates in {blocks_max} blocks"
    );
    assert!(cb.device >= 2, "{cb:?}");
    assert_eq!(cb.verified, cb.device, "every device build checked");
    for p in cpu.bodies().iter().flat_map(|b| b.parts.iter()) {
        assert!(p.force.length() > 0.0 && p.work != 0.0, "{}", p.name);
    }
}
