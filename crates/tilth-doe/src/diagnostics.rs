//! Residual diagnostics and influence of each run, as Design-Expert's "Diagnostics report"
//! shows them (Montgomery, *Design and Analysis of Experiments*, §10.7; Myers, Montgomery &
//! Anderson-Cook, *Response Surface Methodology*, §2.7; Belsley, Kuh & Welsch 1980;
//! Cook 1977). With eᵢ = yᵢ − ŷᵢ, hᵢ the i-th diagonal element of H = X(XᵀX)⁻¹Xᵀ,
//! s² = MSE = SSE/(n − p):
//!
//! - internally studentized residual  rᵢ = eᵢ / (s·√(1 − hᵢ))                     (MM 2.48)
//! - deleted variance s₍ᵢ₎² = [(n − p)s² − eᵢ²/(1 − hᵢ)] / (n − p − 1)            (MM 2.49)
//! - externally studentized residual tᵢ = eᵢ / (s₍ᵢ₎·√(1 − hᵢ))
//!   = rᵢ·√((n − p − 1)/(n − p − rᵢ²)), distributed t(n − p − 1) for a run that fits;
//! - Cook's distance Dᵢ = rᵢ²·hᵢ / (p·(1 − hᵢ))                                     (Cook 1977)
//! - DFFITSᵢ = tᵢ·√(hᵢ/(1 − hᵢ))                                                    (BKW 1980)
//! - DFBETASⱼ,ᵢ = (bⱼ − bⱼ₍ᵢ₎) / (s₍ᵢ₎·√Cⱼⱼ), C = (XᵀX)⁻¹, the change of coefficient j when
//!   run i is left out, in standard errors; by the deletion formula
//!   b − b₍ᵢ₎ = C·xᵢ·eᵢ/(1 − hᵢ), so no refit is needed                            (BKW 1980)
//!
//! Limits drawn on the plots (a run beyond the first two is flagged in the report):
//! - externally studentized residuals: ±t(1 − α/(2n), n − p − 1), the Bonferroni-corrected
//!   outlier test at α = 0.05 (Design-Expert's "outlier t" limits);
//! - Cook's distance: F⁻¹(0.5; p, n − p), the median of F (Cook 1977: a run past it moves the
//!   coefficient vector beyond the 50 % confidence ellipsoid);
//! - leverage: 2p/n, twice the average leverage (Design-Expert);
//! - DFFITS: ±2√(p/n) (Belsley, Kuh & Welsch).
//! - DFBETAS: ±2/√n (Belsley, Kuh & Welsch).

use crate::fit::FittedModel;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Significance level of the outlier-t limits (Bonferroni over the n runs).
pub const OUTLIER_ALPHA: f64 = 0.05;

/// A leverage closer to 1 than this leaves the studentized residuals undefined.
const LEVERAGE_ONE_TOL: f64 = 1e-10;

/// The diagnostics of one run. `None` (JSON `null`) where a value is undefined (leverage 1,
/// zero residual variance, or no degree of freedom left for the deleted variance).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunDiagnostic {
    /// Run order (the data file's `run` column when it has one, else the row number).
    pub run_order: usize,
    /// Row number in the data file (1-based), Design-Expert's "standard order" of the table.
    pub std_order: usize,
    /// Observed response yᵢ.
    pub actual: f64,
    /// Fitted value ŷᵢ.
    pub predicted: f64,
    /// Residual eᵢ = yᵢ − ŷᵢ.
    pub residual: f64,
    /// Leverage hᵢ (diagonal of the hat matrix).
    pub leverage: f64,
    /// rᵢ = eᵢ/(s√(1 − hᵢ)).
    pub internally_studentized_residual: Option<f64>,
    /// tᵢ = eᵢ/(s₍ᵢ₎√(1 − hᵢ)).
    pub externally_studentized_residual: Option<f64>,
    /// Dᵢ = rᵢ²hᵢ/(p(1 − hᵢ)).
    pub cooks_distance: Option<f64>,
    /// DFFITSᵢ = tᵢ√(hᵢ/(1 − hᵢ)).
    pub dffits: Option<f64>,
    /// DFBETASⱼ,ᵢ for each coefficient j (intercept first, then the model's terms, as
    /// [`Diagnostics::coefficients`] names them): (bⱼ − bⱼ₍ᵢ₎)/(s₍ᵢ₎√Cⱼⱼ).
    pub dfbetas: Option<Vec<f64>>,
    /// True when the run lies beyond the outlier-t limits or the Cook's distance limit (high
    /// leverage or DFFITS alone do not flag a run: in small response-surface designs every
    /// edge point has a large leverage, and DFFITS follows it).
    pub flagged: bool,
}

