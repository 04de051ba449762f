//! `tilth bench` — the standard performance cases of `tilth_dem::bench` (SPEC §9), and
//! `tiller`: the rotary tiller of the shipped `default` scenario cutting its reduced bin (bed
//! made and relaxed first, not timed; no files but a scratch directory). Prints per case: case,
//! particles, steps, threads, wall_s, particle_steps_per_s.

use tilth_dem::bench::{self, BenchCase, BenchResult};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Which case: settle-hertz, settle-jkr, settle-jkr-edem, tiller or all.
    #[arg(long, default_value = "all")]
    case: String,
    /// Worker threads of the engine (results are identical for any count).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Steps per case (the standard cases use 8000; for tiller, from t = 0 of the default
    /// scenario: 8000 steps = 0.23 s, the descent into the soil and the start of the cut).
    #[arg(long, default_value_t = BenchCase::STANDARD_STEPS)]
    steps: u64,
    /// Output format: text or json (a JSON array of objects with the keys above).
    #[arg(long, default_value = "text")]
    format: String,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let tiller = matches!(args.case.as_str(), "all" | "tiller");
    let cases: Vec<BenchCase> = if args.case == "all" {
        BenchCase::ALL.to_vec()
    } else if args.case == "tiller" {
        Vec::new()
    } else {
        match BenchCase::from_name(&args.case) {
            Some(c) => vec![c],
            None => {
                return Err(crate::error::input(format!(
                    "--case = {} is not a bench case; allowed: settle-hertz, settle-jkr, settle-jkr-edem, tiller, all",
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
        let r = bench::run(case, args.threads, args.steps)
            .map_err(|e| anyhow::anyhow!("bench case {}: {e}", case.name()))?;
        if !json {
            println!(
                "{:<16} {:>9} {:>7} {:>7} {:>9.3} {:>20.0}",
                r.case, r.particles, r.steps, r.threads, r.wall_s, r.particle_steps_per_s
            );
        }
        results.push(r);
    }
    if tiller {
        let r = tiller_case(args.threads, args.steps)?;
        if !json {
            println!(
                "{:<16} {:>9} {:>7} {:>7} {:>9.3} {:>20.0}",
                r.case, r.particles, r.steps, r.threads, r.wall_s, r.particle_steps_per_s
            );
        }
        results.push(r);
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    Ok(())
}

/// The `tiller` case: the shipped default scenario (1 rotor unit in a 0.58 × 0.14 × 0.2 m bin,
/// ≈ 38,000 particles, 5 % Δt_R) with its outputs off, run for `steps` steps from t = 0 into a
/// scratch directory that is removed afterwards. The time is that of the stepping with its
/// sensors (the run's `wall_time_s`); making and relaxing the bed is not timed.
fn tiller_case(threads: usize, steps: u64) -> anyhow::Result<BenchResult> {
    use tilth_study::run::{self, Observer, Progress, RunOptions};
    struct Quiet;
    impl Observer for Quiet {
        fn message(&mut self, _: &str) {}
        fn progress(&mut self, _: &Progress) {}
    }
    let mut s = crate::run_cli::load_scenario("default")?;
    s.threads = threads;
    s.output.vtk = false;
    s.output.pictures.clear();
    s.output.slab = None;
    let dir = std::env::temp_dir().join(format!("tilth-bench-tiller-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        out_dir: dir.clone(),
        resume: false,
        max_steps: Some(steps),
    };
    let result = run::run(&s, &opts, &mut Quiet);
    let _ = std::fs::remove_dir_all(&dir);
    let summary = result.map_err(|e| anyhow::anyhow!("bench case tiller: {e}"))?;
    Ok(BenchResult {
        case: "tiller".into(),
        particles: summary.particles as usize,
        steps: summary.steps,
        threads,
        wall_s: summary.wall_time_s,
        particle_steps_per_s: summary.particle_steps_per_s,
    })
}
