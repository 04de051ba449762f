//! The campaign driver (SPEC §7 and §10, paper §2.3): [noise stage: replicates at the centre
//! point → σ → the screening's replicates] → [twin target: replicates at the known parameters →
//! the target and its interval] → screening runs (each design point replicated) → significant
//! factors (the others held at their middle level) → response-surface runs → quadratic model
//! and ANOVA (replicates as pure error) → candidate solutions of ŷ = target, spread over the
//! solution set → verification runs (replicated: mean and interval) → the chosen set (smallest
//! relative error of the verified mean).
//!
//! The campaign directory is the state. [`Campaign::advance`] derives every stage from the
//! campaign file and the runs' summaries on disk, runs (or submits) what is missing and stops
//! at the first stage that is not complete, so it can be killed at any moment and called again:
//! finished runs are never re-run, and the result is the same as an uninterrupted campaign's.
//!
//! Layout: `campaign.toml` (copy), `base_scenario.toml` (copy), `campaign.lock` (while a
//! command works on it, [`Campaign::lock`]), `runs/<stage>-NNN/` (`scenario.toml`,
//! `summary.json`, `log.txt`, `status.json`, the simulator's `checkpoint.json`, `run.lock`
//! while it executes), `state.json`,
//! `noise.json` (the noise stage), `screening.json` and `rsm.json` (tilth-doe analyses),
//! `result.json`, `report.md`,
//! `report.html`, `report/*.png`, and `bed/bed.json` (with `bed/log.txt`), the soil bed every
//! run loads when the campaign shares one ([`Campaign::shared_bed`]).

use crate::config::CampaignConfig;
use crate::error::{CampaignError, Result};
use crate::executor::{Dispatch, Executor, Job};
use crate::patch;
use crate::result::*;
use crate::rundir::{self, RunState};
use crate::stats;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tilth_doe::{Analysis, Design, Factor, FittedModel, ModelKind};

/// Copy of the campaign file inside the campaign directory.
pub const CAMPAIGN_FILE: &str = "campaign.toml";
/// Copy of the base scenario inside the campaign directory.
pub const BASE_FILE: &str = "base_scenario.toml";
/// The state record.
pub const STATE_FILE: &str = "state.json";
/// The screening analysis (tilth-doe JSON).
pub const SCREENING_FILE: &str = "screening.json";
/// The response-surface analysis of round 0 (tilth-doe JSON); refinements `rsm-refineN.json`.
pub const RSM_FILE: &str = "rsm.json";
/// The result.
pub const RESULT_FILE: &str = "result.json";
/// The noise stage's analysis.
pub const NOISE_FILE: &str = "noise.json";
/// Directory of the shared soil bed (and its log) inside the campaign directory.
pub const BED_DIR: &str = "bed";
/// The shared soil bed, in [`BED_DIR`].
pub const BED_FILE: &str = "bed.json";
/// Stage number of the noise stage (seeds `seeds.runs + 100000 + i − 1`).
pub const NOISE_STAGE: usize = 100;
/// Stage number of a twin target's runs.
pub const TARGET_STAGE: usize = 101;

/// One run of a stage.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// `screening-003`.
    pub name: String,
    /// 1-based index in its stage.
    pub index: usize,
    /// Coded levels of the stage's design factors.
    pub coded: Vec<f64>,
    /// Actual value of every campaign factor, file order.
    pub values: Vec<f64>,
    /// Scenario seed of the run (when the campaign sets seeds).
    pub seed: Option<i64>,
    /// (design point, replicate), 1-based, for a run of a replicated stage (None for a stage
    /// of one replicate, whose scenarios say `run i of n` as they always did).
    pub replicate: Option<(usize, usize)>,
}

/// The runs of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StagePlan {
    /// `noise`, `target`, `screening`, `rsm`, `verify`, `refine1-rsm`, `refine1-verify`, …
    pub name: String,
    /// Position in the campaign (0 screening, 1 rsm, 2 verify, 3 refine1-rsm, …; 100 the noise
    /// stage, 101 the twin target's runs); run seeds are `seeds.runs + 1000·number + index − 1`.
    pub number: usize,
    /// Runs in standard order.
    pub runs: Vec<RunSpec>,
}

/// A run that failed.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedRun {
    /// Run name.
    pub name: String,
    /// Why.
    pub reason: String,
    /// Its log file.
    pub log: PathBuf,
}

/// Where [`Campaign::advance`] stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// All stages done; the report is written.
    Finished(Box<CampaignResult>),
    /// A stage has runs that are not done: submitted to a scheduler, stopped by `max_runs`,
    /// or no executor was given. The words say which and what to do.
    Waiting {
        /// The stage.
        stage: String,
        /// Runs not done.
        pending: Vec<String>,
        /// What happened and what to do next.
        message: String,
    },
    /// Runs failed; the campaign stops at this stage until they are retried (`run-one`).
    Failed {
        /// The stage.
        stage: String,
        /// The failed runs with their logs.
        failed: Vec<FailedRun>,
    },
}

/// Options of [`Campaign::advance`].
#[derive(Debug, Clone, Default)]
pub struct AdvanceOptions {
    /// Execute at most this many runs in this call (then stop, as if killed).
    pub max_runs: Option<usize>,
    /// Also re-run failed runs.
    pub retry_failed: bool,
}

/// One run in `state.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run name.
    pub name: String,
    /// `pending`, `done` or `failed`.
    pub state: String,
    /// Response when done.
    pub response: Option<f64>,
    /// Reason when failed.
    pub reason: Option<String>,
}

/// One stage in `state.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// Stage name.
    pub name: String,
    /// Its runs.
    pub runs: Vec<RunRecord>,
}

/// `state.json`: what the last call of [`Campaign::advance`] found (a record for people and
/// for `status`; the driver itself re-derives everything from the run directories).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StateRecord {
    /// `running`, `waiting`, `failed`, `error` or `finished`.
    pub status: String,
    /// The stage it stopped at (or the last one).
    pub stage: String,
    /// Words.
    pub message: String,
    /// The stages seen so far.
    pub stages: Vec<StageRecord>,
}

/// An opened campaign directory.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The campaign directory.
    pub dir: PathBuf,
    /// The validated campaign file.
    pub cfg: CampaignConfig,
    base: toml::Value,
}

type Step<T> = std::result::Result<T, Outcome>;

/// What one pass over the stages carries along.
struct Ctx<'e> {
    exec: Option<&'e mut dyn Executor>,
    budget: Option<usize>,
    opts: AdvanceOptions,
    record: StateRecord,
    /// Every stage plan met, in order.
    plans: Vec<StagePlan>,
    /// Write analyses, result and report (false: only look).
    write: bool,
}

impl<'e> Ctx<'e> {
    fn new(exec: Option<&'e mut dyn Executor>, opts: &AdvanceOptions, write: bool) -> Self {
        Ctx {
            exec,
            budget: opts.max_runs,
            opts: opts.clone(),
            record: StateRecord {
                status: "running".into(),
                ..Default::default()
            },
            plans: Vec::new(),
            write,
        }
    }
}

