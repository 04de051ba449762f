//! One run per directory, and what it was made from (issue 16).
//!
//! - [`claim`]: before a run writes anything, it takes the directory's lock (`run.lock`, see
//!   `tilth-lock`; a stale lock is taken over with a warning, a lock held by the campaign that
//!   started this run is worked under), removes stale temporaries of atomic writes
//!   (`.NAME.tmp-PID-N` of processes that are gone), and refuses a directory that already holds
//!   a run unless it is resumed or overwritten (`--overwrite` removes the old run's files
//!   first; other files are left and named).
//! - [`ScenarioRecord`]: the canonical scenario (TOML, without `threads` and `description`,
//!   which do not change what is computed) and the SHA-256 of it and of every input file it
//!   reads (particle CSV, STL tools, bed file). The checkpoint keeps it, and a resume with a
//!   scenario that differs is refused, naming the first differing field.
//! - [`Provenance`]: what `summary.json` records of the run: tilth version and git commit,
//!   command line, start time, host and its thread count, the scenario's hash and the inputs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::scenario::{Scenario, ToolShape};

/// The lock file of a run directory.
pub const RUN_LOCK: &str = tilth_lock::RUN_LOCK;

/// Files a run writes in its directory.
pub const RUN_FILES: [&str; 7] = [
    "scenario.toml",
    "bed.json",
    "timeseries.csv",
    "particles.pvd",
    "checkpoint.json",
    "stopped_checkpoint.json",
    "summary.json",
];

/// Folders a run writes in its directory.
pub const RUN_DIRS: [&str; 3] = ["frames", "pictures", "slabs"];

/// Files another tool keeps in a run directory (a campaign's record of the run, its log and
/// exit status), which are not a run's and are left alone.
pub const FOREIGN_FILES: [&str; 4] = ["input.toml", "log.txt", "status.json", RUN_LOCK];

/// How a run treats its directory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DirMode {
    /// A new run: the directory must not hold one.
    #[default]
    Fresh,
    /// A new run replacing the one in the directory (whose files are removed first).
    Overwrite,
    /// Continue the run in the directory from its checkpoint.
    Resume,
}

/// Whether `name` (an entry of a run directory) is something a run writes.
pub fn is_run_output(name: &str, is_dir: bool) -> bool {
    if is_dir {
        return RUN_DIRS.contains(&name);
    }
    RUN_FILES.contains(&name)
        || name.ends_with(".pvd")
        || (name.starts_with("slab_t") && name.ends_with(".csv"))
        || temporary_pid(name).is_some()
}

/// The process id in a temporary of an atomic write, `.NAME.tmp-PID-N`.
pub fn temporary_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let (_, tail) = rest.rsplit_once(".tmp-")?;
    let (pid, n) = tail.split_once('-')?;
    n.parse::<u64>().ok()?;
    pid.parse().ok()
}

/// A claimed run directory: hold it for the whole run (dropping it releases the lock).
#[derive(Debug)]
pub struct Claim {
    pub lock: tilth_lock::Lock,
    /// Things said while claiming it (a stale lock taken over, temporaries removed, files of
    /// other programs left in place).
    pub messages: Vec<String>,
}

