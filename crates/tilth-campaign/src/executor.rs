//! Executors of runs. The campaign prepares run directories (each with `scenario.toml`); an
//! executor makes the simulator produce `summary.json` and `log.txt` in them:
//! - [`LocalExecutor`]: child processes on this machine, `parallel` at a time. A run directory
//!   that holds `checkpoint.json` of an earlier attempt that did not finish (killed with the
//!   campaign, by the scheduler's time limit, by a signal) is *resumed*: `{resume}` in the
//!   command becomes `--resume` (`tilth run … --resume` continues bit-identically from the
//!   checkpoint), and the log is appended to, not replaced;
//! - [`SlurmExecutor`]: a job-array script whose task *i* runs
//!   `tilth calibrate run-one DIR --stage STAGE --index i`, submitted with `sbatch`
//!   (or only written, for `--print`); results are gathered afterwards. The job id is kept in
//!   `runs/STAGE.jobid`; while `squeue` still lists it, the stage is not submitted again;
//! - [`InProcessExecutor`]: a closure per run, for tests and embedding.

use crate::config::ExecutorSpec;
use crate::error::{CampaignError, Result};
use crate::rundir::{self, ExitStatus};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// One run to execute.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Run name, e.g. `screening-003`.
    pub name: String,
    /// 1-based index within its stage.
    pub index: usize,
    /// The run directory (holds `scenario.toml`).
    pub dir: PathBuf,
}

/// What an executor did.
#[derive(Debug, Clone, PartialEq)]
pub enum Dispatch {
    /// The runs were executed here and have exited (successfully or not).
    Ran(usize),
    /// The runs were handed to a scheduler; gather the results later. The words say how.
    Submitted(String),
}

/// Something that executes runs.
pub trait Executor {
    /// Execute `jobs` of stage `stage`.
    fn execute(&mut self, stage: &str, jobs: &[Job]) -> Result<Dispatch>;

    /// Whether the runs execute in this process's lifetime (true), so that the campaign holds
    /// each run's lock (`run.lock`) while they execute; false for a scheduler, whose array
    /// tasks take the locks themselves (`run-one`).
    fn runs_here(&self) -> bool {
        true
    }

    /// The tilth executable and the threads a process may use on this machine, for the work the
    /// campaign does itself before its runs (the shared soil bed); `None` for an executor that
    /// does not run tilth.
    fn tilth(&self) -> Option<(PathBuf, usize)> {
        None
    }
}

/// Substitute `{exe}`, `{dir}`, `{threads}` and `{resume}` in a command template. An argument
/// that is exactly `{resume}` becomes `--resume` when `resume` is set and is dropped otherwise;
/// inside a longer argument (a shell command line) `{resume}` becomes `--resume` or nothing.
/// `{overwrite}` is the other way round: `--overwrite` when the attempt starts afresh (`tilth
/// run` then replaces what an earlier attempt left in the run directory), nothing when it
/// resumes.
pub fn expand_command(
    template: &[String],
    exe: &Path,
    dir: &Path,
    threads: usize,
    resume: bool,
) -> Vec<String> {
    let flag = if resume { "--resume" } else { "" };
    let fresh = if resume { "" } else { "--overwrite" };
    template
        .iter()
        .filter(|a| resume || a.as_str() != "{resume}")
        .filter(|a| !resume || a.as_str() != "{overwrite}")
        .map(|a| {
            a.replace("{exe}", &exe.to_string_lossy())
                .replace("{dir}", &dir.to_string_lossy())
                .replace("{threads}", &threads.to_string())
                .replace("{resume}", flag)
                .replace("{overwrite}", fresh)
        })
        .collect()
}

/// Whether a run in `dir` would be resumed by a command `template`: the template can pass
/// `{resume}` and the directory holds `checkpoint.json` (an earlier attempt's state).
pub fn would_resume(template: &[String], dir: &Path) -> bool {
    template.iter().any(|a| a.contains("{resume}")) && dir.join(rundir::CHECKPOINT).is_file()
}

