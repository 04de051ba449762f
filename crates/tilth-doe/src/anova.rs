//! Analysis of variance of a least-squares fit (Montgomery, *Design and Analysis of
//! Experiments*, §10.3 and §11.4; Design-Expert's ANOVA table):
//! - total SS_T = Σ(y − ȳ)², df n − 1; model SS_M = Σ(ŷ − ȳ)², df p − 1; residual SS_E = Σ(y − ŷ)²,
//!   df n − p; MS = SS/df; F = MS/MS_E; p = P(F(df, n − p) > F).
//! - each term: partial (Type III) SS = bⱼ²/Cⱼⱼ with C = (XᵀX)⁻¹ (1 df per term), the increase of
//!   SS_E when that term alone is dropped;
//! - pure error from replicated points: SS_PE = Σ_groups Σ (y − ȳ_group)², df Σ(nᵍ − 1);
//!   lack of fit SS_LOF = SS_E − SS_PE, df (n − p) − df_PE, F = MS_LOF/MS_PE.

use crate::fit::FittedModel;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
use std::collections::BTreeMap;

/// One row of the ANOVA table. `None` (JSON `null`) where a value is undefined.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnovaRow {
    /// Sum of squares, (response unit)².
    pub sum_of_squares: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// SS/df.
    pub mean_square: Option<f64>,
    /// F statistic.
    pub f_value: Option<f64>,
    /// Upper-tail probability of F.
    pub p_value: Option<f64>,
}

/// Upper-tail p-value P(F(d1, d2) > f). Uses statrs' regularised incomplete beta.
pub fn f_test_p(f: f64, d1: usize, d2: usize) -> Option<f64> {
    if d1 == 0 || d2 == 0 || !f.is_finite() || f < 0.0 {
        return None;
    }
    let dist = FisherSnedecor::new(d1 as f64, d2 as f64).ok()?;
    Some(dist.sf(f))
}

impl AnovaRow {
    /// A row tested against the error mean square `mse` with `df_err` degrees of freedom.
    pub fn tested(ss: f64, df: usize, mse: f64, df_err: usize) -> Self {
        let ms = if df > 0 { Some(ss / df as f64) } else { None };
        let f = ms.filter(|_| mse > 0.0 && df_err > 0).map(|m| m / mse);
        let p = f.and_then(|f| f_test_p(f, df, df_err));
        AnovaRow {
            sum_of_squares: ss,
            df,
            mean_square: ms,
            f_value: f,
            p_value: p,
        }
    }

    /// A row with SS, df and MS only.
    pub fn plain(ss: f64, df: usize) -> Self {
        AnovaRow {
            sum_of_squares: ss,
            df,
            mean_square: if df > 0 { Some(ss / df as f64) } else { None },
            f_value: None,
            p_value: None,
        }
    }
}

/// The parts of the ANOVA that do not depend on the individual terms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnovaTable {
    /// Regression (model) row: SS_M, p − 1 df, tested against the residual.
    pub model: AnovaRow,
    /// Residual row: SS_E, n − p df.
    pub residual: AnovaRow,
    /// Lack of fit, tested against pure error (present when there are replicates and df_LOF > 0).
    pub lack_of_fit: Option<AnovaRow>,
    /// Pure error from replicated points (present when some point is replicated).
    pub pure_error: Option<AnovaRow>,
    /// Corrected total: SS_T, n − 1 df.
    pub total: AnovaRow,
}

/// Partial (Type III) sum of squares of coefficient j (j ≥ 1): bⱼ²/Cⱼⱼ.
pub fn partial_ss(m: &FittedModel, j: usize) -> f64 {
    let b = m.coefficients[j];
    b * b / m.c_diag(j)
}

/// Pure-error SS and df from groups of runs with identical coded settings (to 1e−9). The groups
/// are summed in the order of their settings, so the result does not depend on hashing.
pub fn pure_error(m: &FittedModel) -> (f64, usize) {
    let k = m.spec.n_factors();
    let mut groups: BTreeMap<Vec<i64>, Vec<f64>> = BTreeMap::new();
    for (x, &y) in m.points.chunks_exact(k).zip(&m.observed) {
        let key: Vec<i64> = x.iter().map(|v| (v * 1e9).round() as i64).collect();
        groups.entry(key).or_default().push(y);
    }
    let mut ss = 0.0;
    let mut df = 0;
    for ys in groups.values() {
        if ys.len() > 1 {
            let mean = ys.iter().sum::<f64>() / ys.len() as f64;
            ss += ys.iter().map(|y| (y - mean).powi(2)).sum::<f64>();
            df += ys.len() - 1;
        }
    }
    (ss, df)
}

/// Build the ANOVA table of a fit.
pub fn anova_table(m: &FittedModel) -> AnovaTable {
    let n = m.n_runs();
    let p = m.n_params();
    let mean = m.mean();
    let ss_t: f64 = m.observed.iter().map(|y| (y - mean).powi(2)).sum();
    let ss_m: f64 = m.fitted.iter().map(|y| (y - mean).powi(2)).sum();
    let ss_e = m.sse;
    let df_e = m.df_residual;
    let mse = m.mse();
    let (ss_pe, df_pe) = pure_error(m);
    let (lack_of_fit, pure_error) = if df_pe > 0 {
        let ms_pe = ss_pe / df_pe as f64;
        let df_lof = df_e.saturating_sub(df_pe);
        let lof = if df_lof > 0 {
            Some(AnovaRow::tested(
                (ss_e - ss_pe).max(0.0),
                df_lof,
                ms_pe,
                df_pe,
            ))
        } else {
            None
        };
        (lof, Some(AnovaRow::plain(ss_pe, df_pe)))
    } else {
        (None, None)
    };
    AnovaTable {
        model: AnovaRow::tested(ss_m, p - 1, mse, df_e),
        residual: AnovaRow::plain(ss_e, df_e),
        lack_of_fit,
        pure_error,
        total: AnovaRow::plain(ss_t, n - 1),
    }
}
