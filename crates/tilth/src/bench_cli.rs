//! `tilth bench` — the standard performance cases of `tilth_dem::bench` (SPEC §9), and
//! `tiller`: the rotary tiller of the shipped `default` scenario cutting its reduced bin (bed
//! made and relaxed first, not timed; no files but a scratch directory). Prints per case: case,
//! particles, steps, threads, wall_s, particle_steps_per_s. `--backend gpu` runs the cases on
//! `tilth_dem_gpu::GpuWorld` (issue 15); there `tiller` and `paper-cut` step the scenario's
//! tillage world (bed relaxed, tools added, as a run builds it) without the run's sensors.

use tilth_dem::bench::{self, BenchCase, BenchResult};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Which case: settle-hertz, settle-jkr, settle-jkr-edem, tiller, paper-cut, paper-relax or
    /// all (all = every case but paper-cut and paper-relax, whose bed alone takes long to make
    /// the first time). paper-relax: the paper's bed (≈ 2.9 × 10⁵ particles) relaxing under the
    /// run's law before tillage, without tools, so that it runs on either backend.
    #[arg(long, default_value = "all")]
    case: String,
    /// The bed file of `paper-cut`, made there when missing. Default: `$TILTH_CACHE`, else
    /// `$XDG_CACHE_HOME/tilth`, else `~/.cache/tilth`, file `paper-bed.json`.
    #[arg(long)]
    paper_bed: Option<std::path::PathBuf>,
    /// Worker threads of the engine (results are identical for any count).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Steps per case (the standard cases use 8000; for tiller, from t = 0 of the default
    /// scenario: 8000 steps = 0.23 s, the descent into the soil and the start of the cut).
    #[arg(long, default_value_t = BenchCase::STANDARD_STEPS)]
    steps: u64,
    /// Output format: text or json (a JSON array of objects with the keys above and
    /// `profile`, the wall seconds per stage of the step).
    #[arg(long, default_value = "text")]
    format: String,
    /// In text format, also print each case's wall time per stage of the step.
    #[arg(long)]
    profile: bool,
    /// Engine backend: cpu, or gpu (the adapter is chosen by WGPU_BACKEND, Vulkan by default,
    /// and WGPU_ADAPTER_NAME). On the GPU, `tiller` and `paper-cut` time the tillage world's
    /// steps without the run's sensors, with sleeping particles off (the device does not run
    /// them).
    #[arg(long, default_value = "cpu")]
    backend: String,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let gpu = match args.backend.as_str() {
        "cpu" => false,
        "gpu" => true,
        other => {
            return Err(crate::error::input(format!(
                "--backend = {other} is not allowed; use cpu or gpu"
            )))
        }
    };
    let paper_relax = args.case == "paper-relax";
    let tiller = matches!(args.case.as_str(), "all" | "tiller");
    let paper_cut = args.case == "paper-cut";
    let cases: Vec<BenchCase> = if args.case == "all" {
        BenchCase::ALL.to_vec()
    } else if tiller || paper_cut || paper_relax {
        Vec::new()
    } else {
        match BenchCase::from_name(&args.case) {
            Some(c) => vec![c],
            None => {
                return Err(crate::error::input(format!(
                    "--case = {} is not a bench case; allowed: settle-hertz, settle-jkr, settle-jkr-edem, tiller, paper-cut, paper-relax, all",
                    args.case
                )))
            }
        }
    };
    if !(1..=1024).contains(&args.threads) {
        return Err(crate::error::input(format!(
            "--threads = {} is outside the allowed range [1, 1024]",
            args.threads
        )));
    }
    if args.steps == 0 {
        return Err(crate::error::input(
            "--steps = 0 is outside the allowed range [1, ∞)",
        ));
    }
    let json = match args.format.as_str() {
        "text" => false,
        "json" => true,
        other => {
            return Err(crate::error::input(format!(
                "--format = {other} is not allowed; use text or json"
            )))
        }
    };
    let mut results: Vec<BenchResult> = Vec::new();
    if !json {
        println!(
            "{:<16} {:>9} {:>7} {:>7} {:>9} {:>20}",
            "case", "particles", "steps", "threads", "wall_s", "particle_steps_per_s"
        );
    }
    for case in cases {
        let r = if gpu {
            gpu_case(case, args.steps)
        } else {
            bench::run(case, args.threads, args.steps)
        }
        .map_err(|e| anyhow::anyhow!("bench case {} ({}): {e}", case.name(), args.backend))?;
        if !json {
            println!(
                "{:<16} {:>9} {:>7} {:>7} {:>9.3} {:>20.0}",
                r.case, r.particles, r.steps, r.threads, r.wall_s, r.particle_steps_per_s
            );
            if args.profile {
                print_profile(&r);
            }
        }
        results.push(r);
    }
    let scenario_cases = [
        (tiller, "tiller"),
        (paper_cut, "paper-cut"),
        (paper_relax, "paper-relax"),
    ];
    for (_, name) in scenario_cases.iter().filter(|c| c.0) {
        let bed = || args.paper_bed.clone().unwrap_or_else(paper_bed_path);
        let r = match *name {
            "tiller" if gpu => gpu_tillage_case("tiller", "default", None, args.steps)?,
            "paper-cut" if gpu => gpu_tillage_case("paper-cut", "paper", Some(&bed()), args.steps)?,
            "tiller" => tiller_case(args.threads, args.steps)?,
            "paper-cut" => paper_cut_case(args.threads, args.steps, &bed())?,
            _ => paper_relax_case(args.threads, args.steps, &bed(), gpu)?,
        };
        if !json {
            println!(
                "{:<16} {:>9} {:>7} {:>7} {:>9.3} {:>20.0}",
                r.case, r.particles, r.steps, r.threads, r.wall_s, r.particle_steps_per_s
            );
            if args.profile {
                print_profile(&r);
            }
        }
        results.push(r);
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    Ok(())
}

