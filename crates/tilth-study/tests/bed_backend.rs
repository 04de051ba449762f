//! The bed made on the GPU backend (`[performance] backend = "gpu"`, issue 15) is the bed the
//! CPU makes: a small periodic bin of cohesive soil (the paper's JKR γ), settled, consolidated
//! under the soil's own law and trimmed, then relaxed as a run relaxes it. On a machine without
//! a Vulkan adapter the test says why and skips, except under `CI=true`, where it fails.

use tilth_study::backend::Backend;
use tilth_study::bed;
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

/// The drop scenario's soil as a 70 × 70 mm bed periodic in x and y, 40 mm of 4 mm particles
/// at 1150 kg/m³, JKR γ = 61.55 J/m² between particles, consolidated.
fn scenario() -> Scenario {
    let text = shipped("drop")
        .unwrap()
        .replace("step_fraction = 0.02", "step_fraction = 0.2")
        .replace(
            "material = \"steel\"\n\n[[particles]]",
            "material = \"steel\"\nperiodic = [\"x\", \"y\"]\n\n[[particles]]",
        )
        .replace("size = [0.05, 0.05, 0.05]", "size = [0.07, 0.07, 0.06]")
        .replace("seed = 1", "seed = 3")
        .replace(
            "[[particles]]\nposition = [0.025, 0.025, 0.03]\nradius = 0.004\nmaterial = \"soil\"\n",
            "[bed]\nmaterial = \"soil\"\nradius = 0.004\nbulk_density = 1150.0\n\
             height = 0.04\nsettle_time = 0.2\n",
        );
    let mut s = Scenario::from_toml_str(&text, "gpu-bed").unwrap();
    let key = s.interaction_between("soil", "soil").unwrap().0.clone();
    let law = s.interactions.get_mut(&key).unwrap();
    law.normal = tilth_study::scenario::NormalKind::Jkr;
    law.surface_energy = Some(61.55);
    s
}

struct Quiet;
impl tilth_study::run::Observer for Quiet {
    fn message(&mut self, _: &str) {}
    fn progress(&mut self, _: &tilth_study::run::Progress) {}
}

#[test]
fn a_bed_made_and_relaxed_on_the_gpu_backend_is_the_cpu_bed() {
    if tilth_dem_gpu::context_or_skip("a_bed_made_on_the_gpu_backend").is_none() {
        return;
    }
    let cpu_s = scenario();
    let mut gpu_s = scenario();
    gpu_s.performance.backend = Backend::Gpu;
    let cpu = bed::make(&cpu_s, 0.0).unwrap();
    let gpu = bed::make(&gpu_s, 0.0).unwrap();
    let (c, g) = (&cpu.report, &gpu.report);
    eprintln!(
        "cpu: {} particles, {:.4} kg/m³, {} steps; gpu: {} particles, {:.4} kg/m³, {} steps",
        c.particles, c.bulk_density, c.settle_steps, g.particles, g.bulk_density, g.settle_steps
    );
    assert!(c.consolidated && g.consolidated);
    assert_eq!(g.particles, c.particles);
    assert_eq!(g.settle_steps, c.settle_steps);
    let worst = cpu
        .positions
        .iter()
        .zip(&gpu.positions)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    eprintln!("largest position difference {worst:.3e} m");
    assert!(worst <= 1e-9 * 0.004, "positions differ by {worst} m");
    assert!((g.bulk_density - c.bulk_density).abs() <= 1e-9 * c.bulk_density);

    // the run's relaxation of it, on either backend
    let mut run_cpu = cpu_s.clone();
    run_cpu.time.relax_time = 0.02;
    let mut run_gpu = run_cpu.clone();
    run_gpu.performance.backend = Backend::Gpu;
    let a = tilth_study::relax::relax(&run_cpu, &cpu, &mut Quiet).unwrap();
    let b = tilth_study::relax::relax(&run_gpu, &cpu, &mut Quiet).unwrap();
    let worst = a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    eprintln!("relaxed: largest position difference {worst:.3e} m");
    assert!(
        worst <= 1e-9 * 0.004,
        "relaxed positions differ by {worst} m"
    );
}

