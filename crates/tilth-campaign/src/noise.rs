//! The noise stage and the replicates it sizes (SPEC §10). A DEM response is a random variable;
//! before the screening the campaign runs `[noise] replicates` runs at the centre point (every
//! factor at its middle level, each with its own seed), estimates the run-to-run standard
//! deviation σ̂ from them, and computes with [`tilth_doe::power`] the smallest effect
//! (ȳ₊ − ȳ₋) the Plackett-Burman screening detects at its α with the requested power. With a
//! stated `detectable_effect` (a fraction of the centre mean) it chooses the number of
//! replicates of every screening run — the smallest r ≤ `max_replicates` that reaches the power
//! — or says plainly that the design cannot resolve that effect.
//!
//! ```toml
//! [noise]
//! replicates = 5            # centre-point runs (0: no noise stage)
//! power = 0.8               # power of the screening's effect tests
//! detectable_effect = 0.10  # effect to detect, fraction of the centre mean (optional)
//! max_replicates = 4        # cap on the replicates of every screening run
//!
//! [verification]
//! replicates = 3            # runs per verified candidate (their mean and its interval)
//! confidence = 0.95         # level of the verification and target intervals
//! ```

use crate::config::CampaignConfig;
use crate::error::{CampaignError, Result};
use crate::result::{NoiseLine, NoiseResult, RunResult};
use serde::{Deserialize, Serialize};
use tilth_doe::power;
use tilth_doe::replicate;

/// `[noise]`: replicate runs at the centre point before the screening.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Centre-point runs (2 to 50; 0, the default, means no noise stage).
    #[serde(default)]
    pub replicates: usize,
    /// Power of the screening's effect tests at its α (in (α, 1); default 0.8).
    #[serde(default = "default_power")]
    pub power: f64,
    /// The effect (ȳ₊ − ȳ₋) the screening must detect, as a fraction of the centre mean
    /// (e.g. 0.10); when given, the replicates of every screening run are chosen for it.
    #[serde(default)]
    pub detectable_effect: Option<f64>,
    /// Cap on the replicates of every screening run (1 to 20; default 4).
    #[serde(default = "default_max_replicates")]
    pub max_replicates: usize,
}

fn default_power() -> f64 {
    0.8
}
fn default_max_replicates() -> usize {
    4
}

impl Default for NoiseSpec {
    fn default() -> Self {
        NoiseSpec {
            replicates: 0,
            power: default_power(),
            detectable_effect: None,
            max_replicates: default_max_replicates(),
        }
    }
}

/// `[verification]`: replicated verification runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerificationSpec {
    /// Runs per candidate (1 to 20; default 1). Their mean is the verified response.
    #[serde(default = "default_one")]
    pub replicates: usize,
    /// Confidence level of the intervals of the verified mean, the target mean and the model's
    /// prediction (in (0, 1); default 0.95).
    #[serde(default = "default_confidence")]
    pub confidence: f64,
}

fn default_one() -> usize {
    1
}
fn default_confidence() -> f64 {
    0.95
}

impl Default for VerificationSpec {
    fn default() -> Self {
        VerificationSpec {
            replicates: 1,
            confidence: default_confidence(),
        }
    }
}

