//! A tillage phase on the GPU backend (`[performance] backend = "gpu"`, issue 15, milestone 3):
//! the shipped `tiny` scenario's world — 98 soil particles held by linear cohesion (V1) and JKR
//! on a steel plate, a moving tool — built as a run builds it and stepped through the study's
//! engine selection on both backends: the selection puts the world with its tool on the GPU,
//! and the particles and the tool's loads agree with the CPU. On a machine without a Vulkan
//! adapter the test says why and skips, except under `CI=true`, where it fails.

use tilth_dem::{DVec3, Engine, World};
use tilth_study::backend::{self, Backend};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

/// Per particle, by id: position, velocity, ω, force.
fn state(w: &World) -> Vec<[DVec3; 4]> {
    let p = w.particles();
    let mut v: Vec<(u32, [DVec3; 4])> = (0..p.len())
        .map(|i| (p.id[i], [p.pos[i], p.vel[i], p.omega[i], p.force[i]]))
        .collect();
    v.sort_by_key(|e| e.0);
    v.into_iter().map(|e| e.1).collect()
}

#[test]
fn a_tillage_world_with_a_tool_runs_on_the_gpu_backend_as_on_the_cpu() {
    if tilth_dem_gpu::context_or_skip("a_tillage_world_with_a_tool_runs_on_the_gpu_backend")
        .is_none()
    {
        return;
    }
    let mut s = Scenario::from_toml_str(shipped("tiny").unwrap(), "tiny").unwrap();
    s.output.vtk = false;
    // the plate turns over from t = 0.02 s: start there, so that the tool moves
    let shift = |w: &mut World| {
        let t0 = 0.0195;
        let dt = w.time_step(s.time.step_fraction).unwrap().dt;
        w.run(dt, (t0 / dt) as u64).unwrap();
        dt
    };
    let mut cpu = backend::tillage_world(&s, None).unwrap();
    let dt = shift(&mut cpu);
    let gpu_world = backend::tillage_world(&s, None).unwrap();
    assert!(!gpu_world.bodies().is_empty());
    let mut gpu_start = gpu_world;
    shift(&mut gpu_start);
    let mut gpu = backend::engine(gpu_start, Backend::Gpu, "tillage").unwrap();
    assert_eq!(
        gpu.backend(),
        "gpu",
        "a world with a tool is on the GPU backend"
    );
    let steps = 300;
    Engine::run(&mut cpu, dt, steps).unwrap();
    gpu.run(dt, steps).unwrap();
    let g = gpu.world().unwrap();
    let (sc, sg) = (state(&cpu), state(g));
    assert_eq!(sc.len(), sg.len());
    let mut worst = [0.0f64; 4];
    for (q, w) in worst.iter_mut().enumerate() {
        let scale = sc.iter().map(|x| x[q].length()).fold(0.0, f64::max);
        let diff = sc
            .iter()
            .zip(&sg)
            .map(|(a, b)| (a[q] - b[q]).length())
            .fold(0.0, f64::max);
        *w = diff / scale;
    }
    let (fc, fg) = (cpu.bodies()[0].force(), g.bodies()[0].force());
    let (tc, tg) = (cpu.bodies()[0].torque(), g.bodies()[0].torque());
    let touching = cpu.body_contacts().count();
    eprintln!(
        "tiny, {steps} steps from t = {:.4} s: state {worst:?}; plate force {fc} (gpu {fg}), \
         torque {tc} (gpu {tg}), work {:e} J (gpu {:e}); {touching} particles on the plate",
        cpu.time() - steps as f64 * dt,
        cpu.body_work(),
        g.body_work()
    );
    assert!(touching >= 10, "{touching} particles touch the plate");
    assert!(worst.iter().all(|&e| e <= 1e-9), "state {worst:?}");
    assert!(
        (fg - fc).length() <= 1e-9 * fc.length(),
        "{fg} against {fc}"
    );
    assert!(
        (tg - tc).length() <= 1e-9 * tc.length().max(1e-12),
        "{tg} against {tc}"
    );
    assert!((g.body_work() - cpu.body_work()).abs() <= 1e-9 * cpu.body_work().abs().max(1e-12));
}
