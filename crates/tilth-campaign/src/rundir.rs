//! One run's directory (`runs/screening-003/`): `scenario.toml` and `input.toml` written by
//! the campaign,
//! `summary.json` and `log.txt` written by the simulator, `status.json` (the exit status)
//! written by the executor. A run is *done* when its summary is present and valid (it is then
//! never run again), *failed* when the simulator exited without a valid summary, and *pending*
//! otherwise (never started, or killed before it exited). `checkpoint.json`, written by the
//! simulator while it runs, lets the next attempt resume instead of starting afresh
//! (see [`crate::executor`]); `run.lock` is held while a process executes the run
//! ([`crate::lock`]).

use crate::error::{CampaignError, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// File names inside a run directory: the scenario the simulator reads.
pub const SCENARIO: &str = "scenario.toml";
/// The campaign's record of the run's scenario (checked on every resume).
pub const INPUT: &str = "input.toml";
/// The simulator's summary.
pub const SUMMARY: &str = "summary.json";
/// The simulator's standard output and error.
pub const LOG: &str = "log.txt";
/// The exit status, written by the executor once the simulator has exited.
pub const STATUS: &str = "status.json";
/// The simulator's checkpoint (`tilth run` writes it at intervals and at the end; `--resume`
/// continues from it).
pub const CHECKPOINT: &str = "checkpoint.json";

/// Where a run stands.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Not run yet, or killed while running: it will be (re-)run.
    Pending,
    /// Finished with a valid summary: the response value.
    Done(f64),
    /// Exited without a valid summary (or the summary says the run stopped early).
    Failed {
        /// Why, in words.
        reason: String,
        /// The run's log.
        log: PathBuf,
    },
}

/// The exit status of the simulator of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExitStatus {
    /// Exit code (None when killed by a signal or when it could not start).
    pub exit_code: Option<i32>,
    /// Words, e.g. `exit status 1` or `cannot start: No such file or directory`.
    pub message: String,
}

/// Write the scenario of a run: `input.toml` (the campaign's own record) and `scenario.toml`
/// (what the simulator reads; `tilth run --out DIR` rewrites it into its canonical form, so a
/// done run's `scenario.toml` is left alone). A different `input.toml` already there means that
/// the campaign (or the base scenario) changed after the run was prepared: refused, so a
/// directory never mixes results of two campaigns.
pub fn write_scenario(dir: &Path, text: &str) -> Result<()> {
    let input = dir.join(INPUT);
    match std::fs::read_to_string(&input) {
        Ok(old) if old != text => {
            return Err(CampaignError::Conflict(format!(
                "{} differs from what this campaign would write now: the campaign file or the \
                 base scenario changed since the run was prepared; use a new campaign directory",
                input.display()
            )))
        }
        Ok(_) => {}
        Err(_) => {
            std::fs::create_dir_all(dir).map_err(CampaignError::io(dir))?;
            tilth_doe::write_atomic(&input, text.as_bytes()).map_err(CampaignError::io(&input))?;
        }
    }
    let scenario = dir.join(SCENARIO);
    if !dir.join(SUMMARY).exists()
        && std::fs::read_to_string(&scenario).ok().as_deref() != Some(text)
    {
        tilth_doe::write_atomic(&scenario, text.as_bytes())
            .map_err(CampaignError::io(&scenario))?;
    }
    Ok(())
}

/// Look up `key` (dotted for nested objects) in a summary: at the top level, then under
/// `responses` (the layout of `tilth run`'s summary.json).
pub fn lookup<'a>(summary: &'a Value, key: &str) -> Option<&'a Value> {
    let walk = |root: &'a Value| key.split('.').try_fold(root, |v, k| v.get(k));
    walk(summary).or_else(|| summary.get("responses").and_then(walk))
}

