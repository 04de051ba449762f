//! `tilth calibrate` end to end with a stand-in simulator (a shell script that writes a
//! summary.json with a constant response): the SPEC §1 spelling `tilth calibrate CAMPAIGN.toml`,
//! the campaign and run locks, and the cost estimate of `plan` from a measured speed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tilth-cal-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn tilth(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tilth"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run tilth")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn ok(o: &Output) -> String {
    let (out, err) = text(o);
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {out}\nstderr: {err}",
        o.status.code()
    );
    out
}

/// A campaign `camp.toml` with two factors in `d`, its base scenario and the simulator
/// `sim.sh`: it records `start NAME` / `end NAME` in `sim-events.log` of the campaign
/// directory, sleeps 1 s in screening-003 and -004, and writes a summary (1000 particles × 100
/// steps at 5e4 particle-steps/s, response 1 kg).
fn setup(d: &Path, estimate: &str) -> PathBuf {
    std::fs::write(
        d.join("base.toml"),
        "name = \"cli\"\nseed = 1\n[a]\nb = 0.5\nc = 0.5\n",
    )
    .unwrap();
    std::fs::write(
        d.join("sim.sh"),
        r#"#!/bin/sh
dir="$1"
name=$(basename "$dir")
echo "start $name" >> "$dir/../../sim-events.log"
case "$name" in screening-003|screening-004) sleep 1;; esac
printf '{"finished": true, "particles": 1000, "steps": 100, "wall_time_s": 2.0, "particle_steps_per_s": 50000.0, "responses": {"adhered_mass_kg": 1.0}}' > "$dir/summary.json"
echo "end $name" >> "$dir/../../sim-events.log"
"#,
    )
    .unwrap();
    let sim = d.join("sim.sh");
    std::fs::write(
        d.join("camp.toml"),
        format!(
            "name = \"cli\"\nbase_scenario = \"base.toml\"\ntarget = 1.5\n\
             [[factors]]\nname = \"B\"\npath = \"a.b\"\nlow = 0.0\nhigh = 1.0\n\
             [[factors]]\nname = \"C\"\npath = \"a.c\"\nlow = 0.0\nhigh = 1.0\n\
             [executor]\nkind = \"local\"\ncommand = [\"/bin/sh\", \"{}\", \"{{dir}}\", \"{{resume}}\"]\n{estimate}",
            sim.display()
        ),
    )
    .unwrap();
    d.join("camp.toml")
}

fn summaries(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("runs"))
        .map(|r| {
            r.flatten()
                .filter(|e| e.path().join("summary.json").exists())
                .count()
        })
        .unwrap_or(0)
}