impl Campaign {
    /// Create the campaign directory `dir` from `campaign_file` (copying it and its base
    /// scenario), or re-open it when it already holds the same campaign; a different campaign
    /// file or base scenario there is refused.
    pub fn create(campaign_file: &Path, dir: &Path) -> Result<Campaign> {
        let text =
            std::fs::read_to_string(campaign_file).map_err(CampaignError::io(campaign_file))?;
        let cfg = CampaignConfig::from_toml_str(&text, campaign_file)?;
        let (base_text, base_path) = crate::check::read_base(&cfg, campaign_file)?;
        Self::check_base(&cfg, &base_text, &base_path)?;
        for (name, new) in [(CAMPAIGN_FILE, &text), (BASE_FILE, &base_text)] {
            let p = dir.join(name);
            if let Ok(old) = std::fs::read_to_string(&p) {
                if &old != new {
                    return Err(CampaignError::Conflict(format!(
                        "{} holds a different {}; a campaign directory belongs to one campaign: \
                         choose a new directory or restore the original file",
                        dir.display(),
                        if name == CAMPAIGN_FILE {
                            "campaign file"
                        } else {
                            "base scenario"
                        }
                    )));
                }
            }
        }
        std::fs::create_dir_all(dir.join("runs")).map_err(CampaignError::io(dir))?;
        for (name, new) in [(CAMPAIGN_FILE, &text), (BASE_FILE, &base_text)] {
            let p = dir.join(name);
            if !p.exists() {
                tilth_doe::write_atomic(&p, new.as_bytes()).map_err(CampaignError::io(&p))?;
            }
        }
        Self::open(dir)
    }

    /// Open an existing campaign directory.
    pub fn open(dir: &Path) -> Result<Campaign> {
        let cfg_path = dir.join(CAMPAIGN_FILE);
        if !cfg_path.exists() {
            return Err(CampaignError::invalid(
                "campaign directory",
                dir.display(),
                format!("has no {CAMPAIGN_FILE}; start the campaign with `tilth calibrate run CAMPAIGN.toml --dir DIR`"),
            ));
        }
        let cfg = CampaignConfig::load(&cfg_path)?;
        let base_path = dir.join(BASE_FILE);
        let base_text =
            std::fs::read_to_string(&base_path).map_err(CampaignError::io(&base_path))?;
        let base = Self::check_base(&cfg, &base_text, &base_path)?;
        let c = Campaign {
            dir: dir.to_path_buf(),
            cfg,
            base,
        };
        // `shared_bed.mode = "on"` that cannot be honoured is an input error, found now.
        c.shared_bed()?;
        Ok(c)
    }

    /// The bed file every run loads when the campaign shares one soil bed (see
    /// [`crate::config::SharedBedSpec`]): `bed/bed.json` of the campaign directory, absolute,
    /// since each run executes in its own directory. `None` when every run makes its own.
    pub fn shared_bed(&self) -> Result<Option<PathBuf>> {
        let mode = self.cfg.shared_bed.mode.as_str();
        if mode == "off" {
            return Ok(None);
        }
        match (self.shared_bed_obstacle(mode == "on"), mode) {
            (None, _) => {
                let dir = std::path::absolute(&self.dir).map_err(CampaignError::io(&self.dir))?;
                Ok(Some(dir.join(BED_DIR).join(BED_FILE)))
            }
            (Some(why), "on") => Err(CampaignError::invalid(
                "shared_bed.mode",
                "on",
                format!("the bed cannot be shared: {why}; set mode = \"off\" or \"auto\""),
            )),
            (Some(_), _) => Ok(None),
        }
    }

    /// Why one bed cannot serve every run, or `None` when it can.
    fn shared_bed_obstacle(&self, on: bool) -> Option<String> {
        let Some(bed) = self.base.get("bed") else {
            return Some("the base scenario has no [bed]".into());
        };
        if bed.get("file").is_some() {
            return Some("the base scenario already loads its bed (bed.file)".into());
        }
        if let Some(f) = self.cfg.factors.iter().find(|f| {
            f.path.starts_with("bed.") || f.path.starts_with("bin.") || f.path.ends_with(".density")
        }) {
            return Some(format!(
                "factor {} ({}) changes the bed, so each run must make its own",
                f.name, f.path
            ));
        }
        if !on && self.cfg.executor.kind != "local" {
            return Some(format!(
                "the executor is {} (mode = \"on\" makes the bed on this machine before the first \
                 job array is submitted)",
                self.cfg.executor.kind
            ));
        }
        None
    }

    /// Make the shared bed if it is missing (`None`), or say why not (`Some(outcome)`).
    fn ensure_shared_bed(&self, ctx: &mut Ctx<'_>) -> Result<Option<Outcome>> {
        let Some(file) = self.shared_bed()? else {
            return Ok(None);
        };
        if file.is_file() || !ctx.write {
            return Ok(None);
        }
        let pending = || vec![BED_DIR.to_string()];
        let Some(ex) = ctx.exec.as_deref() else {
            return Ok(Some(Outcome::Waiting {
                stage: BED_DIR.into(),
                pending: pending(),
                message: format!(
                    "the shared soil bed {} is not made yet; `tilth calibrate run` makes it",
                    file.display()
                ),
            }));
        };
        let Some((exe, threads)) = ex.tilth() else {
            return Err(CampaignError::invalid(
                "shared_bed.mode",
                &self.cfg.shared_bed.mode,
                "this executor does not run tilth, so it cannot make the shared bed; set mode = \"off\"",
            ));
        };
        let dir = file.parent().expect("bed/bed.json").to_path_buf();
        std::fs::create_dir_all(&dir).map_err(CampaignError::io(&dir))?;
        let log_path = dir.join(rundir::LOG);
        let log = std::fs::File::create(&log_path).map_err(CampaignError::io(&log_path))?;
        let err = log.try_clone().map_err(CampaignError::io(&log_path))?;
        let scenario = file
            .parent()
            .and_then(Path::parent)
            .expect("campaign directory")
            .join(BASE_FILE);
        let argv: Vec<String> = self
            .cfg
            .shared_bed
            .command
            .iter()
            .map(|a| {
                a.replace("{exe}", &exe.to_string_lossy())
                    .replace("{scenario}", &scenario.to_string_lossy())
                    .replace("{file}", &file.to_string_lossy())
                    .replace("{threads}", &threads.to_string())
            })
            .collect();
        let status = std::process::Command::new(&argv[0])
            .args(&argv[1..])
            .current_dir(&dir)
            .env("TILTH_THREADS", threads.to_string())
            .env("RAYON_NUM_THREADS", threads.to_string())
            .stdin(std::process::Stdio::null())
            .stdout(log)
            .stderr(err)
            .status();
        let reason = match status {
            Ok(s) if s.success() && file.is_file() => return Ok(None),
            Ok(s) if s.success() => format!(
                "`{}` exited with 0 but wrote no {}",
                argv.join(" "),
                file.display()
            ),
            Ok(s) => format!("`{}` failed ({s})", argv.join(" ")),
            Err(e) => format!("cannot start `{}`: {e}", argv[0]),
        };
        Ok(Some(Outcome::Failed {
            stage: BED_DIR.into(),
            failed: vec![FailedRun {
                name: BED_DIR.into(),
                reason: format!(
                    "the shared soil bed was not made: {reason}; `tilth calibrate run` tries again"
                ),
                log: log_path,
            }],
        }))
    }

