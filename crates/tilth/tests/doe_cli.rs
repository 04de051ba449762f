//! `tilth doe` end to end: the binary on the shipped paper data, JSON numbers checked against the
//! paper's Tables 4 and 6, and exit code 2 with a message naming the problem on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tilth(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tilth"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("run tilth")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// Exit code 2 and a message on stderr that contains every one of `needles`.
fn fails_with(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(out.stdout.is_empty(), "nothing on stdout on error");
}

fn round(v: &serde_json::Value, decimals: i32) -> f64 {
    let s = 10f64.powi(decimals);
    (v.as_f64().unwrap() * s).round() / s
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tilth-doe-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn analyze_plackett_burman_json_reproduces_table4() {
    let v = json(&tilth(&[
        "doe",
        "analyze",
        "examples/paper_pb12.csv",
        "--response",
        "Q",
        "--factors",
        "A,B,C,D,E,F,G,H",
        "--format",
        "json",
    ]));
    assert_eq!(round(&v["r_squared"], 4), 0.9678);
    assert_eq!(round(&v["adj_r_squared"], 4), 0.8818);
    assert_eq!(round(&v["cv_percent"], 2), 8.43);
    assert_eq!(round(&v["adequate_precision"], 3), 11.294);
    assert_eq!(v["residual"]["df"], 3);
    assert!(v["lack_of_fit"].is_null() && v["pure_error"].is_null());
    let c = &v["terms"][2];
    assert_eq!(c["name"], "C");
    assert_eq!(round(&c["effect"], 2), -0.92);
    assert_eq!(round(&c["sum_of_squares"], 2), 2.53);
    assert_eq!(round(&c["contribution_percent"], 2), 34.57);
    assert_eq!(round(&c["p_value"], 4), 0.0109);
    let sig: Vec<&str> = v["significant"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(sig, ["C", "E", "G"]);
}

#[test]
fn analyze_box_behnken_json_reproduces_table6() {
    let v = json(&tilth(&[
        "doe",
        "analyze",
        "examples/paper_bbd.csv",
        "--response",
        "Q",
        "--factors",
        "C,E,G",
        "--model",
        "quadratic",
        "--ranges-file",
        "examples/paper_ranges.csv",
        "--format",
        "json",
    ]));
    assert_eq!(round(&v["lack_of_fit"]["p_value"], 4), 0.0541);
    assert_eq!(v["pure_error"]["df"], 4);
    assert_eq!(round(&v["pure_error"]["mean_square"], 5), 0.00787);
    assert_eq!(round(&v["model"]["p_value"], 4), 0.0004);
    assert_eq!(round(&v["r_squared"], 4), 0.9616);
    assert_eq!(round(&v["adequate_precision"], 3), 14.037);
    assert_eq!(round(&v["intercept"], 2), 3.26);
    assert_eq!(v["terms"][7]["name"], "E^2");
    assert_eq!(round(&v["terms"][7]["coefficient"], 2), 0.48);
    assert!(v["total"]["p_value"].is_null());
    // Actual-unit equation present, intercept first.
    assert_eq!(v["actual_coefficients"][0]["name"], "intercept");
    assert_eq!(v["canonical"]["nature"], "saddle");
}

#[test]
fn optimize_for_the_measured_target() {
    let v = json(&tilth(&[
        "doe",
        "optimize",
        "examples/paper_bbd.csv",
        "--response",
        "Q",
        "--factors",
        "C,E,G",
        "--model",
        "quadratic",
        "--ranges-file",
        "examples/paper_ranges.csv",
        "--target",
        "3.23205",
        "--solutions",
        "6",
        "--seed",
        "7",
        "--format",
        "json",
    ]));
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 6);
    for s in sols {
        assert!((s["predicted"].as_f64().unwrap() - 3.23205).abs() < 1e-4);
        let g = s["actual"][2].as_f64().unwrap();
        assert!(
            (50.0..=100.0).contains(&g),
            "G = {g} J/m² outside Table 2's range"
        );
    }
}

#[test]
fn design_pb12_is_table3_and_is_written_atomically() {
    let out = tmp("pb12.csv");
    let o = tilth(&[
        "doe",
        "design",
        "pb",
        "--runs",
        "12",
        "--factors-file",
        "examples/paper_ranges.csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let made = std::fs::read_to_string(&out).unwrap();
    let paper = std::fs::read_to_string(root().join("examples/paper_pb12.csv")).unwrap();
    for (m, p) in made.lines().skip(1).zip(paper.lines().skip(1)) {
        let m: Vec<&str> = m.split(',').collect();
        let p: Vec<&str> = p.split(',').collect();
        assert_eq!(m[3..14], p[1..12], "coded A..K");
    }
    assert_eq!(made.lines().count(), 13);
    // Only the output file in the folder: no temporary left behind.
    let dir = out.parent().unwrap();
    assert!(std::fs::read_dir(dir).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp")));
    let _ = std::fs::remove_file(&out);
}

#[test]
fn bad_input_exits_2_and_names_the_problem() {
    let bbd = [
        "doe",
        "analyze",
        "examples/paper_bbd.csv",
        "--factors",
        "C,E,G",
        "--model",
        "quadratic",
    ];
    // Missing column.
    let mut a = bbd.to_vec();
    a.extend(["--response", "Z"]);
    fails_with(&tilth(&a), &["`Z`", "run, C, E, G, Q"]);
    // Non-numeric cell.
    let bad = tmp("bad.csv");
    std::fs::write(&bad, "A,B,Q\n1,1,2\n-1,1,x\n1,-1,3\n-1,-1,4\n").unwrap();
    fails_with(
        &tilth(&[
            "doe",
            "analyze",
            bad.to_str().unwrap(),
            "--response",
            "Q",
            "--factors",
            "A,B",
        ]),
        &["`Q`", "line 3", "`x`"],
    );
    // Malformed CSV (ragged row).
    std::fs::write(&bad, "A,B,Q\n1,1,2\n-1,1\n").unwrap();
    fails_with(
        &tilth(&[
            "doe",
            "analyze",
            bad.to_str().unwrap(),
            "--response",
            "Q",
            "--factors",
            "A,B",
        ]),
        &["malformed CSV", "line 3"],
    );
    // Fewer runs than model terms: the 2FI model in 8 factors has 37 parameters, the data 12 runs.
    fails_with(
        &tilth(&[
            "doe",
            "analyze",
            "examples/paper_pb12.csv",
            "--response",
            "Q",
            "--factors",
            "A,B,C,D,E,F,G,H",
            "--model",
            "2fi",
        ]),
        &["37 parameters", "12 runs"],
    );
    // Singular model matrix: in a two-level design A² is the intercept column.
    let out = tmp("never.json");
    fails_with(
        &tilth(&[
            "doe",
            "analyze",
            "examples/paper_pb12.csv",
            "--response",
            "Q",
            "--factors",
            "A,B",
            "--model",
            "quadratic",
            "--format",
            "json",
            "--out",
            out.to_str().unwrap(),
        ]),
        &["singular", "`A^2`"],
    );
    assert!(!out.exists(), "nothing written on error");
    // Unreachable target.
    fails_with(
        &tilth(&[
            "doe",
            "optimize",
            "examples/paper_bbd.csv",
            "--response",
            "Q",
            "--factors",
            "C,E,G",
            "--model",
            "quadratic",
            "--target",
            "10",
        ]),
        &["target 10", "reachable range [2.56"],
    );
    // Bad factor range and bad design kind.
    fails_with(
        &tilth(&["doe", "design", "bbd", "--factor", "G:100:50"]),
        &["`G`", "low < high"],
    );
    fails_with(
        &tilth(&["doe", "design", "lhs", "--factor", "G:50:100"]),
        &["`lhs`"],
    );
    let _ = std::fs::remove_file(&bad);
}

#[test]
fn design_kinds_run_counts_and_seeded_order() {
    let f = [
        "--factor",
        "C:0.01:0.41",
        "--factor",
        "E:0.1:1.1",
        "--factor",
        "G:50:100",
    ];
    let run = |extra: &[&str]| {
        let mut a = vec!["doe", "design"];
        a.extend_from_slice(extra);
        a.extend_from_slice(&f);
        let o = tilth(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    // CCD, 3 factors: 8 cube + 6 axial + 6 centre; α = 8^¼ = 1.681793, G at α is 75 + 25α.
    let ccd = run(&["ccd"]);
    assert_eq!(ccd.lines().count(), 1 + 20);
    let axial: Vec<&str> = ccd.lines().filter(|l| l.contains("axial")).collect();
    assert_eq!(axial.len(), 6);
    let last: Vec<f64> = axial[5]
        .split(',')
        .skip(3)
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((last[2] - 8f64.powf(0.25)).abs() < 1e-9);
    assert!((last[5] - (75.0 + 25.0 * 8f64.powf(0.25))).abs() < 1e-9);
    // Box-Behnken with the default 5 centre points: Table 5's 17 runs.
    assert_eq!(run(&["bbd"]).lines().count(), 1 + 17);
    // Half fraction 2^(3−1) with G = CE: 4 runs.
    assert_eq!(
        run(&["factorial", "--generators", "G=CE"]).lines().count(),
        1 + 4
    );
    // Seeded order: reproducible, a permutation of the standard order.
    let a = run(&["bbd", "--seed", "11"]);
    assert_eq!(a, run(&["bbd", "--seed", "11"]));
    assert_ne!(a, run(&["bbd"]));
    let mut orders: Vec<usize> = a
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    orders.sort();
    assert_eq!(orders, (1..=17).collect::<Vec<_>>());
}
