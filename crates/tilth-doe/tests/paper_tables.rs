//! The paper's Tables 4 and 6 and Eq. (6) (Processes 2021, 9, 845), reproduced to the printed
//! digits from the data of its Tables 3 and 5 (typed in below from the paper).
//!
//! "To the printed digits": the computed value, rounded to as many decimals as the paper prints
//! (for `a×10^e` forms: as many decimals of the mantissa), equals the printed number.

use tilth_doe::analysis::{Analysis, FitRequest, Units};
use tilth_doe::{fit_table, DataTable, Factor, FittedModel, Goal, ModelKind, OptimizeOptions};

/// Paper Table 3: run, A..K (coded), Q (kg).
const TABLE3: [[f64; 12]; 12] = [
    [1., 1., -1., 1., 1., 1., -1., -1., -1., 1., -1., 3.08929],
    [-1., 1., 1., -1., 1., 1., 1., -1., -1., -1., 1., 3.16071],
    [1., -1., 1., 1., -1., 1., 1., 1., -1., -1., -1., 2.57697],
    [-1., 1., -1., 1., 1., -1., 1., 1., 1., -1., -1., 4.26519],
    [-1., -1., 1., -1., 1., 1., -1., 1., 1., 1., -1., 1.89305],
    [-1., -1., -1., 1., -1., 1., 1., -1., 1., 1., 1., 4.80082],
    [1., -1., -1., -1., 1., -1., 1., 1., -1., 1., 1., 3.28965],
    [1., 1., -1., -1., -1., 1., -1., 1., 1., -1., 1., 3.44142],
    [1., 1., 1., -1., -1., -1., 1., -1., 1., 1., -1., 3.81288],
    [-1., 1., 1., 1., -1., -1., -1., 1., -1., 1., 1., 3.45382],
    [1., -1., 1., 1., 1., -1., -1., -1., 1., -1., 1., 2.30370],
    [
        -1., -1., -1., -1., -1., -1., -1., -1., -1., -1., -1., 3.82330,
    ],
];

/// Paper Table 5: X1 (C), X2 (E), X3 (G) coded, Q (kg).
const TABLE5: [[f64; 4]; 17] = [
    [-1., -1., 0., 4.18287],
    [1., -1., 0., 3.83967],
    [-1., 1., 0., 4.22254],
    [1., 1., 0., 3.56838],
    [-1., 0., -1., 3.17658],
    [1., 0., -1., 2.59036],
    [-1., 0., 1., 4.34951],
    [1., 0., 1., 3.50291],
    [0., -1., -1., 3.44985],
    [0., 1., -1., 2.80660],
    [0., -1., 1., 4.49234],
    [0., 1., 1., 3.90811],
    [0., 0., 0., 3.16467],
    [0., 0., 0., 3.20683],
    [0., 0., 0., 3.35562],
    [0., 0., 0., 3.35264],
    [0., 0., 0., 3.21725],
];

/// Does `value` round to the number printed as `printed` (e.g. "0.095", "-0.3", "8.71e-4")?
fn printed(value: f64, printed: &str) -> bool {
    let (mant, exp) = match printed.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap()),
        None => (printed, 0),
    };
    let decimals = mant.split_once('.').map(|(_, d)| d.len()).unwrap_or(0) as i32;
    let scale = 10f64.powi(decimals - exp);
    let want: f64 = printed.parse().unwrap();
    (value * scale).round() == (want * scale).round()
}