/// A settle case on the GPU backend: the world made and stepped once on the CPU (the set-up, as
/// for the CPU case), then moved to the device; the timed steps include its upload.
fn gpu_case(
    case: BenchCase,
    steps: u64,
) -> Result<BenchResult, Box<dyn std::error::Error + Send + Sync>> {
    let (mut world, dt) = bench::settle_world(case, 1)?;
    world.step(dt)?;
    world.reset_profile();
    let mut engine = on_gpu(case.name(), world)?;
    bench::time_engine(case.name(), &mut engine, dt, steps, 1)
}

/// `world` moved onto the GPU backend's adapter, which is named on stderr.
fn on_gpu(
    case: &str,
    world: tilth_dem::World,
) -> Result<tilth_dem_gpu::GpuWorld, tilth_dem_gpu::GpuError> {
    let ctx = tilth_dem_gpu::GpuContext::new()?;
    eprintln!("{case}: GPU adapter {}", ctx.adapter());
    tilth_dem_gpu::GpuWorld::new(ctx, world)
}

/// The stage table of one case, indented under its row.
fn print_profile(r: &BenchResult) {
    let p = &r.profile;
    for (name, sec) in p.stages() {
        println!(
            "    {name:<18} {sec:>9.3} s {:>6.1}%",
            100.0 * sec / r.wall_s.max(1e-300)
        );
    }
    println!(
        "    {} neighbour rebuilds, {} tool-candidate rebuilds",
        p.neighbour_builds, p.body_candidate_builds
    );
}

/// The `tiller` case: the shipped default scenario (1 rotor unit in a 0.58 × 0.14 × 0.2 m bin,
/// ≈ 38,000 particles, 5 % Δt_R) with its outputs off, run for `steps` steps from t = 0 into a
/// scratch directory that is removed afterwards. The time is that of the stepping with its
/// sensors (the run's `wall_time_s`); making and relaxing the bed is not timed.
fn tiller_case(threads: usize, steps: u64) -> anyhow::Result<BenchResult> {
    let s = crate::run_cli::load_scenario("default")?;
    scenario_case("tiller", s, threads, steps)
}

