//! The plan of a campaign before anything runs: the stages, their runs and a cost estimate.
//! The screening is known exactly; the response-surface size depends on how many factors the
//! screening finds significant, so it is listed for every possible count; verification is
//! `candidates` runs (per refinement round too).
//!
//! Cost: particle-steps of one run (particles × steps) from the campaign's `[estimate]` or,
//! failing that, from a `summary.json` next to the base scenario (a run of it); time at the
//! measured particle-steps per second of one run (same sources), divided by the runs at a time.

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

/// The campaign's cost per run: `[estimate]`, else `summary.json` beside the base scenario.
pub fn cost(cfg: &CampaignConfig, campaign_file: &Path) -> Cost {
    let mut c = Cost {
        particle_steps_per_run: cfg.estimate.particle_steps_per_run,
        particle_steps_per_s: cfg.estimate.particle_steps_per_s,
        source: "campaign [estimate]".into(),
    };
    if c.particle_steps_per_run.is_some() && c.particle_steps_per_s.is_some() {
        return c;
    }
    let base = campaign_file
        .parent()
        .unwrap_or(Path::new("."))
        .join(&cfg.base_scenario);
    let summary = base.parent().unwrap_or(Path::new(".")).join("summary.json");
    if let Some(v) = std::fs::read_to_string(&summary)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    {
        let f = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
        if c.particle_steps_per_run.is_none() {
            c.particle_steps_per_run = f("particles").zip(f("steps")).map(|(p, s)| p * s);
        }
        if c.particle_steps_per_s.is_none() {
            c.particle_steps_per_s = f("particle_steps_per_s").filter(|v| *v > 0.0);
        }
        c.source = format!("campaign [estimate] and {}", summary.display());
    }
    c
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

/// The plan as text (what `tilth calibrate plan` prints).
pub fn plan_text(cfg: &CampaignConfig, campaign_file: &Path) -> Result<String> {
    let mut s = String::new();
    let design = stats::screening_design(&cfg.doe_factors(), cfg.screening.runs)?;
    let nf = cfg.factors.len();
    let _ = writeln!(
        s,
        "Campaign `{}`: response `{}` ({}), target {}",
        cfg.name, cfg.response, cfg.response_unit, cfg.target
    );
    let _ = writeln!(s, "\nFactors:");
    for f in &cfg.factors {
        let _ = writeln!(
            s,
            "  {:<8} {:<48} {} … {} {}",
            f.name, f.path, f.low, f.high, f.unit
        );
    }
    let _ = writeln!(
        s,
        "\nStage 1, screening: {} ({} runs, {} dummy columns, α = {})",
        design.kind,
        design.n_runs(),
        design.n_columns() - nf,
        cfg.screening.alpha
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
    let _ = writeln!(
        s,
        "\nStage 3, verification: {} runs (one per candidate solution of ŷ = {}).",
        cfg.candidates, cfg.target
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
    let total_typ = design.n_runs() + n_typ + cfg.candidates;
    let total_max = design.n_runs() + (n_max + cfg.candidates) * (1 + cfg.refinement_rounds);
    let _ = writeln!(
        s,
        "\nTotal runs: {total_typ} with {k_typ} significant factors; at most {total_max}."
    );
    let c = cost(cfg, campaign_file);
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
            let _ = writeln!(s, "Cost: {ps:.3e} particle-steps per run, {:.3e} for {total_typ} runs; no throughput known (set [estimate] particle_steps_per_s, from `tilth bench`).", ps * total_typ as f64);
        }
        _ => {
            let _ = writeln!(s, "Cost: unknown; set [estimate] particle_steps_per_run and particle_steps_per_s, or put a summary.json of a base-scenario run beside it.");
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
}