#[test]
fn calibrate_with_a_campaign_file_and_no_subcommand_is_calibrate_run() {
    let d = tmp("spelling");
    setup(&d, "");
    // SPEC §1: `tilth calibrate campaign.toml`, default directory `<stem>-campaign`.
    let out = ok(&tilth(&d, &["calibrate", "camp.toml", "--max-runs", "3"]));
    assert!(out.contains("stage `screening`: 9 runs not done"), "{out}");
    let cdir = d.join("camp-campaign");
    assert_eq!(summaries(&cdir), 3);
    // `calibrate run` continues the same campaign in the same default directory.
    let out = ok(&tilth(
        &d,
        &["calibrate", "run", "camp.toml", "--max-runs", "2"],
    ));
    assert!(out.contains("stage `screening`: 7 runs not done"), "{out}");
    assert_eq!(summaries(&cdir), 5);
    // And the short spelling resumes a campaign directory, with --dir too.
    let out = ok(&tilth(
        &d,
        &["calibrate", "camp-campaign", "--max-runs", "1"],
    ));
    assert!(out.contains("6 runs not done"), "{out}");
    let out = ok(&tilth(
        &d,
        &[
            "calibrate",
            "camp.toml",
            "--dir",
            "other",
            "--max-runs",
            "1",
        ],
    ));
    assert!(out.contains("11 runs not done"), "{out}");
    assert_eq!(summaries(&d.join("other")), 1);

    // The help still lists every sub-command.
    let help = ok(&tilth(&d, &["calibrate", "--help"]));
    for sub in ["run", "plan", "status", "run-one", "gather", "report"] {
        assert!(
            help.lines()
                .any(|l| l.trim_start().starts_with(&format!("{sub} "))),
            "`{sub}` not listed:\n{help}"
        );
    }
    assert!(help.contains("[CAMPAIGN]"), "{help}");
    // Nothing at all: the help, exit 2.
    let o = tilth(&d, &["calibrate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("run-one"), "{}", text(&o).1);
    // Run flags do not mix with a sub-command.
    let o = tilth(
        &d,
        &["calibrate", "--max-runs", "1", "status", "camp-campaign"],
    );
    assert_eq!(o.status.code(), Some(2));
}

fn write_lock(path: &Path, pid: u32) {
    let h = tilth_campaign::lock::Holder {
        pid,
        host: tilth_campaign::lock::host_name(),
        started: "2026-12-12T15:00:00Z".into(),
        started_unix_s: 1_797_087_600,
        command: "tilth calibrate run".into(),
        process_start: None,
        slurm_job: None,
    };
    std::fs::write(path, serde_json::to_string(&h).unwrap()).unwrap();
}

#[test]
fn locks_refuse_a_second_command_but_let_run_one_tasks_run_at_once() {
    let d = tmp("locks");
    setup(&d, "");
    ok(&tilth(&d, &["calibrate", "plan", "camp.toml", "--dry-run"]));
    let cdir = d.join("camp-campaign");
    let lock = cdir.join("campaign.lock");
    let me = std::process::id();
    // A live holder (this test process, this host): run and gather are refused, nothing runs.
    write_lock(&lock, me);
    for args in [
        &["calibrate", "run", "camp-campaign"][..],
        &["calibrate", "camp-campaign"][..],
        &["calibrate", "gather", "camp-campaign"][..],
    ] {
        let o = tilth(&d, args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        for needle in [
            lock.display().to_string(),
            format!("pid {me}"),
            "`tilth calibrate run`".to_string(),
            "in use".to_string(),
        ] {
            assert!(err.contains(&needle), "{args:?}: `{needle}` not in {err}");
        }
    }
    assert_eq!(summaries(&cdir), 0);
    let status = ok(&tilth(&d, &["calibrate", "status", "camp-campaign"]));
    assert!(
        status.contains(&format!("in use by `tilth calibrate run` (pid {me}")),
        "{status}"
    );

    // run-one (a Slurm array task) takes only its run's lock: two at once, while the campaign
    // lock is held.
    let spawn = |i: &str| {
        Command::new(env!("CARGO_BIN_EXE_tilth"))
            .current_dir(&d)
            .args([
                "calibrate",
                "run-one",
                "camp-campaign",
                "--stage",
                "screening",
                "--index",
                i,
            ])
            .output()
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| spawn("3").unwrap());
        let b = s.spawn(|| spawn("4").unwrap());
        (a.join().unwrap(), b.join().unwrap())
    });
    ok(&a);
    ok(&b);
    let events = std::fs::read_to_string(cdir.join("sim-events.log")).unwrap();
    let ev: Vec<&str> = events.lines().collect();
    assert_eq!(ev.len(), 4, "{events}");
    assert!(
        ev[0].starts_with("start") && ev[1].starts_with("start"),
        "the two runs overlap in time:\n{events}"
    );
    // The same run twice: refused, naming the run lock.
    let run_lock = cdir.join("runs/screening-002/run.lock");
    write_lock(&run_lock, me);
    let o = spawn("2").unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&run_lock.display().to_string()) && err.contains(&format!("pid {me}")),
        "{err}"
    );
    std::fs::remove_file(&run_lock).unwrap();

    // A stale campaign lock (its process is gone): taken over with a warning, released at exit.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    write_lock(&lock, dead);
    let o = tilth(
        &d,
        &["calibrate", "run", "camp-campaign", "--max-runs", "1"],
    );
    let (_, err) = text(&o);
    ok(&o);
    assert!(
        err.contains("warning: took over the stale lock") && err.contains(&format!("pid {dead}")),
        "{err}"
    );
    assert!(!lock.exists(), "the lock is released at exit");
    assert_eq!(summaries(&cdir), 3);

    // Released on an error too: the constant response stops the campaign after the screening.
    let o = tilth(&d, &["calibrate", "run", "camp-campaign"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(summaries(&cdir), 12);
    assert!(!lock.exists(), "the lock is released on an error");
    assert!(!cdir.join("runs/screening-005/run.lock").exists());
}

#[test]
fn plan_estimates_the_cost_from_a_measured_speed() {
    let d = tmp("plan");
    setup(
        &d,
        "[estimate]\nparticle_steps_per_run = 1.0e9\nparticle_steps_per_s = 1.0e6\n",
    );
    // [estimate] alone: 1e9 / 1e6 = 1000 s = 16.7 min per run.
    let out = ok(&tilth(&d, &["calibrate", "plan", "camp.toml"]));
    assert!(
        out.contains("at 1.000e6 particle-steps/s = 16.7 min per run (campaign [estimate])"),
        "{out}"
    );
    // --speed (measured, e.g. by `tilth bench`) is used before the estimate: 500 s per run.
    let out = ok(&tilth(
        &d,
        &["calibrate", "plan", "camp.toml", "--speed", "2e6"],
    ));
    assert!(
        out.contains("at 2.000e6 particle-steps/s = 8.3 min per run") && out.contains("--speed"),
        "{out}"
    );
    // Finished runs in the campaign directory give measured numbers: 1e5 particle-steps at
    // 5e4 particle-steps/s = 2 s per run.
    ok(&tilth(&d, &["calibrate", "camp.toml", "--max-runs", "2"]));
    let out = ok(&tilth(&d, &["calibrate", "plan", "camp.toml"]));
    assert!(
        out.contains(
            "Cost: 1.000e5 particle-steps per run at 5.000e4 particle-steps/s = 2 s per run"
        ) && out.contains("median of 2 finished runs"),
        "{out}"
    );
    // The help says where the numbers come from.
    let help = ok(&tilth(&d, &["calibrate", "plan", "--help"]));
    assert!(
        help.contains("--speed <PARTICLE_STEPS_PER_S>")
            && help.contains("median particle_steps_per_s"),
        "{help}"
    );
    let o = tilth(&d, &["calibrate", "plan", "camp.toml", "--speed", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--speed"), "{}", text(&o).1);
}