fn bad(field: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> CampaignError {
    CampaignError::invalid(field, value, allowed)
}

/// Check `[noise]`, `[verification]` and the replicate fields of the designs.
pub fn validate(cfg: &CampaignConfig) -> Result<()> {
    let n = &cfg.noise;
    if n.replicates == 1 || n.replicates > 50 {
        return Err(bad(
            "noise.replicates",
            n.replicates,
            "0 (no noise stage) or 2 to 50 centre-point runs (σ needs two)",
        ));
    }
    let alpha = cfg.screening.alpha;
    if !(n.power > alpha && n.power < 1.0) {
        return Err(bad(
            "noise.power",
            n.power,
            format!("a probability in (screening.alpha = {alpha}, 1), e.g. 0.8"),
        ));
    }
    if !(1..=20).contains(&n.max_replicates) {
        return Err(bad("noise.max_replicates", n.max_replicates, "1 to 20"));
    }
    if let Some(d) = n.detectable_effect {
        if !(d.is_finite() && d > 0.0 && d <= 10.0) {
            return Err(bad(
                "noise.detectable_effect",
                d,
                "a fraction of the centre mean in (0, 10], e.g. 0.10 for 10 %",
            ));
        }
        if n.replicates == 0 {
            return Err(bad(
                "noise.detectable_effect",
                d,
                "only with noise.replicates ≥ 2 (the noise stage measures σ)",
            ));
        }
        if cfg.screening.replicates != 1 {
            return Err(bad(
                "screening.replicates",
                cfg.screening.replicates,
                "1 when noise.detectable_effect is set (the noise stage chooses the replicates)",
            ));
        }
    }
    if !(1..=20).contains(&cfg.screening.replicates) {
        return Err(bad(
            "screening.replicates",
            cfg.screening.replicates,
            "1 to 20",
        ));
    }
    if !(1..=10).contains(&cfg.response_surface.replicates) {
        return Err(bad(
            "response_surface.replicates",
            cfg.response_surface.replicates,
            "1 to 10",
        ));
    }
    let v = &cfg.verification;
    if !(1..=20).contains(&v.replicates) {
        return Err(bad("verification.replicates", v.replicates, "1 to 20"));
    }
    if !(v.confidence > 0.0 && v.confidence < 1.0) {
        return Err(bad(
            "verification.confidence",
            v.confidence,
            "a level in (0, 1), e.g. 0.95",
        ));
    }
    Ok(())
}

fn doe(context: &'static str) -> impl FnOnce(tilth_doe::DoeError) -> CampaignError {
    CampaignError::doe(context)
}

/// Percentage of `x` in `mean` (0 when the mean is 0).
fn percent(x: f64, mean: f64) -> f64 {
    if mean == 0.0 {
        0.0
    } else {
        100.0 * x / mean.abs()
    }
}

/// Analyse the noise stage: σ̂ of the centre-point runs `runs`, and the replicates of the
/// screening (see the module docs).
pub fn analyse(cfg: &CampaignConfig, runs: Vec<RunResult>) -> Result<NoiseResult> {
    let y: Vec<f64> = runs.iter().map(|r| r.response).collect();
    let spec = &cfg.noise;
    let mean = replicate::mean(&y);
    let sd = replicate::std_dev(&y);
    let df = y.len() - 1;
    let (sd_lo, sd_hi) =
        replicate::std_dev_interval(sd, df, 0.95).map_err(doe("noise stage: interval of σ"))?;
    let alpha = cfg.screening.alpha;
    let n_runs = cfg.screening.runs;
    let params = cfg.factors.len() + 1;
    let unit = &cfg.response_unit;
    let stated_abs = spec.detectable_effect.map(|f| f * mean.abs());
    let cap = spec.max_replicates.max(cfg.screening.replicates);
    let mut table = Vec::new();
    for r in 1..=cap {
        if n_runs * r <= params {
            continue;
        }
        let det = power::detectable_effect(sd, n_runs, r, params, alpha, spec.power)
            .map_err(doe("noise stage: detectable effect"))?;
        let pw = match stated_abs {
            Some(e) => Some(
                power::effect_power(e, sd, n_runs, r, params, alpha)
                    .map_err(doe("noise stage: power"))?
                    .power,
            ),
            None => None,
        };
        table.push(NoiseLine {
            replicates: r,
            runs: n_runs * r,
            df: n_runs * r - params,
            detectable_effect: det,
            detectable_percent: percent(det, mean),
            power: pw,
        });
    }
    let chosen = match stated_abs {
        Some(_) => table
            .iter()
            .find(|l| l.power.is_some_and(|p| p >= spec.power))
            .or(table.last()),
        None => table
            .iter()
            .find(|l| l.replicates == cfg.screening.replicates),
    }
    .cloned()
    .ok_or_else(|| {
        bad(
            "noise.max_replicates",
            spec.max_replicates,
            format!("enough replicates for more than {params} screening runs"),
        )
    })?;
    let resolved = stated_abs.map(|_| chosen.power.is_some_and(|p| p >= spec.power));
    let pct = |x: f64| format!("{:.1} %", percent(x, mean));
    let num = crate::report::num;
    let mut statement = format!(
        "{} centre-point runs gave a mean of {} {unit} and σ = {} {unit} (95 % interval {} to {} {unit}, {df} df): \
         CV {:.1} %.",
        y.len(),
        num(mean),
        num(sd),
        num(sd_lo),
        num(sd_hi),
        percent(sd, mean)
    );
    let design = format!(
        "{} replicate{} of each of the {n_runs} screening runs ({} runs, {} residual df)",
        chosen.replicates,
        if chosen.replicates == 1 { "" } else { "s" },
        chosen.runs,
        chosen.df
    );
    match (stated_abs, resolved) {
        (Some(e), Some(true)) => {
            statement += &format!(
                " To detect an effect of {} {unit} ({} of the centre mean) at α = {alpha} with {:.0} % power the \
                 screening needs {design}: power {:.1} %. The smallest effect it detects so is {} {unit} ({}).",
                num(e),
                pct(e),
                100.0 * spec.power,
                100.0 * chosen.power.unwrap_or(0.0),
                num(chosen.detectable_effect),
                pct(chosen.detectable_effect)
            );
        }
        (Some(e), _) => {
            statement += &format!(
                " The screening design CANNOT resolve the stated effect of {} {unit} ({} of the centre mean) at \
                 α = {alpha} with {:.0} % power: even with {design}, the most noise.max_replicates allows, its power \
                 is {:.1} %; the smallest effect it detects with {:.0} % power is {} {unit} ({}). Reduce the noise \
                 (response definition, scale), raise noise.max_replicates, or state a larger detectable_effect.",
                num(e),
                pct(e),
                100.0 * spec.power,
                100.0 * chosen.power.unwrap_or(0.0),
                100.0 * spec.power,
                num(chosen.detectable_effect),
                pct(chosen.detectable_effect)
            );
        }
        (None, _) => {
            statement += &format!(
                " With {design} the screening detects effects of {} {unit} ({} of the centre mean) or more at \
                 α = {alpha} with {:.0} % power; smaller effects may go unseen (set noise.detectable_effect to size \
                 the replicates for one).",
                num(chosen.detectable_effect),
                pct(chosen.detectable_effect),
                100.0 * spec.power
            );
        }
    }
    Ok(NoiseResult {
        runs,
        mean,
        std_dev: sd,
        std_dev_low: sd_lo,
        std_dev_high: sd_hi,
        cv_percent: percent(sd, mean),
        df,
        alpha,
        power: spec.power,
        screening_runs: n_runs,
        params,
        stated_effect: spec.detectable_effect,
        stated_effect_abs: stated_abs,
        replicates: chosen.replicates,
        max_replicates: spec.max_replicates,
        resolved,
        power_at_choice: chosen.power,
        detectable_at_choice: chosen.detectable_effect,
        table,
        statement,
    })
}

/// For the plan, before anything runs: the replicates the noise stage would choose for a
/// coefficient of variation `cv` (σ/mean) — (r, resolved, detectable effect as a fraction of
/// the centre mean at that r).
pub fn replicates_for_cv(cfg: &CampaignConfig, cv: f64) -> Result<(usize, bool, f64)> {
    let spec = &cfg.noise;
    let (n, p, a) = (
        cfg.screening.runs,
        cfg.factors.len() + 1,
        cfg.screening.alpha,
    );
    let r_fixed = cfg.screening.replicates;
    let det = |r: usize| power::detectable_effect(cv, n, r, p, a, spec.power);
    match spec.detectable_effect {
        Some(e) => {
            let c = power::replicates_for_effect(e, cv, n, p, a, spec.power, spec.max_replicates)
                .map_err(doe("plan: replicates"))?;
            Ok((
                c.replicates,
                c.resolved,
                det(c.replicates).map_err(doe("plan"))?,
            ))
        }
        None => Ok((r_fixed, true, det(r_fixed).map_err(doe("plan"))?)),
    }
}
