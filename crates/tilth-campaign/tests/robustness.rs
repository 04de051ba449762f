//! Robustness of a campaign against the test double `tilth-fake-sim`: a simulator killed
//! mid-run is resumed from its checkpoint (not restarted) and the campaign's result is the same
//! as an uninterrupted one; lock files keep two commands out of one campaign directory and two
//! processes out of one run directory, while different runs may execute at the same time.

use std::path::Path;
use tilth_campaign::lock::{self, Holder};
use tilth_campaign::{AdvanceOptions, Campaign, CampaignError, Outcome, RunState};

mod common;
use common::{factor_tables, invocations, local, tmp, PAPER_FACTORS};

const FAKE: &str = env!("CARGO_BIN_EXE_tilth-fake-sim");

/// The paper's eight factors (Table 2), target 3.23205 kg; the fake simulator as a child
/// process, resumable (`{resume}` in its command).
fn campaign_toml() -> String {
    let mut s = format!(
        "name = \"robust\"\nbase_scenario = \"base.toml\"\ntarget = 3.23205\ncandidates = 3\ntolerance = 0.02\n\
         [executor]\nkind = \"local\"\nparallel = 2\ncommand = [\"{FAKE}\", \"{{dir}}\", \"{{resume}}\"]\n"
    );
    s += &factor_tables(&PAPER_FACTORS);
    s
}

fn setup(dir: &Path) -> Campaign {
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        dir.join("base.toml"),
    )
    .unwrap();
    std::fs::write(dir.join("campaign.toml"), campaign_toml()).unwrap();
    Campaign::create(&dir.join("campaign.toml"), &dir.join("c")).unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn failed_run(o: &Outcome, stage: &str, run: &str) -> String {
    match o {
        Outcome::Failed { stage: s, failed } if s == stage && failed.len() == 1 => {
            assert_eq!(failed[0].name, run);
            failed[0].reason.clone()
        }
        other => panic!("expected {run} of {stage} to fail alone: {other:?}"),
    }
}

#[test]
fn a_killed_simulator_run_is_resumed_from_its_checkpoint_and_the_result_is_unchanged() {
    // Uninterrupted.
    let d1 = tmp("uninterrupted");
    let whole = setup(&d1);
    let o = whole
        .advance(Some(&mut local(&whole)), &AdvanceOptions::default())
        .unwrap();
    assert!(matches!(o, Outcome::Finished(_)), "{o:?}");

    // The same campaign; screening-005 and rsm-007 are killed (SIGKILL) mid-run the first time,
    // after writing half their time series and a checkpoint.
    let d2 = tmp("killed-sim");
    let c = setup(&d2);
    std::fs::write(c.dir.join("fake-kill.txt"), "screening-005\nrsm-007\n").unwrap();
    let mut ex = local(&c);
    let o = c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap();
    let reason = failed_run(&o, "screening", "screening-005");
    assert!(reason.contains("killed by signal 9"), "{reason}");
    let run5 = c.run_dir("screening-005");
    let cp: serde_json::Value = serde_json::from_str(&read(&run5.join("checkpoint.json"))).unwrap();
    assert_eq!(cp["rows_written"], 35);
    assert_eq!(read(&run5.join("timeseries.csv")).lines().count(), 1 + 35);

    // Retried: resumed from the checkpoint (a restart would be killed again).
    let o = c
        .advance(
            Some(&mut ex),
            &AdvanceOptions {
                retry_failed: true,
                ..Default::default()
            },
        )
        .unwrap();
    let reason = failed_run(&o, "rsm", "rsm-007");
    assert!(reason.contains("killed by signal 9"), "{reason}");
    let log = read(&run5.join("log.txt"));
    assert!(
        log.contains("checkpoint written at row 35")
            && log.contains("resuming screening-005 from checkpoint.json")
            && log.contains("resumed from checkpoint.json at row 35"),
        "the log keeps the killed attempt and shows the resumption:\n{log}"
    );
    assert!(matches!(
        tilth_campaign::rundir::run_state(&run5, "adhered_mass_kg"),
        RunState::Done(_)
    ));

    // rsm-007 as if the whole campaign had been killed with it: no exit status recorded, so the
    // run is pending, and a plain `run` resumes it.
    let run7 = c.run_dir("rsm-007");
    std::fs::remove_file(run7.join("status.json")).unwrap();
    assert_eq!(
        tilth_campaign::rundir::run_state(&run7, "adhered_mass_kg"),
        RunState::Pending
    );
    let o = c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap();
    assert!(matches!(o, Outcome::Finished(_)), "{o:?}");

    // Each killed run: one fresh start and one resumption, never a second fresh start.
    let inv = invocations(&c);
    for run in ["screening-005", "rsm-007"] {
        assert_eq!(inv.iter().filter(|l| *l == run).count(), 1, "{inv:?}");
        assert_eq!(
            inv.iter()
                .filter(|l| **l == format!("{run} resumed"))
                .count(),
            1,
            "{inv:?}"
        );
    }
    assert_eq!(inv.len(), 12 + 17 + 3 + 2);
    // Byte-identical to the uninterrupted campaign, down to the resumed runs' time series.
    for f in ["result.json", "report.md", "screening.json", "rsm.json"] {
        assert_eq!(
            read(&whole.dir.join(f)),
            read(&c.dir.join(f)),
            "{f} differs"
        );
    }
    for run in ["screening-005", "rsm-007"] {
        for f in ["timeseries.csv", "summary.json"] {
            assert_eq!(
                read(&whole.run_dir(run).join(f)),
                read(&c.run_dir(run).join(f)),
                "{run}/{f} differs"
            );
        }
    }

    // `run-one --force` discards the checkpoint and starts afresh (and is killed again here);
    // without --force the next attempt resumes it.
    let st = c.run_one("screening", 5, &mut ex, true).unwrap();
    assert!(
        matches!(&st, RunState::Failed { reason, .. } if reason.contains("killed by signal 9")),
        "{st:?}"
    );
    let st = c.run_one("screening", 5, &mut ex, false).unwrap();
    let y_whole =
        tilth_campaign::rundir::run_state(&whole.run_dir("screening-005"), "adhered_mass_kg");
    assert_eq!(st, y_whole);
    let inv = invocations(&c);
    assert_eq!(
        inv[inv.len() - 2..],
        [
            "screening-005".to_string(),
            "screening-005 resumed".to_string()
        ]
    );
}

