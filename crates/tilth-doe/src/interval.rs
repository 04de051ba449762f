//! Confidence interval of the mean response and prediction interval of future runs at a point:
//! the numbers of Design-Expert's "Confirmation" / "Point prediction" (Montgomery, *Design and
//! Analysis of Experiments*, §10.5–10.6, eqs. 10.38 and 10.40; Myers, Montgomery &
//! Anderson-Cook, *Response Surface Methodology*, §2.5 and §2.6).
//!
//! With x₀ the model row at the point, C = (XᵀX)⁻¹, s² = MSE on ν = n − p df and t = t(1 − α/2, ν):
//!
//!   mean:                    ŷ₀ ± t·s·√(x₀ᵀCx₀)
//!   mean of m future runs:   ŷ₀ ± t·s·√(1/m + x₀ᵀCx₀)        (m = 1: a single new run)

use crate::error::{DoeError, Result};
use crate::fit::FittedModel;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Intervals of the fitted model at one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionInterval {
    /// ŷ₀.
    pub predicted: f64,
    /// α (0.05 for 95 % intervals).
    pub alpha: f64,
    /// m, the number of future runs whose mean the prediction interval covers.
    pub replicates: usize,
    /// Residual degrees of freedom ν.
    pub df: usize,
    /// t(1 − α/2, ν).
    pub t: f64,
    /// Standard error of the mean response, s√(x₀ᵀCx₀).
    pub std_error_mean: f64,
    /// Standard error of the mean of m future runs, s√(1/m + x₀ᵀCx₀).
    pub std_error_prediction: f64,
    /// Confidence interval of the mean, lower end.
    pub ci_low: f64,
    /// Confidence interval of the mean, upper end.
    pub ci_high: f64,
    /// Prediction interval of the mean of m future runs, lower end.
    pub pi_low: f64,
    /// Prediction interval, upper end.
    pub pi_high: f64,
}

impl FittedModel {
    /// x₀ᵀ(XᵀX)⁻¹x₀ at coded point `x` (length k).
    pub fn variance_factor_coded(&self, x: &[f64]) -> f64 {
        let p = self.n_params();
        let mut row = vec![0.0; p];
        self.spec.row_into(x, &mut row);
        let q: f64 = self
            .xtx_inv
            .chunks_exact(p)
            .zip(&row)
            .map(|(c_i, r_i)| r_i * c_i.iter().zip(&row).map(|(c, r)| c * r).sum::<f64>())
            .sum();
        q.max(0.0)
    }

    /// Confidence and prediction intervals at coded point `x` for the mean of `replicates`
    /// future runs, at level 1 − `alpha`. Errors: `x` of the wrong length or not finite,
    /// `replicates` = 0, `alpha` outside (0, 1).
    pub fn interval_coded(
        &self,
        x: &[f64],
        replicates: usize,
        alpha: f64,
    ) -> Result<PredictionInterval> {
        let k = self.spec.n_factors();
        if x.len() != k || x.iter().any(|v| !v.is_finite()) {
            return Err(DoeError::invalid(
                "point",
                format!("{x:?}"),
                format!("{k} finite coded values"),
            ));
        }
        if replicates == 0 {
            return Err(DoeError::invalid("replicates", 0, "at least 1"));
        }
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(DoeError::invalid("alpha", alpha, "a number in (0, 1)"));
        }
        let df = self.df_residual;
        let t = StudentsT::new(0.0, 1.0, df as f64)
            .map_err(|e| DoeError::invalid("residual df", df, e.to_string()))?
            .inverse_cdf(1.0 - alpha / 2.0);
        let s = self.mse().sqrt();
        let q = self.variance_factor_coded(x);
        let y = self.predict_coded(x);
        let se_mean = s * q.sqrt();
        let se_pred = s * (1.0 / replicates as f64 + q).sqrt();
        Ok(PredictionInterval {
            predicted: y,
            alpha,
            replicates,
            df,
            t,
            std_error_mean: se_mean,
            std_error_prediction: se_pred,
            ci_low: y - t * se_mean,
            ci_high: y + t * se_mean,
            pi_low: y - t * se_pred,
            pi_high: y + t * se_pred,
        })
    }

    /// [`FittedModel::interval_coded`] at a point in actual units (needs the ranges).
    pub fn interval_actual(
        &self,
        x: &[f64],
        replicates: usize,
        alpha: f64,
    ) -> Result<PredictionInterval> {
        let r = self.ranges.as_ref().ok_or_else(|| {
            DoeError::invalid(
                "ranges",
                "none",
                "factor ranges for a point in actual units",
            )
        })?;
        if x.len() != r.len() {
            return Err(DoeError::invalid(
                "point",
                format!("{x:?}"),
                format!("{} actual values", r.len()),
            ));
        }
        let coded: Vec<f64> = r.iter().zip(x).map(|(f, &v)| f.to_coded(v)).collect();
        self.interval_coded(&coded, replicates, alpha)
    }
}

#[cfg(test)]
mod tests {
    use crate::fit::FittedModel;
    use crate::model::{ModelSpec, Term};
    use statrs::distribution::{ContinuousCDF, StudentsT};

    #[test]
    fn intercept_only_model_is_the_textbook_interval() {
        // y = μ + ε: ŷ = ȳ, x₀ᵀCx₀ = 1/n, so the interval is ȳ ± t s √(1/m + 1/n).
        let spec = ModelSpec {
            kind: crate::ModelKind::Linear,
            factors: vec!["A".into()],
            terms: Vec::<Term>::new(),
        };
        let y = vec![3.0, 5.0, 4.0, 6.0, 2.0];
        let m = FittedModel::fit(spec, vec![0.0; 5], y).unwrap();
        // ȳ = 4, s² = (1 + 1 + 0 + 4 + 4)/4 = 2.5.
        let t = StudentsT::new(0.0, 1.0, 4.0).unwrap().inverse_cdf(0.975);
        let iv = m.interval_coded(&[0.3], 3, 0.05).unwrap();
        assert!((iv.predicted - 4.0).abs() < 1e-12);
        let half = t * 2.5f64.sqrt() * (1.0 / 3.0 + 0.2f64).sqrt();
        assert!((iv.pi_high - (4.0 + half)).abs() < 1e-12);
        assert!((iv.pi_low - (4.0 - half)).abs() < 1e-12);
        let half = t * 2.5f64.sqrt() * 0.2f64.sqrt();
        assert!((iv.ci_high - (4.0 + half)).abs() < 1e-12);
        assert!((t - 2.776445).abs() < 1e-6);
        assert!(m.interval_coded(&[0.0], 0, 0.05).is_err());
        assert!(m.interval_coded(&[0.0, 1.0], 1, 0.05).is_err());
    }
}
