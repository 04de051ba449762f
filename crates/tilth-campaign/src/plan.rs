//! The plan of a campaign before anything runs: the stages, their runs and a cost estimate.
//! The screening is known exactly; the response-surface size depends on how many factors the
//! screening finds significant, so it is listed for every possible count; verification is
//! `candidates` runs (per refinement round too).
//!
//! Cost: wall time of one run = particle-steps of one run (particles × steps) / particle-steps
//! per second of one run; the campaign's time is that × runs / runs at a time. Each number is
//! taken from the first source that has it:
//! - particle-steps per second: the `--speed` given to `plan` ([`CostInputs::speed`]); the
//!   median `particle_steps_per_s` of the finished runs of the campaign directory (a previous
//!   or partial run of this campaign: measured, same scenario, machine and threads); the
//!   campaign's `[estimate] particle_steps_per_s`; a `summary.json` beside the base scenario;
//! - particle-steps per run: the median `particles × steps` of the campaign directory's
//!   finished runs; `[estimate] particle_steps_per_run`; the `summary.json` beside the base
//!   scenario.

use crate::config::CampaignConfig;
use crate::error::Result;
use crate::stats;
use std::fmt::Write;
use std::path::Path;

/// What one run costs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cost {
    /// Particle-steps of one run.
    pub particle_steps_per_run: Option<f64>,
    /// Particle-steps per second of one run.
    pub particle_steps_per_s: Option<f64>,
    /// Where the numbers come from.
    pub source: String,
}

impl Cost {
    /// Wall seconds of one run, when both numbers are known.
    pub fn seconds_per_run(&self) -> Option<f64> {
        Some(self.particle_steps_per_run? / self.particle_steps_per_s?)
    }
}

/// Measured numbers for the estimate beyond the campaign file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CostInputs {
    /// Particle-steps per second of one run, measured (e.g. `tilth bench`), from `--speed`.
    pub speed: Option<f64>,
    /// A campaign directory whose finished runs' `summary.json` give measured numbers.
    pub campaign_dir: Option<std::path::PathBuf>,
}

/// The campaign's cost per run from the campaign file alone (`[estimate]`, else the
/// `summary.json` beside the base scenario).
pub fn cost(cfg: &CampaignConfig, campaign_file: &Path) -> Cost {
    cost_with(cfg, campaign_file, &CostInputs::default())
}

use tilth_doe::effects::median;

/// What a run's `summary.json` says of its cost.
struct SummaryCost {
    /// particles × steps.
    per_run: Option<f64>,
    /// particle-steps per second.
    speed: Option<f64>,
    finished: bool,
}

/// The cost numbers of the summary at `path`; `None` when it cannot be read as JSON.
fn summary_cost(path: &Path) -> Option<SummaryCost> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let f = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    Some(SummaryCost {
        per_run: f("particles").zip(f("steps")).map(|(p, s)| p * s),
        speed: f("particle_steps_per_s"),
        finished: v.get("finished") == Some(&serde_json::Value::Bool(true)),
    })
}

/// Medians of (particles × steps, particle-steps/s) over the finished runs under
/// `dir/runs/*/summary.json`, and how many runs gave them.
pub fn measured_in_campaign(dir: &Path) -> (Option<f64>, Option<f64>, usize) {
    let mut per_run = Vec::new();
    let mut speed = Vec::new();
    let mut n = 0;
    let Ok(entries) = std::fs::read_dir(dir.join("runs")) else {
        return (None, None, 0);
    };
    for e in entries.flatten() {
        let Some(c) = summary_cost(&e.path().join(crate::rundir::SUMMARY)) else {
            continue;
        };
        if !c.finished {
            continue;
        }
        let mut used = false;
        if let Some(ps) = c.per_run {
            if ps > 0.0 {
                per_run.push(ps);
                used = true;
            }
        }
        if let Some(sp) = c.speed.filter(|v| v.is_finite() && *v > 0.0) {
            speed.push(sp);
            used = true;
        }
        n += usize::from(used);
    }
    (median(per_run), median(speed), n)
}

