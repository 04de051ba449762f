//! Does the calibrated response track the quantity it stands for? (issue 14)
//!
//! A smoother response (e.g. the soil in contact with the tool, `contact_mass_kg`) may be
//! calibrated in place of the measured one (the soil a balance weighs on the lifted tool,
//! `adhered_mass_kg`) only where it follows it across the factor space. With `[tracking]
//! reference = "adhered_mass_kg"` the campaign reads the reference from every screening run's
//! summary as well and reports, over the screening design points (each the mean of its
//! replicates), Pearson's r with its 95 % interval (Fisher's z: atanh r ± z₀.₉₇₅ / √(n − 3)),
//! Spearman's rank correlation ρ (ties by mean ranks), and Pearson's r over the single runs.
//! The design points span the factor ranges, so a high r says the two move together where the
//! calibration searches; a low one says the calibrated response cannot stand for the reference.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal};

/// `[tracking]` in the campaign file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingSpec {
    /// The quantity the response stands for: a key of the runs' summary.json (looked up as the
    /// response is), e.g. `adhered_mass_kg`.
    pub reference: String,
}

/// One screening design point: its runs and the means of both quantities over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackingPoint {
    /// The point's runs (its replicates).
    pub runs: Vec<String>,
    /// Mean of the calibrated response.
    pub response: f64,
    /// Mean of the reference.
    pub reference: f64,
}

/// The tracking analysis over the screening runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackingResult {
    /// The reference key.
    pub reference: String,
    /// The design points.
    pub points: Vec<TrackingPoint>,
    /// Pearson's r over the points, and its 95 % interval (NaN with fewer than 4 points).
    pub pearson: f64,
    pub pearson_low: f64,
    pub pearson_high: f64,
    /// Spearman's ρ over the points.
    pub spearman: f64,
    /// Pearson's r over the single runs, and their number.
    pub run_pearson: f64,
    pub runs: usize,
    /// The finding in words.
    pub statement: String,
}

/// Pearson's correlation coefficient of `x` and `y` (NaN when either is constant or n < 2).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    if n < 2 {
        return f64::NAN;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x[..n].iter().zip(&y[..n]) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    sxy / (sxx * syy).sqrt()
}

/// Ranks 1 … n of `v`, ties given the mean of the ranks they span.
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < order.len() {
        let mut e = k;
        while e + 1 < order.len() && v[order[e + 1]] == v[order[k]] {
            e += 1;
        }
        let mean_rank = (k + e) as f64 / 2.0 + 1.0;
        for &i in &order[k..=e] {
            r[i] = mean_rank;
        }
        k = e + 1;
    }
    r
}

/// Spearman's rank correlation of `x` and `y`.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    pearson(&ranks(x), &ranks(y))
}

/// The `confidence` interval of a correlation `r` from `n` pairs by Fisher's z transformation;
/// (NaN, NaN) for n < 4 or r undefined.
pub fn fisher_interval(r: f64, n: usize, confidence: f64) -> (f64, f64) {
    if n < 4 || !r.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    let z0 = Normal::new(0.0, 1.0)
        .expect("the standard normal")
        .inverse_cdf(0.5 + 0.5 * confidence);
    let z = r.clamp(-1.0 + 1e-15, 1.0 - 1e-15).atanh();
    let half = z0 / ((n - 3) as f64).sqrt();
    ((z - half).tanh(), (z + half).tanh())
}

/// One run for [`analyse`]: its name, coded design levels, response and reference.
pub type TrackingRun = (String, Vec<f64>, f64, f64);

