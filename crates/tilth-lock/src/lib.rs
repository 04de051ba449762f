//! Lock files against two commands working on one directory at the same time: a campaign
//! directory (`campaign.lock`, held by `tilth calibrate run`), or a run directory (`run.lock`,
//! held by `tilth run` and by a campaign while it executes that run). Shared by `tilth-study`
//! and `tilth-campaign`, which do not depend on each other.
//!
//! A lock file is created atomically (`create_new`, which fails when the file exists) and holds
//! JSON: the holder's process id, host name, start time (UTC, and seconds since the Unix epoch),
//! the command, and on Linux the process start time from `/proc/PID/stat` (so that a recycled
//! process id is not mistaken for the holder). A second command refuses with
//! [`LockError::Locked`], which names the lock file and its holder. A *stale* lock — its
//! holder ran on this host and is no longer alive — is taken over with a warning on standard
//! error. A lock of another host is judged stale only when its holder was a Slurm job that
//! `squeue` no longer lists (its processes cannot be seen from here); otherwise the message says
//! to remove the file if that process is gone. The lock is released (its file
//! removed) when the [`Lock`] is dropped, also on an error return or a panic; a process that is
//! killed leaves a stale lock, which the next command takes over.
//!
//! [`acquire_or_inherit`] also accepts a lock held by an ancestor of this process on this host
//! (a campaign holds `run.lock` of a run directory while the `tilth run` it started writes
//! there): the lock is then used as it is and left to its holder.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The campaign lock file inside a campaign directory.
pub const CAMPAIGN_LOCK: &str = "campaign.lock";
/// The lock file inside a run directory.
pub const RUN_LOCK: &str = "run.lock";

/// Why a lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live process holds the lock.
    #[error(
        "{what} is in use: the lock file {path} is held by {holder}; wait for it to finish, \
         or remove the lock file if that process is gone"
    )]
    Locked {
        /// The lock file.
        path: PathBuf,
        /// What is locked, e.g. `campaign directory /x/c`.
        what: String,
        /// Who holds it, in words (command, pid, host, start time).
        holder: String,
    },
    /// The lock file could not be written (e.g. a read-only directory).
    #[error("cannot create the lock file {}: {source}", .path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Result of this crate.
pub type Result<T> = std::result::Result<T, LockError>;

