//! Properties of designs and fits that must hold whatever the data: exact polynomials are
//! recovered from the designs meant for them, with zero residual and lack of fit; F-test
//! p-values follow the closed form of F(1, ν); screening designs resolve main effects.

use tilth_doe::analysis::Analysis;
use tilth_doe::design::{self, CcdType};
use tilth_doe::{Factor, FittedModel, ModelKind, ModelSpec};

fn factors(k: usize) -> Vec<Factor> {
    (0..k)
        .map(|j| Factor::new(format!("x{}", j + 1), 0.0, 10.0 * (j + 1) as f64).unwrap())
        .collect()
}

/// Fit `kind` to the design's real-factor columns with y = the polynomial `truth` (coded units).
fn fit_exact(d: &tilth_doe::Design, kind: ModelKind, truth: &[f64]) -> FittedModel {
    let k = d.factors.len();
    let names: Vec<String> = d.columns[..k].to_vec();
    let spec = ModelSpec::new(kind, &names).unwrap();
    let mut pts = Vec::new();
    let mut y = Vec::new();
    for i in 0..d.n_runs() {
        let x = &d.row(i)[..k];
        pts.extend_from_slice(x);
        y.push(spec.predict(truth, x));
    }
    FittedModel::fit(spec, pts, y).unwrap()
}

fn truth(p: usize) -> Vec<f64> {
    (0..p)
        .map(|i| ((i * 7 + 3) % 11) as f64 / 4.0 - 1.2)
        .collect()
}

#[test]
fn response_surface_designs_recover_a_quadratic_exactly() {
    let cases = [
        (design::box_behnken(&factors(3), 3).unwrap(), "bbd3"),
        (design::box_behnken(&factors(4), 3).unwrap(), "bbd4"),
        (design::box_behnken(&factors(6), 3).unwrap(), "bbd6"),
        (design::box_behnken(&factors(7), 3).unwrap(), "bbd7"),
        (
            design::central_composite(&factors(3), CcdType::Circumscribed, 4, &[]).unwrap(),
            "ccc3",
        ),
        (
            design::central_composite(&factors(4), CcdType::Face, 3, &[]).unwrap(),
            "ccf4",
        ),
        (
            design::central_composite(&factors(3), CcdType::Inscribed, 3, &[]).unwrap(),
            "cci3",
        ),
    ];
    for (d, name) in cases {
        let k = d.factors.len();
        let p = (k + 1) * (k + 2) / 2;
        let t = truth(p);
        let m = fit_exact(&d, ModelKind::Quadratic, &t);
        for (c, want) in m.coefficients.iter().zip(&t) {
            assert!((c - want).abs() < 1e-10, "{name}: {c} vs {want}");
        }
        assert!(m.sse < 1e-20, "{name}: SSE {}", m.sse);
    }
}

#[test]
fn fractional_factorial_recovers_a_2fi_model_at_resolution_v() {
    // 2^(5−1) with E = ABCD is resolution V: main effects and 2FIs are all estimable.
    let f = factors(5);
    let names: Vec<String> = f.iter().map(|f| f.name.clone()).collect();
    let g = design::parse_generators("x5=x1*x2*x3*x4", &names).unwrap();
    assert_eq!(design::resolution(&g), Some(5));
    let d = design::fractional_factorial(&f, &g).unwrap();
    assert_eq!(d.n_runs(), 16);
    let t = truth(16);
    // 16 runs, 16 parameters: saturated, so add 2 centre points to leave residual df.
    let d = d.with_center_points(2);
    let m = fit_exact(&d, ModelKind::TwoFi, &t);
    for (c, want) in m.coefficients.iter().zip(&t) {
        assert!((c - want).abs() < 1e-10);
    }
    // Resolution III (D = AB) cannot separate the AB interaction from D.
    let g3 = design::parse_generators("x4=x1*x2", &names[..4]).unwrap();
    let d3 = design::fractional_factorial(&f[..4], &g3)
        .unwrap()
        .with_center_points(8);
    let spec = ModelSpec::new(ModelKind::TwoFi, &names[..4]).unwrap();
    let pts: Vec<f64> = (0..d3.n_runs()).flat_map(|i| d3.row(i).to_vec()).collect();
    let e = FittedModel::fit(spec, pts, vec![1.0; d3.n_runs()]).unwrap_err();
    assert!(matches!(e, tilth_doe::DoeError::Singular { .. }), "{e}");
}

#[test]
fn plackett_burman_main_effects_are_unbiased_by_the_other_columns() {
    // y = 1 + Σ bⱼ xⱼ over all 19 columns of the 20-run design, but only the first 15 columns
    // fitted: orthogonality keeps those 15 coefficients exact, and the 4 left-out columns'
    // SS, 20·Σbⱼ², is exactly the residual.
    let d = design::plackett_burman(&factors(15), 20).unwrap();
    let t = truth(20);
    let mut pts = Vec::new();
    let mut y = Vec::new();
    for i in 0..20 {
        let r = d.row(i);
        pts.extend_from_slice(&r[..15]);
        y.push(t[0] + r.iter().zip(&t[1..]).map(|(x, b)| x * b).sum::<f64>());
    }
    let names: Vec<String> = d.columns[..15].to_vec();
    let m = FittedModel::fit(ModelSpec::new(ModelKind::Linear, &names).unwrap(), pts, y).unwrap();
    for (c, want) in m.coefficients.iter().zip(&t[..16]) {
        assert!((c - want).abs() < 1e-12);
    }
    let left_out: f64 = 20.0 * t[16..].iter().map(|b| b * b).sum::<f64>();
    assert!((m.sse - left_out).abs() < 1e-10, "{} vs {left_out}", m.sse);
    let a = Analysis::new(&m, "y", 0.05).unwrap();
    for (term, b) in a.terms.iter().zip(&t[1..]) {
        assert!((term.effect - 2.0 * b).abs() < 1e-12);
    }
}

#[test]
fn f_test_p_value_matches_the_t_distribution_closed_form() {
    // For ν = 1 the t distribution is Cauchy: P(|T| > t) = 1 − (2/π)·atan(t), and F(1, 1) = T².
    for t in [0.5f64, 1.0, 3.0, 12.7062] {
        let p = tilth_doe::anova::f_test_p(t * t, 1, 1).unwrap();
        let exact = 1.0 - 2.0 / std::f64::consts::PI * t.atan();
        assert!((p - exact).abs() < 1e-10, "t={t}: {p} vs {exact}");
    }
    // For ν = 2: P(|T| > t) = 1 − t/√(t² + 2).
    for t in [0.5f64, 2.0, 4.303] {
        let p = tilth_doe::anova::f_test_p(t * t, 1, 2).unwrap();
        let exact = 1.0 - t / (t * t + 2.0).sqrt();
        assert!((p - exact).abs() < 1e-10);
    }
}

#[test]
fn constant_response_is_an_error() {
    let d = design::box_behnken(&factors(3), 3).unwrap();
    let m = fit_exact(&d, ModelKind::Linear, &[2.0, 0.0, 0.0, 0.0]);
    let e = Analysis::new(&m, "Q", 0.05).unwrap_err().to_string();
    assert!(e.contains("`Q`") && e.contains("constant"), "{e}");
}