/// The campaign's cost per run from the sources in the module docs, best first.
pub fn cost_with(cfg: &CampaignConfig, campaign_file: &Path, inputs: &CostInputs) -> Cost {
    let mut per_run: Option<(f64, String)> = None;
    let mut speed: Option<(f64, String)> = inputs.speed.map(|v| {
        (
            v,
            "--speed (measured, given on the command line)".to_string(),
        )
    });
    if let Some(d) = &inputs.campaign_dir {
        let (ps, sp, n) = measured_in_campaign(d);
        let src = format!("median of {n} finished runs in {}", d.display());
        if per_run.is_none() {
            per_run = ps.map(|v| (v, src.clone()));
        }
        if speed.is_none() {
            speed = sp.map(|v| (v, src));
        }
    }
    if per_run.is_none() {
        per_run = cfg
            .estimate
            .particle_steps_per_run
            .map(|v| (v, "campaign [estimate]".to_string()));
    }
    if speed.is_none() {
        speed = cfg
            .estimate
            .particle_steps_per_s
            .map(|v| (v, "campaign [estimate]".to_string()));
    }
    if per_run.is_none() || speed.is_none() {
        let base = campaign_file
            .parent()
            .unwrap_or(Path::new("."))
            .join(&cfg.base_scenario);
        let summary = base.parent().unwrap_or(Path::new(".")).join("summary.json");
        if let Some(c) = summary_cost(&summary) {
            let src = summary.display().to_string();
            if per_run.is_none() {
                per_run = c.per_run.map(|v| (v, src.clone()));
            }
            if speed.is_none() {
                speed = c.speed.filter(|v| *v > 0.0).map(|v| (v, src));
            }
        }
    }
    let source = match (&per_run, &speed) {
        (Some((_, a)), Some((_, b))) if a == b => a.clone(),
        (Some((_, a)), Some((_, b))) => format!("particle-steps per run: {a}; speed: {b}"),
        (Some((_, a)), None) => a.clone(),
        (None, Some((_, b))) => b.clone(),
        (None, None) => String::new(),
    };
    Cost {
        particle_steps_per_run: per_run.map(|p| p.0),
        particle_steps_per_s: speed.map(|p| p.0),
        source,
    }
}

/// Runs of a twin target at its known parameters (0 for other targets).
fn twin_runs(cfg: &CampaignConfig) -> usize {
    match &cfg.target {
        crate::target::TargetSpec::Twin { replicates, .. } => *replicates,
        _ => 0,
    }
}

/// The stages before the screening (noise, twin target) in words, with the screening's
/// replicates as far as they are known before anything runs: (text, replicates with a CV of
/// 5 %, the most replicates).
fn pre_screening_text(cfg: &CampaignConfig) -> Result<(String, usize, usize)> {
    let mut s = String::new();
    let n = &cfg.noise;
    let r_fixed = cfg.screening.replicates;
    let mut r_typ = r_fixed;
    let mut r_max = r_fixed;
    if n.replicates > 0 {
        let _ = writeln!(
            s,
            "\nStage 0, noise: {} runs at the centre point (every factor at its middle level, each with its own \
             seed): their standard deviation σ, and the smallest effect the screening detects at α = {} with {:.0} % \
             power.",
            n.replicates,
            cfg.screening.alpha,
            100.0 * n.power
        );
        match n.detectable_effect {
            Some(e) => {
                let _ = writeln!(
                    s,
                    "  Replicates of every screening run: the fewest (1 to {}) that detect an effect of {:.1} % of \
                     the centre mean. By the coefficient of variation the noise stage may find:",
                    n.max_replicates,
                    100.0 * e
                );
                r_max = n.max_replicates;
            }
            None => {
                let _ = writeln!(
                    s,
                    "  The screening runs {r_fixed} time(s) each (no noise.detectable_effect); by the coefficient of \
                     variation the noise stage may find, the effect it detects:"
                );
            }
        }
        let _ = writeln!(
            s,
            "  {:>6}  {:>10}  {:>22}",
            "CV", "replicates", "detectable effect"
        );
        for cv in [0.02, 0.05, 0.10, 0.20, 0.40] {
            let (r, ok, det) = crate::noise::replicates_for_cv(cfg, cv)?;
            if cv == 0.05 {
                r_typ = r;
            }
            let _ = writeln!(
                s,
                "  {:>5.0} %  {:>10}  {:>20.1} %{}",
                100.0 * cv,
                r,
                100.0 * det,
                if ok {
                    ""
                } else {
                    "  the design cannot resolve the stated effect"
                }
            );
        }
    }
    if let crate::target::TargetSpec::Twin { replicates, .. } = &cfg.target {
        let _ = writeln!(
            s,
            "\nTarget: {replicates} runs at the known parameters (a twin experiment); their mean is the target, with \
             its {:.0} % interval.",
            100.0 * cfg.verification.confidence
        );
    }
    Ok((s, r_typ, r_max))
}