/// Read the response `key` from the summary text; an error says what is wrong.
pub fn response_from_summary(text: &str, key: &str) -> std::result::Result<f64, String> {
    let v: Value =
        serde_json::from_str(text).map_err(|e| format!("summary.json is not valid JSON: {e}"))?;
    if !v.is_object() {
        return Err("summary.json is not a JSON object".into());
    }
    if v.get("finished") == Some(&Value::Bool(false)) {
        let why = v
            .get("stopped_by")
            .and_then(Value::as_str)
            .unwrap_or("no reason given");
        return Err(format!("the run stopped early: {why}"));
    }
    match lookup(&v, key) {
        Some(Value::Number(n)) => n
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("response `{key}` = {n} is not a finite number")),
        Some(other) => Err(format!("response `{key}` is {other}, not a number")),
        None => Err(format!(
            "summary.json has no key `{key}` (neither at the top level nor under `responses`)"
        )),
    }
}

/// The state of the run in `dir` for response `key`.
pub fn run_state(dir: &Path, key: &str) -> RunState {
    let log = dir.join(LOG);
    let status: Option<ExitStatus> = std::fs::read_to_string(dir.join(STATUS))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    match std::fs::read_to_string(dir.join(SUMMARY)) {
        Ok(text) => match response_from_summary(&text, key) {
            Ok(y) => RunState::Done(y),
            Err(reason) => RunState::Failed { reason, log },
        },
        Err(_) => match status {
            Some(s) => RunState::Failed {
                reason: format!("{} and wrote no summary.json", s.message),
                log,
            },
            None => RunState::Pending,
        },
    }
}

/// Remove the outputs of a previous attempt (summary, status, log) before a fresh attempt.
pub fn clear_attempt(dir: &Path) -> Result<()> {
    clear_outcome(dir)?;
    remove_if_there(&dir.join(LOG))
}

/// Remove the outcome of a previous attempt (summary, status) but keep its log and checkpoint,
/// before the attempt is resumed.
pub fn clear_outcome(dir: &Path) -> Result<()> {
    for f in [SUMMARY, STATUS] {
        remove_if_there(&dir.join(f))?;
    }
    Ok(())
}

/// Remove the checkpoint, so that the next attempt starts afresh (`run-one --force`).
pub fn clear_checkpoint(dir: &Path) -> Result<()> {
    remove_if_there(&dir.join(CHECKPOINT))
}

/// Take the lock of the run directory `dir` (see [`crate::lock`]).
pub fn lock(dir: &Path, command: &str) -> Result<crate::lock::Lock> {
    std::fs::create_dir_all(dir).map_err(CampaignError::io(dir))?;
    crate::lock::acquire(
        &dir.join(crate::lock::RUN_LOCK),
        &format!(
            "run directory {}",
            std::path::absolute(dir)
                .unwrap_or_else(|_| dir.to_path_buf())
                .display()
        ),
        command,
    )
}

fn remove_if_there(p: &Path) -> Result<()> {
    match std::fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(CampaignError::Io {
            path: p.to_path_buf(),
            source: e,
        }),
    }
}

/// Record the exit status of the run in `dir` (atomically).
pub fn write_status(dir: &Path, status: &ExitStatus) -> Result<()> {
    let path = dir.join(STATUS);
    let text = serde_json::to_string_pretty(status).expect("plain struct");
    tilth_doe::write_atomic(&path, text.as_bytes()).map_err(CampaignError::io(&path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn responses_are_found_at_the_top_or_under_responses() {
        let s =
            r#"{"finished": true, "responses": {"adhered_mass_kg": 3.29164}, "wall_time_s": 2.0}"#;
        assert_eq!(response_from_summary(s, "adhered_mass_kg"), Ok(3.29164));
        assert_eq!(response_from_summary(s, "wall_time_s"), Ok(2.0));
        assert_eq!(
            response_from_summary(s, "responses.adhered_mass_kg"),
            Ok(3.29164)
        );
        let e = response_from_summary(s, "mass").unwrap_err();
        assert!(e.contains("`mass`"), "{e}");
        let e = response_from_summary(
            r#"{"finished": false, "stopped_by": "NaN at t = 0.3 s"}"#,
            "m",
        )
        .unwrap_err();
        assert!(e.contains("NaN at t = 0.3 s"), "{e}");
        assert!(response_from_summary("{", "m")
            .unwrap_err()
            .contains("not valid JSON"));
        assert!(response_from_summary(r#"{"m": "3"}"#, "m")
            .unwrap_err()
            .contains("not a number"));
    }
}
