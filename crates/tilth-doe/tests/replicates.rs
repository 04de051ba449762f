//! Replicated design points enter the analysis as pure error (Design-Expert; Montgomery,
//! *Design and Analysis of Experiments*, §6.2 and §10.3): worked examples whose sums of squares
//! are computed here by hand.

use statrs::distribution::{ContinuousCDF, FisherSnedecor};
use tilth_doe::design::plackett_burman;
use tilth_doe::{Analysis, Factor, FittedModel, ModelKind, ModelSpec};

fn fit(names: &[&str], kind: ModelKind, points: Vec<f64>, y: Vec<f64>) -> Analysis {
    let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    let spec = ModelSpec::new(kind, &names).unwrap();
    let m = FittedModel::fit(spec, points, y).unwrap();
    Analysis::new(&m, "y", 0.05).unwrap()
}

#[test]
fn a_duplicated_two_squared_factorial_by_hand() {
    // 2² factorial, every run twice; the linear model A + B leaves the AB interaction as lack
    // of fit. Cell means 11, 16, 12.5, 20.5; grand mean 15.
    //   SS_PE = (1+1) + (1+1) + (2.25+2.25) + (0.25+0.25) = 9 on 4 df;
    //   b_A = 26/8, b_B = 12/8, b_AB = 6/8; SS_A = 8·3.25² = 84.5, SS_B = 18, SS_LOF = SS_AB = 4.5
    //   on 1 df; residual 13.5 on 5 df; SS_T = 116 on 7 df;
    //   F_LOF = 4.5/(9/4) = 2; p = P(F(1, 4) > 2) = P(|t₄| > √2) = 1 − 4/(3√3).
    let pts = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)];
    let y1 = [10.0, 15.0, 11.0, 20.0];
    let y2 = [12.0, 17.0, 14.0, 21.0];
    let mut points = Vec::new();
    let mut y = Vec::new();
    for ys in [y1, y2] {
        for (p, v) in pts.iter().zip(ys.iter()) {
            points.extend([p.0, p.1]);
            y.push(*v);
        }
    }
    let a = fit(&["A", "B"], ModelKind::Linear, points, y);
    let pe = a.pure_error.as_ref().expect("pure error");
    let lof = a.lack_of_fit.as_ref().expect("lack of fit");
    assert!((pe.sum_of_squares - 9.0).abs() < 1e-12 && pe.df == 4);
    assert!((lof.sum_of_squares - 4.5).abs() < 1e-12 && lof.df == 1);
    assert!((lof.f_value.unwrap() - 2.0).abs() < 1e-12);
    let p_hand = 1.0 - 4.0 / (3.0 * 3f64.sqrt());
    assert!(
        (lof.p_value.unwrap() - p_hand).abs() < 1e-10,
        "{:?}",
        lof.p_value
    );
    assert!((a.residual.sum_of_squares - 13.5).abs() < 1e-12 && a.residual.df == 5);
    assert!((a.total.sum_of_squares - 116.0).abs() < 1e-12 && a.total.df == 7);
    let t = |n: &str| a.terms.iter().find(|t| t.name == n).unwrap();
    assert!((t("A").sum_of_squares - 84.5).abs() < 1e-12);
    assert!((t("B").sum_of_squares - 18.0).abs() < 1e-12);
    assert!((t("A").effect - 6.5).abs() < 1e-12);
    // Terms are tested against the residual mean square 13.5/5 (Design-Expert).
    assert!((t("A").f_value.unwrap() - 84.5 / 2.7).abs() < 1e-10);
}

#[test]
fn a_replicated_plackett_burman_design_gives_pure_error_and_dummy_lack_of_fit() {
    // PB-12 with 6 real factors (any two rows of PB-12 agree in at most 5 columns, so the 12
    // points are distinct), run twice (Design::replicated); any responses. By hand:
    //   pure error = Σ over the 12 points of (y₁ − y₂)²/2 on 12 df;
    //   lack of fit = 2 × (the residual of the linear model fitted to the 12 point means), on
    //   12 − 7 = 5 df (the 5 dummy columns): with orthogonal columns that residual is
    //   Σ(ȳᵢ − ȳ)² − 12 Σⱼ bⱼ², bⱼ = Σᵢ xᵢⱼȳᵢ/12.
    let names = ["A", "B", "C", "D", "E", "F"];
    let f: Vec<Factor> = names
        .iter()
        .map(|n| Factor::new(*n, -1.0, 1.0).unwrap())
        .collect();
    let d = plackett_burman(&f, 12).unwrap().replicated(2);
    assert_eq!(d.n_runs(), 24);
    assert_eq!(d.row(3), d.row(15));
    let y: Vec<f64> = (0..24)
        .map(|i| {
            let x = d.row(i);
            5.0 + 1.5 * x[0] - 0.7 * x[2] + 0.3 * x[8] + ((i * 7919) % 13) as f64 / 13.0
        })
        .collect();
    let points: Vec<f64> = (0..24).flat_map(|i| d.row(i)[..6].to_vec()).collect();
    let a = fit(&names, ModelKind::Linear, points, y.clone());
    let pe_hand: f64 = (0..12).map(|i| (y[i] - y[i + 12]).powi(2) / 2.0).sum();
    let means: Vec<f64> = (0..12).map(|i| 0.5 * (y[i] + y[i + 12])).collect();
    let gm = means.iter().sum::<f64>() / 12.0;
    let ss_means: f64 = means.iter().map(|m| (m - gm).powi(2)).sum();
    let ss_b: f64 = (0..6)
        .map(|j| {
            let b = (0..12).map(|i| d.row(i)[j] * means[i]).sum::<f64>() / 12.0;
            12.0 * b * b
        })
        .sum();
    let lof_hand = 2.0 * (ss_means - ss_b);
    let pe = a.pure_error.as_ref().unwrap();
    let lof = a.lack_of_fit.as_ref().unwrap();
    assert_eq!((pe.df, lof.df, a.residual.df), (12, 5, 17));
    assert!(
        (pe.sum_of_squares - pe_hand).abs() < 1e-10,
        "{} {pe_hand}",
        pe.sum_of_squares
    );
    assert!((lof.sum_of_squares - lof_hand).abs() < 1e-10);
    let f_hand = (lof_hand / 5.0) / (pe_hand / 12.0);
    assert!((lof.f_value.unwrap() - f_hand).abs() < 1e-9);
    let p = FisherSnedecor::new(5.0, 12.0).unwrap().sf(f_hand);
    assert!((lof.p_value.unwrap() - p).abs() < 1e-12);
    // The main effects are those of the point means (replication does not move them).
    let t = a.terms.iter().find(|t| t.name == "A").unwrap();
    let b_a = (0..12).map(|i| d.row(i)[0] * means[i]).sum::<f64>() / 12.0;
    assert!((t.effect - 2.0 * b_a).abs() < 1e-12);
}
