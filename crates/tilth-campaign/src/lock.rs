//! Lock files against two commands working on one campaign (or one run) at the same time.
//!
//! - `DIR/campaign.lock` ([`CAMPAIGN_LOCK`]) is held by `tilth calibrate run` and `gather` (and
//!   `plan --dry-run`) for as long as they run;
//! - `DIR/runs/NAME/run.lock` ([`RUN_LOCK`]) is held while the run `NAME` executes here
//!   (`run-one`, or a run of `run` with a local executor), so that many Slurm array tasks
//!   (`run-one`, one index each) run at once, but never two processes in one run directory.
//!   The `tilth run` that the campaign starts there finds the lock held by its ancestor and
//!   works under it.
//!
//! The lock files themselves (what they hold, when a lock is stale and taken over) are the
//! `tilth-lock` crate's, shared with `tilth run`; this module maps its errors to
//! [`CampaignError`].

use crate::error::{CampaignError, Result};
use std::path::Path;

pub use tilth_lock::{
    holder, host_name, is_stale, process_alive, process_start, slurm_job_gone, utc_text, Holder,
    Lock, LockError, CAMPAIGN_LOCK, RUN_LOCK,
};

/// Take the lock file `path` for `command` (words for the holder record, e.g.
/// `tilth calibrate run`); `what` names the locked thing in messages (`campaign directory
/// /x/c`). Fails with [`CampaignError::Locked`] when a live holder has it; takes over a stale
/// lock with a warning on standard error.
pub fn acquire(path: &Path, what: &str, command: &str) -> Result<Lock> {
    tilth_lock::acquire(path, what, command).map_err(|e| match e {
        LockError::Locked { path, what, holder } => CampaignError::Locked { path, what, holder },
        LockError::Io { path, source } => CampaignError::Io { path, source },
    })
}
