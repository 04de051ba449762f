//! Ordinary least squares by Householder QR of the model matrix X = QR (nalgebra):
//! b = R⁻¹Qᵀy, (XᵀX)⁻¹ = R⁻¹R⁻ᵀ, leverages hᵢ = Σⱼ Qᵢⱼ² (diagonal of the hat matrix
//! H = X(XᵀX)⁻¹Xᵀ). Montgomery, *Design and Analysis of Experiments*, §10.2–10.4.

use crate::error::{DoeError, Result};
use crate::factor::Factor;
use crate::model::ModelSpec;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Relative size of a diagonal element of R below which a column is taken as aliased with the
/// columns before it: |Rⱼⱼ| < ALIAS_TOL·‖Xⱼ‖.
const ALIAS_TOL: f64 = 1e-9;

/// A least-squares fit of a [`ModelSpec`] to data in coded units.
#[derive(Debug, Clone, Serialize)]
pub struct FittedModel {
    /// The model (kind, factor names, terms).
    pub spec: ModelSpec,
    /// Coefficients in coded units, intercept first (length p).
    pub coefficients: Vec<f64>,
    /// Standard errors √(MSE·Cⱼⱼ), C = (XᵀX)⁻¹ (length p).
    pub std_errors: Vec<f64>,
    /// Coded design points, row-major n × k.
    pub points: Vec<f64>,
    /// Observed responses (length n).
    pub observed: Vec<f64>,
    /// Fitted values ŷ = Xb (length n).
    pub fitted: Vec<f64>,
    /// Residuals y − ŷ (length n).
    pub residuals: Vec<f64>,
    /// Leverages hᵢᵢ, the diagonal of the hat matrix (length n).
    pub leverage: Vec<f64>,
    /// (XᵀX)⁻¹, row-major p × p.
    pub xtx_inv: Vec<f64>,
    /// Residual sum of squares Σ(y − ŷ)².
    pub sse: f64,
    /// Residual degrees of freedom n − p.
    pub df_residual: usize,
    /// Factor ranges in the order of `spec.factors`, when known (for actual units).
    pub ranges: Option<Vec<Factor>>,
}

impl FittedModel {
    /// Fit `spec` to coded points `points` (row-major n × k) and responses `y` (length n).
    /// Errors: too few runs (n ≤ p), a singular model matrix (names the first aliased term).
    pub fn fit(spec: ModelSpec, points: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        let k = spec.n_factors();
        let p = spec.n_params();
        let n = y.len();
        if points.len() != n * k {
            return Err(DoeError::invalid(
                "points",
                points.len(),
                format!("{n} runs × {k} factors = {} values", n * k),
            ));
        }
        if n <= p {
            return Err(DoeError::TooFewRuns {
                model: spec.kind.to_string(),
                runs: n,
                params: p,
            });
        }
        let xm = DMatrix::from_row_slice(n, p, &spec.model_matrix(&points));
        let qr = xm.clone().qr();
        let r = qr.r();
        for j in 0..p {
            let norm = xm.column(j).norm();
            if norm == 0.0 || r[(j, j)].abs() < ALIAS_TOL * norm {
                let term = if j == 0 {
                    "intercept".to_string()
                } else {
                    spec.terms[j - 1].name.clone()
                };
                return Err(DoeError::Singular { term });
            }
        }
        let q = qr.q(); // n × p, orthonormal columns
        let r_inv = r
            .solve_upper_triangular(&DMatrix::identity(p, p))
            .ok_or_else(|| DoeError::Singular {
                term: "intercept".into(),
            })?;
        let yv = DVector::from_column_slice(&y);
        let coef = &r_inv * (q.transpose() * &yv);
        let c = &r_inv * r_inv.transpose();
        let fitted_v = &xm * &coef;
        let fitted: Vec<f64> = fitted_v.iter().copied().collect();
        let residuals: Vec<f64> = y.iter().zip(&fitted).map(|(a, b)| a - b).collect();
        let leverage: Vec<f64> = (0..n).map(|i| q.row(i).norm_squared()).collect();
        let sse: f64 = residuals.iter().map(|e| e * e).sum();
        let df_residual = n - p;
        let mse = sse / df_residual as f64;
        let std_errors = (0..p).map(|j| (mse * c[(j, j)]).sqrt()).collect();
        let mut xtx_inv = Vec::with_capacity(p * p);
        for i in 0..p {
            for j in 0..p {
                xtx_inv.push(c[(i, j)]);
            }
        }
        Ok(FittedModel {
            spec,
            coefficients: coef.iter().copied().collect(),
            std_errors,
            points,
            observed: y,
            fitted,
            residuals,
            leverage,
            xtx_inv,
            sse,
            df_residual,
            ranges: None,
        })
    }

