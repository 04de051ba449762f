//! Residual diagnostics, Box-Cox, model reduction and prediction intervals on the paper's
//! Box-Behnken data (examples/paper_bbd.csv, quadratic in C, E, G), each checked against an
//! independent computation done here: the hat matrix H = X(XᵀX)⁻¹Xᵀ by an explicit inverse,
//! leave-one-out refits, and a direct scan of the Box-Cox profile likelihood.

use nalgebra::{DMatrix, DVector};
use statrs::distribution::{ContinuousCDF, StudentsT};
use tilth_doe::analysis::{Analysis, FitRequest, Units};
use tilth_doe::reduce::{backward_eliminate, contains};
use tilth_doe::{fit_table, DataTable, FittedModel, ModelKind};

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bbd() -> FittedModel {
    let text = std::fs::read_to_string(root().join("examples/paper_bbd.csv")).unwrap();
    let t = DataTable::from_csv_str_raw(&text).unwrap();
    let req = FitRequest {
        response: "Q".into(),
        factors: vec!["C".into(), "E".into(), "G".into()],
        kind: ModelKind::Quadratic,
        units: Units::Coded,
        ranges: vec![],
    };
    fit_table(&t, &req).unwrap()
}

/// The quadratic model matrix in C, E, G written out by hand: 1, C, E, G, CE, CG, EG, C², E², G².
fn x_row(c: f64, e: f64, g: f64) -> Vec<f64> {
    vec![1.0, c, e, g, c * e, c * g, e * g, c * c, e * e, g * g]
}

fn bbd_xy() -> (DMatrix<f64>, DVector<f64>) {
    let text = std::fs::read_to_string(root().join("examples/paper_bbd.csv")).unwrap();
    let mut rows = Vec::new();
    let mut y = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        rows.extend(x_row(v[1], v[2], v[3]));
        y.push(v[4]);
    }
    let n = y.len();
    (DMatrix::from_row_slice(n, 10, &rows), DVector::from_vec(y))
}

/// Least squares by the normal equations with an explicit inverse: (b, SSE).
fn ols(x: &DMatrix<f64>, y: &DVector<f64>) -> (DVector<f64>, f64) {
    let xtx_inv = (x.transpose() * x).try_inverse().unwrap();
    let b = &xtx_inv * x.transpose() * y;
    let e = y - x * &b;
    (b, e.norm_squared())
}

fn drop_row(x: &DMatrix<f64>, y: &DVector<f64>, i: usize) -> (DMatrix<f64>, DVector<f64>) {
    (x.clone().remove_row(i), y.clone().remove_row(i))
}