/// What a lock file holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Holder {
    /// Process id of the holder.
    pub pid: u32,
    /// Host name of the holder.
    pub host: String,
    /// Start time of the lock, UTC, `YYYY-MM-DDTHH:MM:SSZ`.
    pub started: String,
    /// Start time of the lock, seconds since the Unix epoch.
    pub started_unix_s: u64,
    /// The command that holds it, e.g. `tilth calibrate run`.
    pub command: String,
    /// Linux: start time of the holder process, clock ticks after boot (`/proc/PID/stat`
    /// field 22); guards against a recycled process id.
    #[serde(default)]
    pub process_start: Option<u64>,
    /// The Slurm job of the holder (`$SLURM_JOB_ID`; an array task has its own), when it runs
    /// as one: a lock of another host is stale once Slurm no longer lists that job.
    #[serde(default)]
    pub slurm_job: Option<String>,
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` (pid {} on host {}, since {})",
            self.command, self.pid, self.host, self.started
        )
    }
}

/// A held lock; dropping it removes the lock file (when it is still ours).
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
    text: String,
    /// Set when a stale lock was taken over: the warning that was printed.
    pub took_over: Option<String>,
    /// Set when the lock is held by an ancestor process for this one ([`acquire_or_inherit`]):
    /// that holder. Dropping such a lock leaves the file to its holder.
    pub inherited: Option<Holder>,
}

impl Lock {
    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Only our own file: a lock that was (wrongly) taken over by another process is left.
        if self.inherited.is_none()
            && std::fs::read_to_string(&self.path).ok().as_deref() == Some(self.text.as_str())
        {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// This machine's host name (`/proc/sys/kernel/hostname`, `/etc/hostname`, `$HOSTNAME`,
/// `hostname`; `unknown` when none answers).
pub fn host_name() -> String {
    let read = |p: &str| {
        std::fs::read_to_string(p)
            .ok()
            .map(|s| s.trim().to_string())
    };
    read("/proc/sys/kernel/hostname")
        .or_else(|| read("/etc/hostname"))
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| {
            std::process::Command::new("hostname")
                .output()
                .ok()
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        })
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Linux: the start time of process `pid` in clock ticks after boot (field 22 of
/// `/proc/PID/stat`); None elsewhere or when the process does not exist.
pub fn process_start(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    // rest starts with field 3 (state); field 22 is the 20th after it.
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// Whether process `pid` is alive on this host: `/proc/PID` where `/proc` is mounted, else
/// `kill -0 PID`.
pub fn process_alive(pid: u32) -> bool {
    if Path::new("/proc/self").exists() {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    std::process::Command::new("kill")
        .args(["-0", &pid.to_string()])
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(true)
}

/// `YYYY-MM-DDTHH:MM:SSZ` of seconds since the Unix epoch (proleptic Gregorian calendar, UTC).
pub fn utc_text(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    // Days to civil date (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs % 3600 / 60,
        secs % 60
    )
}

/// Whether Slurm says that job `id` is over: `squeue -h -o %i -j ID` lists nothing, or answers
/// `Invalid job id` (a job purged after it ended). False when `squeue` cannot be run.
pub fn slurm_job_gone(id: &str) -> bool {
    match std::process::Command::new("squeue")
        .args(["-h", "-o", "%i", "-j", id])
        .output()
    {
        Ok(o) if o.status.success() => o.stdout.iter().all(u8::is_ascii_whitespace),
        Ok(o) => String::from_utf8_lossy(&o.stderr).contains("Invalid job id"),
        Err(_) => false,
    }
}

/// Whether the holder is known to be gone: it ran on this host and its process is not alive
/// (or the process id now belongs to a process started at another time); or it ran on another
/// host as a Slurm job that Slurm no longer lists (an array task killed at its time limit
/// leaves its run's lock behind, and the next task of that run may land on another node).
pub fn is_stale(h: &Holder) -> bool {
    if h.host != host_name() {
        return h.slurm_job.as_deref().is_some_and(slurm_job_gone);
    }
    if !process_alive(h.pid) {
        return true;
    }
    matches!((h.process_start, process_start(h.pid)), (Some(a), Some(b)) if a != b)
}

/// The holder recorded in the lock file `path`, if it exists and can be read.
pub fn holder(path: &Path) -> Option<Holder> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

fn me(command: &str) -> Holder {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let pid = std::process::id();
    Holder {
        pid,
        host: host_name(),
        started: utc_text(now),
        started_unix_s: now,
        command: command.to_string(),
        process_start: process_start(pid),
        slurm_job: std::env::var("SLURM_JOB_ID").ok().filter(|s| !s.is_empty()),
    }
}

/// Parent process id of `pid` (Linux: field 4 of `/proc/PID/stat`).
pub fn parent_of(pid: u32) -> Option<u32> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(1)?.parse().ok()
}

/// Whether the live holder `h` is this process or one of its ancestors on this host.
pub fn held_by_ancestor(h: &Holder) -> bool {
    if h.host != host_name() || is_stale(h) {
        return false;
    }
    let mut pid = std::process::id();
    for _ in 0..64 {
        if pid == h.pid {
            return true;
        }
        match parent_of(pid) {
            Some(p) if p != 0 && p != pid => pid = p,
            _ => return false,
        }
    }
    false
}

/// [`acquire`], except that a lock held by this process's ancestor on this host (a campaign
/// that started this command for the run directory it holds) is accepted as held for us:
/// the returned [`Lock`] has [`Lock::inherited`] set and leaves the file to its holder.
pub fn acquire_or_inherit(path: &Path, what: &str, command: &str) -> Result<Lock> {
    match acquire(path, what, command) {
        Err(LockError::Locked {
            path: p,
            what: w,
            holder: text,
        }) => match holder(&p).filter(held_by_ancestor) {
            Some(h) => Ok(Lock {
                path: p,
                text: String::new(),
                took_over: None,
                inherited: Some(h),
            }),
            None => Err(LockError::Locked {
                path: p,
                what: w,
                holder: text,
            }),
        },
        other => other,
    }
}

/// Take the lock file `path` for `command` (words for the holder record, e.g.
/// `tilth calibrate run`); `what` names the locked thing in messages (`campaign directory
/// /x/c`). Fails with [`LockError::Locked`] when a live holder has it; takes over a stale
/// lock with a warning on standard error.
pub fn acquire(path: &Path, what: &str, command: &str) -> Result<Lock> {
    // Messages name the file absolutely: the holder may have been started elsewhere.
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let path = abs.as_path();
    let holder_rec = me(command);
    let mut text = serde_json::to_string_pretty(&holder_rec).expect("plain struct");
    text.push('\n');
    let mut took_over = None;
    for _attempt in 0..4 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
        {
            Ok(mut f) => {
                f.write_all(text.as_bytes())
                    .and_then(|()| f.sync_all())
                    .map_err(|e| {
                        let _ = std::fs::remove_file(path);
                        LockError::Io {
                            path: path.to_path_buf(),
                            source: e,
                        }
                    })?;
                return Ok(Lock {
                    path: path.to_path_buf(),
                    text,
                    took_over,
                    inherited: None,
                });
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => {
                return Err(LockError::Io {
                    path: path.to_path_buf(),
                    source: e,
                })
            }
        }
        let Ok(old) = std::fs::read_to_string(path) else {
            continue; // released meanwhile: try again
        };
        let Some(h) = serde_json::from_str::<Holder>(&old).ok() else {
            return Err(LockError::Locked {
                path: path.to_path_buf(),
                what: what.to_string(),
                holder: "an unknown holder (the lock file cannot be read as a tilth lock)".into(),
            });
        };
        if !is_stale(&h) {
            return Err(LockError::Locked {
                path: path.to_path_buf(),
                what: what.to_string(),
                holder: h.to_string(),
            });
        }
        // Stale: move it aside (atomic), check that what was moved is what was judged stale
        // (another process may have taken it over in between), then create ours.
        let aside = path.with_extension(format!("stale-{}", holder_rec.pid));
        if std::fs::rename(path, &aside).is_err() {
            continue;
        }
        let moved = std::fs::read_to_string(&aside).unwrap_or_default();
        if moved != old {
            // A live lock was moved: put it back unless someone holds the name again.
            let _ = std::fs::hard_link(&aside, path);
            let _ = std::fs::remove_file(&aside);
            continue;
        }
        let _ = std::fs::remove_file(&aside);
        let w = format!(
            "warning: took over the stale lock {} of {what}: its holder {h} is no longer running",
            path.display()
        );
        eprintln!("{w}");
        took_over = Some(w);
    }
    Err(LockError::Locked {
        path: path.to_path_buf(),
        what: what.to_string(),
        holder: holder(path).map_or_else(|| "another process".to_string(), |h| h.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_text_matches_known_dates() {
        assert_eq!(utc_text(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (leap day of a year divisible by 400) 12:34:56.
        assert_eq!(utc_text(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(utc_text(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn this_process_is_alive_and_its_start_time_is_known_on_linux() {
        let pid = std::process::id();
        assert!(process_alive(pid));
        if Path::new("/proc/self/stat").exists() {
            assert!(process_start(pid).is_some());
        }
        assert!(!is_stale(&me("test")));
        assert!(held_by_ancestor(&me("test")));
    }

    #[test]
    fn a_second_lock_is_refused_an_ancestors_is_inherited_and_a_stale_one_taken_over() {
        let d = std::env::temp_dir().join(format!("tilth-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(RUN_LOCK);
        let first = acquire(&p, "run directory d", "test").unwrap();
        let e = acquire(&p, "run directory d", "test").unwrap_err();
        assert!(matches!(e, LockError::Locked { .. }), "{e}");
        assert!(e.to_string().contains("is in use"), "{e}");
        // held by this very process: inherited, and left in place when dropped
        let again = acquire_or_inherit(&p, "run directory d", "test").unwrap();
        assert!(again.inherited.is_some());
        drop(again);
        assert!(p.exists());
        drop(first);
        assert!(!p.exists());
        // a holder that is gone: taken over with a warning
        let mut dead = me("gone");
        dead.pid = u32::MAX - 7;
        std::fs::write(&p, serde_json::to_string(&dead).unwrap()).unwrap();
        let l = acquire(&p, "run directory d", "test").unwrap();
        assert!(l.took_over.as_deref().unwrap().contains("stale"));
        drop(l);
        let _ = std::fs::remove_dir_all(&d);
    }
}
