//! A campaign's record without what it can make again (`tilth calibrate archive`): the copy to
//! keep, move or commit while a long campaign is part-way, and to resume from.
//!
//! Kept: every top-level file of the campaign directory (the campaign and base-scenario copies,
//! `state.json`, the analyses, the report, the executor's logs) but its lock, `report/`, the
//! shared bed's log, and of every *done* run ([`crate::rundir`]) the files that describe it:
//! `input.toml`, `scenario.toml`, `summary.json`, `status.json`, `log.txt`, `timeseries.csv`.
//! Left out: checkpoints, pictures, VTK frames and locks, the shared soil bed `bed/bed.json`
//! (the next `tilth calibrate run` makes it again, the same bed for the same base scenario and
//! seed), and every run that is not done (it runs again from its start).
//!
//! Put back at the campaign's own path, the copy resumes where the campaign stopped: done runs
//! are never run again. (The runs' scenarios name the shared bed by its absolute path, so at
//! another path they would not be the runs the campaign wrote, and it refuses them.)

use crate::campaign::{Campaign, BED_DIR};
use crate::error::{CampaignError, Result};
use crate::rundir::{self, RunState};
use std::path::{Path, PathBuf};

/// The files of a done run that an archive keeps (those present).
pub const RUN_FILES: [&str; 6] = [
    rundir::INPUT,
    rundir::SCENARIO,
    rundir::SUMMARY,
    rundir::STATUS,
    rundir::LOG,
    "timeseries.csv",
];

/// What [`archive`] copied.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArchiveSummary {
    /// Done runs kept.
    pub runs_kept: usize,
    /// Runs left out (pending or failed: they run again).
    pub runs_left_out: Vec<String>,
    /// Files written.
    pub files: usize,
    /// Bytes written.
    pub bytes: u64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CampaignError + '_ {
    move |source| CampaignError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Copies `c`'s record into `out`, a directory that must not exist yet (or be empty). The
/// copy is written beside `out` and renamed into place, so an interrupted archive leaves no
/// half record at `out`.
pub fn archive(c: &Campaign, out: &Path) -> Result<ArchiveSummary> {
    if let Ok(mut entries) = std::fs::read_dir(out) {
        if entries.next().is_some() {
            return Err(CampaignError::Invalid {
                field: "--out".into(),
                value: out.display().to_string(),
                allowed: "a directory that does not exist yet, or an empty one".into(),
            });
        }
    }
    let name = out
        .file_name()
        .ok_or_else(|| CampaignError::Invalid {
            field: "--out".into(),
            value: out.display().to_string(),
            allowed: "a directory path with a final name".into(),
        })?
        .to_string_lossy()
        .into_owned();
    let tmp = out.with_file_name(format!(".{name}.partial"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
    }
    let mut s = ArchiveSummary {
        runs_kept: 0,
        runs_left_out: Vec::new(),
        files: 0,
        bytes: 0,
    };
    let mut copy = |from: &Path, to: &Path| -> Result<()> {
        if let Some(p) = to.parent() {
            std::fs::create_dir_all(p).map_err(io(p))?;
        }
        s.bytes += std::fs::copy(from, to).map_err(io(from))?;
        s.files += 1;
        Ok(())
    };
    std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    for f in sorted_entries(&c.dir)? {
        let n = file_name(&f);
        if f.is_file() && n != "campaign.lock" {
            copy(&f, &tmp.join(&n))?;
        }
    }
    let report = c.dir.join("report");
    if report.is_dir() {
        for f in sorted_entries(&report)? {
            if f.is_file() {
                copy(&f, &tmp.join("report").join(file_name(&f)))?;
            }
        }
    }
    let bed_log = c.dir.join(BED_DIR).join("log.txt");
    if bed_log.is_file() {
        copy(&bed_log, &tmp.join(BED_DIR).join("log.txt"))?;
    }
    let runs = c.dir.join("runs");
    let mut kept = 0;
    let mut left_out = Vec::new();
    if runs.is_dir() {
        for r in sorted_entries(&runs)? {
            if !r.is_dir() {
                continue;
            }
            let n = file_name(&r);
            match rundir::run_state(&r, &c.cfg.response) {
                RunState::Done(_) => {
                    for f in RUN_FILES {
                        let from = r.join(f);
                        if from.is_file() {
                            copy(&from, &tmp.join("runs").join(&n).join(f))?;
                        }
                    }
                    kept += 1;
                }
                RunState::Pending | RunState::Failed { .. } => left_out.push(n),
            }
        }
    }
    s.runs_kept = kept;
    s.runs_left_out = left_out;
    if out.exists() {
        std::fs::remove_dir(out).map_err(io(out))?;
    }
    std::fs::rename(&tmp, out).map_err(io(out))?;
    Ok(s)
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .map(|e| e.map(|e| e.path()))
        .collect::<std::io::Result<_>>()
        .map_err(io(dir))?;
    v.sort();
    Ok(v)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}