/// Take the run directory `dir` for a run in `mode` (see the module doc). `input` is the
/// scenario file the run reads, when it lies in `dir` (it is never removed). Errors are
/// messages for the user (a bad-input error: exit code 2).
pub fn claim(
    dir: &Path,
    mode: DirMode,
    input: Option<&Path>,
    command: &str,
) -> Result<Claim, String> {
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "the run directory {} is a file, not a directory: choose another --out",
            dir.display()
        ));
    }
    if mode == DirMode::Resume && !dir.join("checkpoint.json").is_file() {
        return Err(format!(
            "--resume: {} holds no checkpoint.json to continue from (a run writes it at \
             time.checkpoint_interval and at its end); start the run without --resume",
            dir.display()
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        format!(
            "cannot create the run directory {}: {e}; choose another --out",
            dir.display()
        )
    })?;
    let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let lock = tilth_lock::acquire_or_inherit(
        &dir.join(RUN_LOCK),
        &format!("run directory {}", abs.display()),
        command,
    )
    .map_err(|e| match e {
        tilth_lock::LockError::Io { source, .. } => format!(
            "cannot write in the run directory {} ({source}): choose another --out",
            abs.display()
        ),
        locked => format!("{locked}; two runs never share a directory"),
    })?;
    let mut messages: Vec<String> = lock.took_over.iter().cloned().collect();
    messages.extend(remove_stale_temporaries(dir)?);
    let input = input.and_then(|p| std::fs::canonicalize(p).ok());
    let mut run_entries = Vec::new();
    let mut other = Vec::new();
    for (name, is_dir, path) in entries(dir)? {
        if FOREIGN_FILES.contains(&name.as_str()) {
            continue;
        }
        if input.is_some() && std::fs::canonicalize(&path).ok() == input {
            continue;
        }
        let shown = if is_dir {
            format!("{name}/")
        } else {
            name.clone()
        };
        if is_run_output(&name, is_dir) {
            run_entries.push((shown, is_dir, path));
        } else {
            other.push(shown);
        }
    }
    match mode {
        DirMode::Resume => {}
        DirMode::Fresh => {
            if !run_entries.is_empty() || !other.is_empty() {
                let mut names: Vec<String> = run_entries.iter().map(|e| e.0.clone()).collect();
                names.extend(other);
                return Err(format!(
                    "the run directory {} is not empty: it holds {}; one directory holds one \
                     run: continue it with --resume, replace it with --overwrite (which removes \
                     the old run's files first), or choose another --out",
                    abs.display(),
                    list(&names)
                ));
            }
        }
        DirMode::Overwrite => {
            for (shown, is_dir, path) in &run_entries {
                let r = if *is_dir {
                    std::fs::remove_dir_all(path)
                } else {
                    std::fs::remove_file(path)
                };
                r.map_err(|e| {
                    format!(
                        "--overwrite: cannot remove {shown} of {}: {e}",
                        abs.display()
                    )
                })?;
            }
            if !run_entries.is_empty() {
                let names: Vec<String> = run_entries.iter().map(|e| e.0.clone()).collect();
                messages.push(format!(
                    "--overwrite: removed the old run's {} from {}",
                    list(&names),
                    abs.display()
                ));
            }
            if !other.is_empty() {
                messages.push(format!(
                    "warning: {} also holds {}, which are not a run's files: left in place",
                    abs.display(),
                    list(&other)
                ));
            }
        }
    }
    Ok(Claim { lock, messages })
}

/// `a, b, c and 4 more`.
fn list(names: &[String]) -> String {
    const SHOWN: usize = 8;
    let mut s = names
        .iter()
        .take(SHOWN)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s += &format!(" and {} more", names.len() - SHOWN);
    }
    s
}

/// (name, is a directory, path) of every entry of `dir`, sorted by name.
fn entries(dir: &Path) -> Result<Vec<(String, bool, PathBuf)>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for e in rd.flatten() {
        let is_dir = e.file_type().map(|t| t.is_dir()).unwrap_or(false);
        out.push((
            e.file_name().to_string_lossy().into_owned(),
            is_dir,
            e.path(),
        ));
    }
    out.sort();
    Ok(out)
}

/// Remove the temporaries of atomic writes (`.NAME.tmp-PID-N`) in `dir` and its `frames/`
/// whose writer is gone (a run killed while it wrote a checkpoint leaves one of the
/// checkpoint's size); returns what was said about it.
pub fn remove_stale_temporaries(dir: &Path) -> Result<Vec<String>, String> {
    let me = std::process::id();
    let mut removed = Vec::new();
    let mut bytes = 0u64;
    for d in [dir.to_path_buf(), dir.join("frames")] {
        let Ok(list) = entries(&d) else { continue };
        for (name, is_dir, path) in list {
            let Some(pid) = temporary_pid(&name) else {
                continue;
            };
            if is_dir || (pid != me && tilth_lock::process_alive(pid)) {
                continue;
            }
            bytes += std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            std::fs::remove_file(&path).map_err(|e| {
                format!("cannot remove the stale temporary {}: {e}", path.display())
            })?;
            removed.push(name);
        }
    }
    Ok(if removed.is_empty() {
        Vec::new()
    } else {
        vec![format!(
            "removed {} stale temporar{} of an interrupted write ({bytes} bytes) from {}: {}",
            removed.len(),
            if removed.len() == 1 { "y" } else { "ies" },
            dir.display(),
            list(&removed)
        )]
    })
}