/// The `paper-cut` case: `scenarios/paper.toml` (7 rotor units, the 1.2 × 0.5 m bin, ≈ 2.9 × 10⁵
/// particles) for `steps` steps from t = 0, while the blades enter the soil and cut (0.2 s of
/// descent to 150 mm; 3000 steps ≈ 0.086 s), on a bed made once and kept in `bed` (made there
/// first when missing, which takes long: the paper's bed). Outputs off; bed and relaxation not
/// timed.
fn paper_cut_case(
    threads: usize,
    steps: u64,
    bed: &std::path::Path,
) -> anyhow::Result<BenchResult> {
    let mut s = crate::run_cli::load_scenario("paper")?;
    s.threads = threads;
    ensure_paper_bed(&s, bed)?;
    if let Some(b) = s.bed.as_mut() {
        b.file = Some(bed.display().to_string());
    }
    scenario_case("paper-cut", s, threads, steps)
}

/// `tiller` or `paper-cut` on the GPU backend: the shipped scenario `scenario`'s bed (made, or
/// for paper-cut the file `bed`, made there first when missing) relaxed as a run relaxes it,
/// its tillage world (`tilth_study::backend::tillage_world`: the tools added), one step on the
/// CPU (set-up), then `steps` steps from there on the device, timed (the upload included).
/// Without the run's sensors and outputs, and with sleeping particles off; the step is the
/// scenario's fraction of the Rayleigh step. Not timed: the bed, the relaxation, the set-up.
fn gpu_tillage_case(
    name: &str,
    scenario: &str,
    bed: Option<&std::path::Path>,
    steps: u64,
) -> anyhow::Result<BenchResult> {
    struct Quiet;
    impl tilth_study::run::Observer for Quiet {
        fn message(&mut self, _: &str) {}
        fn progress(&mut self, _: &tilth_study::run::Progress) {}
    }
    let fail = |e: &dyn std::fmt::Display| anyhow::anyhow!("bench case {name} (gpu): {e}");
    let mut s = crate::run_cli::load_scenario(scenario)?;
    s.threads = 1;
    s.output.vtk = false;
    s.performance.sleep = None;
    let made = match bed {
        Some(path) => {
            ensure_paper_bed(&s, path)?;
            tilth_study::bed::Bed::load(path).map_err(|e| fail(&e))?
        }
        None => tilth_study::bed::make(&s, tilth_study::bed::SettleFriction::Auto)
            .map_err(|e| fail(&e))?,
    };
    let relaxed = tilth_study::relax::relax(&s, &made, &mut Quiet).map_err(|e| fail(&e))?;
    let mut world =
        tilth_study::backend::tillage_world(&s, Some(&relaxed)).map_err(|e| fail(&e))?;
    let ts = world
        .time_step(s.time.step_fraction)
        .map_err(|e| fail(&e))?;
    world.step(ts.dt).map_err(|e| fail(&e))?;
    world.reset_profile();
    let mut engine = on_gpu(name, world)?;
    bench::time_engine(name, &mut engine, ts.dt, steps, 1).map_err(|e| fail(&e))
}

/// Makes the paper's bed into `bed` once (long), unless it is there.
fn ensure_paper_bed(s: &tilth_study::Scenario, bed: &std::path::Path) -> anyhow::Result<()> {
    if !bed.exists() {
        eprintln!(
            "paper bench: making the paper-scale bed once into {} (long; later runs reuse it)",
            bed.display()
        );
        if let Some(dir) = bed.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let made = tilth_study::bed::make(s, tilth_study::bed::SettleFriction::Auto)
            .map_err(|e| anyhow::anyhow!("paper bed: {e}"))?;
        made.save(bed)
            .map_err(|e| anyhow::anyhow!("paper bed: {e}"))?;
    }
    Ok(())
}

