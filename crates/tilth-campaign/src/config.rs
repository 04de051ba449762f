//! The campaign file (SPEC §7 `tilth calibrate`): base scenario, factors with dotted paths into
//! it, the response and its measured target, the screening and response-surface designs, how
//! many candidate solutions to verify, seeds, the accepted verification error and the executor.
//! Every field is checked on load; unknown keys and bad values are errors that name the field,
//! the value and the allowed range.
//!
//! ```toml
//! name = "paper"
//! base_scenario = "paper.toml"      # relative to this file
//! response = "adhered_mass_kg"      # key of summary.json (top level or under `responses`)
//! response_unit = "kg"
//! target = 3.23205                  # measured value, response units (paper §3.1.4)
//! candidates = 5                    # solutions of ŷ = target to verify by simulation
//! tolerance = 0.05                  # accepted relative verification error |y − T|/|T|
//!
//! [[factors]]
//! name = "C"
//! path = "interactions.soil-soil.rolling_friction"
//! low = 0.01
//! high = 0.41
//!
//! [screening]                       # Plackett-Burman, unused columns are dummies
//! runs = 12
//! alpha = 0.05
//!
//! [response_surface]
//! design = "box-behnken"            # or "central-composite" (with ccd_type)
//! center_points = 5
//!
//! [executor]
//! kind = "local"                    # or "slurm"
//! parallel = 2
//! threads_per_run = 1
//! ```

use crate::error::{CampaignError, Result};
pub use crate::noise::{NoiseSpec, VerificationSpec};
pub use crate::target::TargetSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A campaign as written in its TOML file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignConfig {
    /// Name used in job names and the report title.
    #[serde(default = "default_name")]
    pub name: String,
    /// Base scenario file, relative to the campaign file.
    pub base_scenario: PathBuf,
    /// The response: a key of the run's `summary.json` (dotted for nested objects); looked up
    /// at the top level first, then under `responses`.
    #[serde(default = "default_response")]
    pub response: String,
    /// Unit of the response, for the report (e.g. `kg`).
    #[serde(default = "default_unit")]
    pub response_unit: String,
    /// What the calibration must reproduce, response units (paper: 3.23205 kg): a value, a
    /// measured mean with its SD, replicate measurements, or a twin experiment
    /// ([`crate::target`]).
    pub target: TargetSpec,
    /// How many candidate solutions of ŷ = target to verify by simulation (1..=20).
    #[serde(default = "default_candidates")]
    pub candidates: usize,
    /// Accepted relative verification error |y − target|/|target| (0..1; paper: 1.84 % achieved).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Refinement rounds (0..=5) when the best verified error is above the tolerance: a new
    /// response surface on a box around the best candidate, half as wide each round.
    #[serde(default)]
    pub refinement_rounds: usize,
    /// The factors (1..=23, the most a 24-run Plackett-Burman design screens).
    pub factors: Vec<FactorSpec>,
    /// Screening stage.
    #[serde(default)]
    pub screening: ScreeningSpec,
    /// Response-surface stage.
    #[serde(default)]
    pub response_surface: SurfaceSpec,
    /// Seeds.
    #[serde(default)]
    pub seeds: SeedSpec,
    /// How runs are executed.
    #[serde(default)]
    pub executor: ExecutorSpec,
    /// Cost estimate for `plan` (optional).
    #[serde(default)]
    pub estimate: EstimateSpec,
    /// The soil bed made once and loaded by every run (SPEC §7).
    #[serde(default)]
    pub shared_bed: SharedBedSpec,
    /// The noise stage before the screening ([`crate::noise`]; off unless `replicates` ≥ 2).
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Replicated verification runs ([`crate::noise::VerificationSpec`]).
    #[serde(default)]
    pub verification: VerificationSpec,
    /// The quantity the response stands for, whose correlation with it over the screening runs
    /// the report gives ([`crate::tracking`]); none when absent.
    #[serde(default)]
    pub tracking: Option<crate::tracking::TrackingSpec>,
}

