//! `tilth calibrate` — the paper's whole calibration study as one resumable campaign (SPEC §7):
//! `run` executes (locally, or submits Slurm job arrays), `plan` prints the stages and their
//! cost, `status` shows every run, `run-one` runs (or retries) one run (also the Slurm array
//! task), `gather` moves a Slurm campaign to its next stage, `report` rewrites the report,
//! `archive` copies the record without what the campaign can make again (to resume from).
//! `tilth calibrate CAMPAIGN.toml` without a sub-command is `tilth calibrate run CAMPAIGN.toml`
//! (SPEC §1 item 3). `run` and `gather` hold the campaign directory's lock (`campaign.lock`);
//! `run-one` holds only its run's lock (`run.lock`), so that Slurm array tasks run at once.
//! All the work is done by `tilth_campaign`; this file parses flags and maps errors to exit
//! codes (2 for bad input).

use anyhow::Context;
use std::path::{Path, PathBuf};
use tilth_campaign::{
    AdvanceOptions, Campaign, CampaignError, Executor, LocalExecutor, Outcome, RunState,
    SlurmExecutor,
};

#[derive(clap::Args)]
#[command(
    args_conflicts_with_subcommands = true,
    arg_required_else_help = true,
    after_help = "`tilth calibrate CAMPAIGN.toml [OPTIONS]` is `tilth calibrate run CAMPAIGN.toml [OPTIONS]`."
)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    command: Option<CalibrateCommand>,
    /// Campaign file (TOML), or a campaign directory to resume: the same as
    /// `tilth calibrate run CAMPAIGN`.
    campaign: Option<PathBuf>,
    #[command(flatten)]
    run: RunOpts,
}

#[derive(clap::Subcommand)]
enum CalibrateCommand {
    /// Run a campaign (or resume it): screening, response surface, verification, report.
    Run(RunArgs),
    /// Print the stages, the runs and a cost estimate; --dry-run also writes the screening runs.
    ///
    /// Cost per run = particle-steps per run / particle-steps per second of one run; the
    /// campaign's time divides by the runs at a time (executor.parallel). The speed is the first
    /// of: --speed; the median particle_steps_per_s of the finished runs already in the campaign
    /// directory (measured: same scenario, machine and threads); [estimate] particle_steps_per_s
    /// of the campaign file; a summary.json beside the base scenario. The particle-steps per
    /// run: the median particles × steps of the campaign directory's finished runs; [estimate]
    /// particle_steps_per_run; that summary.json.
    Plan(PlanArgs),
    /// Show every stage and run of a campaign directory.
    Status(StatusArgs),
    /// Run one run now (a retry, or a Slurm array task). A finished run is left alone.
    RunOne(RunOneArgs),
    /// Analyse the finished stage and prepare (and with --submit, submit) the next job array.
    Gather(GatherArgs),
    /// Rewrite report.md / report.html from result.json.
    Report(DirArgs),
    /// Copy the campaign's record without what it can make again: no checkpoints, pictures,
    /// locks or shared bed, and only the runs that are done. Put back at the campaign's own
    /// path, the copy resumes where the campaign stopped (the bed is made again, done runs are
    /// not run again): for keeping, moving or committing a long campaign part-way.
    Archive(ArchiveArgs),
}

#[derive(clap::Args)]
struct ArchiveArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// Where the copy goes: a directory that does not exist yet (or an empty one).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Campaign file (TOML), or a campaign directory to resume.
    campaign: PathBuf,
    #[command(flatten)]
    opts: RunOpts,
}

#[derive(clap::Args)]
struct RunOpts {
    /// Campaign directory (default: next to the campaign file, `<name>-campaign`).
    #[arg(long)]
    dir: Option<PathBuf>,
    /// Stop after this many runs (the campaign resumes where it stopped).
    #[arg(long)]
    max_runs: Option<usize>,
    /// Also re-run runs that failed.
    #[arg(long)]
    retry_failed: bool,
    /// Slurm: write the job-array script and print how to submit it, without submitting.
    #[arg(long)]
    print: bool,
    /// Output format: text, or json (result.json when finished; else the stage and its runs).
    #[arg(long, default_value = "text")]
    format: String,
}