/// The pid of a process that has exited (so a lock that names it is stale).
fn dead_pid() -> u32 {
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    pid
}

fn write_lock(path: &Path, pid: u32, host: &str) {
    let h = Holder {
        pid,
        host: host.into(),
        started: lock::utc_text(1_700_000_000),
        started_unix_s: 1_700_000_000,
        command: "tilth calibrate run".into(),
        process_start: None,
        slurm_job: None,
    };
    std::fs::write(path, serde_json::to_string(&h).unwrap()).unwrap();
}

#[test]
fn the_campaign_lock_refuses_a_second_holder_and_a_stale_lock_is_taken_over() {
    let d = tmp("campaign-lock");
    let c = setup(&d);
    let path = c.dir.join("campaign.lock");
    let first = c.lock("tilth calibrate run").unwrap();
    assert!(first.took_over.is_none());
    let h = lock::holder(&path).unwrap();
    assert_eq!(h.pid, std::process::id());
    assert_eq!(h.host, lock::host_name());
    assert_eq!(h.command, "tilth calibrate run");

    // A second command is refused; the message names the lock file and the holder.
    let e = c.lock("tilth calibrate gather").unwrap_err();
    assert!(matches!(e, CampaignError::Locked { .. }), "{e:?}");
    assert!(!e.is_input());
    let m = e.to_string();
    for needle in [
        path.display().to_string(),
        format!("pid {}", std::process::id()),
        format!("host {}", lock::host_name()),
        "`tilth calibrate run`".to_string(),
        h.started.clone(),
    ] {
        assert!(m.contains(&needle), "`{needle}` not in: {m}");
    }
    // Released when dropped.
    drop(first);
    assert!(!path.exists());
    drop(c.lock("tilth calibrate gather").unwrap());

    // Stale (its process is gone, on this host): taken over, with a warning.
    let dead = dead_pid();
    write_lock(&path, dead, &lock::host_name());
    let l = c.lock("tilth calibrate run").unwrap();
    let w = l.took_over.clone().expect("a warning");
    assert!(
        w.contains("stale") && w.contains(&format!("pid {dead}")) && w.contains("campaign.lock"),
        "{w}"
    );
    assert_eq!(lock::holder(&path).unwrap().pid, std::process::id());
    drop(l);
    assert!(!path.exists());

    // A recycled pid (alive, but started at another time than the holder) is stale too.
    if let Some(start) = lock::process_start(std::process::id()) {
        let mut h = Holder {
            pid: std::process::id(),
            host: lock::host_name(),
            started: lock::utc_text(1_700_000_000),
            started_unix_s: 1_700_000_000,
            command: "tilth calibrate run".into(),
            process_start: Some(start),
            slurm_job: None,
        };
        assert!(!lock::is_stale(&h));
        h.process_start = Some(start + 1);
        assert!(lock::is_stale(&h));
        std::fs::write(&path, serde_json::to_string(&h).unwrap()).unwrap();
        let l = c.lock("tilth calibrate run").unwrap();
        assert!(l.took_over.is_some());
    }

    // Another host's lock is not judged stale from here...
    write_lock(&path, dead, "some-other-node");
    let m = c.lock("tilth calibrate run").unwrap_err().to_string();
    assert!(
        m.contains("some-other-node") && m.contains("remove the lock file"),
        "{m}"
    );
    // ... unless its holder was a Slurm job that Slurm no longer lists (a stand-in `squeue`
    // lists job 4243 and not 4242).
    let bin = d.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::write(
        bin.join("squeue"),
        "#!/bin/sh\nfor a; do last=$a; done\n[ \"$last\" = 4243 ] && echo 4243\nexit 0\n",
    )
    .unwrap();
    std::process::Command::new("chmod")
        .args(["+x", &bin.join("squeue").to_string_lossy()])
        .status()
        .unwrap();
    let path_var = std::env::var("PATH").unwrap_or_default();
    std::env::set_var("PATH", format!("{}:{path_var}", bin.display()));
    let mut h = lock::holder(&path).unwrap();
    h.slurm_job = Some("4243".into());
    std::fs::write(&path, serde_json::to_string(&h).unwrap()).unwrap();
    let still = c.lock("tilth calibrate run");
    h.slurm_job = Some("4242".into());
    std::fs::write(&path, serde_json::to_string(&h).unwrap()).unwrap();
    let gone = c.lock("tilth calibrate run");
    std::env::set_var("PATH", path_var);
    assert!(still.is_err(), "job 4243 is still listed: {still:?}");
    let l = gone.unwrap();
    assert!(l.took_over.as_deref().unwrap().contains("some-other-node"));
    drop(l);
    assert!(!path.exists());
}

