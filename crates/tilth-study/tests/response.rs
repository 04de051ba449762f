//! The response rule (ISSUE 14): sensors read on their own interval, and the adhered soil read
//! once it is at rest — on `tiny`, a soil block on a plate turned over and shaken until
//! t = 0.32 s, whose adhered mass settles once the shaking stops.

use std::path::{Path, PathBuf};

use tilth_study::output::{read_time_series, Summary};
use tilth_study::run::{run, Observer, Progress, RunOptions};
use tilth_study::shipped::shipped;
use tilth_study::Scenario;

struct Quiet;
impl Observer for Quiet {
    fn message(&mut self, _: &str) {}
    fn progress(&mut self, _: &Progress) {}
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `tiny` without frames or pictures, run on to `duration` (s), with `extra` TOML appended to
/// its `[sensors]` table.
fn tiny(duration: f64, sensors: &str) -> Scenario {
    let text = shipped("tiny")
        .unwrap()
        .replace("duration = 0.4", &format!("duration = {duration}"));
    let text = format!("{text}\n[sensors]\n{sensors}\n");
    let mut s = Scenario::from_toml_str(&text, "tiny").unwrap();
    s.output.vtk = false;
    s.output.pictures.clear();
    s
}

fn go(s: &Scenario, name: &str) -> (Summary, PathBuf) {
    let d = dir(name);
    let opts = RunOptions {
        out_dir: d.clone(),
        ..Default::default()
    };
    let summary = run(s, &opts, &mut Quiet).unwrap();
    (summary, d)
}

#[test]
fn at_rest_reads_the_adhered_soil_once_it_has_stopped_moving_and_ends_the_run() {
    let rest_time = 0.03;
    let s = tiny(
        0.7,
        &format!(
            "interval = 0.005\nresponse = {{ rule = \"at_rest\", rest_speed = 0.01, rest_time = {rest_time}, window = 0.03 }}"
        ),
    );
    let (sum, d) = go(&s, "response_at_rest");
    let r = &sum.response;
    eprintln!("{r:?}; adhered {} kg", sum.responses.adhered_mass_kg);
    // the shaking ends at 0.32 s; the run stops once the soil has been still for 0.03 s, long
    // before 0.7 s
    assert!(r.at_rest, "never at rest: {r:?}");
    assert_eq!(r.rule, "at_rest");
    let since = r.rest_since_s.unwrap();
    assert!(
        since >= 0.32 - 1e-9,
        "at rest from {since} s, while the plate still shook"
    );
    assert!((r.read_at_s - since - rest_time).abs() < 0.0051, "{r:?}");
    assert!(
        sum.simulated_time_s < 0.6,
        "ran to {} s",
        sum.simulated_time_s
    );
    assert!(sum.finished);
    assert!(r.loose_speed_m_s < 0.01);
    // readings every 5 ms, independent of the 50 ms frames; the rest speed column says why
    let t = read_time_series(&d.join("timeseries.csv")).unwrap();
    let (ct, cs, cm) = (
        t.column("time_s").unwrap(),
        t.column("loose_soil_rms_speed_m_s").unwrap(),
        t.column("adhered_mass_kg").unwrap(),
    );
    // (every 5 ms up to the reading that ends the run)
    for w in t.rows.windows(2) {
        assert!(
            (w[1][ct] - w[0][ct] - 0.005).abs() < 1e-4,
            "rows at {} and {}",
            w[0][ct],
            w[1][ct]
        );
    }
    assert!(t.rows.len() > 80, "{} rows", t.rows.len());
    let last = t.rows.last().unwrap();
    assert!((last[ct] - r.read_at_s).abs() < 1e-12);
    assert_eq!(last[cm], sum.responses.adhered_mass_kg);
    assert!(t
        .rows
        .iter()
        .filter(|row| row[ct] >= since - 1e-9)
        .all(|row| row[cs] < 0.01));
    // while the plate shakes, the soil on it moves faster than that
    assert!(t.rows.iter().any(|row| row[ct] < 0.32 && row[cs] > 0.01));
    // at rest, the adhered mass no longer changes: the drift over the window is 0
    assert_eq!(r.adhered_mass_drift_kg, 0.0);
    // statics: the plate carries the weight of the soil hanging from it, nothing else (the
    // fallen soil lies on the floor), so the balance reading is the adhered cluster's mass
    let (w, a) = (sum.responses.weighed_mass_kg, sum.responses.adhered_mass_kg);
    assert!(
        a > 0.0 && (w - a).abs() < 0.01 * a,
        "weighed {w} kg, adhered {a} kg"
    );
}

#[test]
fn final_mean_averages_the_readings_of_the_final_window_and_the_drift_is_their_change() {
    let s = tiny(
        0.4,
        "interval = 0.01\nresponse = { rule = \"final_mean\", window = 0.04 }",
    );
    let (sum, d) = go(&s, "response_final_mean");
    let t = read_time_series(&d.join("timeseries.csv")).unwrap();
    let (ct, cm, cc) = (
        t.column("time_s").unwrap(),
        t.column("adhered_mass_kg").unwrap(),
        t.column("contact_mass_kg").unwrap(),
    );
    let end = t.rows.last().unwrap()[ct];
    assert!((end - 0.4).abs() < 1e-4);
    let w: Vec<&Vec<f64>> = t
        .rows
        .iter()
        .filter(|r| r[ct] >= end - 0.04 - 1e-9)
        .collect();
    // readings every 10 ms and the last at the end: 0.36 (0.3600x) … 0.39, 0.40 s
    assert!(w.len() >= 5, "{} readings in the window", w.len());
    let mean = |c: usize| w.iter().map(|r| r[c]).sum::<f64>() / w.len() as f64;
    assert!((sum.responses.adhered_mass_kg - mean(cm)).abs() <= 1e-15);
    assert!((sum.responses.contact_mass_kg - mean(cc)).abs() <= 1e-15);
    assert_eq!(sum.response.readings, w.len() as u64);
    assert_eq!(
        sum.response.adhered_mass_drift_kg,
        w.last().unwrap()[cm] - w[0][cm]
    );
    // 0.4 s is 0.08 s after the shaking: at rest for this rule too, which only reports it
    assert_eq!(sum.response.rule, "final_mean");
}

#[test]
fn an_at_rest_run_interrupted_while_the_soil_settles_resumes_to_the_same_reading() {
    let s = tiny(
        0.7,
        "interval = 0.005\nresponse = { rule = \"at_rest\", rest_speed = 0.01, rest_time = 0.03 }",
    );
    let (whole, dw) = go(&s, "response_whole");
    // stop after the rest began (≈ 0.40 s of 0.43 s, 2.9e-5 s steps), then resume
    let d = dir("response_split");
    let first = RunOptions {
        out_dir: d.clone(),
        max_steps: Some((whole.steps as f64 * 0.97) as u64),
        ..Default::default()
    };
    let part = run(&s, &first, &mut Quiet).unwrap();
    assert!(!part.finished);
    let rest = RunOptions {
        out_dir: d.clone(),
        resume: true,
        ..Default::default()
    };
    let resumed = run(&s, &rest, &mut Quiet).unwrap();
    assert!(resumed.finished);
    assert_eq!(resumed.steps, whole.steps);
    assert_eq!(resumed.response, whole.response);
    assert_eq!(resumed.responses, whole.responses);
    assert_eq!(
        std::fs::read(d.join("timeseries.csv")).unwrap(),
        std::fs::read(dw.join("timeseries.csv")).unwrap()
    );
}

/// SPEC §5: an adhered cluster touches no static geometry. The `tiny` block resting on its
/// plate (before the turn-over at 0.02 s), with the bin's wall y = W moved to touch the block's
/// outer row and the plate moving 0.5 mm towards it: the block touches the tool and a wall, so
/// it is not adhered but wall-bridged. With that axis periodic (no wall) or
/// the wall far off, the same block is adhered.
#[test]
fn a_block_on_the_tool_that_leans_on_a_wall_is_wall_bridged_not_adhered() {
    let block = |width: f64, periodic: bool, name: &str| {
        let text = shipped("tiny")
            .unwrap()
            .replace("duration = 0.4", "duration = 0.005")
            .replace("save_interval = 0.05", "save_interval = 0.005")
            .replace(
                "[[tools.motion]]            # turn over",
                "[[tools.motion]]\nstart = 0.0\nend = 0.005\nvelocity = [0.0, 0.1, 0.0]\n\n\
                 [[tools.motion]]            # turn over",
            );
        let mut s = Scenario::from_toml_str(&text, "tiny").unwrap();
        s.output.pictures.clear();
        // the outer row's centres at y = 0.17352 m, R = 4 mm: a wall at 0.17752 m touches it
        s.bin.size[1] = width;
        if periodic {
            s.bin.periodic = vec!["y".into()];
        }
        let (sum, _) = go(&s, name);
        sum.responses
    };
    let mass = 1850.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.004f64.powi(3);
    let all = 98.0 * mass;
    let near = block(0.17752, false, "response_wall_bridged");
    assert_eq!(near.adhered_mass_kg, 0.0, "{near:?}");
    assert!(
        (near.wall_bridged_mass_kg - all).abs() < 1e-9 * all,
        "{near:?}"
    );
    for (r, what) in [
        (block(0.17752, true, "response_wall_periodic"), "periodic"),
        (block(0.3, false, "response_wall_far"), "wall far"),
    ] {
        assert!(
            (r.adhered_mass_kg - all).abs() < 1e-9 * all,
            "{what}: {r:?}"
        );
        assert_eq!(r.wall_bridged_mass_kg, 0.0, "{what}: {r:?}");
    }
}
