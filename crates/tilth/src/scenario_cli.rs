//! `tilth scenario list | show NAME | check FILE`: the shipped scenarios, to copy and edit.

use anyhow::Context;
use tilth_study::shipped::{shipped, SHIPPED};
use tilth_study::Scenario;

#[derive(clap::Args)]
pub struct ScenarioArgs {
    #[command(subcommand)]
    command: ScenarioCommand,
}

#[derive(clap::Subcommand)]
enum ScenarioCommand {
    /// List the shipped scenarios.
    List,
    /// Print a shipped scenario's TOML (redirect it to a file to edit it).
    Show {
        /// Name of a shipped scenario (see `tilth scenario list`).
        name: String,
    },
    /// Check a scenario as a run would before it starts: fields, files (STL, particle CSV,
    /// bed file), overlapping particles, tools outside the domain, sizes and costs; prints
    /// every problem and the estimate, exit code 2 if anything would stop the run.
    Check {
        /// Scenario file (TOML), or the name of a shipped scenario.
        scenario: String,
    },
}

pub fn run(args: ScenarioArgs) -> anyhow::Result<()> {
    match args.command {
        ScenarioCommand::List => {
            for (name, text) in SHIPPED {
                let s = Scenario::from_toml_str(text, name)
                    .with_context(|| format!("shipped scenario {name}"))?;
                println!("{name:10} {}", s.description);
            }
            Ok(())
        }
        ScenarioCommand::Show { name } => {
            let text = shipped(&name).ok_or_else(|| {
                let names: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
                crate::error::input(format!("no shipped scenario {name:?}; shipped: {names:?}"))
            })?;
            print!("{text}");
            Ok(())
        }
        ScenarioCommand::Check { scenario } => {
            let s = crate::run_cli::load_scenario(&scenario)?;
            let report = tilth_study::preflight::check(&s);
            for w in &report.warnings {
                eprintln!("warning: {w}");
            }
            if let Some(t) = report.error_text(&scenario) {
                return Err(crate::error::input(t));
            }
            if let Some(e) = &report.estimate {
                println!("{}", e.text());
                if let Some(t) = report.time_limit_text() {
                    eprintln!("warning: {t}");
                }
            }
            println!("{scenario}: valid scenario {:?}", s.name);
            Ok(())
        }
    }
}

/// Read and validate a scenario file (relative file paths in it are taken from its folder);
/// every failure is an input error (exit code 2).
pub fn load(file: &std::path::Path) -> anyhow::Result<Scenario> {
    Scenario::from_file(file).map_err(|e| crate::error::input(e.to_string()))
}