/// Human-readable seconds.
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86400.0)
    }
}

/// The plan as text from the campaign file alone (see [`plan_text_with`]).
pub fn plan_text(cfg: &CampaignConfig, campaign_file: &Path) -> Result<String> {
    plan_text_with(cfg, campaign_file, &CostInputs::default())
}

/// The plan as text (what `tilth calibrate plan` prints), the cost from [`cost_with`].
pub fn plan_text_with(
    cfg: &CampaignConfig,
    campaign_file: &Path,
    inputs: &CostInputs,
) -> Result<String> {
    let mut s = String::new();
    let design = stats::screening_design(&cfg.doe_factors(), cfg.screening.runs)?;
    let nf = cfg.factors.len();
    let _ = writeln!(
        s,
        "Campaign `{}`: response `{}` ({}), target {}",
        cfg.name,
        cfg.response,
        cfg.response_unit,
        cfg.target.describe()
    );
    let _ = writeln!(s, "\nFactors:");
    for f in &cfg.factors {
        let _ = writeln!(
            s,
            "  {:<8} {:<48} {} … {} {}",
            f.name, f.path, f.low, f.high, f.unit
        );
    }
    let (pre, r_typ, r_max) = pre_screening_text(cfg)?;
    s += &pre;
    let _ = writeln!(
        s,
        "\nStage 1, screening: {} ({} runs, {} dummy columns, α = {}){}",
        design.kind,
        design.n_runs(),
        design.n_columns() - nf,
        cfg.screening.alpha,
        if cfg.noise.detectable_effect.is_some() {
            format!(", every run 1 to {r_max} times as the noise stage chooses")
        } else if r_max > 1 {
            format!(", every run {r_max} times")
        } else {
            String::new()
        }
    );
    let _ = write!(s, "  {:<15}", "run");
    for c in &design.columns {
        let _ = write!(s, "{c:>5}");
    }
    let _ = writeln!(s);
    for i in 0..design.n_runs() {
        let _ = write!(s, "  {:<15}", format!("screening-{:03}", i + 1));
        for v in design.row(i) {
            let _ = write!(s, "{:>5}", format!("{v:+}"));
        }
        let _ = writeln!(s);
    }
    if let Some(t) = &cfg.tracking {
        let _ = writeln!(
            s,
            "  Tracking: the report correlates `{}` with `{}` over these design points (each the mean of its \
             replicates): does the calibrated response follow the quantity it stands for?",
            cfg.response, t.reference
        );
    }
    let (kmin, kmax) = stats::surface_factor_limits(&cfg.response_surface);
    let _ = writeln!(
        s,
        "\nStage 2, response surface: {} with {} centre points on the significant factors \
         ({kmin} to {kmax}; the others held at their middle level). Runs by number of factors:",
        cfg.response_surface.design, cfg.response_surface.center_points
    );
    let mut rsm = Vec::new();
    for k in kmin..=kmax.min(nf.max(kmin)) {
        if let Some(n) = stats::surface_runs(k, &cfg.response_surface) {
            let _ = writeln!(s, "  {k} factors: {n} runs");
            rsm.push((k, n));
        }
    }
    let rv = cfg.verification.replicates;
    let rs = cfg.response_surface.replicates;
    if rs > 1 {
        let _ = writeln!(
            s,
            "  (every response-surface run {rs} times: the counts above × {rs})"
        );
    }
    let _ = writeln!(
        s,
        "\nStage 3, verification: {} runs ({} candidate solutions of ŷ = target, spread over the solution set{}).",
        cfg.candidates * rv,
        cfg.candidates,
        if rv > 1 {
            format!(
                ", each run {rv} times: the verified mean with its {:.0} % interval",
                100.0 * cfg.verification.confidence
            )
        } else {
            String::new()
        }
    );
    if cfg.refinement_rounds > 0 {
        let _ = writeln!(
            s,
            "Refinement: up to {} more rounds (response surface + verification) if the best relative error exceeds {:.2} %.",
            cfg.refinement_rounds,
            100.0 * cfg.tolerance
        );
    }
    let k_typ = kmin.max(3.min(nf)).min(kmax);
    let n_typ = stats::surface_runs(k_typ, &cfg.response_surface).unwrap_or(0);
    let n_max = rsm.last().map_or(0, |r| r.1);
    let before = cfg.noise.replicates + twin_runs(cfg);
    let total_typ = before + design.n_runs() * r_typ + n_typ * rs + cfg.candidates * rv;
    let total_max = before
        + design.n_runs() * r_max
        + (n_max * rs + cfg.candidates * rv) * (1 + cfg.refinement_rounds);
    let _ = writeln!(
        s,
        "\nTotal runs: {total_typ} with {k_typ} significant factors{}; at most {total_max}.",
        if cfg.noise.detectable_effect.is_some() {
            format!(" and the {r_typ} screening replicate(s) of a CV of 5 %")
        } else {
            String::new()
        }
    );
    let c = cost_with(cfg, campaign_file, inputs);
    let par = if cfg.executor.kind == "local" {
        cfg.executor.parallel()
    } else {
        1
    };
    match (c.particle_steps_per_run, c.seconds_per_run()) {
        (Some(ps), Some(t)) => {
            let _ = writeln!(
                s,
                "Cost: {ps:.3e} particle-steps per run at {:.3e} particle-steps/s = {} per run ({}); \
                 {} for {total_typ} runs, {} at most ({} runs at a time).",
                c.particle_steps_per_s.unwrap_or(0.0),
                duration(t),
                c.source,
                duration(t * total_typ as f64 / par as f64),
                duration(t * total_max as f64 / par as f64),
                par
            );
        }
        (Some(ps), None) => {
            let _ = writeln!(s, "Cost: {ps:.3e} particle-steps per run, {:.3e} for {total_typ} runs; no throughput known (give --speed PARTICLE_STEPS_PER_S, e.g. from `tilth bench`, or set [estimate] particle_steps_per_s).", ps * total_typ as f64);
        }
        _ => {
            let _ = writeln!(s, "Cost: unknown; set [estimate] particle_steps_per_run and particle_steps_per_s (or give --speed), or put a summary.json of a base-scenario run beside it.");
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_counts_the_papers_runs_and_cost() {
        let mut text = String::from(
            "base_scenario = \"nowhere.toml\"\ntarget = 3.23205\ncandidates = 4\n[estimate]\nparticle_steps_per_run = 3.6e10\nparticle_steps_per_s = 1.0e7\n",
        );
        for (i, n) in ["A", "B", "C", "D", "E", "F", "G", "H"].iter().enumerate() {
            text += &format!("[[factors]]\nname = \"{n}\"\npath = \"p{i}\"\nlow = 0\nhigh = 1\n");
        }
        let cfg = CampaignConfig::from_toml_str(&text, Path::new("c.toml")).unwrap();
        let p = plan_text(&cfg, Path::new("c.toml")).unwrap();
        // Paper: 12 PB runs, 17 BBD runs for 3 factors, then the verifications (here 4).
        assert!(
            p.contains("plackett-burman-12 (12 runs, 3 dummy columns"),
            "{p}"
        );
        assert!(p.contains("3 factors: 17 runs"), "{p}");
        assert!(
            p.contains("Total runs: 33 with 3 significant factors"),
            "{p}"
        );
        // 3.6e10 / 1e7 = 3600 s = 60 min per run; 33 runs one at a time = 33 h.
        assert!(
            p.contains("60.0 min per run") && p.contains("33.0 h for 33 runs"),
            "{p}"
        );
        // The PB generator row + + − + + + − − − + − (SPEC §7) is run 1.
        assert!(
            p.contains("screening-001     +1   +1   -1   +1   +1   +1   -1   -1   -1   +1   -1"),
            "{p}"
        );
    }

    #[test]
    fn a_measured_speed_is_used_before_the_estimate() {
        let text = "base_scenario = \"nowhere.toml\"\ntarget = 3.2\n[estimate]\nparticle_steps_per_run = 3.6e10\nparticle_steps_per_s = 1.0e7\n[[factors]]\nname = \"A\"\npath = \"p\"\nlow = 0\nhigh = 1\n";
        let cfg = CampaignConfig::from_toml_str(text, Path::new("c.toml")).unwrap();
        let file = Path::new("c.toml");
        // The estimate alone: 3.6e10 / 1e7 = 3600 s.
        assert_eq!(cost(&cfg, file).seconds_per_run(), Some(3600.0));
        // --speed wins over [estimate]: 3.6e10 / 2e7 = 1800 s.
        let c = cost_with(
            &cfg,
            file,
            &CostInputs {
                speed: Some(2.0e7),
                campaign_dir: None,
            },
        );
        assert_eq!(c.seconds_per_run(), Some(1800.0));
        assert!(c.source.contains("--speed"), "{}", c.source);
        // Finished runs of the campaign directory: medians of their summaries (an unfinished
        // run and a run without a summary do not count).
        let d = std::env::temp_dir().join(format!("tilth-plan-measured-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        for (name, speed, finished) in [
            ("r1", 4.0e7, true),
            ("r2", 6.0e7, true),
            ("r3", 5.0e7, true),
            ("r4", 1.0e3, false),
        ] {
            let r = d.join("runs").join(name);
            std::fs::create_dir_all(&r).unwrap();
            std::fs::write(
                r.join("summary.json"),
                format!("{{\"finished\": {finished}, \"particles\": 2000, \"steps\": 50000, \"particle_steps_per_s\": {speed}}}"),
            )
            .unwrap();
        }
        std::fs::create_dir_all(d.join("runs/r5")).unwrap();
        let inputs = CostInputs {
            speed: None,
            campaign_dir: Some(d.clone()),
        };
        let c = cost_with(&cfg, file, &inputs);
        assert_eq!(c.particle_steps_per_run, Some(1.0e8));
        assert_eq!(c.particle_steps_per_s, Some(5.0e7));
        assert_eq!(c.seconds_per_run(), Some(2.0));
        assert!(
            c.source.contains("median of 3 finished runs"),
            "{}",
            c.source
        );
        let p = plan_text_with(&cfg, file, &inputs).unwrap();
        assert!(
            p.contains("at 5.000e7 particle-steps/s = 2 s per run"),
            "{p}"
        );
        // --speed still wins over the measured runs for the speed, not for the run size.
        let c = cost_with(
            &cfg,
            file,
            &CostInputs {
                speed: Some(1.0e8),
                ..inputs
            },
        );
        assert_eq!(c.seconds_per_run(), Some(1.0));
        let _ = std::fs::remove_dir_all(&d);
    }
}
