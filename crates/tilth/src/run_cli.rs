//! `tilth run [SCENARIO] [--out DIR] [--resume | --overwrite] [--yes]` and
//! `tilth bed make SCENARIO --out FILE`.

use std::io::IsTerminal;
use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use tilth_study::bed;
use tilth_study::run::{run, Observer, Progress, RunError, RunOptions};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

use crate::error::{input, SimulationStopped};

/// Name of the built-in scenario `tilth run` uses without an argument.
pub const DEFAULT_SCENARIO: &str = "default";

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML), or the name of a shipped scenario (`tilth scenario list`).
    /// Default: the built-in default scenario.
    scenario: Option<String>,
    /// Run directory to write (one run per directory; a directory that already holds files is
    /// refused unless --resume or --overwrite). Default: `out/NAME`.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue an interrupted run from its last checkpoint in the run directory (refused when
    /// the scenario differs from the one the checkpoint was made with).
    #[arg(long, conflicts_with = "overwrite")]
    resume: bool,
    /// Replace the run in the run directory: its files are removed first.
    #[arg(long)]
    overwrite: bool,
    /// Start even when the run is estimated to take more than a day.
    #[arg(long)]
    yes: bool,
    /// Stop after this many steps (a checkpoint is written; continue with --resume).
    #[arg(long)]
    max_steps: Option<u64>,
    /// Override the scenario's thread count.
    #[arg(long)]
    threads: Option<usize>,
    /// Override the scenario's engine backend (`[performance] backend`): cpu or gpu. The GPU
    /// backend runs the bed's relaxation and the tillage (tools, per-triangle forces); a phase
    /// it cannot run stays on the CPU, and the run log says why.
    #[arg(long)]
    backend: Option<String>,
    /// Print where the stepping's wall time went, per stage (also in summary.json, `profile`).
    #[arg(long)]
    profile: bool,
}

#[derive(clap::Args)]
pub struct BedArgs {
    #[command(subcommand)]
    command: BedCommand,
}

#[derive(clap::Subcommand)]
enum BedCommand {
    /// Fill, settle and trim the scenario's soil bed and save it (JSON), for `bed.file = "…"`.
    Make {
        /// Scenario file or shipped scenario name.
        scenario: String,
        /// Bed file to write (JSON; not a directory).
        #[arg(long, value_name = "FILE", default_value = "bed.json")]
        out: PathBuf,
        /// Sliding friction between particles while settling (packing law, no rolling
        /// friction), ≥ 0. Default: the packing's looseness (sliding, then rolling friction) is
        /// calibrated on trial columns so that the consolidated bed's interior (cutting-ring)
        /// density reaches `bed.bulk_density`.
        #[arg(long)]
        settle_friction: Option<f64>,
        /// Engine backend for the settling: cpu or gpu (default: the scenario's
        /// `[performance] backend`). The lid that presses a bed, a tool, stays on the CPU.
        #[arg(long)]
        backend: Option<String>,
    },
}

/// A scenario from a path or a shipped name (a file of that name wins; a directory of that
/// name, e.g. a run directory called `paper`, does not hide the shipped scenario).
pub fn load_scenario(arg: &str) -> anyhow::Result<Scenario> {
    let path = std::path::Path::new(arg);
    if path.is_file() || (path.exists() && shipped(arg).is_none()) {
        return crate::scenario_cli::load(path);
    }
    match shipped(arg) {
        Some(text) => Scenario::from_toml_str(text, &format!("built-in {arg}"))
            .map_err(|e| input(e.to_string())),
        None => Err(input(format!(
            "{arg}: no such file, and no shipped scenario of that name (see `tilth scenario list`)"
        ))),
    }
}

struct Terminal {
    bar: Option<ProgressBar>,
}

impl Observer for Terminal {
    fn message(&mut self, text: &str) {
        match &self.bar {
            Some(b) => b.println(text),
            None => eprintln!("{text}"),
        }
    }

    fn progress(&mut self, p: &Progress) {
        let rate = if p.wall_s > 0.0 {
            p.steps as f64 / p.wall_s
        } else {
            0.0
        };
        match &self.bar {
            Some(b) => {
                b.set_length(p.total_steps);
                b.set_position(p.steps);
                b.set_message(format!(
                    "t = {:.3}/{:.3} s, adhered {:.4} kg, {:.0} steps/s",
                    p.time_s, p.end_time_s, p.adhered_mass_kg, rate
                ));
            }
            None => eprintln!(
                "t = {:.4} s / {:.4} s  step {}/{}  adhered {:.6} kg  {:.0} steps/s",
                p.time_s, p.end_time_s, p.steps, p.total_steps, p.adhered_mass_kg, rate
            ),
        }
    }
}

/// `--backend`: cpu or gpu, else an input error naming the option.
fn parse_backend(b: &str) -> anyhow::Result<tilth_study::backend::Backend> {
    tilth_study::backend::Backend::parse(b).map_err(|e| input(format!("--{e}")))
}