/// The limit lines of the diagnostic plots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiagnosticLimits {
    /// ± this on externally studentized residuals: t(1 − α/(2n), n − p − 1), α = 0.05.
    pub externally_studentized: Option<f64>,
    /// Cook's distance limit F⁻¹(0.5; p, n − p).
    pub cooks_distance: Option<f64>,
    /// Leverage limit 2p/n.
    pub leverage: f64,
    /// ± this on DFFITS: 2√(p/n).
    pub dffits: f64,
    /// ± this on DFBETAS: 2/√n.
    pub dfbetas: f64,
}

/// Diagnostics of every run of a fit, in data order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostics {
    /// The coefficients that [`RunDiagnostic::dfbetas`] lists, in its order: `intercept`,
    /// then the model's terms.
    pub coefficients: Vec<String>,
    /// One entry per run.
    pub runs: Vec<RunDiagnostic>,
    /// Limit lines.
    pub limits: DiagnosticLimits,
}

/// Upper quantile of Student's t: the x with P(T(df) ≤ x) = q.
fn t_quantile(q: f64, df: f64) -> Option<f64> {
    let t = StudentsT::new(0.0, 1.0, df).ok()?;
    let x = t.inverse_cdf(q);
    x.is_finite().then_some(x)
}

/// The diagnostics of fit `m`; the run order is the row number until
/// [`Diagnostics::set_run_order`] says otherwise.
pub fn diagnostics(m: &FittedModel) -> Diagnostics {
    let n = m.n_runs();
    let p = m.n_params();
    let df = m.df_residual;
    let mse = m.mse();
    let s = mse.sqrt();
    let spec = &m.spec;
    let k = spec.n_factors();
    let mut row = vec![0.0; p];
    let runs = (0..n)
        .map(|i| {
            let e = m.residuals[i];
            let h = m.leverage[i];
            let one_h = 1.0 - h;
            let defined = one_h > LEVERAGE_ONE_TOL && s > 0.0;
            let r = defined.then(|| e / (s * one_h.sqrt()));
            // tᵢ = rᵢ √((n − p − 1)/(n − p − rᵢ²)); n − p − rᵢ² > 0 whenever s₍ᵢ₎² > 0.
            let t = r.and_then(|r| {
                let den = df as f64 - r * r;
                (df > 1 && den > 0.0).then(|| r * ((df as f64 - 1.0) / den).sqrt())
            });
            let d = r.map(|r| r * r * h / (p as f64 * one_h));
            let dffits = t.map(|t| t * (h / one_h).sqrt());
            // s₍ᵢ₎ = eᵢ/(tᵢ√(1 − hᵢ)) when tᵢ ≠ 0; from the deleted variance otherwise.
            let s_del = t.map(|_| {
                let v = (df as f64 * mse - e * e / one_h) / (df as f64 - 1.0);
                v.max(0.0).sqrt()
            });
            let dfbetas = s_del.filter(|&sd| sd > 0.0).map(|sd| {
                spec.row_into(&m.points[i * k..(i + 1) * k], &mut row);
                (0..p)
                    .map(|j| {
                        let c_x: f64 = (0..p).map(|l| m.xtx_inv[j * p + l] * row[l]).sum();
                        c_x * e / one_h / (sd * m.xtx_inv[j * p + j].sqrt())
                    })
                    .collect()
            });
            RunDiagnostic {
                run_order: i + 1,
                std_order: i + 1,
                actual: m.observed[i],
                predicted: m.fitted[i],
                residual: e,
                leverage: h,
                internally_studentized_residual: r,
                externally_studentized_residual: t,
                cooks_distance: d,
                dffits,
                dfbetas,
                flagged: false,
            }
        })
        .collect();
    let limits = DiagnosticLimits {
        externally_studentized: (df > 1)
            .then(|| t_quantile(1.0 - OUTLIER_ALPHA / (2.0 * n as f64), (df - 1) as f64))
            .flatten(),
        cooks_distance: FisherSnedecor::new(p as f64, df as f64)
            .ok()
            .map(|f| f.inverse_cdf(0.5))
            .filter(|v| v.is_finite()),
        leverage: 2.0 * p as f64 / n as f64,
        dffits: 2.0 * (p as f64 / n as f64).sqrt(),
        dfbetas: 2.0 / (n as f64).sqrt(),
    };
    let coefficients = std::iter::once("intercept".to_string())
        .chain(spec.terms.iter().map(|t| t.name.clone()))
        .collect();
    let mut d = Diagnostics {
        coefficients,
        runs,
        limits,
    };
    d.flag();
    d
}