/// Check that `path` (a file to be written later, e.g. `tilth bed make --out`) can be written:
/// its folder exists and takes a file. Nothing is left behind.
pub fn check_writable_file(path: &Path) -> Result<(), String> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if path.is_dir() {
        return Err(format!(
            "{} is a directory: --out names the file to write",
            path.display()
        ));
    }
    if !parent.is_dir() {
        return Err(format!(
            "cannot write {}: the folder {} does not exist",
            path.display(),
            parent.display()
        ));
    }
    let probe = parent.join(format!(
        ".{}.tmp-{}-probe",
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(format!(
            "cannot write {} ({e}): choose another --out",
            path.display()
        )),
    }
}

/// One input file of a run: which field names it, where it was read, its size and hash.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The scenario field, e.g. `particles_file`, `tools[0].file`, `bed.file`.
    pub field: String,
    /// The path as resolved (absolute where it could be made so).
    pub path: String,
    pub bytes: u64,
    /// SHA-256 of the content, lower-case hex.
    pub sha256: String,
}

/// The canonical scenario of a run and its inputs, hashed (kept in the checkpoint).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScenarioRecord {
    /// SHA-256 of the canonical scenario and the inputs' hashes.
    pub sha256: String,
    /// The canonical scenario: TOML without `threads` and `description`.
    pub canonical: String,
    pub inputs: Vec<InputFile>,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of `data`, hex.
pub fn sha256_hex(data: &[u8]) -> String {
    hex(&Sha256::digest(data))
}

/// The input files a scenario reads: (field, path).
pub fn input_paths(s: &Scenario) -> Vec<(String, String)> {
    let mut v = Vec::new();
    if let Some(f) = &s.particles_file {
        v.push(("particles_file".to_string(), f.clone()));
    }
    for (i, t) in s.tools.iter().enumerate() {
        if let ToolShape::Stl { file, .. } = &t.shape {
            v.push((format!("tools[{i}].file"), file.clone()));
        }
    }
    if let Some(f) = s.bed.as_ref().and_then(|b| b.file.as_ref()) {
        v.push(("bed.file".to_string(), f.clone()));
    }
    v
}

/// Make the scenario's relative file paths (`particles_file`, `bed.file`, STL tools' `file`)
/// paths from the folder `base` (the scenario file's), absolute.
pub fn resolve_relative_paths(s: &mut Scenario, base: &Path) {
    let fix = |p: &mut String| {
        let path = Path::new(p.as_str());
        if !p.is_empty() && path.is_relative() {
            let joined = base.join(path);
            *p = std::path::absolute(&joined)
                .unwrap_or(joined)
                .display()
                .to_string();
        }
    };
    if let Some(f) = s.particles_file.as_mut() {
        fix(f);
    }
    for t in &mut s.tools {
        if let ToolShape::Stl { file, .. } = &mut t.shape {
            fix(file);
        }
    }
    if let Some(f) = s.bed.as_mut().and_then(|b| b.file.as_mut()) {
        fix(f);
    }
}

/// Hash the scenario's input files (streamed: a bed file may be large).
pub fn hash_inputs(s: &Scenario) -> Result<Vec<InputFile>, String> {
    let mut out = Vec::new();
    for (field, p) in input_paths(s) {
        let path = Path::new(&p);
        let mut f = std::fs::File::open(path).map_err(|e| format!("{field} = {p}: {e}"))?;
        let mut h = Sha256::new();
        let bytes = std::io::copy(&mut f, &mut h).map_err(|e| format!("{field} = {p}: {e}"))?;
        out.push(InputFile {
            field,
            path: std::path::absolute(path)
                .unwrap_or_else(|_| path.to_path_buf())
                .display()
                .to_string(),
            bytes,
            sha256: hex(&h.finalize()),
        });
    }
    Ok(out)
}

/// The canonical TOML of a scenario: what it computes (`threads`, `description` and
/// `performance.backend` left out: a run checkpointed on one backend or thread count resumes
/// on another).
pub fn canonical(s: &Scenario) -> Result<String, String> {
    let mut v = toml::Value::try_from(s).map_err(|e| e.to_string())?;
    if let Some(t) = v.as_table_mut() {
        t.remove("threads");
        t.remove("description");
        if let Some(p) = t.get_mut("performance").and_then(toml::Value::as_table_mut) {
            p.remove("backend");
        }
    }
    toml::to_string(&v).map_err(|e| e.to_string())
}

impl ScenarioRecord {
    /// The record of `s` (reads and hashes its input files).
    pub fn of(s: &Scenario) -> Result<ScenarioRecord, String> {
        let canonical = canonical(s)?;
        let inputs = hash_inputs(s)?;
        let mut h = Sha256::new();
        h.update(canonical.as_bytes());
        for i in &inputs {
            h.update(format!("\n{}={}", i.field, i.sha256).as_bytes());
        }
        Ok(ScenarioRecord {
            sha256: hex(&h.finalize()),
            canonical,
            inputs,
        })
    }