/// The soil bed shared by the campaign's runs: made once, before the first stage, into
/// `bed/bed.json` of the campaign directory, and set as `bed.file` in every run's scenario.
/// The bed is consolidated under the base scenario's contact law (`bed.consolidate`), so its
/// bulk density is the target for the base parameters; each run still relaxes it under its own
/// contact law, stirred by its own seed (`time.relax_jitter`), so replicates differ as separate
/// soil preparations do and a run with other cohesion settles a little denser or looser, as a
/// soil of that cohesion would.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedBedSpec {
    /// `auto` (default): share the bed when it is valid for every run — the base scenario makes
    /// its bed (a `[bed]` without `file`), no factor path starts with `bed.` or `bin.` or ends
    /// in `.density`, and the executor is `local`; `on`: the same conditions but an error when
    /// one fails, and allowed with `slurm` (the bed is then made by the command that advances
    /// the campaign, before it submits the first job array); `off`: every run makes its own.
    #[serde(default = "default_auto")]
    pub mode: String,
    /// The command that makes the bed: `{exe}` the running tilth, `{scenario}` the campaign's
    /// copy of the base scenario, `{file}` the bed file to write. Default
    /// `["{exe}", "bed", "make", "{scenario}", "--out", "{file}"]`.
    #[serde(default = "default_bed_command")]
    pub command: Vec<String>,
}

fn default_auto() -> String {
    "auto".into()
}

/// The default command that makes a campaign's shared bed.
pub fn default_bed_command() -> Vec<String> {
    ["{exe}", "bed", "make", "{scenario}", "--out", "{file}"]
        .map(String::from)
        .to_vec()
}

impl Default for SharedBedSpec {
    fn default() -> Self {
        SharedBedSpec {
            mode: default_auto(),
            command: default_bed_command(),
        }
    }
}

fn default_name() -> String {
    "campaign".into()
}
fn default_response() -> String {
    "adhered_mass_kg".into()
}
fn default_unit() -> String {
    "kg".into()
}
fn default_candidates() -> usize {
    5
}
fn default_tolerance() -> f64 {
    0.05
}

/// One factor: a number in the scenario, varied between `low` (coded −1) and `high` (+1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorSpec {
    /// Short name used in tables and term names (`A`, `C`, `rolling_pp`).
    pub name: String,
    /// Dotted path of the number in the scenario (`interactions.soil-soil.rolling_friction`,
    /// array elements as `key[i]`); the key must exist in the base scenario.
    pub path: String,
    /// Actual value at coded −1, in the factor's unit.
    pub low: f64,
    /// Actual value at coded +1, in the factor's unit.
    pub high: f64,
    /// Unit for the report (e.g. `J/m^2`, `-`).
    #[serde(default)]
    pub unit: String,
    /// Words for the report (e.g. `soil-soil rolling friction`).
    #[serde(default)]
    pub description: String,
}

/// Screening by a Plackett-Burman design (paper §2.3.2: 12 runs, 8 factors, 3 dummies).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScreeningSpec {
    /// `plackett-burman` (the only screening design so far).
    #[serde(default = "default_pb")]
    pub design: String,
    /// Runs: 12, 20 or 24; at least one more than the number of factors + 1 so that a dummy
    /// column estimates the error.
    #[serde(default = "default_pb_runs")]
    pub runs: usize,
    /// Significance level of the screening (0 < α < 1; paper 0.05).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Replicates of every design run (1 to 20; default 1), each with its own seed: their
    /// scatter is the pure error of the analysis. With `noise.detectable_effect` the noise
    /// stage chooses them instead.
    #[serde(default = "default_replicates")]
    pub replicates: usize,
}

fn default_replicates() -> usize {
    1
}

fn default_pb() -> String {
    "plackett-burman".into()
}
fn default_pb_runs() -> usize {
    12
}
fn default_alpha() -> f64 {
    0.05
}

impl Default for ScreeningSpec {
    fn default() -> Self {
        ScreeningSpec {
            design: default_pb(),
            runs: default_pb_runs(),
            alpha: default_alpha(),
            replicates: 1,
        }
    }
}

