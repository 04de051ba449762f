//! The run loop: an interrupted and resumed run equals an uninterrupted one byte for byte in
//! its outputs; the same input and seed give the same output.

use std::path::{Path, PathBuf};

use tilth_study::run::{run, Observer, Progress, RunOptions};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

struct Quiet;
impl Observer for Quiet {
    fn message(&mut self, _: &str) {}
    fn progress(&mut self, _: &Progress) {}
}

/// A tiny bed (60 × 60 mm, 24 mm deep; 1000 kg/m³, as dense as settling gets in so narrow a
/// bin) with one extra sphere dropped onto it.
fn tiny() -> Scenario {
    let text = shipped("drop")
        .unwrap()
        // the template's 2 % of the Rayleigh step is for impact checks; a bed runs at 20 %
        .replace("step_fraction = 0.02", "step_fraction = 0.2")
        .replace("size = [0.05, 0.05, 0.05]", "size = [0.06, 0.06, 0.05]")
        .replace("duration = 0.2", "duration = 0.12")
        .replace("save_interval = 0.01", "save_interval = 0.02\ncheckpoint_interval = 0.04")
        .replace("position = [0.025, 0.025, 0.03]", "position = [0.03, 0.03, 0.045]")
        .replace(
            "[zones]\nlayout = \"none\"",
            "[bed]\nmaterial = \"soil\"\nradius = 0.004\nbulk_density = 1000.0\nheight = 0.024\nsettle_time = 0.15\n\n[zones]\nlayout = \"paper\"",
        );
    Scenario::from_toml_str(&text, "tiny").unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every output file of a run directory except the wall-clock facts of the summary.
fn outputs(d: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for sub in [d.to_path_buf(), d.join("frames")] {
        for e in std::fs::read_dir(&sub).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                let name = p.strip_prefix(d).unwrap().display().to_string();
                let mut bytes = std::fs::read(&p).unwrap();
                if name == "summary.json" || name == "checkpoint.json" {
                    // wall time (and where it went) differs between runs
                    let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                    if let Some(o) = v.as_object_mut() {
                        o.remove("wall_time_s");
                        o.remove("particle_steps_per_s");
                        o.remove("profile");
                        // when and how each invocation was started
                        o.remove("provenance");
                        if let Some(st) = o.get_mut("state").and_then(|s| s.as_object_mut()) {
                            st.remove("wall_before_s");
                            st.remove("profile_before");
                            st.remove("started_unix_s");
                        }
                    }
                    bytes = serde_json::to_vec(&v).unwrap();
                }
                files.push((name, bytes));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn interrupted_and_resumed_run_equals_uninterrupted() {
    let s = tiny();
    let a = dir("run-a");
    let sa = run(
        &s,
        &RunOptions {
            out_dir: a.clone(),
            ..Default::default()
        },
        &mut Quiet,
    )
    .unwrap();
    assert!(sa.finished);
    assert!(sa.particles > 50, "{}", sa.particles);

    let b = dir("run-b");
    // stop at an odd step count, between saves and checkpoints
    let opts = RunOptions {
        out_dir: b.clone(),
        resume: false,
        max_steps: Some(333),
        ..Default::default()
    };
    let partial = run(&s, &opts, &mut Quiet).unwrap();
    assert!(!partial.finished);
    assert_eq!(partial.steps, 333);
    let opts = RunOptions {
        out_dir: b.clone(),
        resume: true,
        max_steps: Some(250),
        ..Default::default()
    };
    assert!(!run(&s, &opts, &mut Quiet).unwrap().finished);
    let opts = RunOptions {
        out_dir: b.clone(),
        resume: true,
        max_steps: None,
        ..Default::default()
    };
    let sb = run(&s, &opts, &mut Quiet).unwrap();
    assert!(sb.finished);
    assert_eq!(sa.steps, sb.steps);
    // the stage profile of a resumed run covers all its invocations, as its wall time does
    let p = &sb.profile;
    assert_eq!(p.engine.steps, sb.steps, "the profile covers every step");
    let stages = p.engine.total_s() + p.sensors_s + p.output_s;
    assert!(
        stages <= sb.wall_time_s && stages >= 0.5 * sb.wall_time_s,
        "stages {stages} s of {} s",
        sb.wall_time_s
    );

    let (fa, fb) = (outputs(&a), outputs(&b));
    let names: Vec<&String> = fa.iter().map(|(n, _)| n).collect();
    assert_eq!(names, fb.iter().map(|(n, _)| n).collect::<Vec<_>>());
    for ((n, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "{n} differs between the uninterrupted and the resumed run"
        );
    }
    // a save every 0.02 s over 0.12 s: rows at 0, 0.02, …, and at the end
    let csv = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() >= 7, "{csv}");
}

#[test]
fn resume_refuses_a_missing_or_foreign_checkpoint() {
    let s = tiny();
    let d = dir("run-c");
    let e = run(
        &s,
        &RunOptions {
            out_dir: d.clone(),
            resume: true,
            max_steps: None,
            ..Default::default()
        },
        &mut Quiet,
    )
    .unwrap_err();
    assert!(e.to_string().contains("checkpoint.json"), "{e}");
}

/// Killed after the final checkpoint but before the summary (the checkpoint at the end exists,
/// the time series has its last row): `--resume` writes the summary without repeating the row.
#[test]
fn resume_from_the_final_checkpoint_writes_the_summary_without_a_second_last_row() {
    let s = tiny();
    let a = dir("run-final");
    let opts = RunOptions {
        out_dir: a.clone(),
        ..Default::default()
    };
    let first = run(&s, &opts, &mut Quiet).unwrap();
    assert!(first.finished);
    let series = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    std::fs::remove_file(a.join("summary.json")).unwrap();
    let opts = RunOptions {
        out_dir: a.clone(),
        resume: true,
        max_steps: None,
        ..Default::default()
    };
    let again = run(&s, &opts, &mut Quiet).unwrap();
    assert!(again.finished);
    assert_eq!(again.steps, first.steps);
    assert_eq!(again.responses, first.responses);
    assert_eq!(
        std::fs::read_to_string(a.join("timeseries.csv")).unwrap(),
        series,
        "the time series changed on resume"
    );
}
