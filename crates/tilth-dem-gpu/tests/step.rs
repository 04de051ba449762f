//! The GPU step against the CPU engine (issue 15, milestone 1): one step and 200 steps of a
//! small, busy bed (three materials, EDEM and hysteretic JKR, Hertz with linear cohesion, CDT
//! rolling, a floor, side walls, a finite plate, a periodic axis, neighbour rebuilds with
//! history carry-over and spatial sorting), run to run determinism, and resuming across the
//! backends. On a machine without an adapter the tests say why and skip, except under
//! `CI=true`, where they fail (`tilth_dem_gpu::context_or_skip`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tilth_dem::{
    CohesionArea, DVec3, Domain, Engine, Interaction, JkrVariant, LinearCohesion, Material,
    MaterialTable, NormalModel, Plane, RollingModel, Sleep, Wall, World, WorldConfig,
};
use tilth_dem_gpu::{context_or_skip, GpuWorld};

/// A soil ten times stiffer than the paper's (G = 10 MPa), so that the JKR pull of the tight lattice
/// stays well inside the overlap limit.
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

/// 8 × 5 × 6 soil spheres (R = 2 mm ± 10 %, two soils alternating) on a jittered lattice of
/// spacing 1.97 R̄ (most neighbours overlap), with random velocities up to 0.15 m/s and spins up
/// to 30 rad/s (a 60 µm skin, sorted every 3 builds), in a bin periodic in x with a floor, side walls in y and a finite plate 0.1 mm
/// above the floor under part of the bed (the lowest layer and the side rows touch them). Soil–soil EDEM JKR (γ = 61.55 J/m²), the two soils
/// hysteretic JKR, soil–steel Hertz with linear cohesion (V2, k = 5e5 J/m³).
fn bed(sleep: bool) -> (World, f64) {
    let jkr = |variant| NormalModel::Jkr {
        surface_energy: 61.55,
        variant,
    };
    let cohesion = Some(LinearCohesion {
        energy_density: 5.0e5,
        area: CohesionArea::V2,
    });
    let table = MaterialTable::new(
        &[SOIL, SOIL, STEEL],
        &[
            ((0, 0), interaction(jkr(JkrVariant::Edem), None)),
            ((1, 1), interaction(jkr(JkrVariant::Edem), None)),
            ((0, 1), interaction(jkr(JkrVariant::Hysteretic), None)),
            ((0, 2), interaction(NormalModel::Hertz, cohesion)),
            ((1, 2), interaction(NormalModel::Hertz, cohesion)),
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
    // a thin skin and frequent sorting: many rebuilds within 200 steps
    c.skin = Some(60e-6);
    c.sort_every = 3;
    if sleep {
        c.sleep = Some(Sleep {
            speed: 1e-3,
            steps: 10,
            force_change: 0.5,
            start_s: 0.0,
            balance: 0.05,
        });
    }
    let mut w = World::new(c, table).unwrap();
    for wall in Wall::bin(DVec3::ZERO, DVec3::new(lx, ly, 0.06), 2, false).unwrap() {
        if wall.name == "floor" || wall.name.starts_with("wall_y") {
            w.add_wall(wall).unwrap();
        }
    }
    let plate = Plane::rectangle(
        DVec3::new(0.3 * lx, 0.5 * ly, 0.0001),
        DVec3::Z,
        DVec3::X,
        0.2 * lx,
        0.3 * ly,
    )
    .unwrap();
    w.add_wall(Wall::plane("plate", plate, 2)).unwrap();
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

fn bits(w: &World) -> Vec<u64> {
    state(w)
        .iter()
        .flat_map(|s| s.iter().flat_map(|v| v.to_array()))
        .map(f64::to_bits)
        .collect()
}

#[test]
fn one_step_and_200_steps_agree_with_the_cpu_engine() {
    let Some(ctx) = context_or_skip("one_step_and_200_steps_agree_with_the_cpu_engine") else {
        return;
    };
    let (mut cpu, dt) = bed(false);
    let (w, _) = bed(false);
    let mut gpu = GpuWorld::new(ctx, w).unwrap();
    cpu.run(dt, 1).unwrap();
    gpu.run(dt, 1).unwrap();
    let e1 = relative_errors(gpu.world().unwrap(), &cpu);
    assert!(e1.iter().all(|&e| e <= 1e-12), "after 1 step: {e1:?}");

    cpu.run(dt, 199).unwrap();
    gpu.run(dt, 199).unwrap();
    // the builds that sort nothing were the device's (milestone 2), the others the host's
    let builds = gpu.list_builds();
    let g = gpu.world().unwrap();
    let e200 = relative_errors(g, &cpu);
    eprintln!(
        "1 step: {e1:?}; 200 steps: {e200:?}; rebuilds cpu {} gpu {} ({builds:?}), {} contacts",
        cpu.rebuilds(),
        g.rebuilds(),
        cpu.contacts().len()
    );
    assert!(builds.device >= 10 && builds.host >= 5, "{builds:?}");
    assert!(e200.iter().all(|&e| e <= 1e-9), "after 200 steps: {e200:?}");
    // the bed was busy: lists rebuilt (with sorting) and contacts of every kind
    assert!(cpu.rebuilds() >= 4, "{} rebuilds", cpu.rebuilds());
    assert_eq!(g.rebuilds(), cpu.rebuilds());
    assert_eq!(g.steps(), 200);
    assert!((g.time() - cpu.time()).abs() <= 1e-15 * cpu.time());
    let walls_touched = cpu
        .contacts()
        .iter()
        .filter(|c| matches!(c.other, tilth_dem::Other::Wall(_)))
        .count();
    assert!(walls_touched >= 5, "{walls_touched} wall contacts");
    // the walls' loads are the CPU's
    for (a, b) in g.walls().iter().zip(cpu.walls()) {
        let scale = b.force.length().max(1e-6);
        assert!(
            (a.force - b.force).length() <= 1e-9 * scale,
            "wall {}: {} against {}",
            a.name,
            a.force,
            b.force
        );
    }
    // elastic energy and the dissipation bookkeeping read from the mirror agree too: the
    // energy-growth check ran on the mirror every 100 steps, as on the CPU, and set its reference
    let (eg, ec) = (g.energy(), cpu.energy());
    assert!(ec.dissipated != 0.0);
    assert!(
        (eg.dissipated - ec.dissipated).abs() <= 1e-9 * ec.dissipated.abs(),
        "dissipated {} against {}",
        eg.dissipated,
        ec.dissipated
    );
    assert!(
        (eg.elastic - ec.elastic).abs() <= 1e-9 * ec.elastic.abs(),
        "elastic {} against {}",
        eg.elastic,
        ec.elastic
    );
}

#[test]
fn gpu_runs_are_bit_identical_for_any_workgroup_and_resume_on_either_backend() {
    let Some(ctx) = context_or_skip(
        "gpu_runs_are_bit_identical_for_any_workgroup_and_resume_on_either_backend",
    ) else {
        return;
    };
    let (w, dt) = bed(false);
    let mut first = GpuWorld::new(ctx, w).unwrap();
    first.run(dt, 150).unwrap();
    assert!(first.list_builds().device >= 5, "{:?}", first.list_builds());
    let reference = first.world().unwrap().clone_state_bits();
    drop(first);

    // again, from scratch: the same bits
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let (w, _) = bed(false);
    let mut again = GpuWorld::new(ctx, w).unwrap();
    again.run(dt, 150).unwrap();
    assert_eq!(again.world().unwrap().clone_state_bits(), reference);

    // other workgroup sizes: the same bits
    for wg in [1, 32, 256] {
        let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
        let (w, _) = bed(false);
        let mut other = GpuWorld::with_workgroup(ctx, w, wg).unwrap();
        other.run(dt, 150).unwrap();
        assert_eq!(
            other.world().unwrap().clone_state_bits(),
            reference,
            "workgroup {wg}"
        );
    }

    // 75 steps, a checkpoint, a new device world from it, 75 more: the same bits
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let (w, _) = bed(false);
    let mut half = GpuWorld::new(ctx, w).unwrap();
    half.run(dt, 75).unwrap();
    let saved = half.into_world().unwrap().checkpoint();
    let json = serde_json::to_string(&saved).unwrap();
    let restored = World::restore(serde_json::from_str(&json).unwrap(), 1).unwrap();
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let mut resumed = GpuWorld::new(ctx, restored).unwrap();
    resumed.run(dt, 75).unwrap();
    assert_eq!(resumed.world().unwrap().clone_state_bits(), reference);

    // and the same checkpoint resumed on the CPU agrees within the backends' tolerance
    let mut cpu = World::restore(serde_json::from_str(&json).unwrap(), 1).unwrap();
    Engine::run(&mut cpu, dt, 75).unwrap();
    let e = relative_errors(&cpu, resumed.world().unwrap());
    assert!(e.iter().all(|&e| e <= 1e-9), "GPU → CPU resume: {e:?}");
}

#[test]
fn what_the_device_does_not_run_is_refused_with_the_reason() {
    let Some(ctx) = context_or_skip("what_the_device_does_not_run_is_refused_with_the_reason")
    else {
        return;
    };
    let (w, _) = bed(true);
    let err = GpuWorld::new(ctx, w).err().expect("sleep is refused");
    assert!(err.to_string().contains("sleeping particles"), "{err}");
    let ctx = tilth_dem_gpu::GpuContext::new().unwrap();
    let (w, _) = bed(false);
    let err = GpuWorld::with_workgroup(ctx, w, 0)
        .err()
        .expect("no threads is refused");
    assert!(err.to_string().contains("workgroup = 0"), "{err}");
}

/// The state's bits by id, for comparisons of whole runs.
trait StateBits {
    fn clone_state_bits(&self) -> Vec<u64>;
}

impl StateBits for World {
    fn clone_state_bits(&self) -> Vec<u64> {
        bits(self)
    }
}