/// The response-surface design on the significant factors (paper: Box-Behnken, 5 centre points).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// `box-behnken` (3–7 factors) or `central-composite` (2–10 factors).
    #[serde(default = "default_bbd")]
    pub design: String,
    /// Centre points (0..=20; paper 5). Replicates give the pure error and lack of fit.
    #[serde(default = "default_center")]
    pub center_points: usize,
    /// For a central composite design: `face` (α = 1, stays inside the factor ranges),
    /// `inscribed` or `circumscribed` (axial points outside the ranges).
    #[serde(default = "default_ccd_type")]
    pub ccd_type: String,
    /// Significance level marked in the ANOVA (0 < α < 1).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Replicates of every design run, centre points included (1 to 10; default 1).
    #[serde(default = "default_replicates")]
    pub replicates: usize,
}

fn default_bbd() -> String {
    "box-behnken".into()
}
fn default_center() -> usize {
    5
}
fn default_ccd_type() -> String {
    "face".into()
}

impl Default for SurfaceSpec {
    fn default() -> Self {
        SurfaceSpec {
            design: default_bbd(),
            center_points: default_center(),
            ccd_type: default_ccd_type(),
            alpha: default_alpha(),
            replicates: 1,
        }
    }
}

/// Seeds (all deterministic).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedSpec {
    /// Seed of the optimiser's random starts.
    #[serde(default = "one")]
    pub optimize: u64,
    /// Run r (1-based over the whole campaign, in stage order) gets the scenario seed
    /// `runs + r − 1`, so that replicated centre points are real replicates (a DEM run is
    /// deterministic: the same seed would repeat the same number).
    #[serde(default = "one")]
    pub runs: u64,
    /// Dotted path of the scenario's integer seed; empty: leave the base scenario's seed.
    #[serde(default = "default_seed_path")]
    pub seed_path: String,
}

fn one() -> u64 {
    1
}
fn default_seed_path() -> String {
    "seed".into()
}

impl Default for SeedSpec {
    fn default() -> Self {
        SeedSpec {
            optimize: 1,
            runs: 1,
            seed_path: default_seed_path(),
        }
    }
}

/// How runs execute. Fields not used by the chosen `kind` are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutorSpec {
    /// `local` (child processes on this machine) or `slurm` (a job array).
    #[serde(default = "default_kind")]
    pub kind: String,
    /// The simulator command of one run; `{exe}` is the running tilth, `{dir}` the run
    /// directory, `{threads}` the threads per run, and `{resume}` becomes `--resume` when the run
    /// directory holds `checkpoint.json` of an earlier attempt that did not finish (a word that
    /// is exactly `{resume}` is dropped otherwise; a command without `{resume}` always starts
    /// runs afresh), and `{overwrite}` becomes `--overwrite` when the run starts afresh (dropped
    /// when it resumes: `tilth run` refuses a run directory that holds an earlier attempt's
    /// files unless told to replace them). Default
    /// `["{exe}", "run", "{dir}/scenario.toml", "--out", "{dir}", "--threads", "{threads}",
    /// "{resume}", "{overwrite}"]`.
    #[serde(default = "default_command")]
    pub command: Vec<String>,
    /// local: runs at a time (1..=1024).
    #[serde(default)]
    pub parallel: Option<usize>,
    /// Threads of each run (1..=1024); passed as `{threads}`, `TILTH_THREADS` and
    /// `RAYON_NUM_THREADS`. For slurm this is `--cpus-per-task` (default 1). For local the
    /// default shares this machine's cores among the runs at a time, so that it is not
    /// oversubscribed: ⌊cores / parallel⌋, at least 1.
    #[serde(default)]
    pub threads_per_run: Option<usize>,
    /// slurm: partition (`--partition`), empty for the cluster default.
    #[serde(default)]
    pub partition: Option<String>,
    /// slurm: wall-clock limit per run, `[D-]HH:MM:SS` (`--time`).
    #[serde(default)]
    pub time_limit: Option<String>,
    /// slurm: at most this many array tasks at once (`--array=…%N`).
    #[serde(default)]
    pub max_concurrent: Option<usize>,
    /// slurm: extra lines put in the script after the generated `#SBATCH` lines
    /// (e.g. `#SBATCH --mem=8G`, `module load …`).
    #[serde(default)]
    pub extra_lines: Vec<String>,
}