/// Runs the simulator as child processes, `parallel` at a time, each with `threads` threads
/// (`{threads}` in the command, and the environment variables `TILTH_THREADS`,
/// `RAYON_NUM_THREADS`). Output goes to the run's `log.txt`, the exit status to `status.json`.
/// A run with a checkpoint of an unfinished attempt is resumed ([`would_resume`]; the
/// environment variable `TILTH_RESUME` is `1` then, else `0`).
#[derive(Debug, Clone)]
pub struct LocalExecutor {
    /// Command template (see [`ExecutorSpec::command`]).
    pub command: Vec<String>,
    /// The tilth executable substituted for `{exe}`.
    pub exe: PathBuf,
    /// Runs at a time (≥ 1).
    pub parallel: usize,
    /// Threads per run (≥ 1).
    pub threads: usize,
}

impl LocalExecutor {
    /// From the campaign's executor section; `exe` is the running tilth.
    pub fn from_spec(spec: &ExecutorSpec, exe: PathBuf) -> Self {
        LocalExecutor {
            command: spec.command.clone(),
            exe,
            parallel: spec.parallel(),
            threads: spec.threads(),
        }
    }

    /// Run one job to its end; never fails (a failure is recorded in the run directory).
    pub fn run_job(&self, job: &Job) -> Result<()> {
        let resume = would_resume(&self.command, &job.dir);
        if resume {
            rundir::clear_outcome(&job.dir)?;
        } else {
            rundir::clear_attempt(&job.dir)?;
        }
        // Absolute, because the simulator runs inside the run directory.
        let dir = std::fs::canonicalize(&job.dir).map_err(CampaignError::io(&job.dir))?;
        let log_path = dir.join(rundir::LOG);
        let mut log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(CampaignError::io(&log_path))?;
        if resume {
            use std::io::Write;
            writeln!(
                log,
                "--- tilth calibrate: resuming {} from {} ---",
                job.name,
                rundir::CHECKPOINT
            )
            .map_err(CampaignError::io(&log_path))?;
        }
        let err = log.try_clone().map_err(CampaignError::io(&log_path))?;
        let argv = expand_command(&self.command, &self.exe, &dir, self.threads, resume);
        let status = Command::new(&argv[0])
            .args(&argv[1..])
            .current_dir(&dir)
            .env("TILTH_THREADS", self.threads.to_string())
            .env("RAYON_NUM_THREADS", self.threads.to_string())
            .env("TILTH_RESUME", if resume { "1" } else { "0" })
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(err)
            .status();
        let resumed = if resume {
            format!(
                " (resumed from {}; `tilth calibrate run-one … --force` starts it afresh)",
                rundir::CHECKPOINT
            )
        } else {
            String::new()
        };
        let st = match status {
            Ok(s) => ExitStatus {
                exit_code: s.code(),
                message: match s.code() {
                    Some(0) => format!("the simulator exited with status 0{resumed}"),
                    Some(c) => format!("the simulator exited with status {c}{resumed}"),
                    None => format!("the simulator was killed by {}{resumed}", signal_words(&s)),
                },
            },
            Err(e) => {
                let msg = format!("cannot start `{}`: {e}", argv[0]);
                let _ = std::fs::write(&log_path, format!("{msg}\n"));
                ExitStatus {
                    exit_code: None,
                    message: msg,
                }
            }
        };
        rundir::write_status(&dir, &st)
    }
}

/// `signal 9`, or `a signal` where the number is not known.
fn signal_words(s: &std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(n) = s.signal() {
            return format!("signal {n}");
        }
    }
    let _ = s;
    "a signal".into()
}

impl Executor for LocalExecutor {
    fn tilth(&self) -> Option<(PathBuf, usize)> {
        // Nothing else runs while the bed is made: all the runs' threads.
        Some((self.exe.clone(), (self.threads * self.parallel).max(1)))
    }

    fn execute(&mut self, _stage: &str, jobs: &[Job]) -> Result<Dispatch> {
        let next = AtomicUsize::new(0);
        let workers = self.parallel.clamp(1, jobs.len().max(1));
        let this = &*self;
        let results: Vec<Result<()>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..workers)
                .map(|_| {
                    s.spawn(|| -> Result<()> {
                        loop {
                            let i = next.fetch_add(1, Ordering::SeqCst);
                            let Some(job) = jobs.get(i) else {
                                return Ok(());
                            };
                            this.run_job(job)?;
                        }
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("executor worker panicked"))
                .collect()
        });
        results.into_iter().collect::<Result<Vec<()>>>()?;
        Ok(Dispatch::Ran(jobs.len()))
    }
}