#[test]
fn studentized_residuals_and_cooks_distance_match_the_hat_matrix_and_deletion() {
    let m = bbd();
    let a = Analysis::new(&m, "Q", 0.05).unwrap();
    let d = &a.diagnostics;
    let (x, y) = bbd_xy();
    let (n, p) = (x.nrows(), x.ncols());
    let h = &x * (x.transpose() * &x).try_inverse().unwrap() * x.transpose();
    let e = &y - &h * &y;
    let s2 = e.norm_squared() / (n - p) as f64;
    let yhat = &h * &y;
    let trace: f64 = (0..n).map(|i| h[(i, i)]).sum();
    assert!((trace - p as f64).abs() < 1e-9);
    let c = (x.transpose() * &x).try_inverse().unwrap();
    let (b, _) = ols(&x, &y);
    for i in 0..n {
        let run = &d.runs[i];
        let hi = h[(i, i)];
        assert!((run.leverage - hi).abs() < 1e-10, "run {i}: h");
        assert!((run.residual - e[i]).abs() < 1e-10, "run {i}: e");
        assert!((run.predicted - yhat[i]).abs() < 1e-10);
        let r = e[i] / (s2 * (1.0 - hi)).sqrt();
        assert!(
            (run.internally_studentized_residual.unwrap() - r).abs() < 1e-8,
            "run {i}: r"
        );
        // External: s₍ᵢ₎ from an actual refit without run i.
        let (xd, yd) = drop_row(&x, &y, i);
        let (bd, sse_d) = ols(&xd, &yd);
        let s2_del = sse_d / (n - 1 - p) as f64;
        let t = e[i] / (s2_del * (1.0 - hi)).sqrt();
        let got = run.externally_studentized_residual.unwrap();
        assert!(
            (got - t).abs() < 1e-7 * t.abs().max(1.0),
            "run {i}: t {got} vs {t}"
        );
        // Cook's distance by its definition: ‖ŷ − ŷ₍ᵢ₎‖² / (p s²).
        let yhat_del = &x * &bd;
        let cook = (&yhat - yhat_del).norm_squared() / (p as f64 * s2);
        let got = run.cooks_distance.unwrap();
        assert!(
            (got - cook).abs() < 1e-7 * cook.max(1e-3),
            "run {i}: D {got} vs {cook}"
        );
        // DFFITS = (ŷᵢ − ŷᵢ₍ᵢ₎)/(s₍ᵢ₎√hᵢ).
        let dffits = (yhat[i] - (x.row(i) * &bd)[0]) / (s2_del * hi).sqrt();
        assert!((run.dffits.unwrap() - dffits).abs() < 1e-7 * dffits.abs().max(1.0));
        // DFBETAS by its definition: the refit's change of each coefficient over
        // s₍ᵢ₎√Cⱼⱼ, C = (XᵀX)⁻¹ of the full design.
        let got = run.dfbetas.as_ref().unwrap();
        assert_eq!(got.len(), p);
        for j in 0..p {
            let want = (b[j] - bd[j]) / (s2_del * c[(j, j)]).sqrt();
            assert!(
                (got[j] - want).abs() < 1e-7 * want.abs().max(1.0),
                "run {i}, coefficient {j}: DFBETAS {} vs {want}",
                got[j]
            );
        }
        assert_eq!(run.std_order, i + 1);
    }
    assert_eq!(d.coefficients[0], "intercept");
    assert_eq!(d.coefficients.len(), p);
    assert!((d.limits.dfbetas - 2.0 / (n as f64).sqrt()).abs() < 1e-12);
    // In the JSON of the analysis: one DFBETAS array of p values per run, and the limit.
    let json = serde_json::to_value(&a).unwrap();
    let runs = json["diagnostics"]["runs"].as_array().unwrap();
    assert_eq!(runs.len(), n);
    for (r, want) in runs.iter().zip(&d.runs) {
        let got: Vec<f64> = r["dfbetas"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(&got, want.dfbetas.as_ref().unwrap());
    }
    assert_eq!(json["diagnostics"]["coefficients"][3], "G");
    // Limits: 2p/n, and the outlier t limit t(1 − 0.05/(2n), n − p − 1).
    assert!((d.limits.leverage - 20.0 / 17.0).abs() < 1e-12);
    let t = StudentsT::new(0.0, 1.0, (n - p - 1) as f64)
        .unwrap()
        .inverse_cdf(1.0 - 0.05 / 34.0);
    assert!((d.limits.externally_studentized.unwrap() - t).abs() < 1e-9);
    // The median of F(10, 7), between the F(10, 7) values at 0.45 and 0.55.
    let f = statrs::distribution::FisherSnedecor::new(10.0, 7.0).unwrap();
    let lim = d.limits.cooks_distance.unwrap();
    assert!((f.cdf(lim) - 0.5).abs() < 1e-9, "{lim}");
}

/// ln-likelihood of λ, maximised over the model parameters (Box & Cox 1964):
/// L(λ) = −(n/2) ln(SSE(λ)/n) + (λ − 1) Σ ln yᵢ with the plain transform (y^λ − 1)/λ.
fn profile_loglik(x: &DMatrix<f64>, y: &DVector<f64>, lambda: f64) -> f64 {
    let n = y.len() as f64;
    let z = y.map(|v| {
        if lambda == 0.0 {
            v.ln()
        } else {
            (v.powf(lambda) - 1.0) / lambda
        }
    });
    let (_, sse) = ols(x, &z);
    -0.5 * n * (sse / n).ln() + (lambda - 1.0) * y.iter().map(|v| v.ln()).sum::<f64>()
}

#[test]
fn box_cox_lambda_and_interval_match_a_likelihood_scan() {
    let m = bbd();
    let bc = tilth_doe::box_cox(&m, 0.05).unwrap();
    let (x, y) = bbd_xy();
    let n = y.len() as f64;
    let grid: Vec<f64> = (0..=6000).map(|k| -3.0 + k as f64 * 0.001).collect();
    let ll: Vec<f64> = grid.iter().map(|&l| profile_loglik(&x, &y, l)).collect();
    let k = (0..ll.len())
        .max_by(|&a, &b| ll[a].total_cmp(&ll[b]))
        .unwrap();
    assert!(
        (bc.lambda_best - grid[k]).abs() < 1.5e-3,
        "λ̂ {} vs scan {}",
        bc.lambda_best,
        grid[k]
    );
    // SS ≤ SS_min (1 + t²/ν)  ⇔  L(λ) ≥ L(λ̂) − (n/2) ln(1 + t²/ν).
    let nu = 7.0;
    let t = StudentsT::new(0.0, 1.0, nu).unwrap().inverse_cdf(0.975);
    let cut = ll[k] - 0.5 * n * (1.0 + t * t / nu).ln();
    let inside: Vec<f64> = grid
        .iter()
        .zip(&ll)
        .filter(|(_, &l)| l >= cut)
        .map(|(&g, _)| g)
        .collect();
    let (lo, hi) = (inside[0], *inside.last().unwrap());
    match bc.ci_low {
        Some(v) => assert!((v - lo).abs() < 2e-3, "low {v} vs {lo}"),
        None => assert!(lo <= -3.0 + 1e-9),
    }
    match bc.ci_high {
        Some(v) => assert!((v - hi).abs() < 2e-3, "high {v} vs {hi}"),
        None => assert!(hi >= 3.0 - 1e-9),
    }
    // The recommendation follows from the interval.
    if lo <= 1.0 && 1.0 <= hi {
        assert_eq!(bc.recommended_transform, "none");
    } else {
        assert_ne!(bc.recommended_transform, "none");
    }
    // The plotted curve is ln SS of the normalised transform: its minimum is at λ̂ too.
    let cmin = bc
        .curve
        .iter()
        .min_by(|a, b| a.ln_residual_ss.total_cmp(&b.ln_residual_ss))
        .unwrap();
    assert!((cmin.lambda - bc.lambda_best).abs() <= 0.05);
    assert!(bc.ln_residual_ss_min <= cmin.ln_residual_ss + 1e-12);
}

#[test]
fn prediction_interval_matches_an_explicit_computation() {
    let m = bbd();
    let (x, y) = bbd_xy();
    let xtx_inv = (x.transpose() * &x).try_inverse().unwrap();
    let (b, sse) = ols(&x, &y);
    let s = (sse / 7.0).sqrt();
    let t = StudentsT::new(0.0, 1.0, 7.0).unwrap().inverse_cdf(0.975);
    for (pt, reps) in [
        ([-0.6, 0.42, -0.538], 1),
        ([0.0, 0.0, 0.0], 3),
        ([1.0, 1.0, 1.0], 2),
    ] {
        let x0 = DVector::from_vec(x_row(pt[0], pt[1], pt[2]));
        let yhat = x0.dot(&b);
        let q = (x0.transpose() * &xtx_inv * &x0)[0];
        let iv = m.interval_coded(&pt, reps, 0.05).unwrap();
        assert!((iv.predicted - yhat).abs() < 1e-10);
        let half_ci = t * s * q.sqrt();
        let half_pi = t * s * (1.0 / reps as f64 + q).sqrt();
        assert!((iv.ci_low - (yhat - half_ci)).abs() < 1e-9);
        assert!((iv.ci_high - (yhat + half_ci)).abs() < 1e-9);
        assert!((iv.pi_low - (yhat - half_pi)).abs() < 1e-9);
        assert!(
            (iv.pi_high - (yhat + half_pi)).abs() < 1e-9,
            "{pt:?} m={reps}"
        );
    }
}

#[test]
fn backward_elimination_of_the_bbd_keeps_hierarchy() {
    let m = bbd();
    let full = Analysis::new(&m, "Q", 0.05).unwrap();
    let (r, rec) = backward_eliminate(&m, 0.1).unwrap();
    // Step 1 by hand from the full model's ANOVA: the removable term (not contained in another
    // term) with the largest p, provided p > 0.1.
    let removable = |name: &str| {
        let t = m.spec.terms.iter().find(|t| t.name == name).unwrap();
        !m.spec.terms.iter().any(|u| contains(u, t))
    };
    let first = full
        .terms
        .iter()
        .filter(|t| removable(&t.name))
        .max_by(|a, b| a.p_value.unwrap().total_cmp(&b.p_value.unwrap()))
        .unwrap();
    assert!(first.p_value.unwrap() > 0.1, "the BBD has a term to remove");
    assert_eq!(rec.steps[0].removed, first.name);
    assert!((rec.steps[0].p_value - first.p_value.unwrap()).abs() < 1e-12);
    // Each step's p exceeds α_out; each removed term is gone; the remaining list shrinks by one.
    let mut left = rec.initial_terms.clone();
    for st in &rec.steps {
        assert!(st.p_value > 0.1);
        left.retain(|t| t != &st.removed);
        assert_eq!(st.remaining, left);
    }
    assert_eq!(rec.final_terms, left);
    // Final model: hierarchical, and every term either significant at 0.1 or needed by another.
    let fin = Analysis::new(&r, "Q", 0.05).unwrap();
    for t in &r.spec.terms {
        for i in t.factor_indices() {
            let parent = &r.spec.factors[i];
            assert!(
                rec.final_terms.contains(parent),
                "{} needs {parent}",
                t.name
            );
        }
        let p = fin
            .terms
            .iter()
            .find(|x| x.name == t.name)
            .unwrap()
            .p_value
            .unwrap();
        let needed = r.spec.terms.iter().any(|u| contains(u, t));
        assert!(p <= 0.1 || needed, "{} p = {p}", t.name);
        if p > 0.1 {
            assert!(rec.kept_for_hierarchy.iter().any(|k| k.term == t.name));
        }
    }
    // The reduced fit is a least-squares fit of the kept columns (explicit normal equations).
    let (x, y) = bbd_xy();
    let all = ["C", "E", "G", "C:E", "C:G", "E:G", "C^2", "E^2", "G^2"];
    let mut cols = vec![0];
    for t in &rec.final_terms {
        cols.push(1 + all.iter().position(|a| a == t).unwrap());
    }
    let xr = x.select_columns(&cols);
    let (b, sse) = ols(&xr, &y);
    assert!((r.sse - sse).abs() < 1e-10);
    for (c, bb) in r.coefficients.iter().zip(b.iter()) {
        assert!((c - bb).abs() < 1e-10);
    }
}
