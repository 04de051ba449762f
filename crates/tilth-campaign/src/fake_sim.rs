//! **Test double** of the simulator (`tilth run`), for the campaign's tests and for trying a
//! campaign without the DEM: it reads a run's `scenario.toml`, evaluates the paper's fitted
//! model Eq. (6) (Processes 2021, 9, 845, §3.1.2) in coded units of three of the scenario's
//! numbers, adds seeded Gaussian noise, and writes `summary.json` (the layout of `tilth run`'s
//! summary, response `responses.adhered_mass_kg`) and `timeseries.csv`, and rewrites
//! `scenario.toml` in canonical form as `tilth run --out DIR` does. It is NOT a
//! simulation. The binary `tilth-fake-sim` calls [`simulate`].
//!
//! Truth (kg):
//!
//! ```text
//! Q = 3.26 − 0.3X₁ − 0.18X₂ + 0.53X₃ − 0.078X₁X₂ − 0.065X₁X₃ + 0.015X₂X₃
//!     + 0.22X₁² + 0.48X₂² − 0.072X₃²
//! ```
//!
//! with X₁ the coded `interactions.soil-soil.rolling_friction` (0.01…0.41), X₂ the coded
//! `interactions.soil-steel.static_friction` (0.1…1.1) and X₃ the coded
//! `interactions.soil-soil.surface_energy` (50…100 J/m², paper Table 2). Every other number of
//! the scenario has no effect.
//!
//! Controls: `[fake] noise_sd` in the scenario (kg, default 0); the noise stream is seeded by
//! the scenario's `seed`. For tests of failures and resumption, the campaign directory (two
//! levels above the run directory) may hold `fake-fail.txt` (run names, one a line: those runs
//! exit with status 1 and no summary), and every call appends the run name to
//! `invocations.log` there (`NAME resumed` for a call with `--resume`).
//!
//! How the response was read, as `tilth run`'s summary has it (SPEC §10): the summary's
//! `response` object says rule `at_rest`, read at 3.5 s, at rest since 2.9 s, loose soil at
//! 0.002 m/s, no drift — unless the run is listed in `fake-restless.txt` of the campaign
//! directory (or its scenario has `[fake] at_rest = false`): then `at_rest` is false, with no
//! rest time, 0.3 m/s and a drift of −0.02 kg, as a run read while soil still falls off the tool.
//!
//! Checkpoints, as `tilth run` has them: a finished run leaves `checkpoint.json` (the number of
//! time-series rows written and the response). A run listed in `fake-kill.txt` of the campaign
//! directory that is started afresh writes the first half of its time series and
//! `checkpoint.json`, prints `checkpoint written`, and then kills itself with SIGKILL (as if
//! killed mid-run; use it only with child processes, never with an in-process executor). With
//! `--resume` ([`simulate_with`]) it reads `checkpoint.json` (an error when there is none, as
//! `tilth run --resume`), prints `resumed from checkpoint.json at row N`, appends the rest of the
//! time series and writes the same summary an uninterrupted run writes.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use std::path::Path;

/// The scenario paths and ranges (low, high) of X₁, X₂, X₃.
pub const FACTORS: [(&str, f64, f64); 3] = [
    ("interactions.soil-soil.rolling_friction", 0.01, 0.41),
    ("interactions.soil-steel.static_friction", 0.1, 1.1),
    ("interactions.soil-soil.surface_energy", 50.0, 100.0),
];

/// Paper Eq. (6): intercept, X₁, X₂, X₃, X₁X₂, X₁X₃, X₂X₃, X₁², X₂², X₃² (kg, coded units).
pub const EQ6: [f64; 10] = [
    3.26, -0.3, -0.18, 0.53, -0.078, -0.065, 0.015, 0.22, 0.48, -0.072,
];

/// The noise-free response at coded (X₁, X₂, X₃), kg.
pub fn truth(x: [f64; 3]) -> f64 {
    let b = EQ6;
    b[0] + b[1] * x[0]
        + b[2] * x[1]
        + b[3] * x[2]
        + b[4] * x[0] * x[1]
        + b[5] * x[0] * x[2]
        + b[6] * x[1] * x[2]
        + b[7] * x[0] * x[0]
        + b[8] * x[1] * x[1]
        + b[9] * x[2] * x[2]
}