#[test]
fn the_backend_is_a_scenario_field_with_its_allowed_values() {
    let text = shipped("drop").unwrap();
    let with = |b: &str| text.to_string() + &format!("\n[performance]\nbackend = \"{b}\"\n");
    let s = Scenario::from_toml_str(&with("gpu"), "x").unwrap();
    assert_eq!(s.performance.backend, Backend::Gpu);
    assert_eq!(
        Scenario::from_toml_str(text, "x")
            .unwrap()
            .performance
            .backend,
        Backend::Cpu
    );
    let e = Scenario::from_toml_str(&with("tpu"), "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("backend") && e.contains("tpu"), "{e}");
}

/// At paper scale: the paper's bed (`PAPER_BED=FILE`, e.g. the `paper-cut` bench's cached bed)
/// relaxing under the paper scenario's law, 20 steps on the GPU backend and on the CPU engine
/// (2 threads), compared particle by particle. Ignored by default (a minute on lavapipe and a
/// 19 MB bed): `PAPER_BED=… cargo test -p tilth-study --test bed_backend -- --ignored`.
#[test]
#[ignore]
fn the_paper_bed_relaxes_alike_on_both_backends() {
    let Ok(path) = std::env::var("PAPER_BED") else {
        panic!("set PAPER_BED to the paper's bed file");
    };
    let Some(ctx) = tilth_dem_gpu::context_or_skip("the_paper_bed_relaxes_alike") else {
        return;
    };
    let mut s = Scenario::from_toml_str(shipped("paper").unwrap(), "paper").unwrap();
    s.threads = 2;
    let b = bed::Bed::load(std::path::Path::new(&path)).unwrap();
    let fraction = s
        .time
        .step_fraction
        .min(tilth_study::relax::RELAX_STEP_FRACTION);
    let (mut cpu, ts) = tilth_study::relax::relax_world(&s, &b, fraction).unwrap();
    let (one, _) = tilth_study::relax::relax_world(&s, &b, fraction).unwrap();
    let mut gpu = tilth_dem_gpu::GpuWorld::new(ctx, one).unwrap();
    let steps = 20;
    let t0 = std::time::Instant::now();
    cpu.run(ts.dt, steps).unwrap();
    let t_cpu = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    gpu.run(ts.dt, steps).unwrap();
    let g = gpu.world().unwrap();
    let t_gpu = t0.elapsed().as_secs_f64();
    let (pc, pg) = (cpu.particles(), g.particles());
    let by_id = |p: &tilth_dem::Particles| {
        let mut v: Vec<(u32, [tilth_dem::DVec3; 3])> = (0..p.len())
            .map(|i| (p.id[i], [p.pos[i], p.vel[i], p.force[i]]))
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    let (a, c) = (by_id(pc), by_id(pg));
    let mut worst = [0.0f64; 3];
    let mut scale = [0.0f64; 3];
    for (x, y) in a.iter().zip(&c) {
        for q in 0..3 {
            worst[q] = worst[q].max((x.1[q] - y.1[q]).length());
            scale[q] = scale[q].max(x.1[q].length());
        }
    }
    let rel: Vec<f64> = (0..3).map(|q| worst[q] / scale[q]).collect();
    eprintln!(
        "{} particles, {steps} steps: CPU (2 threads) {t_cpu:.1} s, GPU {t_gpu:.1} s; relative differences position {:.2e}, velocity {:.2e}, force {:.2e}; rebuilds {} / {}",
        a.len(),
        rel[0],
        rel[1],
        rel[2],
        cpu.rebuilds(),
        g.rebuilds()
    );
    assert!(rel.iter().all(|&e| e <= 1e-9), "{rel:?}");
}