#[test]
fn run_locks_keep_one_process_per_run_and_let_other_runs_execute_at_once() {
    let d = tmp("run-lock");
    let c = setup(&d);
    // A `run` (or `gather`) holds the campaign lock: `run-one` (Slurm array tasks) still runs.
    let _campaign = c.lock("tilth calibrate run").unwrap();
    // Two runs at the same time, in two threads, each with its own executor.
    let (a, b) = std::thread::scope(|s| {
        let t1 = s.spawn(|| c.run_one("screening", 1, &mut local(&c), false));
        let t2 = s.spawn(|| c.run_one("screening", 2, &mut local(&c), false));
        (t1.join().unwrap().unwrap(), t2.join().unwrap().unwrap())
    });
    assert!(matches!(a, RunState::Done(_)) && matches!(b, RunState::Done(_)));
    assert!(!c.run_dir("screening-001").join("run.lock").exists());

    // One run held by another live process: run-one of that run is refused, naming run.lock.
    let held = tilth_campaign::rundir::lock(&c.run_dir("screening-004"), "elsewhere").unwrap();
    let e = c
        .run_one("screening", 4, &mut local(&c), false)
        .unwrap_err();
    let m = e.to_string();
    assert!(
        matches!(e, CampaignError::Locked { .. })
            && m.contains(
                &c.run_dir("screening-004")
                    .join("run.lock")
                    .display()
                    .to_string()
            )
            && m.contains("`elsewhere`"),
        "{m}"
    );
    // `advance` leaves that run to its holder, runs the others and says so.
    let o = c
        .advance(Some(&mut local(&c)), &AdvanceOptions::default())
        .unwrap();
    match &o {
        Outcome::Waiting {
            stage,
            pending,
            message,
        } => {
            assert_eq!(stage, "screening");
            assert_eq!(pending, &["screening-004".to_string()]);
            assert!(
                message.contains("another process") && message.contains("screening-004"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(!invocations(&c).contains(&"screening-004".to_string()));
    // Released: the campaign goes on.
    drop(held);
    let o = c
        .advance(Some(&mut local(&c)), &AdvanceOptions::default())
        .unwrap();
    assert!(matches!(o, Outcome::Finished(_)), "{o:?}");
    assert_eq!(invocations(&c).len(), 12 + 17 + 3);
}

#[test]
fn relative_file_paths_in_the_base_scenario_are_refused() {
    // The simulator runs inside runs/NAME/: a relative bed.file or tool file would not be found
    // there, so every run would fail; the campaign says so before anything runs.
    let d = tmp("relative-files");
    std::fs::write(d.join("campaign.toml"), campaign_toml()).unwrap();
    let base = read(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/base.toml"
    )));
    for (extra, field) in [
        (
            "\n[bed]\nfile = \"beds/soil.json\"\n",
            "base_scenario bed.file",
        ),
        (
            "\n[[tools]]\nkind = \"stl\"\nfile = \"blade.stl\"\n",
            "base_scenario tools[0].file",
        ),
    ] {
        std::fs::write(d.join("base.toml"), format!("{base}{extra}")).unwrap();
        let e = Campaign::create(&d.join("campaign.toml"), &d.join("c")).unwrap_err();
        assert!(e.is_input());
        let m = e.to_string();
        assert!(m.contains(field) && m.contains("absolute path"), "{m}");
        assert!(!d.join("c").exists(), "nothing written");
    }
    // An absolute path is accepted.
    std::fs::write(
        d.join("base.toml"),
        format!("{base}\n[bed]\nfile = \"/data/beds/soil.json\"\n"),
    )
    .unwrap();
    Campaign::create(&d.join("campaign.toml"), &d.join("c")).unwrap();
}