/// Coded X of an actual value of factor `j`.
pub fn coded(j: usize, actual: f64) -> f64 {
    let (_, lo, hi) = FACTORS[j];
    (actual - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
}

/// A standard normal deviate (Box-Muller) from `rng`.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>(); // (0, 1]
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn number(doc: &toml::Value, path: &str) -> Result<f64, String> {
    crate::patch::get_number(doc, path).map_err(|e| e.to_string())
}

/// Rows of the fake time series (`time_s` = 0, 0.05, …, 3.5 s).
const ROWS: usize = 71;

/// The fake time-series row `i` of a run with final response `y`.
fn row(i: usize, y: f64) -> String {
    let t = 0.05 * i as f64;
    format!("{t},{}\n", y * (1.0 - (-t / 0.5).exp()))
}

/// Play one run in `dir` afresh: see the module docs.
pub fn simulate(dir: &Path) -> Result<(), String> {
    simulate_with(dir, false)
}

fn listed(campaign: Option<&Path>, file: &str, name: &str) -> bool {
    campaign
        .and_then(|c| std::fs::read_to_string(c.join(file)).ok())
        .is_some_and(|list| list.lines().any(|l| l.trim() == name))
}

/// Kill this process with SIGKILL (falls back to abort where `kill` is missing).
fn kill_self() -> ! {
    let _ = std::io::stdout().flush();
    let _ = std::process::Command::new("kill")
        .args(["-KILL", &std::process::id().to_string()])
        .status();
    std::thread::sleep(std::time::Duration::from_secs(5));
    std::process::abort()
}

/// Append `line` to `invocations.log` of the campaign directory `campaign`, in one write(2):
/// with O_APPEND, the lines of concurrent runs do not interleave.
fn log_invocation(campaign: &Path, line: &str) {
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(campaign.join("invocations.log"))
    {
        let _ = f.write_all(format!("{line}\n").as_bytes());
    }
}

/// Stand-in for `tilth bed make SCENARIO --out FILE` (a campaign's shared bed): writes a small
/// JSON file naming the scenario's seed — not a bed — and appends `bed` to `invocations.log` of
/// the campaign directory (two levels above `file`, `CAMPAIGN/bed/bed.json`). Fails, writing
/// nothing, when the campaign directory holds `fake-fail.txt` listing `bed`.
pub fn make_bed(scenario: &Path, file: &Path) -> Result<(), String> {
    let campaign = file.parent().and_then(Path::parent);
    if let Some(c) = campaign {
        log_invocation(c, "bed");
        if listed(Some(c), "fake-fail.txt", "bed") {
            return Err("fake failure of the bed (listed in fake-fail.txt)".into());
        }
    }
    let text =
        std::fs::read_to_string(scenario).map_err(|e| format!("{}: {e}", scenario.display()))?;
    let doc: toml::Value =
        toml::from_str(&text).map_err(|e| format!("{}: {e}", scenario.display()))?;
    let seed = doc
        .get("seed")
        .and_then(toml::Value::as_integer)
        .unwrap_or(0);
    tilth_doe::write_atomic(
        file,
        format!("{{\"fake_bed\": true, \"seed\": {seed}}}\n").as_bytes(),
    )
    .map_err(|e| format!("{}: {e}", file.display()))
}

/// Play one run in `dir`; `resume`: continue from `checkpoint.json` (`--resume`). See the
/// module docs.
pub fn simulate_with(dir: &Path, resume: bool) -> Result<(), String> {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let campaign = dir.parent().and_then(Path::parent);
    if let Some(c) = campaign {
        log_invocation(
            c,
            &format!("{name}{}", if resume { " resumed" } else { "" }),
        );
        if listed(Some(c), "fake-fail.txt", &name) {
            return Err(format!("fake failure of {name} (listed in fake-fail.txt)"));
        }
    }
    let scen_path = dir.join("scenario.toml");
    let text =
        std::fs::read_to_string(&scen_path).map_err(|e| format!("{}: {e}", scen_path.display()))?;
    let doc: toml::Value =
        toml::from_str(&text).map_err(|e| format!("{}: {e}", scen_path.display()))?;
    let mut x = [0.0; 3];
    for (j, (path, _, _)) in FACTORS.iter().enumerate() {
        x[j] = coded(j, number(&doc, path)?);
    }
    let seed = doc
        .get("seed")
        .and_then(toml::Value::as_integer)
        .unwrap_or(0) as u64;
    let sd = doc
        .get("fake")
        .and_then(|f| f.get("noise_sd"))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .unwrap_or(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let y = truth(x) + sd * normal(&mut rng);
    let w = |f: &str, s: &str| {
        tilth_doe::write_atomic(&dir.join(f), s.as_bytes()).map_err(|e| format!("{f}: {e}"))
    };
    let checkpoint = |rows: usize| {
        w(
            "checkpoint.json",
            &serde_json::json!({"run": name, "rows_written": rows, "response": y}).to_string(),
        )
    };
    let (mut ts, first) = if resume {
        let path = dir.join("checkpoint.json");
        let cp: serde_json::Value = std::fs::read_to_string(&path)
            .map_err(|e| format!("--resume: cannot read {}: {e}", path.display()))
            .and_then(|t| {
                serde_json::from_str(&t)
                    .map_err(|e| format!("--resume: {} is not a checkpoint: {e}", path.display()))
            })?;
        let rows = cp
            .get("rows_written")
            .and_then(serde_json::Value::as_u64)
            .ok_or("--resume: the checkpoint has no rows_written")? as usize;
        let ts = std::fs::read_to_string(dir.join("timeseries.csv"))
            .map_err(|e| format!("--resume: timeseries.csv: {e}"))?;
        if ts.lines().count() != rows + 1 {
            return Err(format!(
                "--resume: timeseries.csv has {} rows, the checkpoint {rows}",
                ts.lines().count().saturating_sub(1)
            ));
        }
        println!(
            "tilth-fake-sim (test double): {name}: resumed from checkpoint.json at row {rows}"
        );
        (ts, rows)
    } else {
        (String::from("time_s,adhered_mass_kg\n"), 0)
    };
    if !resume && listed(campaign, "fake-kill.txt", &name) {
        let half = ROWS / 2;
        for i in 0..half {
            ts += &row(i, y);
        }
        w("timeseries.csv", &ts)?;
        checkpoint(half)?;
        println!(
            "tilth-fake-sim (test double): {name}: checkpoint written at row {half}; killed (listed in fake-kill.txt)"
        );
        kill_self();
    }
    let at_rest = !listed(campaign, "fake-restless.txt", &name)
        && doc
            .get("fake")
            .and_then(|f| f.get("at_rest"))
            .and_then(toml::Value::as_bool)
            .unwrap_or(true);
    let response = if at_rest {
        serde_json::json!({
            "rule": "at_rest", "read_at_s": 3.5, "window_s": 0.2, "readings": 1,
            "at_rest": true, "rest_since_s": 2.9, "rest_speed_m_s": 0.01, "rest_time_s": 0.2,
            "loose_speed_m_s": 0.002, "adhered_mass_drift_kg": 0.0,
        })
    } else {
        serde_json::json!({
            "rule": "at_rest", "read_at_s": 3.5, "window_s": 0.2, "readings": 1,
            "at_rest": false, "rest_since_s": null, "rest_speed_m_s": 0.01, "rest_time_s": 0.2,
            "loose_speed_m_s": 0.3, "adhered_mass_drift_kg": -0.02,
        })
    };
    println!("tilth-fake-sim (test double): {name}: X = {x:?}, seed {seed}, adhered_mass_kg = {y}");
    let summary = serde_json::json!({
        "tilth_version": "fake",
        "seed": seed,
        "particles": 1000,
        "steps": 100,
        "wall_time_s": 0.001,
        "particle_steps_per_s": 1.0e8,
        "finished": true,
        "stopped_by": null,
        // a second response that follows the first exactly (the `[tracking]` tests)
        "responses": { "adhered_mass_kg": y, "contact_mass_kg": 0.25 * y },
        "response": response,
    });
    for i in first..ROWS {
        ts += &row(i, y);
    }
    w("timeseries.csv", &ts)?;
    checkpoint(ROWS)?;
    w(
        "summary.json",
        &serde_json::to_string_pretty(&summary).expect("json"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truth_is_equation_6() {
        assert_eq!(truth([0.0; 3]), 3.26);
        // At X = (1, 1, 1) every coefficient counts once.
        assert!((truth([1.0; 3]) - EQ6.iter().sum::<f64>()).abs() < 1e-12);
        assert!((coded(2, 61.55) - (-0.538)).abs() < 1e-12);
    }
}
