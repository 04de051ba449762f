//! `tilth bench` — the standard performance cases of `tilth_dem::bench` (SPEC §9), printing
//! per case: case, particles, steps, threads, wall_s, particle_steps_per_s.

use tilth_dem::bench::{self, BenchCase, BenchResult};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Which case: settle-hertz, settle-jkr, settle-jkr-edem or all.
    #[arg(long, default_value = "all")]
    case: String,
    /// Worker threads of the engine (results are identical for any count).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Steps per case (the standard cases use 8000).
    #[arg(long, default_value_t = BenchCase::STANDARD_STEPS)]
    steps: u64,
    /// Output format: text or json (a JSON array of objects with the keys above).
    #[arg(long, default_value = "text")]
    format: String,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let cases: Vec<BenchCase> = if args.case == "all" {
        BenchCase::ALL.to_vec()
    } else {
        match BenchCase::from_name(&args.case) {
            Some(c) => vec![c],
            None => {
                return Err(crate::error::input(format!(
                    "--case = {} is not a bench case; allowed: settle-hertz, settle-jkr, settle-jkr-edem, all",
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
    if json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    }
    Ok(())
}
