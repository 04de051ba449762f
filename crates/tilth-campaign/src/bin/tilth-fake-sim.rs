//! `tilth-fake-sim` — a TEST DOUBLE of `tilth run` (see `tilth_campaign::fake_sim`): writes a
//! summary with the paper's Eq. (6) response plus seeded noise. Not a simulation.
//!
//! Usage: `tilth-fake-sim RUN_DIR [--resume]` or
//! `tilth-fake-sim run RUN_DIR/scenario.toml --out RUN_DIR [--resume]`;
//! and, standing in for `tilth calibrate run-one` in Slurm array tasks (the real-Slurm test),
//! `tilth-fake-sim calibrate run-one CAMPAIGN_DIR --stage STAGE --index I`; and
//! `tilth-fake-sim bed make SCENARIO --out FILE`, a stand-in for a campaign's shared bed.

use std::path::{Path, PathBuf};

fn flag(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn run_one(args: &[String]) -> Result<(), String> {
    let dir = args
        .get(2)
        .ok_or("usage: tilth-fake-sim calibrate run-one DIR --stage S --index I")?;
    let stage = flag(args, "--stage").ok_or("--stage is required")?;
    let index: usize = flag(args, "--index")
        .and_then(|s| s.parse().ok())
        .ok_or("--index I is required")?;
    let c = tilth_campaign::Campaign::open(Path::new(dir)).map_err(|e| e.to_string())?;
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("tilth-fake-sim"));
    let mut ex = tilth_campaign::LocalExecutor::from_spec(&c.cfg.executor, exe);
    match c
        .run_one(&stage, index, &mut ex, false)
        .map_err(|e| e.to_string())?
    {
        tilth_campaign::RunState::Done(y) => {
            println!("{stage} run {index}: {y}");
            Ok(())
        }
        other => Err(format!("{stage} run {index}: {other:?}")),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = if args.first().map(String::as_str) == Some("calibrate") {
        run_one(&args)
    } else if args.first().map(String::as_str) == Some("bed") {
        match (args.get(2), flag(&args, "--out")) {
            (Some(scenario), Some(out)) => {
                tilth_campaign::fake_sim::make_bed(Path::new(scenario), Path::new(&out))
            }
            _ => Err("usage: tilth-fake-sim bed make SCENARIO --out FILE".into()),
        }
    } else {
        let dir = match args.iter().position(|a| a == "--out") {
            Some(i) => args.get(i + 1).cloned(),
            None => args.first().cloned(),
        };
        let resume = args.iter().any(|a| a == "--resume");
        match dir {
            Some(d) => tilth_campaign::fake_sim::simulate_with(Path::new(&d), resume),
            None => Err("usage: tilth-fake-sim RUN_DIR".into()),
        }
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