/// Runs each job by calling a function with its directory (in this process, one after the
/// other). An `Err(message)` is recorded as a failed run with the message in its log.
pub struct InProcessExecutor<F: FnMut(&Path) -> std::result::Result<(), String>> {
    /// The simulator stand-in.
    pub run: F,
}

impl<F: FnMut(&Path) -> std::result::Result<(), String>> Executor for InProcessExecutor<F> {
    fn execute(&mut self, _stage: &str, jobs: &[Job]) -> Result<Dispatch> {
        for job in jobs {
            rundir::clear_attempt(&job.dir)?;
            let st = match (self.run)(&job.dir) {
                Ok(()) => ExitStatus {
                    exit_code: Some(0),
                    message: "the simulator exited with status 0".into(),
                },
                Err(m) => {
                    let log = job.dir.join(rundir::LOG);
                    std::fs::write(&log, format!("{m}\n")).map_err(CampaignError::io(&log))?;
                    ExitStatus {
                        exit_code: Some(1),
                        message: format!("the simulator failed: {m}"),
                    }
                }
            };
            rundir::write_status(&job.dir, &st)?;
        }
        Ok(Dispatch::Ran(jobs.len()))
    }
}

/// Writes (and optionally submits) a Slurm job-array script per stage.
#[derive(Debug, Clone)]
pub struct SlurmExecutor {
    /// The campaign's executor section.
    pub spec: ExecutorSpec,
    /// Campaign name (job name `tilth-NAME-STAGE`).
    pub name: String,
    /// The campaign directory (absolute, as the cluster nodes see it).
    pub campaign_dir: PathBuf,
    /// The tilth executable the tasks call.
    pub exe: PathBuf,
    /// Submit with `sbatch` (false: only write the script and say how to submit it).
    pub submit: bool,
}

/// Compress sorted 1-based indices into Slurm's array syntax: `1-4,7,9-12`.
pub fn array_ranges(indices: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        out.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    out.join(",")
}

/// Quote a word for a POSIX shell.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-=:+,@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

impl SlurmExecutor {
    /// The job-array script for the runs `jobs` of `stage`.
    pub fn script(&self, stage: &str, jobs: &[Job]) -> String {
        let mut idx: Vec<usize> = jobs.iter().map(|j| j.index).collect();
        idx.sort_unstable();
        let mut array = array_ranges(&idx);
        if let Some(m) = self.spec.max_concurrent {
            array += &format!("%{m}");
        }
        let dir = self.campaign_dir.to_string_lossy();
        let mut s = String::new();
        s += "#!/bin/bash\n";
        s += &format!(
            "# tilth calibrate: stage `{stage}` of campaign `{}` ({} runs).\n",
            self.name,
            jobs.len()
        );
        s += "# Each array task runs one simulation; a finished run (valid summary.json) is skipped.\n";
        s += &format!("#SBATCH --job-name=tilth-{}-{stage}\n", self.name);
        s += &format!("#SBATCH --array={array}\n");
        s += "#SBATCH --ntasks=1\n";
        s += &format!("#SBATCH --cpus-per-task={}\n", self.spec.threads());
        if let Some(p) = &self.spec.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        if let Some(t) = &self.spec.time_limit {
            s += &format!("#SBATCH --time={t}\n");
        }
        s += &format!("#SBATCH --output={dir}/runs/slurm-{stage}-%A_%a.out\n");
        for l in &self.spec.extra_lines {
            s += l;
            s += "\n";
        }
        s += "set -euo pipefail\n";
        s += &format!(
            "exec {} calibrate run-one {} --stage {stage} --index \"$SLURM_ARRAY_TASK_ID\"\n",
            shell_quote(&self.exe.to_string_lossy()),
            shell_quote(&dir)
        );
        s
    }

    /// Where the script of `stage` is written.
    pub fn script_path(&self, stage: &str) -> PathBuf {
        self.campaign_dir
            .join("runs")
            .join(format!("{stage}.sbatch"))
    }
}

impl Executor for SlurmExecutor {
    fn runs_here(&self) -> bool {
        false
    }

    fn tilth(&self) -> Option<(PathBuf, usize)> {
        Some((self.exe.clone(), self.spec.threads()))
    }