fn default_kind() -> String {
    "local".into()
}
/// The default simulator command of one run.
pub fn default_command() -> Vec<String> {
    [
        "{exe}",
        "run",
        "{dir}/scenario.toml",
        "--out",
        "{dir}",
        "--threads",
        "{threads}",
        "{resume}",
        "{overwrite}",
    ]
    .map(String::from)
    .to_vec()
}

impl Default for ExecutorSpec {
    fn default() -> Self {
        ExecutorSpec {
            kind: default_kind(),
            command: default_command(),
            parallel: None,
            threads_per_run: None,
            partition: None,
            time_limit: None,
            max_concurrent: None,
            extra_lines: Vec::new(),
        }
    }
}

impl ExecutorSpec {
    /// Runs at a time (local; default 1).
    pub fn parallel(&self) -> usize {
        self.parallel.unwrap_or(1)
    }
    /// Threads per run: `threads_per_run`, else 1 for slurm and
    /// [`default_local_threads`]`(cores, parallel)` for local.
    pub fn threads(&self) -> usize {
        match self.threads_per_run {
            Some(t) => t,
            None if self.kind == "local" => default_local_threads(
                std::thread::available_parallelism().map_or(1, |n| n.get()),
                self.parallel(),
            ),
            None => 1,
        }
    }
}

/// Threads of each of `parallel` runs at a time on a machine with `cores` cores, so that the
/// runs together use the machine without oversubscribing it: ⌊cores / parallel⌋, at least 1.
pub fn default_local_threads(cores: usize, parallel: usize) -> usize {
    (cores / parallel.max(1)).max(1)
}

/// What one run costs, for `plan`'s estimate. Missing numbers are taken from the base
/// scenario's `summary.json` when one lies next to it (`particles × steps`,
/// `particle_steps_per_s`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateSpec {
    /// Particle-steps of one run (particles × steps).
    #[serde(default)]
    pub particle_steps_per_run: Option<f64>,
    /// Measured throughput of one run, particle-steps per second (`tilth bench`).
    #[serde(default)]
    pub particle_steps_per_s: Option<f64>,
}

impl CampaignConfig {
    /// Parse and validate campaign TOML text; `path` is used in messages only.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self> {
        let cfg: CampaignConfig = toml::from_str(text).map_err(|e| CampaignError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read and validate a campaign file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(CampaignError::io(path))?;
        Self::from_toml_str(&text, path)
    }

    /// Factor ranges as `tilth_doe::Factor`s, in file order.
    pub fn doe_factors(&self) -> Vec<tilth_doe::Factor> {
        self.factors
            .iter()
            .map(|f| tilth_doe::Factor {
                name: f.name.clone(),
                low: f.low,
                high: f.high,
            })
            .collect()
    }