    /// `None` when `other` describes the same run; else the first difference, in words.
    pub fn difference(&self, other: &ScenarioRecord) -> Option<String> {
        if self.sha256 == other.sha256 {
            return None;
        }
        let flat = |t: &str| -> BTreeMap<String, serde_json::Value> {
            toml::from_str::<toml::Value>(t)
                .ok()
                .and_then(|v| crate::output::flatten_parameters(&v).ok())
                .unwrap_or_default()
        };
        let (a, b) = (flat(&self.canonical), flat(&other.canonical));
        let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
        let show =
            |v: Option<&serde_json::Value>| v.map_or("(absent)".to_string(), |v| v.to_string());
        for k in keys {
            if a.get(k) != b.get(k) {
                return Some(format!(
                    "{k} = {} in the checkpoint's scenario, {} in this one",
                    show(a.get(k)),
                    show(b.get(k))
                ));
            }
        }
        for i in &other.inputs {
            match self.inputs.iter().find(|j| j.field == i.field) {
                Some(j) if j.sha256 == i.sha256 => {}
                Some(j) => {
                    return Some(format!(
                        "{} ({}): its content changed (SHA-256 {} then, {} now)",
                        i.field,
                        i.path,
                        &j.sha256[..12],
                        &i.sha256[..12]
                    ))
                }
                None => return Some(format!("{} = {} is new", i.field, i.path)),
            }
        }
        Some("the scenario's canonical form differs".to_string())
    }
}

/// Where a run came from, recorded in `summary.json` (`provenance`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The git commit tilth was built from, when the build knew it.
    pub git_commit: Option<String>,
    /// The command line of the invocation that started the run (then of each resume).
    pub command_line: Vec<String>,
    /// Start of the run (of its first invocation), UTC `YYYY-MM-DDTHH:MM:SSZ`.
    pub started: String,
    /// Start of the invocation that wrote this summary, UTC (differs from `started` after a
    /// resume).
    pub this_invocation_started: String,
    /// Host name.
    pub host: String,
    /// Threads the host offers (`available_parallelism`).
    pub host_threads: usize,
    /// Threads the run used.
    pub threads: usize,
    /// SHA-256 of the canonical scenario and its inputs (see `ScenarioRecord`).
    pub scenario_sha256: String,
    /// The input files, with their hashes.
    pub inputs: Vec<InputFile>,
}

/// Now, as seconds since the Unix epoch.
pub fn now_unix_s() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// UTC text of seconds since the Unix epoch.
pub fn utc_text(unix_s: u64) -> String {
    tilth_lock::utc_text(unix_s)
}

/// The host's name and thread count.
pub fn host() -> (String, usize) {
    (
        tilth_lock::host_name(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The engine backend is not part of what a run computes: a run checkpointed on the CPU
    /// resumes with `backend = "gpu"` and back, and a scenario that does not name a backend has
    /// the canonical form (and hash) it had before the field existed (`[performance]` empty).
    #[test]
    fn the_backend_is_not_part_of_a_runs_identity() {
        let text = crate::shipped::shipped("drop").unwrap();
        let cpu = Scenario::from_toml_str(text, "x").unwrap();
        let mut gpu = cpu.clone();
        gpu.performance.backend = crate::scenario::Backend::Gpu;
        let (a, b) = (canonical(&cpu).unwrap(), canonical(&gpu).unwrap());
        assert_eq!(a, b);
        assert!(!a.contains("backend"), "{a}");
        assert!(a.contains("[performance]\n"), "{a}");
        // and the scenario a CPU run writes out does not name it either
        assert!(!toml::to_string(&cpu).unwrap().contains("backend"));
        assert!(toml::to_string(&gpu).unwrap().contains("backend = \"gpu\""));
    }

    #[test]
    fn temporaries_and_run_outputs_are_recognised() {
        assert_eq!(temporary_pid(".checkpoint.json.tmp-1234-7"), Some(1234));
        assert_eq!(temporary_pid("checkpoint.json"), None);
        assert_eq!(temporary_pid(".x.tmp-12-"), None);
        assert!(is_run_output("summary.json", false));
        assert!(is_run_output("tool.pvd", false));
        assert!(is_run_output("frames", true));
        assert!(!is_run_output("notes.txt", false));
        assert!(!is_run_output("frames", false));
    }
}
