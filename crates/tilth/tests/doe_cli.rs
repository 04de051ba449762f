//! `tilth doe` end to end: the binary on the shipped paper data, JSON numbers checked against the
//! paper's Tables 4 and 6, and exit code 2 with a message naming the problem on bad input.

use statrs::distribution::{ContinuousCDF, StudentsT};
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
    let v = analyze_bbd(&[]);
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

const BBD: [&str; 9] = [
    "examples/paper_bbd.csv",
    "--response",
    "Q",
    "--factors",
    "C,E,G",
    "--model",
    "quadratic",
    "--ranges-file",
    "examples/paper_ranges.csv",
];

/// The arguments of `tilth doe CMD` on the paper's BBD (quadratic in C, E, G) and `extra`.
fn bbd_args<'a>(cmd: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    [&["doe", cmd][..], &BBD, extra].concat()
}

fn analyze_bbd(extra: &[&str]) -> serde_json::Value {
    json(&tilth(
        &[&bbd_args("analyze", &["--format", "json"])[..], extra].concat(),
    ))
}

/// A fresh (emptied) directory `name` under the test's temporary directory.
fn fresh_tmp(name: &str) -> PathBuf {
    let d = tmp(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn analyze_json_has_per_run_diagnostics_with_stable_keys() {
    let v = analyze_bbd(&[]);
    let runs = v["diagnostics"]["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 17);
    let keys = [
        "run_order",
        "std_order",
        "actual",
        "predicted",
        "residual",
        "leverage",
        "internally_studentized_residual",
        "externally_studentized_residual",
        "cooks_distance",
        "dffits",
        "dfbetas",
        "flagged",
    ];
    let mut lev = 0.0;
    for (i, r) in runs.iter().enumerate() {
        // The key set (serde_json's map here sorts the keys).
        let obj = r.as_object().unwrap();
        let got: Vec<&str> = obj.keys().map(String::as_str).collect();
        let mut want = keys.to_vec();
        want.sort();
        assert_eq!(got, want, "stable keys");
        // The data file's run column is the run order; here it equals the row number.
        assert_eq!(r["run_order"], i + 1);
        let (a, p, e) = (
            r["actual"].as_f64().unwrap(),
            r["predicted"].as_f64().unwrap(),
            r["residual"].as_f64().unwrap(),
        );
        assert!((a - p - e).abs() < 1e-12);
        lev += r["leverage"].as_f64().unwrap();
        // Box-Behnken with 5 centre points: h = 0.75 on the edges, 0.2 at the centre (each
        // centre run carries 1/5 of the centre's unit leverage).
        let h = if i < 12 { 0.75 } else { 0.2 };
        assert!(
            (r["leverage"].as_f64().unwrap() - h).abs() < 1e-9,
            "run {}",
            i + 1
        );
    }
    assert!((lev - 10.0).abs() < 1e-9, "Σh = p");
    let lim = &v["diagnostics"]["limits"];
    assert!((lim["leverage"].as_f64().unwrap() - 20.0 / 17.0).abs() < 1e-12);
    for k in ["externally_studentized", "cooks_distance", "dffits"] {
        assert!(lim[k].as_f64().unwrap() > 0.0, "{k}");
    }
    // Runs 1 and 4 have Cook's distance 1.497 > the F(10, 7) median 1.03; no other run.
    let flagged: Vec<u64> = runs
        .iter()
        .filter(|r| r["flagged"].as_bool().unwrap())
        .map(|r| r["run_order"].as_u64().unwrap())
        .collect();
    assert_eq!(flagged, [1, 4]);
    assert_eq!(round(&runs[0]["cooks_distance"], 3), 1.497);
    let bc = &v["box_cox"];
    assert_eq!(bc["recommended_transform"], "none");
    assert!(bc["ci_low"].as_f64().unwrap() < 1.0);
    assert!(v["reduction"].is_null());
}

#[test]
fn analyze_reduce_backward_removes_terms_in_order_and_keeps_hierarchy() {
    let v = analyze_bbd(&["--reduce", "backward", "--alpha-out", "0.1"]);
    let red = &v["reduction"];
    assert_eq!(red["method"], "backward");
    let removed: Vec<&str> = red["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["removed"].as_str().unwrap())
        .collect();
    // Each step removes the largest p among the terms (all removable here): E:G (p 0.859 in
    // the full model, Table 6), then, refitted, C:G, G², C:E.
    assert_eq!(removed, ["E:G", "C:G", "G^2", "C:E"]);
    assert_eq!(round(&red["steps"][0]["p_value"], 4), 0.8590);
    let terms: Vec<&str> = v["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(terms, ["C", "E", "G", "C^2", "E^2"]);
    assert_eq!(v["n_params"], 6);
    assert_eq!(v["residual"]["df"], 11);
    // Every remaining term is significant at α_out: nothing kept for hierarchy.
    assert!(red["kept_for_hierarchy"].as_array().unwrap().is_empty());
    for t in v["terms"].as_array().unwrap() {
        assert!(t["p_value"].as_f64().unwrap() <= 0.1);
    }
    // A strict α_out removes C² too, but E (p ≈ 0.019) stays because E² does.
    let v = analyze_bbd(&["--reduce", "backward", "--alpha-out", "0.001"]);
    let terms: Vec<&str> = v["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(terms, ["C", "E", "G", "E^2"]);
    let keep = &v["reduction"]["kept_for_hierarchy"][0];
    assert_eq!(keep["term"], "E");
    assert_eq!(keep["required_by"][0], "E^2");
    assert!(keep["p_value"].as_f64().unwrap() > 0.001);
    // The text report names the removals in order and the reduced model.
    let args = bbd_args("analyze", &["--reduce", "backward"]);
    let out = tilth(&args);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("step  1: removed E:G"), "{text}");
    assert!(text.contains("reduced model: C, E, G, C^2, E^2"));
    let bad = tilth(&[&args[..], &["--alpha-out", "1.5"]].concat());
    fails_with(&bad, &["--alpha-out", "1.5"]);
    let bad = tilth(&[&args[..2], &BBD[..], &["--reduce", "forward"]].concat());
    fails_with(&bad, &["--reduce", "forward", "backward"]);
}

#[test]
fn semicolon_csv_with_decimal_commas_gives_the_same_analysis() {
    // The paper's BBD as a German-locale spreadsheet exports it.
    let text = std::fs::read_to_string(root().join("examples/paper_bbd.csv")).unwrap();
    let de: String = text
        .lines()
        .map(|l| {
            l.split(',')
                .map(|c| c.replace('.', ","))
                .collect::<Vec<_>>()
                .join(";")
                + "\n"
        })
        .collect();
    assert!(de.contains("4,18287") && de.starts_with("run;C;E;G;Q"));
    let p = tmp("bbd_de.csv");
    std::fs::write(&p, de).unwrap();
    let a = analyze_bbd(&[]);
    let mut args = vec!["doe", "analyze", p.to_str().unwrap()];
    args.extend(&BBD[1..]);
    args.extend(["--format", "json"]);
    let b = json(&tilth(&args));
    for k in [
        "r_squared",
        "adj_r_squared",
        "pred_r_squared",
        "std_dev",
        "mean",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
    assert_eq!(a["terms"], b["terms"]);
    assert_eq!(a["diagnostics"], b["diagnostics"]);
}

#[test]
fn optimize_gives_intervals_next_to_each_solution() {
    let mut args = bbd_args(
        "optimize",
        &[
            "--target",
            "3.23205",
            "--solutions",
            "3",
            "--format",
            "json",
        ],
    );
    let v = json(&tilth(&args));
    let a = analyze_bbd(&[]);
    let s = a["std_dev"].as_f64().unwrap();
    let t = StudentsT::new(0.0, 1.0, 7.0).unwrap().inverse_cdf(0.975);
    let sols = v["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    for sol in sols {
        let iv = &sol["interval"];
        let y = sol["predicted"].as_f64().unwrap();
        let f = |k: &str| iv[k].as_f64().unwrap();
        assert_eq!(iv["replicates"], 1);
        assert_eq!(iv["df"], 7);
        assert!((f("t") - t).abs() < 1e-9);
        // CI half-width t·s·√q gives q; the PI half-width must then be t·s·√(1 + q).
        let q = ((f("ci_high") - y) / (t * s)).powi(2);
        assert!((f("pi_high") - y - t * s * (1.0 + q).sqrt()).abs() < 1e-9);
        assert!((y - f("pi_low") - t * s * (1.0 + q).sqrt()).abs() < 1e-9);
        assert!(q > 0.0 && q < 1.0, "inside the region x₀ᵀCx₀ < 1: {q}");
    }
    // The mean of 4 confirmation runs has the narrower interval t·s·√(1/4 + q).
    args.extend(["--confirmation-runs", "4"]);
    let v4 = json(&tilth(&args));
    let (a1, a4) = (&sols[0]["interval"], &v4["solutions"][0]["interval"]);
    let y = sols[0]["predicted"].as_f64().unwrap();
    let q = ((a1["ci_high"].as_f64().unwrap() - y) / (t * s)).powi(2);
    assert!((a4["pi_high"].as_f64().unwrap() - y - t * s * (0.25 + q).sqrt()).abs() < 1e-9);
    // Text output shows both intervals.
    let targs = bbd_args("optimize", &["--target", "3.23205", "--solutions", "1"]);
    let out = tilth(&targs);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("95 % CI of mean") && text.contains("95 % PI (1 run)"),
        "{text}"
    );
    fails_with(
        &tilth(&[&targs[..], &["--confirmation-runs", "0"]].concat()),
        &["--confirmation-runs"],
    );
}

/// Decodes a PNG: its size in px, and how many distinct colours it has.
fn png_info(path: &Path) -> ((u32, u32), usize) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    (img.dimensions(), colours.len())
}

#[test]
fn plot_axes_carry_units_and_optimize_draws_desirability() {
    // (The PNG set of an analysis is checked in tests/doe_plots.rs.)
    // SVG: the axes carry the factors' names and units from the ranges file.
    let svg_dir = fresh_tmp("plots-bbd-svg");
    let args = bbd_args(
        "analyze",
        &[
            "--response-unit",
            "kg",
            "--plot-format",
            "svg",
            "--plots",
            svg_dir.to_str().unwrap(),
        ],
    );
    assert!(tilth(&args).status.success());
    let svg = std::fs::read_to_string(svg_dir.join("contour_C_G.svg")).unwrap();
    for text in [
        "C — soil-soil coefficient of rolling friction",
        "G — soil-soil JKR surface energy (J/m²)",
        "Q (kg)",
    ] {
        assert!(svg.contains(text), "contour axis text {text:?}");
    }
    assert!(std::fs::read_to_string(svg_dir.join("surface_C_G.svg"))
        .unwrap()
        .contains("G (J/m²)"));
    // Desirability contours of an optimisation, one per factor pair.
    let opt = fresh_tmp("plots-opt");
    let args = bbd_args(
        "optimize",
        &[
            "--target",
            "3.23205",
            "--solutions",
            "1",
            "--plots",
            opt.to_str().unwrap(),
        ],
    );
    assert!(tilth(&args).status.success());
    for pair in ["C_E", "C_G", "E_G"] {
        let p = opt.join(format!("desirability_{pair}.png"));
        let (size, colours) = png_info(&p);
        assert_eq!(size, (1000, 700));
        assert!(colours >= 20, "{pair}: {colours}");
    }
}