/// The analysis of `runs`: runs with equal coded levels are replicates of one design point.
pub fn analyse(reference: &str, response: &str, runs: &[TrackingRun]) -> TrackingResult {
    let mut points: Vec<(Vec<f64>, TrackingPoint, usize)> = Vec::new();
    for (name, coded, y, q) in runs {
        match points.iter_mut().find(|p| &p.0 == coded) {
            Some(p) => {
                p.1.runs.push(name.clone());
                p.1.response += y;
                p.1.reference += q;
                p.2 += 1;
            }
            None => points.push((
                coded.clone(),
                TrackingPoint {
                    runs: vec![name.clone()],
                    response: *y,
                    reference: *q,
                },
                1,
            )),
        }
    }
    let points: Vec<TrackingPoint> = points
        .into_iter()
        .map(|(_, mut p, k)| {
            p.response /= k as f64;
            p.reference /= k as f64;
            p
        })
        .collect();
    let (ys, qs): (Vec<f64>, Vec<f64>) = points.iter().map(|p| (p.response, p.reference)).unzip();
    let r = pearson(&ys, &qs);
    let (lo, hi) = fisher_interval(r, points.len(), 0.95);
    let rho = spearman(&ys, &qs);
    let (yr, qr): (Vec<f64>, Vec<f64>) = runs.iter().map(|r| (r.2, r.3)).unzip();
    let run_r = pearson(&yr, &qr);
    let statement = format!(
        "Over the {} screening design points (each the mean of its {} run(s)), `{response}` and `{reference}` correlate with Pearson r = {r:.3} (95 % interval {lo:.3} to {hi:.3}) and Spearman ρ = {rho:.3}; over the {} single runs r = {run_r:.3}. {}",
        points.len(),
        if points.is_empty() { 0 } else { runs.len() / points.len() },
        runs.len(),
        if lo.is_finite() && lo >= 0.7 {
            format!("The calibrated response follows `{reference}` across the factor ranges.")
        } else if lo.is_finite() && lo > 0.0 {
            format!("The two move together across the factor ranges, but loosely: a value calibrated on `{response}` predicts `{reference}` only roughly.")
        } else {
            format!("The design does not show that `{response}` follows `{reference}`: it cannot stand for it.")
        }
    );
    TrackingResult {
        reference: reference.to_string(),
        points,
        pearson: r,
        pearson_low: lo,
        pearson_high: hi,
        spearman: rho,
        run_pearson: run_r,
        runs: runs.len(),
        statement,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_and_spearman_of_a_worked_example() {
        // x = 1…6, y = (2, 1, 4, 3, 6, 5): Σ(x−x̄)(y−ȳ) = 14.5, Σ(x−x̄)² = Σ(y−ȳ)² = 17.5
        let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [2.0, 1.0, 4.0, 3.0, 6.0, 5.0];
        assert!((pearson(&x, &y) - 14.5 / 17.5).abs() < 1e-15);
        // the ranks are the values: ρ = r; a monotone transform keeps ρ, changes r
        assert!((spearman(&x, &y) - 14.5 / 17.5).abs() < 1e-15);
        let y3: Vec<f64> = y.iter().map(|v: &f64| v.powi(3)).collect();
        assert!((spearman(&x, &y3) - 14.5 / 17.5).abs() < 1e-15);
        assert!((pearson(&x, &y3) - 14.5 / 17.5).abs() > 1e-3);
        assert!(pearson(&x, &[1.0; 6]).is_nan());
    }

    #[test]
    fn tied_values_share_their_mean_rank() {
        assert_eq!(ranks(&[10.0, 20.0, 10.0, 30.0]), vec![1.5, 3.0, 1.5, 4.0]);
    }

    #[test]
    fn fisher_interval_of_r_0_8_from_12_pairs() {
        // z = atanh 0.8 = 1.098612, SE = 1/√9, z ± 1.959964/3 → tanh: 0.418020 … 0.941595
        let (lo, hi) = fisher_interval(0.8, 12, 0.95);
        assert!((lo - 0.418_020).abs() < 1e-6, "{lo}");
        assert!((hi - 0.941_595).abs() < 1e-6, "{hi}");
        assert!(fisher_interval(0.8, 3, 0.95).0.is_nan());
    }

    #[test]
    fn replicates_of_a_design_point_are_averaged_before_correlating() {
        let runs = vec![
            ("s-1".to_string(), vec![1.0, -1.0], 1.0, 10.0),
            ("s-1-r2".to_string(), vec![1.0, -1.0], 3.0, 30.0),
            ("s-2".to_string(), vec![-1.0, 1.0], 4.0, 20.0),
            ("s-2-r2".to_string(), vec![-1.0, 1.0], 4.0, 60.0),
            ("s-3".to_string(), vec![1.0, 1.0], 6.0, 50.0),
            ("s-3-r2".to_string(), vec![1.0, 1.0], 6.0, 70.0),
            ("s-4".to_string(), vec![-1.0, -1.0], 1.0, 0.0),
            ("s-4-r2".to_string(), vec![-1.0, -1.0], 1.0, 20.0),
        ];
        let t = analyse("adhered_mass_kg", "contact_mass_kg", &runs);
        assert_eq!(t.points.len(), 4);
        assert_eq!(t.points[0].runs, ["s-1", "s-1-r2"]);
        assert_eq!((t.points[0].response, t.points[0].reference), (2.0, 20.0));
        let means = ([2.0, 4.0, 6.0, 1.0], [20.0, 40.0, 60.0, 10.0]);
        assert!((t.pearson - pearson(&means.0, &means.1)).abs() < 1e-15);
        assert_eq!(t.runs, 8);
        assert!(
            t.statement.contains("4 screening design points"),
            "{}",
            t.statement
        );
    }
}