fn check(what: &str, value: f64, text: &str) {
    assert!(
        printed(value, text),
        "{what}: computed {value}, paper prints {text}"
    );
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn pb_fit() -> FittedModel {
    let f = names(&["A", "B", "C", "D", "E", "F", "G", "H"]);
    let spec = tilth_doe::ModelSpec::new(ModelKind::Linear, &f).unwrap();
    let pts: Vec<f64> = TABLE3.iter().flat_map(|r| r[..8].to_vec()).collect();
    let y: Vec<f64> = TABLE3.iter().map(|r| r[11]).collect();
    FittedModel::fit(spec, pts, y).unwrap()
}

fn bbd_fit() -> FittedModel {
    let f = names(&["X1", "X2", "X3"]);
    let spec = tilth_doe::ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
    let pts: Vec<f64> = TABLE5.iter().flat_map(|r| r[..3].to_vec()).collect();
    let y: Vec<f64> = TABLE5.iter().map(|r| r[3]).collect();
    FittedModel::fit(spec, pts, y).unwrap()
}

fn pb_analysis() -> Analysis {
    Analysis::new(&pb_fit(), "Q", 0.05).unwrap()
}

fn bbd_analysis() -> Analysis {
    Analysis::new(&bbd_fit(), "Q", 0.05).unwrap()
}

#[test]
fn printed_digits_helper() {
    assert!(printed(1.2951, "1.30"));
    assert!(!printed(1.2949, "1.30"));
    assert!(printed(8.7149e-4, "8.71e-4"));
    assert!(printed(8.7051e-4, "8.71e-4"));
    assert!(!printed(8.7049e-4, "8.71e-4"));
    assert!(printed(-0.2963, "-0.3"));
    assert!(printed(0.0109, "0.0109"));
}

/// Table 4: effect, sum of squares, contribution %, p and significance rank of A..H, from the
/// linear model in A..H fitted to Table 3; the dummies I, J, K form the 3-df residual.
#[test]
fn table4_plackett_burman() {
    let a = pb_analysis();
    let rows = [
        ("A", "-0.48", "0.69", "9.47", "0.0592", 4),
        ("B", "0.42", "0.54", "7.33", "0.0797", 5),
        ("C", "-0.92", "2.53", "34.57", "0.0109", 1),
        ("D", "0.18", "0.095", "1.30", "0.3516", 8),
        ("E", "-0.65", "1.27", "17.39", "0.0276", 2),
        ("F", "-0.33", "0.33", "4.49", "0.1334", 7),
        ("G", "0.65", "1.27", "17.34", "0.0277", 3),
        ("H", "-0.35", "0.36", "4.88", "0.1228", 6),
    ];
    assert_eq!(a.terms.len(), 8);
    for (t, (name, eff, ss, pc, p, rank)) in a.terms.iter().zip(rows) {
        assert_eq!(t.name, name);
        check(&format!("{name} effect"), t.effect, eff);
        check(&format!("{name} SS"), t.sum_of_squares, ss);
        check(&format!("{name} contribution"), t.contribution_percent, pc);
        check(&format!("{name} p"), t.p_value.unwrap(), p);
        assert_eq!(t.significance_rank, Some(rank), "{name} rank");
    }
    assert_eq!(a.residual.df, 3);
    check("R²", a.r_squared, "0.9678");
    check("adj R²", a.adj_r_squared, "0.8818");
    check("CV %", a.cv_percent, "8.43");
    check("adequate precision", a.adequate_precision, "11.294");
    // Screening at α = 0.05: C, E, G, in that order.
    let sig: Vec<&str> = a.significant.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(sig, ["C", "E", "G"]);
    // No replicates in a PB design: no pure error, no lack of fit.
    assert!(a.pure_error.is_none() && a.lack_of_fit.is_none());
}

/// In an orthogonal two-level design the residual SS of the model in A..H is exactly the sum
/// of the dummy columns' contrast SS, N·effect²/4 each.
#[test]
fn pb_residual_is_the_dummy_columns() {
    let a = pb_analysis();
    let y: Vec<f64> = TABLE3.iter().map(|r| r[11]).collect();
    let dummy_ss: f64 = (8..11)
        .map(|j| {
            let contrast: f64 = TABLE3.iter().zip(&y).map(|(r, yi)| r[j] * yi).sum();
            let effect = contrast / 6.0;
            12.0 * effect * effect / 4.0
        })
        .sum();
    assert!((a.residual.sum_of_squares - dummy_ss).abs() < 1e-12);
    // And each term's partial SS is its contrast SS (orthogonality).
    for (j, t) in a.terms.iter().enumerate() {
        let contrast: f64 = TABLE3.iter().zip(&y).map(|(r, yi)| r[j] * yi).sum();
        assert!((t.sum_of_squares - contrast * contrast / 12.0).abs() < 1e-12);
        assert!((t.effect - contrast / 6.0).abs() < 1e-12);
    }
}

/// Eq. (6): the coded coefficients of the quadratic model fitted to Table 5.
#[test]
fn equation6_coefficients() {
    let a = bbd_analysis();
    check("intercept", a.intercept, "3.26");
    let printed_coefs = [
        ("X1", "-0.3"),
        ("X2", "-0.18"),
        ("X3", "0.53"),
        ("X1:X2", "-0.078"),
        ("X1:X3", "-0.065"),
        ("X2:X3", "0.015"),
        ("X1^2", "0.22"),
        ("X2^2", "0.48"),
        ("X3^2", "-0.072"),
    ];
    for (t, (name, c)) in a.terms.iter().zip(printed_coefs) {
        assert_eq!(t.name, name);
        check(name, t.coefficient, c);
    }
}

/// Table 6: ANOVA of the quadratic model, with lack of fit and pure error from the 5 centre
/// replicates.
#[test]
fn table6_box_behnken_anova() {
    let a = bbd_analysis();
    check("model SS", a.model.sum_of_squares, "4.49");
    assert_eq!(a.model.df, 9);
    check("model MS", a.model.mean_square.unwrap(), "0.50");
    check("model p", a.model.p_value.unwrap(), "0.0004");
    let rows = [
        ("X1", "0.74", "0.0010"),
        ("X2", "0.27", "0.0146"),
        ("X3", "2.24", "<0.0001"),
        ("X1:X2", "0.024", "0.3640"),
        ("X1:X3", "0.017", "0.4431"),
        ("X2:X3", "8.71e-4", "0.8590"),
        ("X1^2", "0.20", "0.0271"),
        ("X2^2", "0.96", "0.0005"),
        ("X3^2", "0.022", "0.3879"),
    ];
    for (t, (name, ss, p)) in a.terms.iter().zip(rows) {
        assert_eq!(t.name, name);
        assert_eq!(t.df, 1);
        check(&format!("{name} SS"), t.sum_of_squares, ss);
        check(&format!("{name} MS"), t.mean_square, ss);
        let pv = t.p_value.unwrap();
        if p == "<0.0001" {
            assert!(pv < 1e-4, "{name} p {pv}");
        } else {
            check(&format!("{name} p"), pv, p);
        }
    }
    check("residual SS", a.residual.sum_of_squares, "0.18");
    assert_eq!(a.residual.df, 7);
    check("residual MS", a.residual.mean_square.unwrap(), "0.026");
    let lof = a.lack_of_fit.as_ref().unwrap();
    check("lack of fit SS", lof.sum_of_squares, "0.15");
    assert_eq!(lof.df, 3);
    check("lack of fit MS", lof.mean_square.unwrap(), "0.049");
    check("lack of fit p", lof.p_value.unwrap(), "0.0541");
    let pe = a.pure_error.as_ref().unwrap();
    check("pure error SS", pe.sum_of_squares, "0.031");
    assert_eq!(pe.df, 4);
    check("pure error MS", pe.mean_square.unwrap(), "7.87e-3");
    check("total SS", a.total.sum_of_squares, "4.67");
    assert_eq!(a.total.df, 16);
    check("R²", a.r_squared, "0.9616");
    check("adj R²", a.adj_r_squared, "0.9121");
    check("CV %", a.cv_percent, "4.51");
    check("adequate precision", a.adequate_precision, "14.037");
    // The ANOVA adds up: model + residual = total, lack of fit + pure error = residual.
    assert!(
        (a.model.sum_of_squares + a.residual.sum_of_squares - a.total.sum_of_squares).abs() < 1e-12
    );
    assert!((lof.sum_of_squares + pe.sum_of_squares - a.residual.sum_of_squares).abs() < 1e-12);
}

/// Predicted R² from PRESS = Σ(eᵢ/(1 − hᵢᵢ))² equals the one from explicit leave-one-out refits.
#[test]
fn press_equals_leave_one_out() {
    let m = bbd_fit();
    let a = Analysis::new(&m, "Q", 0.05).unwrap();
    let mut press = 0.0;
    for (out, row) in TABLE5.iter().enumerate() {
        let keep: Vec<usize> = (0..17).filter(|&i| i != out).collect();
        let pts: Vec<f64> = keep.iter().flat_map(|&i| TABLE5[i][..3].to_vec()).collect();
        let y: Vec<f64> = keep.iter().map(|&i| TABLE5[i][3]).collect();
        let mi = FittedModel::fit(m.spec.clone(), pts, y).unwrap();
        press += (row[3] - mi.predict_coded(&row[..3])).powi(2);
    }
    assert!((a.press.unwrap() - press).abs() < 1e-10 * press);
}

/// Analysis does not depend on the run order.
#[test]
fn run_order_does_not_matter() {
    let a = bbd_analysis();
    let perm = [16, 3, 9, 0, 12, 5, 14, 7, 1, 11, 4, 15, 8, 2, 13, 6, 10];
    let pts: Vec<f64> = perm.iter().flat_map(|&i| TABLE5[i][..3].to_vec()).collect();
    let y: Vec<f64> = perm.iter().map(|&i| TABLE5[i][3]).collect();
    let m = FittedModel::fit(bbd_fit().spec, pts, y).unwrap();
    let b = Analysis::new(&m, "Q", 0.05).unwrap();
    for (s, t) in a.terms.iter().zip(&b.terms) {
        assert!((s.coefficient - t.coefficient).abs() < 1e-12);
        assert!((s.sum_of_squares - t.sum_of_squares).abs() < 1e-12);
    }
    assert!(
        (a.lack_of_fit.unwrap().sum_of_squares - b.lack_of_fit.unwrap().sum_of_squares).abs()
            < 1e-12
    );
    assert!((a.adequate_precision - b.adequate_precision).abs() < 1e-10);
}

fn example(name: &str) -> DataTable {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    DataTable::from_path(&p).unwrap()
}

fn paper_ranges() -> Vec<Factor> {
    let p =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper_ranges.csv");
    tilth_doe::factor::parse_ranges_csv(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn bbd_example_fit() -> FittedModel {
    let req = FitRequest {
        response: "Q".into(),
        factors: names(&["C", "E", "G"]),
        kind: ModelKind::Quadratic,
        units: Units::Coded,
        ranges: paper_ranges(),
    };
    fit_table(&example("paper_bbd.csv"), &req).unwrap()
}

/// The shipped example files give the same analysis as the tables typed in here.
#[test]
fn example_files_match_the_tables() {
    let req = FitRequest {
        response: "Q".into(),
        factors: names(&["A", "B", "C", "D", "E", "F", "G", "H"]),
        kind: ModelKind::Linear,
        units: Units::Coded,
        ranges: vec![],
    };
    let m = fit_table(&example("paper_pb12.csv"), &req).unwrap();
    let a = Analysis::new(&m, "Q", 0.05).unwrap();
    assert_eq!(a, pb_analysis());
    let m = bbd_example_fit();
    let b = bbd_analysis();
    for (s, t) in m.coefficients.iter().zip(&b_coefs(&b)) {
        assert!((s - t).abs() < 1e-12);
    }
}

fn b_coefs(a: &Analysis) -> Vec<f64> {
    let mut v = vec![a.intercept];
    v.extend(a.terms.iter().map(|t| t.coefficient));
    v
}

/// The equation in actual units (C, E dimensionless; G in J/m²) predicts what the coded one does,
/// and fitting the actual-unit columns directly gives the same model.
#[test]
fn actual_units_equation() {
    let m = bbd_example_fit();
    let a = Analysis::new(&m, "Q", 0.05).unwrap();
    let act: Vec<f64> = a
        .actual_coefficients
        .as_ref()
        .unwrap()
        .iter()
        .map(|c| c.coefficient)
        .collect();
    let r = m.ranges.clone().unwrap();
    for row in TABLE5 {
        let xa: Vec<f64> = r
            .iter()
            .zip(&row[..3])
            .map(|(f, &c)| f.to_actual(c))
            .collect();
        let y_act = m.spec.predict(&act, &xa);
        assert!((y_act - m.predict_coded(&row[..3])).abs() < 1e-9);
    }
    // Same data in actual units → same fit.
    let mut csv = String::from("C,E,G,Q\n");
    for row in TABLE5 {
        let xa: Vec<f64> = r
            .iter()
            .zip(&row[..3])
            .map(|(f, &c)| f.to_actual(c))
            .collect();
        csv.push_str(&format!("{},{},{},{}\n", xa[0], xa[1], xa[2], row[3]));
    }
    let req = FitRequest {
        response: "Q".into(),
        factors: names(&["C", "E", "G"]),
        kind: ModelKind::Quadratic,
        units: Units::Actual,
        ranges: paper_ranges(),
    };
    let m2 = fit_table(&DataTable::from_csv_str_raw(&csv).unwrap(), &req).unwrap();
    for (s, t) in m.coefficients.iter().zip(&m2.coefficients) {
        assert!((s - t).abs() < 1e-9, "{s} vs {t}");
    }
}

/// The paper's 12-run PB design is Table 3, row for row; the 3-factor BBD with 5 centre points
/// is Table 5, row for row.
#[test]
fn designs_equal_tables_3_and_5() {
    let f: Vec<Factor> = paper_ranges();
    let d = tilth_doe::design::plackett_burman(&f, 12).unwrap();
    assert_eq!(
        d.columns,
        names(&["A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K"])
    );
    for (i, row) in TABLE3.iter().enumerate() {
        assert_eq!(d.row(i), &row[..11], "PB row {}", i + 1);
    }
    // Actual levels are Table 2's low / high values.
    assert_eq!(d.actual(0, 6), 50.0);
    assert_eq!(d.actual(1, 6), 100.0);
    let cg: Vec<Factor> = ["C", "E", "G"]
        .iter()
        .map(|n| tilth_doe::factor::find(&f, n).unwrap().clone())
        .collect();
    let d = tilth_doe::design::box_behnken(&cg, 5).unwrap();
    assert_eq!(d.n_runs(), 17);
    for (i, row) in TABLE5.iter().enumerate() {
        assert_eq!(d.row(i), &row[..3], "BBD row {}", i + 1);
    }
    assert_eq!(d.actual(6, 2), 100.0);
}

/// Solving the fitted Eq. (6) for the measured 3.23205 kg: every solution predicts the target to
/// 1e-4 (in fact to ~1e-12), lies in the coded box, and the solutions are distinct.
#[test]
fn optimise_for_the_measured_target() {
    let m = bbd_example_fit();
    let mut o = OptimizeOptions::new(3);
    o.solutions = 8;
    o.seed = 2021;
    let r = tilth_doe::optimize(&m, Goal::Target { value: 3.23205 }, &o).unwrap();
    assert_eq!(r.solutions.len(), 8);
    for (i, s) in r.solutions.iter().enumerate() {
        assert!((s.predicted - 3.23205).abs() < 1e-4, "{}", s.predicted);
        assert!((m.predict_coded(&s.coded) - 3.23205).abs() < 1e-4);
        assert!(s.coded.iter().all(|c| (-1.0..=1.0).contains(c)));
        let act = s.actual.as_ref().unwrap();
        assert!(
            (0.01..=0.41).contains(&act[0])
                && (0.1..=1.1).contains(&act[1])
                && (50.0..=100.0).contains(&act[2])
        );
        for t in &r.solutions[..i] {
            let d: f64 = s
                .coded
                .iter()
                .zip(&t.coded)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d >= 0.1);
        }
    }
    assert!(r.reachable_min < 3.23205 && 3.23205 < r.reachable_max);
}

/// The paper's reported optimum (C = 0.09, E = 0.81, G = 61.55) against the fitted model: its
/// prediction and its first-order distance to the target level set, in coded units.
#[test]
fn paper_optimum_lies_near_the_target_level_set() {
    let m = bbd_example_fit();
    let x_act = [0.09, 0.81, 61.55];
    let y = m.predict_actual(&x_act).unwrap();
    let r = m.ranges.clone().unwrap();
    let xc: Vec<f64> = r.iter().zip(x_act).map(|(f, v)| f.to_coded(v)).collect();
    let d = tilth_doe::optimize::level_set_distance(&m, &xc, 3.23205);
    println!("paper optimum: coded {xc:?}, predicted {y:.5} kg, |ŷ − T| = {:.5} kg, distance to level set {d:.4} coded", (y - 3.23205).abs());
    // Reachable range of the model over the box of values that round to the printed optimum
    // (C, E ± 0.005; G ± 0.005 J/m²).
    let mut o = OptimizeOptions::new(3);
    o.lower = r
        .iter()
        .zip(x_act)
        .map(|(f, v)| f.to_coded(v - 0.005))
        .collect();
    o.upper = r
        .iter()
        .zip(x_act)
        .map(|(f, v)| f.to_coded(v + 0.005))
        .collect();
    let (lo, _, hi, _) = tilth_doe::optimize::reachable_range(&m, &o);
    println!("over the rounding box: [{lo:.5}, {hi:.5}] kg");
    // The target level set passes through the box: the printed optimum is a solution to within
    // the paper's rounding of it.
    assert!(lo <= 3.23205 && 3.23205 <= hi, "[{lo}, {hi}]");
    // The optimum is off the level set by far less than the model's standard deviation.
    let a = Analysis::new(&m, "Q", 0.05).unwrap();
    assert!((y - 3.23205).abs() < 0.1 * a.std_dev, "{y}");
    assert!(d < 0.02, "distance {d}");
}
