//! `[performance] sleep = { after_motion = true }` through `tilth run` (issue 13): until the
//! last tool motion ends the run is the exact engine's, reading for reading; after it the soil
//! at rest sleeps, and what rests on the stopped tool stays there.

use std::path::{Path, PathBuf};

use tilth_study::output::Summary;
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

/// The shipped `tiny` scenario (a soil block on a steel plate that turns over and stops at
/// 0.32 s), run for its whole 0.4 s, with sleep after the motion or exact.
fn tiny(sleep: bool, d: &Path) -> (Summary, Vec<Vec<String>>) {
    let mut text = shipped("tiny").unwrap().to_string();
    if sleep {
        text.push_str("\n[performance.sleep]\nafter_motion = true\n");
    }
    let mut s = Scenario::from_toml_str(&text, "tiny").unwrap();
    s.output.vtk = false;
    s.output.pictures.clear();
    s.sensors.interval = Some(0.005); // s: a reading every 5 ms
    let opts = RunOptions {
        out_dir: d.to_path_buf(),
        ..Default::default()
    };
    let summary = run(&s, &opts, &mut Quiet).unwrap();
    let rows = std::fs::read_to_string(d.join("timeseries.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (summary, rows)
}

#[test]
fn sleep_after_the_motion_is_the_exact_run_until_the_tools_stop() {
    let end = 0.32; // s, the last motion's end in tiny.toml
    let (exact, a) = tiny(false, &dir("sleep_after_motion_exact"));
    let (late, b) = tiny(true, &dir("sleep_after_motion_late"));
    assert_eq!(a[0], b[0], "columns");
    let col = |name: &str| a[0].iter().position(|c| c == name).unwrap();
    let (t, asleep) = (col("time_s"), col("asleep_particles"));
    let time = |r: &Vec<String>| r[t].parse::<f64>().unwrap();
    // every reading up to the stop is the exact run's, to the printed digit
    let before: Vec<_> = a[1..].iter().filter(|r| time(r) < end).collect();
    assert!(
        before.len() > 20,
        "{} readings before the stop",
        before.len()
    );
    for (ra, rb) in before.iter().zip(&b[1..]) {
        assert_eq!(ra, &rb, "reading at t = {} s", ra[t]);
    }
    // after it the resting soil sleeps
    let last = b.last().unwrap();
    let n_asleep: f64 = last[asleep].parse().unwrap();
    eprintln!(
        "asleep at the end: {n_asleep} of {}; adhered {:.6} kg (exact {:.6} kg)",
        late.particles, late.responses.adhered_mass_kg, exact.responses.adhered_mass_kg
    );
    assert!(n_asleep > 0.4 * late.particles as f64, "{n_asleep} asleep");
    assert_eq!(a.last().unwrap()[asleep], "0");
    // and what the stopped plate holds is what it holds in the exact run (within one particle)
    let one = 1850.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.004f64.powi(3);
    assert!(
        (late.responses.adhered_mass_kg - exact.responses.adhered_mass_kg).abs() <= 1.01 * one,
        "adhered {} against {} kg",
        late.responses.adhered_mass_kg,
        exact.responses.adhered_mass_kg
    );
}
