//! `tilth` — the command line. Parses arguments with clap and calls the libraries; nothing else.
//!
//! Exit codes: 0 success, 2 bad input (the message names the field / column and the allowed
//! range), 3 a simulation stopped by a diagnosis, 1 anything else.

mod bench_cli;
mod calibrate_check;
mod calibrate_cli;
mod doe_check;
mod doe_cli;
mod doe_plots;
mod error;
mod geometry_cli;
mod geometry_guard;
mod run_cli;
mod scenario_cli;

use clap::{Parser, Subcommand};

/// DEM simulation of wet clay soil cut by tillage tools, and calibration of its parameters by
/// designed experiments.
#[derive(Parser)]
#[command(name = "tilth", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario: fill the soil bin, till it, report adhered soil, write outputs.
    Run(run_cli::RunArgs),
    /// Soil beds: make and save a settled bed for many runs.
    Bed(run_cli::BedArgs),
    /// Calibration campaigns: screening → response surface → solution → verification → report.
    Calibrate(calibrate_cli::CalibrateArgs),
    /// Designed experiments: make designs, analyse responses, solve a fitted model for a target.
    Doe(doe_cli::DoeArgs),
    /// Standard performance cases; prints particle-steps per second.
    Bench(bench_cli::BenchArgs),
    /// Tool geometry: generate and export the rotary tiller and other tools.
    Geometry(geometry_cli::GeometryArgs),
    /// Shipped scenarios: list, show, check a scenario file.
    Scenario(scenario_cli::ScenarioArgs),
}

/// A closed pipe (`tilth calibrate status camp | head`) ends the program quietly, as it ends any
/// Unix tool, instead of making `println!` panic: Rust ignores SIGPIPE by default.
#[cfg(unix)]
fn quiet_on_closed_pipe() {
    // SAFETY: sets the disposition of one signal to its default before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn quiet_on_closed_pipe() {}

fn main() {
    quiet_on_closed_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run_cli::run_cmd(args),
        Command::Bed(args) => run_cli::bed_cmd(args),
        Command::Calibrate(args) => calibrate_cli::run(args),
        Command::Doe(args) => doe_cli::run(args),
        Command::Bench(args) => bench_cli::run(args),
        Command::Geometry(args) => geometry_cli::run(args),
        Command::Scenario(args) => scenario_cli::run(args),
    };
    if let Err(err) = result {
        eprintln!("error: {err:#}");
        std::process::exit(error::exit_code(&err));
    }
}
