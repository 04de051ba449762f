//! The check of a campaign before any run starts (issue 16): `tilth calibrate plan` and `run`
//! validate the base scenario and every run's scenario as `tilth scenario check` would, the
//! response key and the target.
//!
//! This crate does not know the simulator (it runs it as a process), so the simulator's own
//! checks come in as a [`Simulator`]: the scenario check and the response keys of its summary.
//! They apply only when the executor runs tilth itself (`{exe} run …`); a campaign with another
//! simulator gets the checks of the campaign file alone.
//!
//! The scenarios checked: every screening run (each factor at its low and high level), and
//! where the response-surface design reaches beyond the factor ranges (a circumscribed central
//! composite design) each factor at its axial levels mid ± α·half-range, the others at mid.

use crate::campaign::Campaign;
use crate::config::CampaignConfig;
use crate::error::{CampaignError, Result};
use crate::patch;
use crate::stats;
use std::path::Path;

/// A scenario check: (TOML text, origin) → its warnings, or why a run of it would be refused.
pub type ScenarioCheck<'a> = &'a dyn Fn(&str, &str) -> std::result::Result<Vec<String>, String>;

/// The simulator's checks.
pub struct Simulator<'a> {
    /// Check one scenario (TOML text; `origin` names it in messages): `Err(message)` when a run
    /// of it would be refused, else its warnings.
    pub check_scenario: ScenarioCheck<'a>,
    /// Whether `key` is a response the simulator's summary has: `Err(words)` naming the keys
    /// it has when not.
    pub response: &'a dyn Fn(&str) -> std::result::Result<(), String>,
    /// Whether every response of the simulator is ≥ 0 (masses, counts): the target must be
    /// positive then.
    pub responses_non_negative: bool,
}

/// Whether the campaign's executor runs tilth itself (`{exe} run …`).
pub fn runs_tilth(cfg: &CampaignConfig) -> bool {
    let c = &cfg.executor.command;
    c.first().map(String::as_str) == Some("{exe}") && c.get(1).map(String::as_str) == Some("run")
}

/// The base scenario's text for the campaign file `campaign_file` (an input error when it
/// cannot be read).
pub fn read_base(
    cfg: &CampaignConfig,
    campaign_file: &Path,
) -> Result<(String, std::path::PathBuf)> {
    let base_path = campaign_file
        .parent()
        .unwrap_or(Path::new("."))
        .join(&cfg.base_scenario);
    let text = std::fs::read_to_string(&base_path).map_err(|e| {
        CampaignError::invalid(
            "base_scenario",
            base_path.display(),
            format!("a readable scenario file (relative to the campaign file): {e}"),
        )
    })?;
    Ok((text, base_path))
}

/// Check the campaign `cfg` with base scenario `base_text` (from `base_path`) before any run;
/// returns the warnings. The first problem is an input error naming the field, and for a run's
/// scenario the run and its factor values.
pub fn check(
    cfg: &CampaignConfig,
    base_text: &str,
    base_path: &Path,
    sim: Option<&Simulator<'_>>,
) -> Result<Vec<String>> {
    let base = Campaign::check_base(cfg, base_text, base_path)?;
    let Some(sim) = sim.filter(|_| runs_tilth(cfg)) else {
        return Ok(Vec::new());
    };
    (sim.response)(&cfg.response)
        .map_err(|why| CampaignError::invalid("response", &cfg.response, why))?;
    let target = cfg.target.fixed_value();
    if sim.responses_non_negative && target.is_some_and(|t| t.is_nan() || t <= 0.0) {
        return Err(CampaignError::invalid(
            "target",
            cfg.target.describe(),
            format!(
                "a number > 0: the response `{}` is never negative",
                cfg.response
            ),
        ));
    }
    let mut warnings: Vec<String> = Vec::new();
    (sim.check_scenario)(base_text, &base_path.display().to_string())
        .map(|w| warnings.extend(w))
        .map_err(|why| CampaignError::invalid("base_scenario", base_path.display(), why))?;
    for (name, values) in runs(cfg)? {
        let mut doc = base.clone();
        let mut said = Vec::new();
        for (f, &v) in cfg.factors.iter().zip(&values) {
            patch::set_number(&mut doc, &f.path, v)?;
            said.push(format!("{} = {v}", f.name));
        }
        if !cfg.seeds.seed_path.is_empty() {
            patch::set_integer(&mut doc, &cfg.seeds.seed_path, cfg.seeds.runs as i64)?;
        }
        let text = toml::to_string(&doc)
            .map_err(|e| CampaignError::invalid("base_scenario", "(document)", e.to_string()))?;
        match (sim.check_scenario)(&text, &format!("run {name}")) {
            Ok(w) => {
                for w in w {
                    if !warnings.contains(&w) {
                        warnings.push(w);
                    }
                }
            }
            Err(why) => {
                return Err(CampaignError::invalid(
                    "factors",
                    said.join(", "),
                    format!(
                        "values every run's scenario accepts; the scenario of run {name} is \
                         refused: {why}"
                    ),
                ))
            }
        }
    }
    Ok(warnings)
}

/// (name, value of every factor) of the scenarios to check (module doc).
fn runs(cfg: &CampaignConfig) -> Result<Vec<(String, Vec<f64>)>> {
    let design = stats::screening_design(&cfg.doe_factors(), cfg.screening.runs)?;
    let mut out = Vec::new();
    for i in 0..design.n_runs() {
        let values = stats::run_values(&cfg.factors, &design, i);
        out.push((format!("screening-{:03}", i + 1), values));
    }
    // the largest coded level the response-surface design can reach
    let (kmin, kmax) = stats::surface_factor_limits(&cfg.response_surface);
    let nf = cfg.factors.len();
    let mut alpha: f64 = 1.0;
    for k in kmin..=kmax.min(nf) {
        if let Ok(d) = stats::surface_design(&cfg.doe_factors()[..k], &cfg.response_surface) {
            for i in 0..d.n_runs() {
                for &c in &d.row(i)[..k] {
                    alpha = alpha.max(c.abs());
                }
            }
        }
    }
    if alpha > 1.0 + 1e-9 {
        let mid: Vec<f64> = cfg.factors.iter().map(|f| 0.5 * (f.low + f.high)).collect();
        for (j, f) in cfg.factors.iter().enumerate() {
            for sign in [-1.0, 1.0] {
                let mut v = mid.clone();
                v[j] = mid[j] + sign * alpha * 0.5 * (f.high - f.low);
                out.push((
                    format!(
                        "rsm axial point {}{} (α = {alpha:.4})",
                        if sign < 0.0 { "−" } else { "+" },
                        f.name
                    ),
                    v,
                ));
            }
        }
    }
    Ok(out)
}