    /// Index of the factor called `name`.
    pub fn factor_index(&self, name: &str) -> Option<usize> {
        self.factors.iter().position(|f| f.name == name)
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        {
            return Err(bad(
                "name",
                &self.name,
                "a non-empty name of letters, digits, '-', '_' or '.'",
            ));
        }
        if self.response.is_empty() {
            return Err(bad(
                "response",
                "",
                "a key of summary.json, e.g. adhered_mass_kg",
            ));
        }
        if let Some(t) = &self.tracking {
            if t.reference.is_empty() || t.reference == self.response {
                return Err(bad(
                    "tracking.reference",
                    &t.reference,
                    "a key of summary.json other than the response, e.g. adhered_mass_kg",
                ));
            }
        }
        if !(1..=20).contains(&self.candidates) {
            return Err(bad("candidates", self.candidates, "1 to 20"));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(bad(
                "tolerance",
                self.tolerance,
                "a relative error in (0, 1), e.g. 0.05 for 5 %",
            ));
        }
        if self.refinement_rounds > 5 {
            return Err(bad("refinement_rounds", self.refinement_rounds, "0 to 5"));
        }
        if self.factors.is_empty() || self.factors.len() > 23 {
            return Err(bad(
                "factors",
                self.factors.len(),
                "1 to 23 factors (a 24-run Plackett-Burman design screens at most 23)",
            ));
        }
        for (i, f) in self.factors.iter().enumerate() {
            let field = |k: &str| format!("factors[{i}].{k}");
            tilth_doe::factor::validate_name(&f.name).map_err(|_| {
                bad(
                    field("name"),
                    &f.name,
                    "a non-empty name without spaces or any of : , ^ * = \"",
                )
            })?;
            if self.factors[..i].iter().any(|g| g.name == f.name) {
                return Err(bad(field("name"), &f.name, "factor names must be unique"));
            }
            if f.path.is_empty() {
                return Err(bad(field("path"), "", "a dotted path into the scenario"));
            }
            if self.factors[..i].iter().any(|g| g.path == f.path) {
                return Err(bad(
                    field("path"),
                    &f.path,
                    "each scenario path may be varied by one factor only",
                ));
            }
            if !f.low.is_finite() {
                return Err(bad(field("low"), f.low, "a finite number"));
            }
            if !f.high.is_finite() || f.high <= f.low {
                return Err(bad(
                    field("high"),
                    f.high,
                    format!("a finite number greater than low ({})", f.low),
                ));
            }
        }
        let s = &self.screening;
        if s.design != "plackett-burman" {
            return Err(bad("screening.design", &s.design, "plackett-burman"));
        }
        if ![12, 20, 24].contains(&s.runs) {
            return Err(bad("screening.runs", s.runs, "12, 20 or 24"));
        }
        if self.factors.len() + 1 > s.runs - 1 {
            return Err(bad(
                "screening.runs",
                s.runs,
                format!(
                    "more than {} runs for {} factors: at least one dummy column must estimate the error",
                    self.factors.len() + 1,
                    self.factors.len()
                ),
            ));
        }
        if !(s.alpha > 0.0 && s.alpha < 1.0) {
            return Err(bad(
                "screening.alpha",
                s.alpha,
                "a significance level in (0, 1), e.g. 0.05",
            ));
        }
        let r = &self.response_surface;
        if !["box-behnken", "central-composite"].contains(&r.design.as_str()) {
            return Err(bad(
                "response_surface.design",
                &r.design,
                "box-behnken or central-composite",
            ));
        }
        if r.center_points > 20 {
            return Err(bad(
                "response_surface.center_points",
                r.center_points,
                "0 to 20",
            ));
        }
        if !["face", "inscribed", "circumscribed"].contains(&r.ccd_type.as_str()) {
            return Err(bad(
                "response_surface.ccd_type",
                &r.ccd_type,
                "face, inscribed or circumscribed",
            ));
        }
        if !(r.alpha > 0.0 && r.alpha < 1.0) {
            return Err(bad(
                "response_surface.alpha",
                r.alpha,
                "a significance level in (0, 1)",
            ));
        }
        self.validate_executor()?;
        self.target.validate(&self.factors)?;
        crate::noise::validate(self)?;
        let b = &self.shared_bed;
        if !["auto", "on", "off"].contains(&b.mode.as_str()) {
            return Err(bad("shared_bed.mode", &b.mode, "auto, on or off"));
        }
        if b.command.is_empty()
            || b.command[0].is_empty()
            || !b.command.iter().any(|a| a.contains("{file}"))
        {
            return Err(bad(
                "shared_bed.command",
                format!("{:?}", b.command),
                "a program and its arguments with {file} (the bed file to write) in some argument",
            ));
        }
        for (k, v) in [
            (
                "estimate.particle_steps_per_run",
                self.estimate.particle_steps_per_run,
            ),
            (
                "estimate.particle_steps_per_s",
                self.estimate.particle_steps_per_s,
            ),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(k, v, "a finite number > 0"));
                }
            }
        }
        Ok(())
    }

    fn validate_executor(&self) -> Result<()> {
        let e = &self.executor;
        if e.command.is_empty() || e.command[0].is_empty() {
            return Err(bad(
                "executor.command",
                format!("{:?}", e.command),
                "a program and its arguments, e.g. [\"{exe}\", \"run\", \"{dir}/scenario.toml\", \"--out\", \"{dir}\"]",
            ));
        }
        if !e.command.iter().any(|a| a.contains("{dir}")) {
            return Err(bad(
                "executor.command",
                format!("{:?}", e.command),
                "must contain {dir} (the run directory) in some argument",
            ));
        }
        if let Some(t) = e.threads_per_run {
            if !(1..=1024).contains(&t) {
                return Err(bad("executor.threads_per_run", t, "1 to 1024"));
            }
        }
        match e.kind.as_str() {
            "local" => {
                if let Some(p) = e.parallel {
                    if !(1..=1024).contains(&p) {
                        return Err(bad("executor.parallel", p, "1 to 1024 runs at a time"));
                    }
                }
                let slurm_only = [
                    ("executor.partition", e.partition.is_some()),
                    ("executor.time_limit", e.time_limit.is_some()),
                    ("executor.max_concurrent", e.max_concurrent.is_some()),
                    ("executor.extra_lines", !e.extra_lines.is_empty()),
                ];
                if let Some((k, _)) = slurm_only.iter().find(|(_, set)| *set) {
                    return Err(bad(*k, "(set)", "only with executor.kind = \"slurm\""));
                }
            }
            "slurm" => {
                if e.parallel.is_some() {
                    return Err(bad(
                        "executor.parallel",
                        e.parallel.unwrap_or(0),
                        "only with executor.kind = \"local\" (use max_concurrent for slurm)",
                    ));
                }
                if let Some(p) = &e.partition {
                    if p.is_empty() || p.chars().any(|c| c.is_whitespace()) {
                        return Err(bad(
                            "executor.partition",
                            p,
                            "a partition name without spaces",
                        ));
                    }
                }
                if let Some(t) = &e.time_limit {
                    if !valid_time_limit(t) {
                        return Err(bad(
                            "executor.time_limit",
                            t,
                            "[D-]HH:MM:SS or MM:SS, e.g. 02:00:00",
                        ));
                    }
                }
                if let Some(m) = e.max_concurrent {
                    if m == 0 {
                        return Err(bad("executor.max_concurrent", m, "at least 1"));
                    }
                }
                if let Some(l) = e.extra_lines.iter().find(|l| l.contains('\n')) {
                    return Err(bad("executor.extra_lines", l, "one line per entry"));
                }
            }
            k => return Err(bad("executor.kind", k, "local or slurm")),
        }
        Ok(())
    }
}

