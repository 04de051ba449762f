//! Replicated measurements of one quantity: their mean, standard deviation, the t confidence
//! interval of the mean and the χ² confidence interval of σ (Montgomery, *Design and Analysis
//! of Experiments*, §2.4, eqs. 2.30 and 2.41):
//!
//! ```text
//!   ȳ ± t(1 − α/2, n − 1)·s/√n
//!   s·√((n − 1)/χ²(1 − α/2, n − 1))  ≤  σ  ≤  s·√((n − 1)/χ²(α/2, n − 1))
//! ```
//!
//! and the interval of a mean from a standard deviation estimated elsewhere (s on ν degrees of
//! freedom, e.g. replicated centre points): ȳ ± t(1 − α/2, ν)·s/√n.

use crate::error::{DoeError, Result};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, StudentsT};

/// The mean of n replicates and its confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeanInterval {
    /// ȳ.
    pub mean: f64,
    /// The standard deviation used, s.
    pub std_dev: f64,
    /// Replicates n.
    pub n: usize,
    /// Degrees of freedom of s.
    pub df: usize,
    /// Confidence level 1 − α.
    pub confidence: f64,
    /// t(1 − α/2, df).
    pub t: f64,
    /// Standard error of the mean s/√n.
    pub std_error: f64,
    /// Lower end ȳ − t·s/√n.
    pub low: f64,
    /// Upper end ȳ + t·s/√n.
    pub high: f64,
}

impl MeanInterval {
    /// Whether `x` lies in [low, high].
    pub fn contains(&self, x: f64) -> bool {
        (self.low..=self.high).contains(&x)
    }
}

fn check(values: &[f64], confidence: f64) -> Result<()> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(DoeError::invalid("values", v, "finite numbers"));
    }
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(DoeError::invalid(
            "confidence",
            confidence,
            "a level in (0, 1), e.g. 0.95",
        ));
    }
    Ok(())
}

/// Mean of `values`.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Sample standard deviation (n − 1 in the denominator); 0 for fewer than 2 values.
pub fn std_dev(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

/// The t interval of the mean of `values` from their own standard deviation (n ≥ 2).
pub fn mean_interval(values: &[f64], confidence: f64) -> Result<MeanInterval> {
    check(values, confidence)?;
    if values.len() < 2 {
        return Err(DoeError::invalid(
            "values",
            values.len(),
            "at least 2 replicates for an interval from their own scatter",
        ));
    }
    mean_interval_with(
        mean(values),
        values.len(),
        std_dev(values),
        values.len() - 1,
        confidence,
    )
}

/// The t interval of a mean of `n` values with standard deviation `s` estimated on `df`
/// degrees of freedom.
pub fn mean_interval_with(
    mean: f64,
    n: usize,
    s: f64,
    df: usize,
    confidence: f64,
) -> Result<MeanInterval> {
    check(&[mean, s], confidence)?;
    if n == 0 {
        return Err(DoeError::invalid("n", 0, "at least 1"));
    }
    if df == 0 {
        return Err(DoeError::invalid("df", 0, "at least 1"));
    }
    if s < 0.0 {
        return Err(DoeError::invalid("std_dev", s, "≥ 0"));
    }
    let t = StudentsT::new(0.0, 1.0, df as f64)
        .map_err(|e| DoeError::invalid("df", df, e.to_string()))?
        .inverse_cdf(0.5 + 0.5 * confidence);
    let se = s / (n as f64).sqrt();
    Ok(MeanInterval {
        mean,
        std_dev: s,
        n,
        df,
        confidence,
        t,
        std_error: se,
        low: mean - t * se,
        high: mean + t * se,
    })
}

/// The χ² confidence interval (low, high) of σ from a standard deviation `s` on `df` degrees
/// of freedom.
pub fn std_dev_interval(s: f64, df: usize, confidence: f64) -> Result<(f64, f64)> {
    check(&[s], confidence)?;
    if df == 0 {
        return Err(DoeError::invalid("df", 0, "at least 1"));
    }
    let chi = ChiSquared::new(df as f64).map_err(|e| DoeError::invalid("df", df, e.to_string()))?;
    let a = 1.0 - confidence;
    let nu = df as f64;
    Ok((
        s * (nu / chi.inverse_cdf(1.0 - a / 2.0)).sqrt(),
        s * (nu / chi.inverse_cdf(a / 2.0)).sqrt(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_interval() {
        // 3, 5, 4, 6, 2: ȳ = 4, s² = 2.5, t(0.975, 4) = 2.776445.
        let iv = mean_interval(&[3.0, 5.0, 4.0, 6.0, 2.0], 0.95).unwrap();
        let half = 2.776445 * (2.5f64 / 5.0).sqrt();
        assert!((iv.mean - 4.0).abs() < 1e-12);
        assert!((iv.high - 4.0 - half).abs() < 1e-5 && (4.0 - iv.low - half).abs() < 1e-5);
        assert!(iv.contains(4.5) && !iv.contains(6.0));
        assert!(mean_interval(&[1.0], 0.95).is_err());
        // χ²(0.975, 4) = 11.1433, χ²(0.025, 4) = 0.484419 (Montgomery, Table III).
        let (lo, hi) = std_dev_interval(1.0, 4, 0.95).unwrap();
        assert!((lo - (4.0f64 / 11.1433).sqrt()).abs() < 1e-4);
        assert!((hi - (4.0f64 / 0.484419).sqrt()).abs() < 1e-4);
    }
}