    /// Parse the base scenario and check that every factor path and the seed path exist there.
    pub(crate) fn check_base(cfg: &CampaignConfig, text: &str, path: &Path) -> Result<toml::Value> {
        let base: toml::Value = toml::from_str(text).map_err(|e| CampaignError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        for (i, f) in cfg.factors.iter().enumerate() {
            patch::get_number(&base, &f.path).map_err(|e| {
                CampaignError::invalid(
                    format!("factors[{i}].path"),
                    &f.path,
                    format!("not a number of the base scenario: {e}"),
                )
            })?;
        }
        // Files the scenario names are opened by the simulator inside the run directory
        // (`runs/NAME/` is its working directory), where a relative path does not lead to them.
        let mut files: Vec<(String, String)> = Vec::new();
        if let Some(f) = base
            .get("bed")
            .and_then(|b| b.get("file"))
            .and_then(toml::Value::as_str)
        {
            files.push(("bed.file".into(), f.to_string()));
        }
        if let Some(f) = base.get("particles_file").and_then(toml::Value::as_str) {
            files.push(("particles_file".into(), f.to_string()));
        }
        if let Some(tools) = base.get("tools").and_then(toml::Value::as_array) {
            for (i, t) in tools.iter().enumerate() {
                if let Some(f) = t.get("file").and_then(toml::Value::as_str) {
                    files.push((format!("tools[{i}].file"), f.to_string()));
                }
            }
        }
        for (field, f) in files {
            if Path::new(&f).is_relative() {
                return Err(CampaignError::invalid(
                    format!("base_scenario {field}"),
                    &f,
                    "an absolute path: each run executes in its own directory runs/NAME/, where a \
                     relative path would not be found",
                ));
            }
        }
        if !cfg.seeds.seed_path.is_empty() {
            let mut copy = base.clone();
            patch::set_integer(&mut copy, &cfg.seeds.seed_path, 0).map_err(|e| {
                CampaignError::invalid(
                    "seeds.seed_path",
                    &cfg.seeds.seed_path,
                    format!("must name an integer of the base scenario (or be \"\" to keep its seed): {e}"),
                )
            })?;
        }
        Ok(base)
    }

    /// Take the campaign directory's lock (`campaign.lock`, see [`crate::lock`]) for `command`
    /// (words, e.g. `tilth calibrate run`): held by the commands that advance the campaign, so
    /// that two of them never work on one directory at once. Released when dropped.
    pub fn lock(&self, command: &str) -> Result<crate::lock::Lock> {
        crate::lock::acquire(
            &self.dir.join(crate::lock::CAMPAIGN_LOCK),
            &format!(
                "campaign directory {}",
                std::path::absolute(&self.dir)
                    .unwrap_or_else(|_| self.dir.clone())
                    .display()
            ),
            command,
        )
    }

    /// Who holds the campaign lock now (for `status`), if anyone.
    pub fn lock_holder(&self) -> Option<crate::lock::Holder> {
        crate::lock::holder(&self.dir.join(crate::lock::CAMPAIGN_LOCK))
    }

    /// The run directory of `name`.
    pub fn run_dir(&self, name: &str) -> PathBuf {
        self.dir.join("runs").join(name)
    }

    /// The scenario text of a run: the base scenario with the factor values and the seed set,
    /// preceded by comments that say what it is.
    pub fn scenario_text(&self, stage: &str, run: &RunSpec, n_runs: usize) -> Result<String> {
        let mut doc = self.base.clone();
        let place = match run.replicate {
            None => format!("{} of {n_runs}", run.index),
            Some((point, rep)) => format!("design point {point}, replicate {rep}"),
        };
        let mut head = format!(
            "# tilth calibrate: campaign `{}`, run `{}` (stage {stage}, {place}).\n\
             # The base scenario with these values set; written by the campaign, do not edit.\n",
            self.cfg.name, run.name
        );
        for (f, &v) in self.cfg.factors.iter().zip(&run.values) {
            patch::set_number(&mut doc, &f.path, v)?;
            head += &format!("# {} = {v} ({})\n", f.name, f.path);
        }
        if let Some(s) = run.seed {
            patch::set_integer(&mut doc, &self.cfg.seeds.seed_path, s)?;
            head += &format!("# {} = {s}\n", self.cfg.seeds.seed_path);
        }
        if let Some(bed) = self.shared_bed()? {
            let file = bed.to_string_lossy().into_owned();
            if let Some(t) = doc.get_mut("bed").and_then(toml::Value::as_table_mut) {
                t.insert("file".into(), toml::Value::String(file.clone()));
            }
            head += &format!("# bed.file = {file} (the campaign's shared soil bed)\n");
        }
        let body = toml::to_string(&doc)
            .map_err(|e| CampaignError::invalid("base_scenario", "(document)", e.to_string()))?;
        Ok(format!("{head}\n{body}"))
    }

    fn seed(&self, stage_number: usize, index: usize) -> Option<i64> {
        (!self.cfg.seeds.seed_path.is_empty())
            .then(|| (self.cfg.seeds.runs + 1000 * stage_number as u64 + index as u64 - 1) as i64)
    }

    /// A stage plan from a design over `factors` (a subset of the campaign's, by name); the
    /// other campaign factors are held at their middle level. `replicates`: None for a stage
    /// of one replicate; Some(r) for `design` replicated r times in blocks
    /// ([`Design::replicated`]), its runs labelled with their design point and replicate.
    fn plan_from_design(
        &self,
        name: &str,
        number: usize,
        design: &Design,
        replicates: Option<usize>,
    ) -> StagePlan {
        let k = design.factors.len();
        let points = design.n_runs() / replicates.unwrap_or(1).max(1);
        let runs = (0..design.n_runs())
            .map(|i| {
                let values = stats::run_values(&self.cfg.factors, design, i);
                RunSpec {
                    name: format!("{name}-{:03}", i + 1),
                    index: i + 1,
                    coded: design.row(i)[..k].to_vec(),
                    values,
                    seed: self.seed(number, i + 1),
                    replicate: replicates.map(|_| (i % points + 1, i / points + 1)),
                }
            })
            .collect();
        StagePlan {
            name: name.to_string(),
            number,
            runs,
        }
    }

    /// The screening design and its stage plan as far as the campaign file says: with
    /// `screening.replicates`, or — when the noise stage chooses the replicates — the first
    /// replicate (whose runs are the first ones of every later choice).
    pub fn screening_plan(&self) -> Result<(Design, StagePlan)> {
        self.screening_plan_with(self.cfg.screening.replicates)
    }

    /// Whether the screening's runs are labelled as replicates (their number may exceed 1).
    fn screening_replicated(&self) -> bool {
        self.cfg.screening.replicates > 1 || self.cfg.noise.detectable_effect.is_some()
    }

    /// The screening design replicated `r` times and its stage plan.
    pub fn screening_plan_with(&self, r: usize) -> Result<(Design, StagePlan)> {
        let d = stats::screening_design(&self.cfg.doe_factors(), self.cfg.screening.runs)?
            .replicated(r);
        let label = self.screening_replicated().then_some(r);
        let p = self.plan_from_design("screening", 0, &d, label);
        Ok((d, p))
    }

    /// The noise stage: `noise.replicates` runs at the centre point (None without one).
    pub fn noise_plan(&self) -> Option<StagePlan> {
        let n = self.cfg.noise.replicates;
        (n > 0).then(|| self.point_plan("noise", NOISE_STAGE, None, n))
    }

    /// The twin target's runs at the known parameters (None for other targets).
    pub fn target_plan(&self) -> Option<StagePlan> {
        let values = self.cfg.target.twin_values(&self.cfg.factors)?;
        let n = match &self.cfg.target {
            crate::target::TargetSpec::Twin { replicates, .. } => *replicates,
            _ => 0,
        };
        Some(self.point_plan("target", TARGET_STAGE, Some(values), n))
    }

    /// `n` runs of stage `name` at one point: `values` (every campaign factor), or the centre.
    fn point_plan(
        &self,
        name: &str,
        number: usize,
        values: Option<Vec<f64>>,
        n: usize,
    ) -> StagePlan {
        let factors = &self.cfg.factors;
        let values =
            values.unwrap_or_else(|| factors.iter().map(|f| 0.5 * (f.low + f.high)).collect());
        let coded: Vec<f64> = factors
            .iter()
            .zip(&values)
            .map(|(f, v)| (v - 0.5 * (f.low + f.high)) / (0.5 * (f.high - f.low)))
            .collect();
        StagePlan {
            name: name.into(),
            number,
            runs: (1..=n)
                .map(|i| RunSpec {
                    name: format!("{name}-{i:03}"),
                    index: i,
                    coded: coded.clone(),
                    values: values.clone(),
                    seed: self.seed(number, i),
                    replicate: None,
                })
                .collect(),
        }
    }

    /// Write the scenarios of a stage's runs (those not yet written).
    pub fn prepare(&self, plan: &StagePlan) -> Result<()> {
        for r in &plan.runs {
            let text = self.scenario_text(&plan.name, r, plan.runs.len())?;
            rundir::write_scenario(&self.run_dir(&r.name), &text)?;
        }
        Ok(())
    }

    /// The states of a stage's runs.
    pub fn states(&self, plan: &StagePlan) -> Vec<RunState> {
        plan.runs
            .iter()
            .map(|r| rundir::run_state(&self.run_dir(&r.name), &self.cfg.response))
            .collect()
    }

    fn record_stage(plan: &StagePlan, states: &[RunState]) -> StageRecord {
        StageRecord {
            name: plan.name.clone(),
            runs: plan
                .runs
                .iter()
                .zip(states)
                .map(|(r, s)| {
                    let (state, response, reason) = match s {
                        RunState::Pending => ("pending", None, None),
                        RunState::Done(y) => ("done", Some(*y), None),
                        RunState::Failed { reason, .. } => ("failed", None, Some(reason.clone())),
                    };
                    RunRecord {
                        name: r.name.clone(),
                        state: state.into(),
                        response,
                        reason,
                    }
                })
                .collect(),
        }
    }

    /// Bring a stage to completion as far as the executor and the budget allow.
    fn complete(&self, plan: &StagePlan, ctx: &mut Ctx<'_>) -> Result<Step<Vec<f64>>> {
        ctx.plans.push(plan.clone());
        // Only a call that may write prepares the scenarios: `known_plans` (used by `status`
        // and by `run-one`, which writes its own run's scenario under its lock) leaves the
        // run directories alone, so that concurrent array tasks never touch each other's.
        if ctx.write {
            self.prepare(plan)?;
        }
        let mut states = self.states(plan);
        let todo: Vec<Job> = plan
            .runs
            .iter()
            .zip(&states)
            .filter(|(_, s)| {
                matches!(s, RunState::Pending)
                    || (ctx.opts.retry_failed && matches!(s, RunState::Failed { .. }))
            })
            .map(|(r, _)| Job {
                name: r.name.clone(),
                index: r.index,
                dir: self.run_dir(&r.name),
            })
            .collect();
        let mut submitted = None;
        // Runs that another process is executing now (their run.lock is held): left to it.
        let mut busy: Vec<String> = Vec::new();
        if !todo.is_empty() {
            if let Some(ex) = ctx.exec.as_deref_mut() {
                let mut todo = todo;
                // Executed here: hold each run's lock while it executes, and leave alone the
                // runs another process holds (or finished since the states were read).
                let mut locks = Vec::new();
                if ex.runs_here() {
                    let mut mine = Vec::new();
                    for job in todo {
                        if ctx.budget.is_some_and(|b| mine.len() >= b) {
                            break;
                        }
                        match rundir::lock(&job.dir, "tilth calibrate run") {
                            Ok(l) => {
                                let st = rundir::run_state(&job.dir, &self.cfg.response);
                                let wanted = matches!(st, RunState::Pending)
                                    || (ctx.opts.retry_failed
                                        && matches!(st, RunState::Failed { .. }));
                                if wanted {
                                    locks.push(l);
                                    mine.push(job);
                                }
                            }
                            Err(CampaignError::Locked { .. }) => busy.push(job.name.clone()),
                            Err(e) => return Err(e),
                        }
                    }
                    todo = mine;
                }
                let take = ctx.budget.map_or(todo.len(), |b| b.min(todo.len()));
                if take > 0 {
                    if let Some(b) = ctx.budget.as_mut() {
                        *b -= take;
                    }
                    if let Dispatch::Submitted(msg) = ex.execute(&plan.name, &todo[..take])? {
                        submitted = Some(msg);
                    }
                }
                drop(locks);
                states = self.states(plan);
            }
        }
        ctx.record.stages.push(Self::record_stage(plan, &states));
        ctx.record.stage = plan.name.clone();
        let failed: Vec<FailedRun> = plan
            .runs
            .iter()
            .zip(&states)
            .filter_map(|(r, s)| match s {
                RunState::Failed { reason, log } => Some(FailedRun {
                    name: r.name.clone(),
                    reason: reason.clone(),
                    log: log.clone(),
                }),
                _ => None,
            })
            .collect();
        let pending: Vec<String> = plan
            .runs
            .iter()
            .zip(&states)
            .filter(|(_, s)| matches!(s, RunState::Pending))
            .map(|(r, _)| r.name.clone())
            .collect();
        if let Some(message) = submitted {
            return Ok(Err(Outcome::Waiting {
                stage: plan.name.clone(),
                pending,
                message,
            }));
        }
        if !failed.is_empty() {
            return Ok(Err(Outcome::Failed {
                stage: plan.name.clone(),
                failed,
            }));
        }
        if !pending.is_empty() {
            let running_elsewhere: Vec<&String> =
                busy.iter().filter(|b| pending.contains(b)).collect();
            let message = if !running_elsewhere.is_empty() {
                format!(
                    "{} runs of stage `{}` are being executed by another process (their run.lock \
                     is held: {}); run this command again when they have finished",
                    running_elsewhere.len(),
                    plan.name,
                    running_elsewhere
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            } else if ctx.exec.is_none() {
                format!(
                    "{} runs of stage `{}` are not done yet",
                    pending.len(),
                    plan.name
                )
            } else {
                format!(
                    "stopped after the run limit with {} runs of stage `{}` still to run",
                    pending.len(),
                    plan.name
                )
            };
            return Ok(Err(Outcome::Waiting {
                stage: plan.name.clone(),
                pending,
                message,
            }));
        }
        Ok(Ok(states
            .iter()
            .map(|s| match s {
                RunState::Done(y) => *y,
                _ => unreachable!("all runs are done"),
            })
            .collect()))
    }

    fn write_json<T: Serialize>(&self, name: &str, value: &T) -> Result<()> {
        let path = self.dir.join(name);
        let mut text = serde_json::to_string_pretty(value)
            .map_err(|e| CampaignError::invalid(name, "(json)", e.to_string()))?;
        text.push('\n');
        tilth_doe::write_atomic(&path, text.as_bytes()).map_err(CampaignError::io(&path))
    }

    fn save_state(&self, record: &mut StateRecord, outcome: &Outcome) -> Result<()> {
        let (status, message) = match outcome {
            Outcome::Finished(r) => ("finished", r.conclusion.clone()),
            Outcome::Waiting { message, .. } => ("waiting", message.clone()),
            Outcome::Failed { failed, .. } => (
                "failed",
                failed
                    .iter()
                    .map(|f| format!("{}: {} (log {})", f.name, f.reason, f.log.display()))
                    .collect::<Vec<_>>()
                    .join("; "),
            ),
        };
        record.status = status.into();
        record.message = message;
        self.write_json(STATE_FILE, record)
    }

    /// Advance the campaign as far as possible: run (with `exec`) or just inspect (`None`) the
    /// stages in order; analyse each completed stage; write the result and the report when all
    /// are done. See the module docs.
    pub fn advance(
        &self,
        exec: Option<&mut dyn Executor>,
        opts: &AdvanceOptions,
    ) -> Result<Outcome> {
        let mut ctx = Ctx::new(exec, opts, true);
        let outcome = match self.drive(&mut ctx) {
            Ok(Ok(r)) => Outcome::Finished(Box::new(r)),
            Ok(Err(o)) => o,
            Err(e) => {
                ctx.record.status = "error".into();
                ctx.record.message = e.to_string();
                let _ = self.write_json(STATE_FILE, &ctx.record);
                return Err(e);
            }
        };
        self.save_state(&mut ctx.record, &outcome)?;
        Ok(outcome)
    }

    fn drive(&self, ctx: &mut Ctx<'_>) -> Result<Step<CampaignResult>> {
        // Stage 0: the shared soil bed, made once.
        if let Some(o) = self.ensure_shared_bed(ctx)? {
            return Ok(Err(o));
        }
        // The noise stage: replicates at the centre point, σ, the screening's replicates.
        let noise = match self.noise_plan() {
            Some(plan) => {
                let y = match self.complete(&plan, ctx)? {
                    Ok(y) => y,
                    Err(o) => return Ok(Err(o)),
                };
                let n = crate::noise::analyse(&self.cfg, self.run_results(&plan, &y))?;
                if ctx.write {
                    self.write_json(NOISE_FILE, &n)?;
                }
                Some(n)
            }
            None => None,
        };
        // The target: given, or the mean of the twin runs at the known parameters.
        let target = match self.target_plan() {
            Some(plan) => {
                let y = match self.complete(&plan, ctx)? {
                    Ok(y) => y,
                    Err(o) => return Ok(Err(o)),
                };
                self.resolve_target(self.run_results(&plan, &y))?
            }
            None => self.resolve_target(Vec::new())?,
        };
        // Stage 1: screening, each run replicated as the noise stage chose.
        let r = noise
            .as_ref()
            .map_or(self.cfg.screening.replicates, |n| n.replicates);
        let (design, plan) = self.screening_plan_with(r)?;
        let y = match self.complete(&plan, ctx)? {
            Ok(y) => y,
            Err(o) => return Ok(Err(o)),
        };
        let screening = self.analyse_screening(&design, &plan, y, r, ctx.write)?;
        // Stage 2…: response-surface rounds with their verifications.
        let mut rounds: Vec<SurfaceRound> = Vec::new();
        let mut ranges: Vec<Factor> = screening
            .surface_factors
            .iter()
            .map(|n| {
                self.cfg.doe_factors()[self.cfg.factor_index(n).expect("known factor")].clone()
            })
            .collect();
        let mut unreachable: Option<String> = None;
        let t = target.mean;
        for round in 0..=self.cfg.refinement_rounds {
            match self.surface_round(round, &ranges, &target, noise.as_ref(), ctx)? {
                Ok(r) => rounds.push(r),
                Err(o) => return Ok(Err(o)),
            }
            let r = rounds.last().expect("pushed");
            let (lo, hi) = r.reachable.unwrap_or((f64::NAN, f64::NAN));
            let outside = t < lo || t > hi;
            if r.candidates.is_empty() || outside {
                let unit = &self.cfg.response_unit;
                let nearest = match r.candidates.first() {
                    Some(c) => format!(
                        "the reachable set nearest it (run {}) was verified instead: {} = {:.6} {unit}, a relative \
                         error of {:.2} %",
                        c.run,
                        self.cfg.response,
                        c.verified,
                        100.0 * c.relative_error
                    ),
                    None => "no candidate could be verified".into(),
                };
                unreachable = Some(format!(
                    "The target {} {unit} lies outside the range [{lo:.6}, {hi:.6}] that the fitted model reaches over \
                     the factor ranges; {nearest}. Next step: widen the ranges of the factors (or check the target \
                     and the response key) and run a new campaign.",
                    crate::report::target_value_text(Some(&target.kind), t)
                ));
                break;
            }
            let best = best_candidate(&rounds).expect("candidates exist");
            if best.1.relative_error <= self.cfg.tolerance || round == self.cfg.refinement_rounds {
                break;
            }
            ranges = refine_ranges(&ranges, &best.1.actual, &self.cfg.doe_factors());
        }
        let result = self.conclude(screening, rounds, unreachable, noise, target);
        if ctx.write {
            self.write_json(RESULT_FILE, &result)?;
            crate::report::write_report(self, &result)?;
        }
        Ok(Ok(result))
    }

    /// The target with its uncertainty, from the campaign file and (for a twin target) the
    /// runs at the known parameters.
    fn resolve_target(&self, runs: Vec<RunResult>) -> Result<TargetResult> {
        use crate::target::TargetSpec;
        let conf = self.cfg.verification.confidence;
        let ctx = "the target's interval";
        let from_values =
            |kind: &str, values: Vec<f64>, runs: Vec<RunResult>| -> Result<TargetResult> {
                let interval = if values.len() >= 2 {
                    Some(
                        tilth_doe::replicate::mean_interval(&values, conf)
                            .map_err(CampaignError::doe(ctx))?,
                    )
                } else {
                    None
                };
                let mean = tilth_doe::replicate::mean(&values);
                if !mean.is_finite() || mean == 0.0 {
                    return Err(CampaignError::invalid(
                        "target",
                        mean,
                        "a non-zero mean (the relative error divides by it): the twin runs gave 0",
                    ));
                }
                Ok(TargetResult {
                    kind: kind.into(),
                    mean,
                    std_dev: (values.len() >= 2).then(|| tilth_doe::replicate::std_dev(&values)),
                    n: Some(values.len()),
                    values,
                    interval,
                    parameters: Vec::new(),
                    runs,
                })
            };
        Ok(match &self.cfg.target {
            TargetSpec::Value(x) => TargetResult {
                kind: "value".into(),
                mean: *x,
                values: vec![*x],
                std_dev: None,
                n: None,
                interval: None,
                parameters: Vec::new(),
                runs: Vec::new(),
            },
            TargetSpec::Measured { mean, sd, n } => TargetResult {
                kind: "measured".into(),
                mean: *mean,
                values: Vec::new(),
                std_dev: Some(*sd),
                n: Some(*n),
                interval: Some(
                    tilth_doe::replicate::mean_interval_with(*mean, *n, *sd, n - 1, conf)
                        .map_err(CampaignError::doe(ctx))?,
                ),
                parameters: Vec::new(),
                runs: Vec::new(),
            },
            TargetSpec::Replicates(v) => from_values("replicates", v.clone(), Vec::new())?,
            TargetSpec::Twin { .. } => {
                let values: Vec<f64> = runs.iter().map(|r| r.response).collect();
                let known = self
                    .cfg
                    .target
                    .twin_values(&self.cfg.factors)
                    .expect("a twin target");
                let mut t = from_values("twin", values, runs)?;
                t.parameters = self
                    .cfg
                    .factors
                    .iter()
                    .zip(known)
                    .map(|(f, value)| Parameter {
                        name: f.name.clone(),
                        path: f.path.clone(),
                        value,
                        unit: f.unit.clone(),
                    })
                    .collect();
                t
            }
        })
    }

    fn analyse_screening(
        &self,
        design: &Design,
        plan: &StagePlan,
        y: Vec<f64>,
        replicates: usize,
        write: bool,
    ) -> Result<ScreeningResult> {
        let s = &self.cfg.screening;
        let factors = self.cfg.doe_factors();
        let (m, a) = stats::fit(
            &factors,
            stats::real_columns(design),
            y.clone(),
            ModelKind::Linear,
            &self.cfg.response,
            s.alpha,
            "screening analysis",
        )?;
        if write {
            self.write_json(SCREENING_FILE, &a)?;
        }
        let significant: Vec<String> = a.significant.iter().map(|t| t.name.clone()).collect();
        let (kmin, kmax) = stats::surface_factor_limits(&self.cfg.response_surface);
        // Rank every factor by p (most significant first) to fill or trim the design's needs.
        let mut by_p: Vec<(String, f64)> = a
            .terms
            .iter()
            .map(|t| (t.name.clone(), t.p_value.unwrap_or(1.0)))
            .collect();
        by_p.sort_by(|x, y| x.1.total_cmp(&y.1));
        let mut chosen: Vec<String> = significant.clone();
        let mut note = None;
        if chosen.len() < kmin {
            let k = kmin.min(factors.len());
            for (n, _) in &by_p {
                if chosen.len() >= k {
                    break;
                }
                if !chosen.contains(n) {
                    chosen.push(n.clone());
                }
            }
            note = Some(format!(
                "{} factor(s) significant at α = {}; the {} design needs at least {kmin}, so the next most \
                 significant by p were added: {}",
                significant.len(),
                s.alpha,
                self.cfg.response_surface.design,
                chosen[significant.len()..].join(", ")
            ));
        } else if chosen.len() > kmax {
            chosen.truncate(kmax);
            note = Some(format!(
                "{} factors significant; the {} design takes at most {kmax}: the {kmax} most significant were kept",
                significant.len(),
                self.cfg.response_surface.design
            ));
        }
        // File order, as the paper's X1, X2, X3.
        let surface_factors: Vec<String> = self
            .cfg
            .factors
            .iter()
            .map(|f| f.name.clone())
            .filter(|n| chosen.contains(n))
            .collect();
        Ok(ScreeningResult {
            design: design.kind.clone(),
            alpha: s.alpha,
            runs: self.run_results(plan, &y),
            terms: term_results(&a),
            intercept: a.intercept,
            stats: fit_stats(&m, &a),
            anova: anova_lines(&a),
            t_limit: stats::t_critical(s.alpha, m.df_residual),
            significant,
            replicates,
            surface_factors,
            note,
        })
    }

    /// One response-surface round: design runs, quadratic fit, solutions, verification runs.
    fn surface_round(
        &self,
        round: usize,
        ranges: &[Factor],
        target: &TargetResult,
        noise: Option<&NoiseResult>,
        ctx: &mut Ctx<'_>,
    ) -> Result<Step<SurfaceRound>> {
        let prefix = if round == 0 {
            String::new()
        } else {
            format!("refine{round}-")
        };
        let spec = &self.cfg.response_surface;
        let t = target.mean;
        let design = stats::surface_design(ranges, spec)?.replicated(spec.replicates);
        let plan = self.plan_from_design(
            &format!("{prefix}rsm"),
            1 + 2 * round,
            &design,
            (spec.replicates > 1).then_some(spec.replicates),
        );
        let y = match self.complete(&plan, ctx)? {
            Ok(y) => y,
            Err(o) => return Ok(Err(o)),
        };
        let (m, a) = stats::fit(
            ranges,
            stats::real_columns(&design),
            y.clone(),
            ModelKind::Quadratic,
            &self.cfg.response,
            spec.alpha,
            &format!("response-surface analysis ({})", plan.name),
        )?;
        let file = if round == 0 {
            RSM_FILE.to_string()
        } else {
            format!("rsm-refine{round}.json")
        };
        if ctx.write {
            self.write_json(&file, &a)?;
        }
        let held: Vec<HeldFactor> = self
            .cfg
            .factors
            .iter()
            .filter(|f| !ranges.iter().any(|r| r.name == f.name))
            .map(|f| HeldFactor {
                name: f.name.clone(),
                value: 0.5 * (f.low + f.high),
            })
            .collect();
        let mut out = SurfaceRound {
            round,
            stage: plan.name.clone(),
            design: design.kind.clone(),
            ranges: ranges
                .iter()
                .map(|f| RangeResult {
                    name: f.name.clone(),
                    low: f.low,
                    high: f.high,
                })
                .collect(),
            held,
            runs: self.run_results(&plan, &y),
            intercept: a.intercept,
            terms: term_results(&a),
            stats: fit_stats(&m, &a),
            anova: anova_lines(&a),
            equation_coded: equation(
                &self.response_symbol(),
                a.intercept,
                a.terms.iter().map(|t| (t.name.as_str(), t.coefficient)),
            ),
            equation_actual: String::new(),
            actual_coefficients: Vec::new(),
            reachable: None,
            solutions_found: 0,
            candidate_spacing: None,
            twin: None,
            candidates: Vec::new(),
        };
        if let Some(ac) = &a.actual_coefficients {
            out.actual_coefficients = ac
                .iter()
                .map(|c| Coefficient {
                    name: c.name.clone(),
                    value: c.coefficient,
                })
                .collect();
            out.equation_actual = equation(
                &self.response_symbol(),
                ac[0].coefficient,
                ac[1..].iter().map(|c| (c.name.as_str(), c.coefficient)),
            );
        }
        let vspec = &self.cfg.verification;
        let solved = match stats::solve_target(
            &m,
            t,
            self.cfg.candidates,
            self.cfg.seeds.optimize,
            vspec.replicates,
            vspec.confidence,
        ) {
            Ok(o) => o,
            Err(e) => match stats::unreachable_range(&e) {
                // Out of reach: verify the reachable point nearest the target instead, so the
                // campaign still ends with a simulated set and its error (and says why).
                Some(r) => {
                    let mut o = stats::nearest_to_target(&m, t, r, self.cfg.seeds.optimize)?;
                    o.reachable_min = r.0;
                    o.reachable_max = r.1;
                    o
                }
                None => return Err(e),
            },
        };
        out.reachable = Some((solved.reachable_min, solved.reachable_max));
        out.solutions_found = solved.found;
        out.candidate_spacing = solved.min_spacing;
        // Verification runs: the solutions (the held factors at their middle level), each
        // replicated `verification.replicates` times in blocks.
        let nc = solved.solutions.len();
        let rv = vspec.replicates;
        let vplan = StagePlan {
            name: format!("{prefix}verify"),
            number: 2 + 2 * round,
            runs: (0..nc * rv)
                .map(|idx| {
                    let (i, j) = (idx % nc, idx / nc);
                    let s = &solved.solutions[i];
                    let actual = s.actual.clone().unwrap_or_default();
                    let values = self
                        .cfg
                        .factors
                        .iter()
                        .map(|f| match ranges.iter().position(|r| r.name == f.name) {
                            Some(jf) => actual[jf],
                            None => 0.5 * (f.low + f.high),
                        })
                        .collect();
                    RunSpec {
                        name: format!("{prefix}verify-{:03}", idx + 1),
                        index: idx + 1,
                        coded: s.coded.clone(),
                        values,
                        seed: self.seed(2 + 2 * round, idx + 1),
                        replicate: (rv > 1).then_some((i + 1, j + 1)),
                    }
                })
                .collect(),
        };
        let yv = match self.complete(&vplan, ctx)? {
            Ok(y) => y,
            Err(o) => return Ok(Err(o)),
        };
        let conf = vspec.confidence;
        out.candidates = solved
            .solutions
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let idx: Vec<usize> = (0..rv).map(|j| j * nc + i).collect();
                let values: Vec<f64> = idx.iter().map(|&k| yv[k]).collect();
                let runs: Vec<String> = idx.iter().map(|&k| vplan.runs[k].name.clone()).collect();
                let mean = tilth_doe::replicate::mean(&values);
                let (interval, source) = self.verification_interval(&values, noise);
                Candidate {
                    run: runs[0].clone(),
                    coded: s.coded.clone(),
                    actual: s.actual.clone().unwrap_or_default(),
                    predicted: s.predicted,
                    verified: mean,
                    relative_error: (mean - t).abs() / t.abs(),
                    target_in_interval: interval.as_ref().map(|iv| iv.contains(t)),
                    interval,
                    interval_source: source,
                    prediction: m.interval_coded(&s.coded, rv, 1.0 - conf).ok(),
                    runs,
                    values,
                }
            })
            .collect();
        out.twin = self.twin_location(&m, ranges, &out, target);
        Ok(Ok(out))
    }

