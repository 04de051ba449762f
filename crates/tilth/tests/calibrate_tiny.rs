//! A real calibration campaign on the shipped `tiny` scenario (issue 5's acceptance test): the
//! `tilth` binary runs every simulation itself. Three factors (JKR surface energy γ, linear
//! cohesion k, soil–soil rolling friction), Plackett-Burman screening in 12 runs, a Box-Behnken
//! surface on the significant factors (the most significant ones if fewer, as the stages do),
//! two verification runs. The campaign is killed (its whole process group, simulators included)
//! once a few runs have finished, then run again: it must finish without running a finished
//! run a second time, and its report and result must hold the numbers.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

const TILTH: &str = env!("CARGO_BIN_EXE_tilth");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tilth-cal-tiny-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Finished runs: (run name, summary modification time, summary text).
fn finished(camp: &Path) -> Vec<(String, SystemTime, String)> {
    let mut v = Vec::new();
    let Ok(entries) = std::fs::read_dir(camp.join("runs")) else {
        return v;
    };
    for e in entries.flatten() {
        let s = e.path().join("summary.json");
        if let (Ok(meta), Ok(text)) = (std::fs::metadata(&s), std::fs::read_to_string(&s)) {
            if text.contains("\"finished\": true") {
                v.push((
                    e.file_name().to_string_lossy().into_owned(),
                    meta.modified().unwrap(),
                    text,
                ));
            }
        }
    }
    v.sort();
    v
}

#[test]
fn a_tiny_campaign_is_killed_resumed_and_reports_its_numbers() {
    let d = tmp("camp");
    let base = Command::new(TILTH)
        .args(["scenario", "show", "tiny"])
        .output()
        .unwrap();
    assert!(base.status.success());
    std::fs::write(d.join("tiny.toml"), &base.stdout).unwrap();
    std::fs::write(
        d.join("camp.toml"),
        "name = \"tiny\"\nbase_scenario = \"tiny.toml\"\nresponse = \"adhered_mass_kg\"\n\
         target = 0.036\ncandidates = 2\nrefinement_rounds = 0\n\
         [[factors]]\nname = \"G\"\npath = \"interactions.soil-soil.surface_energy\"\nlow = 30.0\nhigh = 100.0\n\
         [[factors]]\nname = \"H\"\npath = \"interactions.soil-steel.cohesion_energy_density\"\nlow = 2e5\nhigh = 6e5\n\
         [[factors]]\nname = \"C\"\npath = \"interactions.soil-soil.rolling_friction\"\nlow = 0.01\nhigh = 0.41\n\
         [response_surface]\ncenter_points = 1\n\
         [executor]\nkind = \"local\"\nparallel = 2\nthreads_per_run = 1\n",
    )
    .unwrap();
    let camp = d.join("camp");
    let args = ["calibrate", "run", "camp.toml", "--dir", "camp"];

    // Start, and kill the whole process group once 4 runs have finished.
    let mut child = Command::new(TILTH)
        .current_dir(&d)
        .args(args)
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while finished(&camp).len() < 4 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the campaign ended before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(300), "no progress");
        std::thread::sleep(Duration::from_millis(50));
    }
    let killed = Command::new("kill")
        .args(["-s", "KILL", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(killed.success());
    let _ = child.wait();
    let before = finished(&camp);
    assert!(
        before.len() >= 4 && before.len() < 12,
        "{} finished",
        before.len()
    );

    // Run again: it finishes, and no finished run was run again.
    let out = Command::new(TILTH)
        .current_dir(&d)
        .args(args)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    let after = finished(&camp);
    for run in &before {
        let again = after.iter().find(|a| a.0 == run.0).expect("run kept");
        assert_eq!(again, run, "{} was run again", run.0);
    }
    // 12 screening + Box-Behnken (3 factors: 12 edge runs + 1 centre) + 2 verification runs
    assert_eq!(
        after.len(),
        12 + 13 + 2,
        "{:?}",
        after.iter().map(|a| &a.0).collect::<Vec<_>>()
    );

    // The result and the report hold the numbers.
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(camp.join("result.json")).unwrap()).unwrap();
    let chosen = &result["chosen"];
    assert!(chosen.is_object(), "{result}");
    let r2 = result["rounds"][0]["stats"]["r_squared"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&r2), "R² = {r2}");
    let report = std::fs::read_to_string(camp.join("report.md")).unwrap();
    assert!(report.contains("0.036"), "the target is in the report");
    assert!(
        report.contains(&format!("{r2:.4}")),
        "R² {r2:.4} is in the report"
    );
    assert!(camp.join("report.html").exists());
    let e = chosen["relative_error"].as_f64().unwrap();
    assert!(e.is_finite(), "relative error {e}");
}
