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
    /// Parse and validate a scenario file; prints every problem, exit code 2 if any.
    Check {
        /// Path of a scenario TOML file.
        file: std::path::PathBuf,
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
        ScenarioCommand::Check { file } => {
            let s = load(&file)?;
            println!("{}: valid scenario {:?}", file.display(), s.name);
            Ok(())
        }
    }
}

/// Read and validate a scenario file; every failure is an input error (exit code 2).
pub fn load(file: &std::path::Path) -> anyhow::Result<Scenario> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| crate::error::input(format!("cannot read {}: {e}", file.display())))?;
    Scenario::from_toml_str(&text, &file.display().to_string())
        .map_err(|e| crate::error::input(e.to_string()))
}