#[derive(clap::Args)]
struct PlanArgs {
    /// Campaign file (TOML).
    campaign: PathBuf,
    /// Write the campaign directory and the screening runs' scenarios, run nothing.
    #[arg(long)]
    dry_run: bool,
    /// Campaign directory: read for measured numbers, written by --dry-run (default:
    /// `<name>-campaign` next to the file).
    #[arg(long)]
    dir: Option<PathBuf>,
    /// Measured speed of one run, particle-steps per second (e.g. from `tilth bench` or an
    /// earlier run's summary.json); used before every other source.
    #[arg(long, value_name = "PARTICLE_STEPS_PER_S")]
    speed: Option<f64>,
}

#[derive(clap::Args)]
struct StatusArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// Output format: text or json.
    #[arg(long, default_value = "text")]
    format: String,
}

#[derive(clap::Args)]
struct RunOneArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// 1-based index of the run in its stage (`$SLURM_ARRAY_TASK_ID`).
    #[arg(long)]
    index: usize,
    /// Stage: screening, rsm, verify, refine1-rsm, … (default: the stage the campaign is at).
    #[arg(long)]
    stage: Option<String>,
    /// Run it even if it has a valid summary.
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct GatherArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// Submit the next stage's job array with sbatch (otherwise only write it).
    #[arg(long)]
    submit: bool,
    /// Output format: text or json.
    #[arg(long, default_value = "text")]
    format: String,
}

#[derive(clap::Args)]
struct DirArgs {
    /// Campaign directory.
    dir: PathBuf,
}

/// Map a campaign error: input errors exit with code 2.
fn map(e: CampaignError) -> anyhow::Error {
    if e.is_input() {
        crate::error::input(e.to_string())
    } else {
        anyhow::Error::new(e)
    }
}

fn default_dir(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "campaign".into());
    file.parent()
        .unwrap_or(Path::new("."))
        .join(format!("{stem}-campaign"))
}

fn open_or_create(path: &Path, dir: Option<&PathBuf>) -> anyhow::Result<Campaign> {
    if path.is_dir() {
        return Campaign::open(path).map_err(map);
    }
    let dir = dir.cloned().unwrap_or_else(|| default_dir(path));
    Campaign::create(path, &dir).map_err(map)
}

fn exe() -> anyhow::Result<PathBuf> {
    std::env::current_exe().context("cannot find the path of the running tilth")
}

fn slurm(c: &Campaign, submit: bool) -> anyhow::Result<SlurmExecutor> {
    let dir = std::fs::canonicalize(&c.dir).with_context(|| format!("{}", c.dir.display()))?;
    Ok(SlurmExecutor {
        spec: c.cfg.executor.clone(),
        name: c.cfg.name.clone(),
        campaign_dir: dir,
        exe: exe()?,
        submit,
    })
}

fn check_format(f: &str) -> anyhow::Result<bool> {
    match f {
        "text" => Ok(false),
        "json" => Ok(true),
        _ => Err(crate::error::input(format!(
            "--format = `{f}` is invalid: text or json"
        ))),
    }
}

/// Print an outcome; a failure is an error (exit 1) that names each run, its log and the retry.
fn report_outcome(c: &Campaign, o: Outcome, json: bool) -> anyhow::Result<()> {
    if json {
        let v = match &o {
            Outcome::Finished(r) => serde_json::to_value(r)?,
            Outcome::Waiting {
                stage,
                pending,
                message,
            } => serde_json::json!({
                "status": "waiting", "stage": stage, "pending": pending, "message": message
            }),
            Outcome::Failed { stage, failed } => serde_json::json!({
                "status": "failed", "stage": stage,
                "failed": failed.iter().map(|f| serde_json::json!({
                    "name": f.name, "reason": f.reason, "log": f.log
                })).collect::<Vec<_>>()
            }),
        };
        println!("{}", serde_json::to_string_pretty(&v)?);
        if let Outcome::Failed { stage, failed } = &o {
            anyhow::bail!("{} run(s) of stage `{stage}` failed", failed.len());
        }
        return Ok(());
    }
    match o {
        Outcome::Finished(r) => {
            println!("{}", r.conclusion);
            println!(
                "Report: {}, {}; numbers: {}",
                c.dir.join("report.md").display(),
                c.dir.join("report.html").display(),
                c.dir.join("result.json").display()
            );
            Ok(())
        }
        Outcome::Waiting {
            stage,
            pending,
            message,
        } => {
            println!(
                "stage `{stage}`: {} runs not done; {message}",
                pending.len()
            );
            Ok(())
        }
        Outcome::Failed { stage, failed } => {
            let mut m = format!("{} run(s) of stage `{stage}` failed:\n", failed.len());
            for f in &failed {
                let idx = f
                    .name
                    .rsplit('-')
                    .next()
                    .and_then(|s| s.parse::<usize>().ok())
                    .unwrap_or(0);
                m += &format!(
                    "  {}: {}\n    log: {}\n    retry: tilth calibrate run-one {} --stage {stage} --index {idx}\n",
                    f.name,
                    f.reason,
                    f.log.display(),
                    c.dir.display()
                );
            }
            m += "or re-run all failed runs with `tilth calibrate run DIR --retry-failed`";
            anyhow::bail!(m)
        }
    }
}