impl Diagnostics {
    fn flag(&mut self) {
        let l = self.limits.clone();
        for r in &mut self.runs {
            let out_t = matches!((r.externally_studentized_residual, l.externally_studentized),
                (Some(t), Some(lim)) if t.abs() > lim);
            let out_d =
                matches!((r.cooks_distance, l.cooks_distance), (Some(d), Some(lim)) if d > lim);
            r.flagged = out_t || out_d;
        }
    }

    /// Set the run order of each run (data order), e.g. from the data file's `run` column.
    /// Error unless there is one positive entry per run.
    pub fn set_run_order(&mut self, order: &[usize]) -> crate::Result<()> {
        if order.len() != self.runs.len() || order.contains(&0) {
            return Err(crate::DoeError::invalid(
                "run order",
                format!("{} entries", order.len()),
                format!("one positive run number per run ({})", self.runs.len()),
            ));
        }
        for (r, &o) in self.runs.iter_mut().zip(order) {
            r.run_order = o;
        }
        Ok(())
    }

    /// The run orders of the flagged runs.
    pub fn flagged_runs(&self) -> Vec<usize> {
        self.runs
            .iter()
            .filter(|r| r.flagged)
            .map(|r| r.run_order)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelKind, ModelSpec};

    #[test]
    fn straight_line_by_hand() {
        // y = (−1, 0.2, 1, 3) on x = (−1, 0, 1, 2), the straight-line fit by hand:
        // x̄ = 0.5, ȳ = 0.8, Sxx = 5, Sxy = 1.5 − 0.1 + 0.5 + 4.5 = 6.4, b = 1.28, a = 0.16;
        // ŷ = (−1.12, 0.16, 1.44, 2.72), e = (0.12, 0.04, −0.44, 0.28), SSE = 0.288, s² = 0.144,
        // hᵢ = 1/4 + (xᵢ − x̄)²/5 = (0.7, 0.3, 0.3, 0.7).
        let spec = ModelSpec::new(ModelKind::Linear, &["x".to_string()]).unwrap();
        let m =
            FittedModel::fit(spec, vec![-1.0, 0.0, 1.0, 2.0], vec![-1.0, 0.2, 1.0, 3.0]).unwrap();
        let d = diagnostics(&m);
        let e = [0.12, 0.04, -0.44, 0.28];
        let h = [0.7, 0.3, 0.3, 0.7];
        for i in 0..4 {
            let r = e[i] / (0.144f64 * (1.0 - h[i])).sqrt();
            // s₍ᵢ₎² = ((n − p)s² − eᵢ²/(1 − hᵢ))/(n − p − 1) with n − p = 2.
            let s2_del = (2.0 * 0.144 - e[i] * e[i] / (1.0 - h[i])) / 1.0;
            let t = e[i] / (s2_del * (1.0 - h[i])).sqrt();
            let run = &d.runs[i];
            assert!((run.residual - e[i]).abs() < 1e-12);
            assert!((run.leverage - h[i]).abs() < 1e-12);
            assert!((run.internally_studentized_residual.unwrap() - r).abs() < 1e-9);
            assert!((run.externally_studentized_residual.unwrap() - t).abs() < 1e-9);
            let cook = r * r * h[i] / (2.0 * (1.0 - h[i]));
            assert!((run.cooks_distance.unwrap() - cook).abs() < 1e-9);
        }
        assert!((d.limits.leverage - 1.0).abs() < 1e-12);
        assert!((d.limits.dffits - 2.0 * 0.5f64.sqrt()).abs() < 1e-12);
    }
}
