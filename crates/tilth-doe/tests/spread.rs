//! Candidates spread over the solution set, and where a known point lies relative to it.

use tilth_doe::design::box_behnken;
use tilth_doe::optimize::min_spacing;
use tilth_doe::{
    locate, optimize, Factor, FittedModel, Goal, ModelKind, ModelSpec, OptimizeOptions,
};

/// Paper Eq. (6) (coded C, E, G), fitted exactly on its Box-Behnken design.
fn eq6() -> FittedModel {
    let b = [
        3.26, -0.3, -0.18, 0.53, -0.078, -0.065, 0.015, 0.22, 0.48, -0.072,
    ];
    let f: Vec<Factor> = ["C", "E", "G"]
        .iter()
        .map(|n| Factor::new(*n, -1.0, 1.0).unwrap())
        .collect();
    let d = box_behnken(&f, 3).unwrap();
    let names: Vec<String> = ["C", "E", "G"].map(String::from).to_vec();
    let spec = ModelSpec::new(ModelKind::Quadratic, &names).unwrap();
    let pts: Vec<f64> = (0..d.n_runs())
        .flat_map(|i| d.row(i)[..3].to_vec())
        .collect();
    let y: Vec<f64> = (0..d.n_runs())
        .map(|i| spec.predict(&b, &d.row(i)[..3]))
        .collect();
    FittedModel::fit(spec, pts, y).unwrap()
}

#[test]
fn candidates_spread_over_the_level_set() {
    let m = eq6();
    let mut o = OptimizeOptions::new(3);
    o.solutions = 5;
    let r = optimize(&m, Goal::Target { value: 3.23205 }, &o).unwrap();
    assert_eq!(r.solutions.len(), 5);
    let pts: Vec<Vec<f64>> = r.solutions.iter().map(|s| s.coded.clone()).collect();
    for s in &r.solutions {
        assert!((s.predicted - 3.23205).abs() < 1e-9);
        assert!(s.coded.iter().all(|c| c.abs() <= 1.0));
    }
    // The level set ŷ = 3.232 crosses the whole cube (ŷ runs from about 2.1 to 4.6 over it):
    // five points picked farthest first are far apart, not near-copies of one point.
    let spacing = min_spacing(&pts).unwrap();
    eprintln!("spacing {spacing:.3}, found {}", r.found);
    assert_eq!(r.min_spacing, Some(spacing));
    assert!(spacing > 0.5, "closest two candidates {spacing} apart");
    assert!(r.found >= 5);
}

#[test]
fn a_point_is_located_relative_to_the_level_set() {
    // y = 1 + 2A − B exactly: the level set y = 2 is the line 2A − B = 1; from (0, 0) the
    // nearest point is the orthogonal projection (0.4, −0.2), at distance 1/√5.
    let names: Vec<String> = ["A", "B"].map(String::from).to_vec();
    let spec = ModelSpec::new(ModelKind::Linear, &names).unwrap();
    let pts = vec![-1.0, -1.0, 1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 0.0, 0.0];
    let y: Vec<f64> = pts.chunks(2).map(|p| 1.0 + 2.0 * p[0] - p[1]).collect();
    let m = FittedModel::fit(spec, pts, y).unwrap();
    let l = locate(&m, &[0.0, 0.0], 2.0, &[-1.0, -1.0], &[1.0, 1.0]);
    assert!((l.predicted - 1.0).abs() < 1e-12);
    let n = l.nearest.unwrap();
    assert!(
        (n[0] - 0.4).abs() < 1e-9 && (n[1] + 0.2).abs() < 1e-9,
        "{n:?}"
    );
    assert!((l.distance.unwrap() - 1.0 / 5f64.sqrt()).abs() < 1e-9);
    // On the level set: distance 0. Out of reach (y ≤ 4 in the box): none.
    assert!(
        locate(&m, &[0.5, 0.0], 2.0, &[-1.0; 2], &[1.0; 2])
            .distance
            .unwrap()
            < 1e-12
    );
    assert!(locate(&m, &[0.0, 0.0], 9.0, &[-1.0; 2], &[1.0; 2])
        .distance
        .is_none());
}