/// `tilth calibrate run` (and `tilth calibrate CAMPAIGN`).
fn run_cmd(campaign: &Path, a: &RunOpts) -> anyhow::Result<()> {
    let json = check_format(&a.format)?;
    // every run's scenario, the response and the target, before anything is written or run
    crate::calibrate_check::preflight(campaign)?;
    let c = open_or_create(campaign, a.dir.as_ref())?;
    let _lock = c.lock("tilth calibrate run").map_err(map)?;
    let opts = AdvanceOptions {
        max_runs: a.max_runs,
        retry_failed: a.retry_failed,
    };
    let o = if c.cfg.executor.kind == "slurm" {
        let mut ex = slurm(&c, !a.print)?;
        c.advance(Some(&mut ex as &mut dyn Executor), &opts)
    } else {
        let mut ex = LocalExecutor::from_spec(&c.cfg.executor, exe()?);
        c.advance(Some(&mut ex as &mut dyn Executor), &opts)
    }
    .map_err(map)?;
    report_outcome(&c, o, json)
}

/// Entry point of `tilth calibrate`.
pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let Some(command) = args.command else {
        return match &args.campaign {
            Some(campaign) => run_cmd(campaign, &args.run),
            None => Err(crate::error::input(
                "tilth calibrate: give a campaign file (`tilth calibrate CAMPAIGN.toml`) or a \
                 sub-command (see `tilth calibrate --help`)",
            )),
        };
    };
    match command {
        CalibrateCommand::Run(a) => run_cmd(&a.campaign, &a.opts),
        CalibrateCommand::Plan(a) => {
            let cfg = tilth_campaign::CampaignConfig::load(&a.campaign).map_err(map)?;
            crate::calibrate_check::preflight(&a.campaign)?;
            if let Some(v) = a.speed {
                if !(v.is_finite() && v > 0.0) {
                    return Err(crate::error::input(format!(
                        "--speed = {v} is invalid: particle-steps per second, a finite number > 0"
                    )));
                }
            }
            let dir = a.dir.clone().unwrap_or_else(|| default_dir(&a.campaign));
            let inputs = tilth_campaign::plan::CostInputs {
                speed: a.speed,
                campaign_dir: Some(dir.clone()),
            };
            let text =
                tilth_campaign::plan::plan_text_with(&cfg, &a.campaign, &inputs).map_err(map)?;
            if a.dry_run {
                let c = Campaign::create(&a.campaign, &dir).map_err(map)?;
                let _lock = c.lock("tilth calibrate plan --dry-run").map_err(map)?;
                let (_, plan) = c.screening_plan().map_err(map)?;
                c.prepare(&plan).map_err(map)?;
                print!("{text}");
                println!(
                    "\nDry run: wrote {} screening scenarios under {}",
                    plan.runs.len(),
                    c.dir.join("runs").display()
                );
            } else {
                print!("{text}");
            }
            Ok(())
        }
        CalibrateCommand::Status(a) => {
            let c = Campaign::open(&a.dir).map_err(map)?;
            let stages = c.status().map_err(map)?;
            match a.format.as_str() {
                "json" => {
                    let v: Vec<serde_json::Value> = stages
                        .iter()
                        .map(|(p, s)| {
                            serde_json::json!({
                                "stage": p.name,
                                "runs": p.runs.iter().zip(s).map(|(r, st)| match st {
                                    RunState::Pending => serde_json::json!({"name": r.name, "state": "pending"}),
                                    RunState::Done(y) => serde_json::json!({"name": r.name, "state": "done", "response": y}),
                                    RunState::Failed { reason, log } => serde_json::json!({"name": r.name, "state": "failed", "reason": reason, "log": log}),
                                }).collect::<Vec<_>>(),
                            })
                        })
                        .collect();
                    println!(
                        "{}",
                        serde_json::to_string_pretty(
                            &serde_json::json!({"stages": v, "result": c.result().map_err(map)?})
                        )?
                    );
                }
                "text" => {
                    for (p, s) in &stages {
                        let done = s.iter().filter(|x| matches!(x, RunState::Done(_))).count();
                        println!("{:<16} {done}/{} done", p.name, p.runs.len());
                        for (r, st) in p.runs.iter().zip(s) {
                            if let RunState::Failed { reason, log } = st {
                                println!("  FAILED {}: {reason} (log {})", r.name, log.display());
                            }
                        }
                    }
                    if let Some(h) = c.lock_holder() {
                        println!("in use by {h}");
                    }
                    if let Some(r) = c.result().map_err(map)? {
                        println!("{}", r.conclusion);
                    } else if let Some(st) = c.state() {
                        println!(
                            "last run: {} at stage `{}`: {}",
                            st.status, st.stage, st.message
                        );
                    }
                }
                f => {
                    return Err(crate::error::input(format!(
                        "--format = `{f}` is invalid: text or json"
                    )))
                }
            }
            Ok(())
        }
        CalibrateCommand::RunOne(a) => {
            let c = Campaign::open(&a.dir).map_err(map)?;
            let stage = match a.stage {
                Some(s) => s,
                None => c
                    .state()
                    .map(|s| s.stage)
                    .filter(|s| !s.is_empty())
                    .unwrap_or_else(|| "screening".into()),
            };
            let mut ex = LocalExecutor::from_spec(&c.cfg.executor, exe()?);
            if let Some(n) = std::env::var("SLURM_CPUS_PER_TASK")
                .ok()
                .and_then(|v| v.parse::<usize>().ok())
            {
                ex.threads = n.max(1);
            }
            ex.parallel = 1;
            match c.run_one(&stage, a.index, &mut ex, a.force).map_err(map)? {
                RunState::Done(y) => {
                    println!("{stage} run {}: {} = {y}", a.index, c.cfg.response);
                    Ok(())
                }
                RunState::Failed { reason, log } => anyhow::bail!(
                    "{stage} run {} failed: {reason}; log {}",
                    a.index,
                    log.display()
                ),
                RunState::Pending => anyhow::bail!("{stage} run {} did not finish", a.index),
            }
        }
        CalibrateCommand::Gather(a) => {
            let json = check_format(&a.format)?;
            let c = Campaign::open(&a.dir).map_err(map)?;
            let _lock = c.lock("tilth calibrate gather").map_err(map)?;
            let o = if c.cfg.executor.kind == "slurm" {
                let mut ex = slurm(&c, a.submit)?;
                c.advance(
                    Some(&mut ex as &mut dyn Executor),
                    &AdvanceOptions::default(),
                )
            } else {
                c.advance(None, &AdvanceOptions::default())
            }
            .map_err(map)?;
            report_outcome(&c, o, json)
        }
        CalibrateCommand::Archive(a) => {
            let c = Campaign::open(&a.dir).map_err(map)?;
            let s = tilth_campaign::archive::archive(&c, &a.out).map_err(map)?;
            println!(
                "archived {} done runs ({} files, {:.1} MB) into {}",
                s.runs_kept,
                s.files,
                s.bytes as f64 / 1e6,
                a.out.display()
            );
            if !s.runs_left_out.is_empty() {
                println!(
                    "left out (not done: they run again): {}",
                    s.runs_left_out.join(", ")
                );
            }
            Ok(())
        }
        CalibrateCommand::Report(a) => {
            let c = Campaign::open(&a.dir).map_err(map)?;
            let r = c.result().map_err(map)?.ok_or_else(|| {
                crate::error::input(format!("{} has no result.json yet: the campaign is not finished (see `tilth calibrate status`)", c.dir.display()))
            })?;
            tilth_campaign::report::write_report(&c, &r).map_err(map)?;
            println!(
                "wrote {} and {}",
                c.dir.join("report.md").display(),
                c.dir.join("report.html").display()
            );
            Ok(())
        }
    }
}