    /// Attach factor ranges (any order; those of the model's factors are picked by name).
    /// Error when a model factor has no range.
    pub fn with_ranges(mut self, ranges: &[Factor]) -> Result<Self> {
        let picked = self
            .spec
            .factors
            .iter()
            .map(|name| {
                crate::factor::find(ranges, name).cloned().ok_or_else(|| {
                    DoeError::invalid(
                        "ranges",
                        name,
                        format!(
                            "every model factor needs a range; given: {}",
                            ranges
                                .iter()
                                .map(|f| f.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })
            })
            .collect::<Result<Vec<_>>>()?;
        self.ranges = Some(picked);
        Ok(self)
    }

    /// Number of runs n.
    pub fn n_runs(&self) -> usize {
        self.observed.len()
    }

    /// Number of parameters p (intercept included).
    pub fn n_params(&self) -> usize {
        self.spec.n_params()
    }

    /// Residual mean square MSE = SSE/(n − p).
    pub fn mse(&self) -> f64 {
        self.sse / self.df_residual as f64
    }

    /// Prediction at a coded point (length k).
    pub fn predict_coded(&self, x: &[f64]) -> f64 {
        self.spec.predict(&self.coefficients, x)
    }

    /// Prediction at an actual point (length k), when ranges are known.
    pub fn predict_actual(&self, x: &[f64]) -> Option<f64> {
        let r = self.ranges.as_ref()?;
        let coded: Vec<f64> = r.iter().zip(x).map(|(f, &v)| f.to_coded(v)).collect();
        Some(self.predict_coded(&coded))
    }

    /// Gradient of the prediction with respect to the coded factors.
    pub fn gradient_coded(&self, x: &[f64], grad: &mut [f64]) {
        self.spec.gradient_into(&self.coefficients, x, grad);
    }

    /// Predictions on an n × n grid over the coded square [−1, 1]² of factors `fx` (columns) and
    /// `fy` (rows), the other factors held at `hold` (coded, length k; its `fx`/`fy` entries are
    /// ignored) — the data of a response-surface or contour plot (paper Fig. 5).
    /// Returns (grid coordinates `g`, row-major `z` with `z[r·n + c]` at x = `g[c]`, y = `g[r]`).
    pub fn grid_coded(&self, fx: usize, fy: usize, hold: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
        let n = n.max(2);
        let g: Vec<f64> = (0..n)
            .map(|i| -1.0 + 2.0 * i as f64 / (n - 1) as f64)
            .collect();
        let mut x = hold.to_vec();
        let mut z = Vec::with_capacity(n * n);
        for &yv in &g {
            for &xv in &g {
                x[fx] = xv;
                x[fy] = yv;
                z.push(self.predict_coded(&x));
            }
        }
        (g, z)
    }

    /// Mean of the observed responses.
    pub fn mean(&self) -> f64 {
        self.observed.iter().sum::<f64>() / self.n_runs() as f64
    }

    /// Cⱼⱼ, the j-th diagonal element of (XᵀX)⁻¹.
    pub fn c_diag(&self, j: usize) -> f64 {
        self.xtx_inv[j * self.n_params() + j]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelKind;

    #[test]
    fn exact_polynomial_is_recovered() {
        // y = 2 + 3A − B + 0.5AB − 1.5A² + 0.25B² on a 3×3 grid: exact data → exact coefficients.
        let f = vec!["A".to_string(), "B".to_string()];
        let spec = ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
        let truth = [2.0, 3.0, -1.0, 0.5, -1.5, 0.25];
        let mut pts = Vec::new();
        let mut y = Vec::new();
        for a in [-1.0, 0.0, 1.0] {
            for b in [-1.0, 0.0, 1.0] {
                pts.extend([a, b]);
                y.push(spec.predict(&truth, &[a, b]));
            }
        }
        let m = FittedModel::fit(spec, pts, y).unwrap();
        for (c, t) in m.coefficients.iter().zip(truth) {
            assert!((c - t).abs() < 1e-12, "{c} vs {t}");
        }
        assert!(m.sse < 1e-24);
        // Σ hᵢᵢ = trace(H) = p.
        let tr: f64 = m.leverage.iter().sum();
        assert!((tr - 6.0).abs() < 1e-12);
    }

    #[test]
    fn grid_spans_the_coded_square() {
        let f = vec!["A".to_string(), "B".to_string(), "C".to_string()];
        let spec = ModelSpec::new(ModelKind::Linear, &f).unwrap();
        // y = 1 + 2A − B + 0.5C, exactly.
        let mut pts = Vec::new();
        let mut y = Vec::new();
        for (a, b, c) in [
            (-1., -1., 0.),
            (1., -1., 1.),
            (-1., 1., -1.),
            (1., 1., 0.),
            (0., 0., 1.),
        ] {
            pts.extend([a, b, c]);
            y.push(1.0 + 2.0 * a - b + 0.5 * c);
        }
        let m = FittedModel::fit(spec, pts, y).unwrap();
        let (g, z) = m.grid_coded(0, 2, &[0.0, 0.4, 0.0], 5);
        assert_eq!(g, vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        // Corner (A = +1, C = −1) with B held at 0.4: 1 + 2 − 0.4 − 0.5.
        assert!((z[4] - 2.1).abs() < 1e-12);
        // Corner (A = −1, C = +1): 1 − 2 − 0.4 + 0.5.
        assert!((z[20] + 0.9).abs() < 1e-12);
    }

    #[test]
    fn singular_and_too_few_runs() {
        let f = vec!["A".to_string(), "B".to_string()];
        // B = A in every run: B is aliased with A.
        let spec = ModelSpec::new(ModelKind::Linear, &f).unwrap();
        let pts = vec![-1.0, -1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0];
        let e = FittedModel::fit(spec.clone(), pts, vec![1.0, 2.0, 3.0, 4.0]).unwrap_err();
        assert_eq!(e, DoeError::Singular { term: "B".into() });
        let e =
            FittedModel::fit(spec, vec![-1.0, 1.0, 1.0, -1.0, 0.0, 0.0], vec![1.0; 3]).unwrap_err();
        assert!(matches!(
            e,
            DoeError::TooFewRuns {
                runs: 3,
                params: 3,
                ..
            }
        ));
    }
}