/// The `paper-relax` case: `scenarios/paper.toml`'s bed (the file `bed`, made there first when
/// missing) relaxing under the run's contact law as a run does before tillage — the bin and
/// its walls, no tools, at min(run step, 5 % Δt_R) — for `steps` steps on the CPU (`threads`)
/// or the GPU backend. One step before the timed ones is set-up (lists, first forces).
fn paper_relax_case(
    threads: usize,
    steps: u64,
    bed: &std::path::Path,
    gpu: bool,
) -> anyhow::Result<BenchResult> {
    let mut s = crate::run_cli::load_scenario("paper")?;
    s.threads = if gpu { 1 } else { threads };
    ensure_paper_bed(&s, bed)?;
    let b = tilth_study::bed::Bed::load(bed).map_err(|e| anyhow::anyhow!("paper bed: {e}"))?;
    let fraction = s
        .time
        .step_fraction
        .min(tilth_study::relax::RELAX_STEP_FRACTION);
    let (mut world, ts) = tilth_study::relax::relax_world(&s, &b, fraction)
        .map_err(|e| anyhow::anyhow!("paper-relax: {e}"))?;
    world
        .step(ts.dt)
        .map_err(|e| anyhow::anyhow!("paper-relax: {e}"))?;
    world.reset_profile();
    let fail = |e: Box<dyn std::error::Error + Send + Sync>| anyhow::anyhow!("paper-relax: {e}");
    if gpu {
        let mut engine = on_gpu("paper-relax", world)?;
        bench::time_engine("paper-relax", &mut engine, ts.dt, steps, 1).map_err(fail)
    } else {
        bench::time_engine("paper-relax", &mut world, ts.dt, steps, threads).map_err(fail)
    }
}

/// Where `paper-cut` keeps its bed: `$TILTH_CACHE`, else `$XDG_CACHE_HOME/tilth`, else
/// `~/.cache/tilth`, file `paper-bed.json`.
fn paper_bed_path() -> std::path::PathBuf {
    let dir = std::env::var_os("TILTH_CACHE")
        .map(std::path::PathBuf::from)
        .or_else(|| {
            std::env::var_os("XDG_CACHE_HOME").map(|d| std::path::PathBuf::from(d).join("tilth"))
        })
        .or_else(|| {
            std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".cache/tilth"))
        })
        .unwrap_or_else(|| std::env::temp_dir().join("tilth"));
    dir.join("paper-bed.json")
}

/// A shipped scenario as a bench case: outputs off, `steps` steps from t = 0 into a scratch
/// directory that is removed afterwards; the time is the run's stepping with its sensors.
fn scenario_case(
    name: &str,
    mut s: tilth_study::Scenario,
    threads: usize,
    steps: u64,
) -> anyhow::Result<BenchResult> {
    use tilth_study::run::{self, Observer, Progress, RunOptions};
    struct Quiet;
    impl Observer for Quiet {
        fn message(&mut self, _: &str) {}
        fn progress(&mut self, _: &Progress) {}
    }
    s.threads = threads;
    s.output.vtk = false;
    s.output.pictures.clear();
    s.output.slab = None;
    let dir = std::env::temp_dir().join(format!("tilth-bench-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        out_dir: dir.clone(),
        resume: false,
        max_steps: Some(steps),
        // a bench case runs a window of its scenario, whatever the whole would cost
        yes: true,
        ..Default::default()
    };
    let result = run::run(&s, &opts, &mut Quiet);
    let _ = std::fs::remove_dir_all(&dir);
    let summary = result.map_err(|e| anyhow::anyhow!("bench case {name}: {e}"))?;
    Ok(BenchResult {
        case: name.into(),
        particles: summary.particles as usize,
        steps: summary.steps,
        threads,
        wall_s: summary.wall_time_s,
        particle_steps_per_s: summary.particle_steps_per_s,
        profile: summary.profile.engine,
        backend: "cpu".into(),
    })
}