pub fn run_cmd(args: RunArgs) -> anyhow::Result<()> {
    let name = args
        .scenario
        .unwrap_or_else(|| DEFAULT_SCENARIO.to_string());
    let mut scenario = load_scenario(&name)?;
    if let Some(t) = args.threads {
        if t == 0 || t > 1024 {
            return Err(input(format!("--threads = {t}: allowed 1..=1024")));
        }
        scenario.threads = t;
    }
    if let Some(b) = &args.backend {
        scenario.performance.backend = parse_backend(b)?;
    }
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let path = std::path::Path::new(&name);
    let opts = RunOptions {
        out_dir: out.clone(),
        resume: args.resume,
        max_steps: args.max_steps,
        overwrite: args.overwrite,
        yes: args.yes,
        scenario_file: path.is_file().then(|| path.to_path_buf()),
        command_line: std::env::args().collect(),
        git_commit: option_env!("TILTH_GIT_COMMIT").map(str::to_string),
    };
    tilth_study::bed::progress::enable(true);
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(1);
        b.set_style(
            ProgressStyle::with_template("{bar:30} {percent:>3}% {msg} ETA {eta}")
                .expect("valid template"),
        );
        b
    });
    let mut obs = Terminal { bar };
    let result = run(&scenario, &opts, &mut obs);
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    match result {
        Ok(summary) => {
            let r = &summary.responses;
            println!("scenario {}: {} particles, {} steps of {:.4e} s ({:.3} of the Rayleigh step {:.4e} s)",
                scenario.name, summary.particles, summary.steps, summary.dt_s,
                summary.dt_fraction_of_rayleigh, summary.rayleigh_dt_s);
            println!(
                "adhered mass {:.6} kg ({} particles), contact mass {:.6} kg",
                r.adhered_mass_kg, r.adhered_count, r.contact_mass_kg
            );
            println!(
                "  weighed on the tools {:.6} kg (their load along gravity over g, the final \
                 window's mean)",
                r.weighed_mass_kg
            );
            if r.wall_bridged_mass_kg > 0.0 {
                println!(
                    "  not counted: {:.6} kg on the tool in clods that also touch a bin wall \
                     (wall_bridged_mass_kg; a periodic bin axis has no walls)",
                    r.wall_bridged_mass_kg
                );
            }
            if !r.adhered_by_part.is_empty() {
                let parts: Vec<String> = r
                    .adhered_by_part
                    .iter()
                    .map(|(p, c)| format!("{p} {c}"))
                    .collect();
                println!("  adhered by part: {}", parts.join(", "));
            }
            for (region, c) in &r.adhered_by_region {
                match (r.region_area_m2.get(region), r.adhered_per_m2_by_region.get(region)) {
                    (Some(a), Some(per)) => println!(
                        "  adhered on blade region {region}: {c} particles on {a:.5} m² = {per:.0} per m²"
                    ),
                    _ => println!("  adhered on blade region {region}: {c} particles"),
                }
            }
            for (zone, c) in &r.adhered_by_zone {
                println!("  adhered from {zone}: {c}");
            }
            println!(
                "wall time {:.2} s, {:.3e} particle-steps/s; outputs in {}",
                summary.wall_time_s,
                summary.particle_steps_per_s,
                out.display()
            );
            if args.profile {
                print!("{}", summary.profile.table(summary.wall_time_s));
            }
            Ok(())
        }
        Err(RunError::Stopped(d)) => Err(anyhow::Error::new(SimulationStopped(format!(
            "{d}\n(summary, the state it stopped in (stopped_checkpoint.json) and the last good checkpoint in {})",
            out.display()
        )))),
        Err(e @ RunError::Invalid(_)) | Err(e @ RunError::Engine(_)) => Err(input(e.to_string())),
        Err(e) => Err(e.into()),
    }
}

pub fn bed_cmd(args: BedArgs) -> anyhow::Result<()> {
    match args.command {
        BedCommand::Make {
            scenario,
            out,
            settle_friction,
            backend,
        } => {
            let mut s = load_scenario(&scenario)?;
            if let Some(b) = &backend {
                s.performance.backend = parse_backend(b)?;
            }
            // everything the bed needs, before minutes of work: the scenario, the sizes, the file
            let report = tilth_study::preflight::check(&s);
            for w in &report.warnings {
                eprintln!("warning: {w}");
            }
            if let Some(t) = report.error_text(&scenario) {
                return Err(input(t));
            }
            if let Some(e) = &report.estimate {
                eprintln!("{}", e.text());
            }
            tilth_study::rundir::check_writable_file(&out).map_err(input)?;
            tilth_study::bed::progress::enable(true);
            let friction = match settle_friction {
                Some(mu) if !(mu.is_finite() && mu >= 0.0) => {
                    return Err(input(format!("--settle-friction = {mu}: allowed >= 0")));
                }
                Some(mu) => bed::SettleFriction::Fixed(mu),
                None => bed::SettleFriction::Auto,
            };
            let b = bed::make(&s, friction).map_err(|e| input(e.to_string()))?;
            b.save(&out)?;
            let r = &b.report;
            if let Some(t) = r.trial_bin {
                println!(
                    "settle friction calibrated on a trial column {} × {} × {} m",
                    t[0], t[1], t[2]
                );
            }
            for t in &r.trials {
                let inside = t
                    .interior_bulk_density
                    .map_or(String::new(), |d| format!("interior {d:.1} kg/m³, "));
                println!(
                    "  {:<5} {}: {} particles, {inside}bin average {:.1} kg/m³, solid fraction \
                     {:.4}",
                    t.kind,
                    t.packing_text(),
                    t.particles,
                    t.bulk_density,
                    t.solid_fraction
                );
            }
            println!(
                "bed: {} particles, height {} m, {}, coordination number {:.2}, {}, settled \
                 {:.3} s in {} steps → {}",
                r.particles,
                r.height_m,
                r.density_text(),
                r.coordination_number,
                r.packing_text(),
                r.settle_time_s,
                r.settle_steps,
                out.display()
            );
            for w in &r.warnings {
                eprintln!("warning: {w}");
            }
            Ok(())
        }
    }
}