    /// The interval of a verified mean: from the replicates' own scatter (two or more), else
    /// from the noise stage's σ (one run), else none; with the words for its source.
    fn verification_interval(
        &self,
        values: &[f64],
        noise: Option<&NoiseResult>,
    ) -> (Option<tilth_doe::MeanInterval>, Option<String>) {
        let conf = self.cfg.verification.confidence;
        if values.len() >= 2 {
            return (
                tilth_doe::replicate::mean_interval(values, conf).ok(),
                Some(format!(
                    "the {} verification runs' own scatter",
                    values.len()
                )),
            );
        }
        match noise {
            Some(n) if n.df > 0 => (
                tilth_doe::replicate::mean_interval_with(
                    tilth_doe::replicate::mean(values),
                    values.len(),
                    n.std_dev,
                    n.df,
                    conf,
                )
                .ok(),
                Some(format!("the noise stage's σ ({} df)", n.df)),
            ),
            _ => (None, None),
        }
    }

    /// Where a twin target's known parameters lie relative to the round's solution set.
    fn twin_location(
        &self,
        m: &FittedModel,
        ranges: &[Factor],
        round: &SurfaceRound,
        target: &TargetResult,
    ) -> Option<TwinLocation> {
        if target.kind != "twin" {
            return None;
        }
        let t = target.mean;
        let known = |name: &str| {
            target
                .parameters
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.value)
        };
        let coded: Vec<f64> = ranges
            .iter()
            .map(|f| f.to_coded(known(&f.name).unwrap_or(f.mid())))
            .collect();
        let held_elsewhere: Vec<String> = round
            .held
            .iter()
            .filter(|h| {
                let f = &self.cfg.factors[self.cfg.factor_index(&h.name).expect("factor")];
                known(&h.name).is_some_and(|v| (v - h.value).abs() > 1e-9 * (f.high - f.low).abs())
            })
            .map(|h| h.name.clone())
            .collect();
        let inside_box = coded.iter().all(|c| c.abs() <= 1.0 + 1e-9);
        let predicted = m.predict_coded(&coded);
        let relative_deviation = (predicted - t) / t.abs();
        let k = coded.len();
        let loc = tilth_doe::locate(m, &coded, t, &vec![-1.0; k], &vec![1.0; k]);
        let nearest = round
            .candidates
            .iter()
            .map(|c| {
                let d = c
                    .coded
                    .iter()
                    .zip(&coded)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                (c.run.clone(), d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        Some(TwinLocation {
            in_solution_set: inside_box
                && held_elsewhere.is_empty()
                && relative_deviation.abs() <= self.cfg.tolerance,
            coded,
            inside_box,
            held_elsewhere,
            predicted,
            relative_deviation,
            level_set_distance: loc.distance,
            nearest_candidate_distance: nearest.as_ref().map(|n| n.1),
            nearest_candidate: nearest.map(|n| n.0),
        })
    }

    /// The runs of `plan` with their responses `y` and how each response was read.
    fn run_results(&self, plan: &StagePlan, y: &[f64]) -> Vec<RunResult> {
        plan.runs
            .iter()
            .zip(y)
            .map(|(r, &v)| RunResult {
                name: r.name.clone(),
                coded: r.coded.clone(),
                values: r.values.clone(),
                response: v,
                rest: crate::rest::read(&self.run_dir(&r.name)),
            })
            .collect()
    }

    fn response_symbol(&self) -> String {
        self.cfg.response.clone()
    }

    fn conclude(
        &self,
        screening: ScreeningResult,
        rounds: Vec<SurfaceRound>,
        unreachable: Option<String>,
        noise: Option<NoiseResult>,
        target: TargetResult,
    ) -> CampaignResult {
        let t = target.mean;
        let best = best_candidate(&rounds).map(|(round, c)| (round, c.clone()));
        let chosen = best.map(|(round, c)| {
            let r = &rounds[round];
            let parameters = self
                .cfg
                .factors
                .iter()
                .map(|f| {
                    let value = match r.ranges.iter().position(|x| x.name == f.name) {
                        Some(j) => c.actual[j],
                        None => 0.5 * (f.low + f.high),
                    };
                    Parameter {
                        name: f.name.clone(),
                        path: f.path.clone(),
                        value,
                        unit: f.unit.clone(),
                    }
                })
                .collect();
            Chosen {
                round,
                run: c.run.clone(),
                parameters,
                predicted: c.predicted,
                verified: c.verified,
                relative_error: c.relative_error,
                values: c.values.clone(),
                interval: c.interval.clone(),
                target_in_interval: c.target_in_interval,
                prediction: c.prediction.clone(),
            }
        });
        let within = chosen
            .as_ref()
            .is_some_and(|c| c.relative_error <= self.cfg.tolerance);
        let unit = &self.cfg.response_unit;
        let tn = crate::report::target_value_text(Some(&target.kind), t);
        let interval_words = |c: &Chosen| {
            match (&c.interval, c.target_in_interval) {
            (Some(iv), Some(inside)) => format!(
                " The {:.0} % interval of the verified mean ({} run{}) is [{}, {}] {unit}: the target lies {}.",
                100.0 * iv.confidence,
                c.values.len().max(1),
                if c.values.len() > 1 { "s" } else { "" },
                crate::report::num(iv.low),
                crate::report::num(iv.high),
                if inside { "inside it" } else { "OUTSIDE it" }
            ),
            _ => String::new(),
        }
        };
        let conclusion = match (&chosen, unreachable) {
            (_, Some(msg)) => msg,
            (Some(c), None) if within => format!(
                "Chosen set: run {} with {}; verified {} = {:.6} {unit} against the target {tn} {unit}: relative error \
                 {:.2} %, within the tolerance of {:.2} %.{}",
                c.run,
                params_text(&c.parameters),
                self.cfg.response,
                c.verified,
                100.0 * c.relative_error,
                100.0 * self.cfg.tolerance,
                interval_words(c)
            ),
            (Some(c), None) => format!(
                "NOT within the tolerance: the best verified set (run {} with {}) gives {} = {:.6} {unit} against the target \
                 {tn} {unit}, a relative error of {:.2} % > {:.2} %.{} Next step: set `refinement_rounds` (now {}) to fit a new \
                 response surface on a box around this set, add centre points, or revisit the factor ranges.",
                c.run,
                params_text(&c.parameters),
                self.cfg.response,
                c.verified,
                100.0 * c.relative_error,
                100.0 * self.cfg.tolerance,
                interval_words(c),
                self.cfg.refinement_rounds
            ),
            (None, None) => "No candidate was verified.".into(),
        };
        let mut not_at_rest: Vec<String> = Vec::new();
        let mut flag = |runs: &[RunResult]| {
            not_at_rest.extend(
                runs.iter()
                    .filter(|r| r.rest.as_ref().is_some_and(|x| !x.at_rest))
                    .map(|r| r.name.clone()),
            )
        };
        if let Some(n) = &noise {
            flag(&n.runs);
        }
        flag(&target.runs);
        flag(&screening.runs);
        for r in &rounds {
            flag(&r.runs);
        }
        // Verification runs are not in a run table of their own: read their flags here.
        for r in &rounds {
            for c in &r.candidates {
                for name in &c.runs {
                    if crate::rest::read(&self.run_dir(name)).is_some_and(|x| !x.at_rest) {
                        not_at_rest.push(name.clone());
                    }
                }
            }
        }
        let tracking = self.tracking(&screening.runs);
        CampaignResult {
            campaign: self.cfg.name.clone(),
            response: self.cfg.response.clone(),
            unit: unit.clone(),
            target: t,
            tolerance: self.cfg.tolerance,
            factors: self.cfg.factors.clone(),
            screening,
            rounds,
            chosen,
            within_tolerance: within,
            conclusion,
            noise,
            target_detail: Some(target),
            not_at_rest,
            tracking,
        }
    }

    /// The `[tracking]` analysis over the screening runs: the reference read from each run's
    /// summary as the response is; None without `[tracking]` or when a run lacks it.
    fn tracking(&self, runs: &[RunResult]) -> Option<crate::tracking::TrackingResult> {
        let spec = self.cfg.tracking.as_ref()?;
        let rows: Option<Vec<crate::tracking::TrackingRun>> = runs
            .iter()
            .map(|r| {
                let path = self.run_dir(&r.name).join(crate::rundir::SUMMARY);
                let text = std::fs::read_to_string(path).ok()?;
                let q = crate::rundir::response_from_summary(&text, &spec.reference).ok()?;
                Some((r.name.clone(), r.coded.clone(), r.response, q))
            })
            .collect();
        Some(crate::tracking::analyse(
            &spec.reference,
            &self.cfg.response,
            &rows?,
        ))
    }

    /// The run `index` (1-based) of stage `stage`, when that stage is known now (its earlier
    /// stages are complete). Used by `run-one`.
    pub fn find_run(&self, stage: &str, index: usize) -> Result<(StagePlan, RunSpec)> {
        let plans = self.known_plans()?;
        let names: Vec<String> = plans.iter().map(|p| p.name.clone()).collect();
        let plan = plans.into_iter().find(|p| p.name == stage).ok_or_else(|| {
            CampaignError::invalid(
                "stage",
                stage,
                format!("a stage known now: {}", names.join(", ")),
            )
        })?;
        let run = plan
            .runs
            .get(index.wrapping_sub(1))
            .cloned()
            .ok_or_else(|| {
                CampaignError::invalid(
                    "index",
                    index,
                    format!("1 to {} (runs of stage `{stage}`)", plan.runs.len()),
                )
            })?;
        Ok((plan, run))
    }

    /// The plans of every stage that can be derived now (screening always; later stages once
    /// the stages before them are complete). Executes and writes nothing.
    pub fn known_plans(&self) -> Result<Vec<StagePlan>> {
        let mut ctx = Ctx::new(
            None,
            &AdvanceOptions {
                max_runs: Some(0),
                retry_failed: false,
            },
            false,
        );
        // An error in a later stage (say, a constant response) leaves the plans met before it.
        if let Err(e) = self.drive(&mut ctx) {
            if ctx.plans.is_empty() {
                return Err(e);
            }
        }
        Ok(ctx.plans)
    }

    /// Execute one run now with `exec` (a retry of a failed run, or a Slurm array task). A run
    /// that is already done is left alone unless `force`; `force` also discards the run's
    /// checkpoint, so that it starts afresh (otherwise an unfinished attempt is resumed). The
    /// run's lock (`run.lock`) is held meanwhile: the same run in another process is refused
    /// with [`CampaignError::Locked`], other runs of the campaign may execute at the same time.
    pub fn run_one(
        &self,
        stage: &str,
        index: usize,
        exec: &mut dyn Executor,
        force: bool,
    ) -> Result<RunState> {
        let (plan, run) = self.find_run(stage, index)?;
        let dir = self.run_dir(&run.name);
        let _lock = if exec.runs_here() {
            Some(rundir::lock(
                &dir,
                &format!("tilth calibrate run-one --stage {stage} --index {index}"),
            )?)
        } else {
            None
        };
        let text = self.scenario_text(&plan.name, &run, plan.runs.len())?;
        rundir::write_scenario(&dir, &text)?;
        let state = rundir::run_state(&dir, &self.cfg.response);
        if matches!(state, RunState::Done(_)) && !force {
            return Ok(state);
        }
        if force {
            rundir::clear_checkpoint(&dir)?;
        }
        exec.execute(
            stage,
            &[Job {
                name: run.name.clone(),
                index,
                dir: dir.clone(),
            }],
        )?;
        Ok(rundir::run_state(&dir, &self.cfg.response))
    }

    /// Every stage known now with the state of each run (for `status`; executes nothing).
    pub fn status(&self) -> Result<Vec<(StagePlan, Vec<RunState>)>> {
        Ok(self
            .known_plans()?
            .into_iter()
            .map(|p| {
                let s = self.states(&p);
                (p, s)
            })
            .collect())
    }

    /// The result of a finished campaign (`result.json`), if there is one.
    pub fn result(&self) -> Result<Option<CampaignResult>> {
        let p = self.dir.join(RESULT_FILE);
        let Ok(text) = std::fs::read_to_string(&p) else {
            return Ok(None);
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| CampaignError::Parse {
                path: p,
                message: e.to_string(),
            })
    }

    /// The state record of the last `advance` (None before the first).
    pub fn state(&self) -> Option<StateRecord> {
        let t = std::fs::read_to_string(self.dir.join(STATE_FILE)).ok()?;
        serde_json::from_str(&t).ok()
    }
}

/// The verified candidate with the smallest relative error over all rounds: (round, candidate).
pub fn best_candidate(rounds: &[SurfaceRound]) -> Option<(usize, &Candidate)> {
    rounds
        .iter()
        .enumerate()
        .flat_map(|(i, r)| r.candidates.iter().map(move |c| (i, c)))
        .min_by(|a, b| a.1.relative_error.total_cmp(&b.1.relative_error))
}

/// The box of the next refinement round: each range half as wide, centred on the best set,
/// shifted to stay inside the campaign's original range.
pub fn refine_ranges(ranges: &[Factor], best: &[f64], original: &[Factor]) -> Vec<Factor> {
    ranges
        .iter()
        .zip(best)
        .map(|(r, &c)| {
            let o = original.iter().find(|o| o.name == r.name).unwrap_or(r);
            let half = 0.25 * (r.high - r.low);
            let mut low = (c - half).max(o.low);
            let mut high = low + 2.0 * half;
            if high > o.high {
                high = o.high;
                low = high - 2.0 * half;
            }
            Factor {
                name: r.name.clone(),
                low,
                high,
            }
        })
        .collect()
}

fn params_text(p: &[Parameter]) -> String {
    p.iter()
        .map(|p| format!("{} = {}", p.name, crate::report::num(p.value)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn term_results(a: &Analysis) -> Vec<TermResult> {
    a.terms
        .iter()
        .map(|t| TermResult {
            name: t.name.clone(),
            effect: t.effect,
            coefficient: t.coefficient,
            sum_of_squares: t.sum_of_squares,
            contribution_percent: t.contribution_percent,
            t_value: t.t_value,
            p_value: t.p_value,
            significant: t.p_value.is_some_and(|p| p < a.alpha),
        })
        .collect()
}

fn anova_lines(a: &Analysis) -> Vec<AnovaLine> {
    let line = |source: &str, r: &tilth_doe::AnovaRow| AnovaLine {
        source: source.into(),
        sum_of_squares: r.sum_of_squares,
        df: r.df,
        mean_square: r.mean_square,
        f_value: r.f_value,
        p_value: r.p_value,
    };
    let mut v = vec![line("Model", &a.model)];
    v.extend(a.terms.iter().map(|t| AnovaLine {
        source: t.name.clone(),
        sum_of_squares: t.sum_of_squares,
        df: t.df,
        mean_square: Some(t.mean_square),
        f_value: t.f_value,
        p_value: t.p_value,
    }));
    v.push(line("Residual", &a.residual));
    if let Some(r) = &a.lack_of_fit {
        v.push(line("Lack of fit", r));
    }
    if let Some(r) = &a.pure_error {
        v.push(line("Pure error", r));
    }
    v.push(line("Total", &a.total));
    v
}

fn fit_stats(m: &FittedModel, a: &Analysis) -> FitStats {
    FitStats {
        r_squared: a.r_squared,
        adj_r_squared: a.adj_r_squared,
        pred_r_squared: a.pred_r_squared,
        cv_percent: a.cv_percent,
        adequate_precision: a.adequate_precision,
        std_dev: a.std_dev,
        mean: a.mean,
        df_residual: m.df_residual,
        model_p_value: a.model.p_value,
        lack_of_fit_p_value: a.lack_of_fit.as_ref().and_then(|r| r.p_value),
    }
}

/// `y = b0 + b1*A - b2*B + …` with 4 significant digits (term names `A:B` shown as `A*B`).
pub fn equation<'a>(
    lhs: &str,
    intercept: f64,
    terms: impl Iterator<Item = (&'a str, f64)>,
) -> String {
    let mut s = format!("{lhs} = {}", crate::report::num(intercept));
    for (name, c) in terms {
        let sign = if c < 0.0 { '-' } else { '+' };
        s += &format!(
            " {sign} {}*{}",
            crate::report::num(c.abs()),
            name.replace(':', "*")
        );
    }
    s
}
