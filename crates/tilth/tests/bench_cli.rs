//! `tilth bench`: JSON keys and the case definition; bad arguments exit with code 2.

use std::process::Command;

fn tilth(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tilth"))
        .args(args)
        .output()
        .expect("run tilth")
}

#[test]
fn bench_json_has_the_documented_keys_and_the_standard_case() {
    let out = tilth(&[
        "bench",
        "--case",
        "settle-hertz",
        "--steps",
        "3",
        "--threads",
        "2",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let rows = v.as_array().expect("an array of cases");
    assert_eq!(rows.len(), 1);
    let r = rows[0].as_object().unwrap();
    let mut keys: Vec<&str> = r.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "backend",
            "case",
            "particle_steps_per_s",
            "particles",
            "profile",
            "steps",
            "threads",
            "wall_s"
        ]
    );
    assert_eq!(r["backend"], "cpu");
    // The stage profile covers the timed steps, and its stages lie inside the wall time.
    let prof = r["profile"].as_object().expect("profile object");
    assert_eq!(prof["steps"], 3);
    let stages: f64 = prof
        .iter()
        .filter(|(k, _)| k.ends_with("_s"))
        .map(|(_, v)| v.as_f64().unwrap())
        .sum();
    let wall_s = r["wall_s"].as_f64().unwrap();
    assert!(
        stages > 0.0 && stages <= wall_s,
        "stages {stages} s, wall {wall_s} s"
    );
    assert_eq!(r["case"], "settle-hertz");
    assert_eq!(r["particles"], 20_000); // 25 × 25 × 32 lattice
    assert_eq!(r["steps"], 3);
    assert_eq!(r["threads"], 2);
    let (wall, rate) = (
        r["wall_s"].as_f64().unwrap(),
        r["particle_steps_per_s"].as_f64().unwrap(),
    );
    assert!(
        (rate * wall - 60_000.0).abs() < 1e-6 * 60_000.0,
        "rate × wall = particles × steps"
    );
}

#[test]
fn bad_bench_arguments_exit_with_code_2_and_name_the_option() {
    let out = tilth(&["bench", "--case", "settle-soup"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--case") && err.contains("settle-soup") && err.contains("settle-hertz"),
        "{err}"
    );
    let out = tilth(&["bench", "--threads", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--threads"));
    let out = tilth(&["bench", "--backend", "tpu"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--backend") && err.contains("cpu or gpu"),
        "{err}"
    );
    // the tool cases run on the GPU backend too (issue 15, milestone 3): their arguments are
    // checked before any bed is made or device opened
    let out = tilth(&[
        "bench",
        "--backend",
        "gpu",
        "--case",
        "tiller",
        "--steps",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--steps"));
    // `tilth run` and `tilth bed make` take the same backends
    for args in [
        &["run", "tiny", "--backend", "tpu"][..],
        &["bed", "make", "default", "--backend", "tpu"][..],
    ] {
        let out = tilth(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--backend") && err.contains("cpu or gpu"),
            "{err}"
        );
    }
}