    fn execute(&mut self, stage: &str, jobs: &[Job]) -> Result<Dispatch> {
        let path = self.script_path(stage);
        let text = self.script(stage, jobs);
        tilth_doe::write_atomic(&path, text.as_bytes()).map_err(CampaignError::io(&path))?;
        let gather = format!(
            "when the array has finished: {} calibrate gather {}",
            shell_quote(&self.exe.to_string_lossy()),
            shell_quote(&self.campaign_dir.to_string_lossy())
        );
        if !self.submit {
            return Ok(Dispatch::Submitted(format!(
                "wrote {} ({} runs); submit it with `sbatch {}`; {gather}",
                path.display(),
                jobs.len(),
                shell_quote(&path.to_string_lossy())
            )));
        }
        // A job array of this stage still queued or running: do not submit its runs twice.
        let id_path = self
            .campaign_dir
            .join("runs")
            .join(format!("{stage}.jobid"));
        if let Ok(id) = std::fs::read_to_string(&id_path) {
            let id = id.trim();
            let active = Command::new("squeue")
                .args(["-h", "-o", "%i", "-j", id])
                .output()
                .map(|o| o.status.success() && !o.stdout.iter().all(u8::is_ascii_whitespace))
                .unwrap_or(false);
            if active {
                return Ok(Dispatch::Submitted(format!(
                    "job array {id} of stage `{stage}` is still queued or running; {gather}"
                )));
            }
        }
        let out = Command::new("sbatch")
            .arg("--parsable")
            .arg(&path)
            .output()
            .map_err(|source| CampaignError::Spawn {
                command: "sbatch".into(),
                source,
            })?;
        if !out.status.success() {
            return Err(CampaignError::invalid(
                "sbatch",
                path.display(),
                format!(
                    "sbatch refused the script: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
            ));
        }
        // `--parsable` prints `jobid` or `jobid;cluster`.
        let id = String::from_utf8_lossy(&out.stdout)
            .trim()
            .split(';')
            .next()
            .unwrap_or("")
            .to_string();
        tilth_doe::write_atomic(&id_path, format!("{id}\n").as_bytes())
            .map_err(CampaignError::io(&id_path))?;
        Ok(Dispatch::Submitted(format!(
            "submitted job array {id} ({} runs, script {}); {gather}",
            jobs.len(),
            path.display()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_ranges_compress_runs_of_indices() {
        assert_eq!(array_ranges(&[1, 2, 3, 4, 7, 9, 10, 11, 12]), "1-4,7,9-12");
        assert_eq!(array_ranges(&[5]), "5");
        assert_eq!(array_ranges(&[]), "");
    }

    #[test]
    fn commands_are_expanded_and_quoted() {
        let argv = expand_command(
            &crate::config::default_command(),
            Path::new("/opt/tilth"),
            Path::new("/c/runs/rsm-001"),
            4,
            false,
        );
        let fresh = [
            "/opt/tilth",
            "run",
            "/c/runs/rsm-001/scenario.toml",
            "--out",
            "/c/runs/rsm-001",
            "--threads",
            "4",
        ];
        // A fresh attempt replaces what an earlier one left (`{overwrite}`).
        assert_eq!(argv[..7], fresh);
        assert_eq!(argv[7..], ["--overwrite"]);
        // Resuming adds `--resume` where `{resume}` stands (the real `tilth run` flag).
        let argv = expand_command(
            &crate::config::default_command(),
            Path::new("/opt/tilth"),
            Path::new("/c/runs/rsm-001"),
            4,
            true,
        );
        assert_eq!(argv[..7], fresh);
        assert_eq!(argv[7..], ["--resume"]);
        // Inside a shell line it becomes the flag or nothing.
        let sh = ["sh".to_string(), "-c".into(), "sim {dir} {resume}".into()];
        assert_eq!(
            expand_command(&sh, Path::new("x"), Path::new("/d"), 1, true)[2],
            "sim /d --resume"
        );
        assert_eq!(
            expand_command(&sh, Path::new("x"), Path::new("/d"), 1, false)[2],
            "sim /d "
        );
        assert_eq!(shell_quote("/a b/it's"), "'/a b/it'\\''s'");
        assert_eq!(shell_quote("/plain/path-1"), "/plain/path-1");
    }
}