fn bad(
    field: impl Into<String>,
    value: impl std::fmt::Display,
    allowed: impl Into<String>,
) -> CampaignError {
    CampaignError::invalid(field, value, allowed)
}

/// `[D-]HH:MM:SS`, `HH:MM:SS`, `MM:SS` or minutes, as `sbatch --time` takes them.
fn valid_time_limit(t: &str) -> bool {
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    if let Some(d) = days {
        if d.is_empty() || !d.chars().all(|c| c.is_ascii_digit()) {
            return false;
        }
    }
    let parts: Vec<&str> = rest.split(':').collect();
    !parts.is_empty()
        && parts.len() <= 3
        && parts
            .iter()
            .all(|p| !p.is_empty() && p.len() <= 3 && p.chars().all(|c| c.is_ascii_digit()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
base_scenario = "base.toml"
target = 3.23205
[[factors]]
name = "C"
path = "interactions.soil-soil.rolling_friction"
low = 0.01
high = 0.41
"#;

    fn parse(text: &str) -> Result<CampaignConfig> {
        CampaignConfig::from_toml_str(text, Path::new("campaign.toml"))
    }

    #[test]
    fn defaults_are_the_papers_method() {
        let c = parse(GOOD).unwrap();
        assert_eq!(c.response, "adhered_mass_kg");
        assert_eq!(c.screening.runs, 12);
        assert_eq!(c.screening.alpha, 0.05);
        assert_eq!(c.response_surface.design, "box-behnken");
        assert_eq!(c.response_surface.center_points, 5);
        assert_eq!(c.executor.kind, "local");
        assert_eq!(c.executor.command, default_command());
        // Local runs share the cores: 16 cores, 3 at a time → 5 threads each; never 0.
        assert_eq!(default_local_threads(16, 3), 5);
        assert_eq!(default_local_threads(2, 4), 1);
        assert_eq!(default_local_threads(8, 1), 8);
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(c.executor.threads(), cores);
    }

    /// Each bad file must fail with a message naming the field (and the value where there is one).
    #[test]
    fn bad_files_name_the_field() {
        let cases: &[(&str, &str, &[&str])] = &[
            ("target = 3.23205", "target = 0.0", &["target", "`0`"]),
            (
                "high = 0.41",
                "high = 0.001",
                &["factors[0].high", "`0.001`", "greater than low"],
            ),
            ("low = 0.01", "low = nan", &["factors[0].low"]),
            (
                "name = \"C\"",
                "name = \"C D\"",
                &["factors[0].name", "`C D`"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\ncandidates = 0",
                &["candidates", "`0`", "1 to 20"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\ntolerance = 2.0",
                &["tolerance", "`2`"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\nfoo = 1",
                &["unknown field", "foo"],
            ),
            (
                "target = 3.23205",
                "target = \"x\"",
                &["target", "invalid type"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[screening]\nruns = 16",
                &["screening.runs", "`16`", "12, 20 or 24"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[screening]\nalpha = 1.5",
                &["screening.alpha", "`1.5`"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[screening]\nrunz = 12",
                &["unknown field", "runz"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[response_surface]\ndesign = \"taguchi\"",
                &["response_surface.design", "`taguchi`"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[executor]\nkind = \"pbs\"",
                &["executor.kind", "`pbs`", "local or slurm"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[executor]\nparallel = 0",
                &["executor.parallel", "`0`"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[executor]\npartition = \"gpu\"",
                &["executor.partition", "slurm"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[executor]\nkind = \"slurm\"\ntime_limit = \"2 hours\"",
                &["executor.time_limit", "`2 hours`"],
            ),
            (
                "target = 3.23205",
                "target = 3.2\n[executor]\ncommand = [\"sim\"]",
                &["executor.command", "{dir}"],
            ),
        ];
        for (from, to, needles) in cases {
            let text = GOOD.replacen(from, to, 1);
            assert_ne!(text, GOOD, "case {to} did not change the file");
            let e = parse(&text).unwrap_err();
            assert!(e.is_input(), "{e}");
            let msg = e.to_string();
            for n in *needles {
                assert!(msg.contains(n), "`{to}`: message `{msg}` lacks `{n}`");
            }
        }
    }

    #[test]
    fn duplicate_factors_and_too_many_factors_for_the_screening_are_refused() {
        let two = format!("{GOOD}\n[[factors]]\nname = \"C\"\npath = \"x\"\nlow = 0\nhigh = 1\n");
        let e = parse(&two).unwrap_err().to_string();
        assert!(e.contains("factors[1].name") && e.contains("unique"), "{e}");
        let mut many = GOOD.to_string();
        for i in 0..10 {
            many +=
                &format!("\n[[factors]]\nname = \"F{i}\"\npath = \"p{i}\"\nlow = 0\nhigh = 1\n");
        }
        // 11 factors in 12 runs leave no dummy column for the error.
        let e = parse(&many).unwrap_err().to_string();
        assert!(e.contains("screening.runs") && e.contains("dummy"), "{e}");
    }

    #[test]
    fn time_limits() {
        for ok in ["02:00:00", "1-00:00:00", "30:00", "90"] {
            assert!(valid_time_limit(ok), "{ok}");
        }
        for bad in ["", "2h", "1-", "::", "1:2:3:4"] {
            assert!(!valid_time_limit(bad), "{bad}");
        }
    }
}
