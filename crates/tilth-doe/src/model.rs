//! Polynomial response-surface models in coded units (Montgomery, *Design and Analysis of
//! Experiments*, ch. 10–11; Myers & Montgomery, *Response Surface Methodology*):
//! linear  y = b0 + Σ bi xi,
//! 2FI     + Σ_{i<j} bij xi xj,
//! quadratic + Σ bii xi².
//! Every term is a monomial ∏ xi^pi stored as its exponent vector, which keeps the model matrix,
//! the gradient and the conversion to actual units generic.

use crate::error::{DoeError, Result};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which polynomial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Main effects only.
    Linear,
    /// Main effects and two-factor interactions.
    #[serde(rename = "2fi")]
    TwoFi,
    /// Full second order: main effects, two-factor interactions, pure squares.
    Quadratic,
}

impl FromStr for ModelKind {
    type Err = DoeError;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "linear" => Ok(ModelKind::Linear),
            "2fi" | "interaction" => Ok(ModelKind::TwoFi),
            "quadratic" => Ok(ModelKind::Quadratic),
            _ => Err(DoeError::invalid(
                "model",
                s,
                "one of linear, 2fi, quadratic",
            )),
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ModelKind::Linear => "linear",
            ModelKind::TwoFi => "2fi",
            ModelKind::Quadratic => "quadratic",
        })
    }
}

/// One model term (not the intercept): a monomial ∏ xᵢ^`powers[i]` in the coded factors.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Term {
    /// `A`, `A:B` or `A^2`.
    pub name: String,
    /// Exponent of each model factor, in the order of [`ModelSpec::factors`].
    pub powers: Vec<u8>,
}

impl Term {
    /// Value of the monomial at coded point `x`.
    #[inline]
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut v = 1.0;
        for (&p, &xi) in self.powers.iter().zip(x) {
            for _ in 0..p {
                v *= xi;
            }
        }
        v
    }

    /// True for a pure square `A^2`.
    pub fn is_square(&self) -> bool {
        self.powers.contains(&2)
    }

    /// Factor indices the term involves.
    pub fn factor_indices(&self) -> Vec<usize> {
        self.powers
            .iter()
            .enumerate()
            .filter(|(_, &p)| p > 0)
            .map(|(i, _)| i)
            .collect()
    }
}

/// A model: its kind, the factor names (columns of the data, in coded units), and the terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSpec {
    /// Polynomial kind.
    pub kind: ModelKind,
    /// Factor names, in the order of the exponent vectors.
    pub factors: Vec<String>,
    /// Terms in the order main effects, interactions (i<j, lexicographic), squares.
    pub terms: Vec<Term>,
}

impl ModelSpec {
    /// Build the standard term list for `kind` in `factors`.
    pub fn new(kind: ModelKind, factors: &[String]) -> Result<Self> {
        if factors.is_empty() {
            return Err(DoeError::invalid("factors", "", "at least one factor"));
        }
        for f in factors {
            crate::factor::validate_name(f)?;
        }
        crate::factor::check_unique(factors, "factors")?;
        let k = factors.len();
        let mut terms = Vec::new();
        let unit = |idx: &[(usize, u8)]| {
            let mut p = vec![0u8; k];
            for &(i, e) in idx {
                p[i] = e;
            }
            p
        };
        for (i, f) in factors.iter().enumerate() {
            terms.push(Term {
                name: f.clone(),
                powers: unit(&[(i, 1)]),
            });
        }
        if matches!(kind, ModelKind::TwoFi | ModelKind::Quadratic) {
            for i in 0..k {
                for j in i + 1..k {
                    terms.push(Term {
                        name: format!("{}:{}", factors[i], factors[j]),
                        powers: unit(&[(i, 1), (j, 1)]),
                    });
                }
            }
        }
        if kind == ModelKind::Quadratic {
            for (i, f) in factors.iter().enumerate() {
                terms.push(Term {
                    name: format!("{f}^2"),
                    powers: unit(&[(i, 2)]),
                });
            }
        }
        Ok(ModelSpec {
            kind,
            factors: factors.to_vec(),
            terms,
        })
    }

    /// Number of parameters p, intercept included.
    pub fn n_params(&self) -> usize {
        self.terms.len() + 1
    }

    /// Number of factors k.
    pub fn n_factors(&self) -> usize {
        self.factors.len()
    }

    /// One row of the model matrix at coded point `x`: `out[0] = 1`, `out[1 + t]` = term t.
    #[inline]
    pub fn row_into(&self, x: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        for (o, t) in out[1..].iter_mut().zip(&self.terms) {
            *o = t.eval(x);
        }
    }

    /// Model matrix X (n × p, row-major) for `n` coded points given row-major in `x` (n × k).
    pub fn model_matrix(&self, x: &[f64]) -> Vec<f64> {
        let k = self.n_factors();
        let p = self.n_params();
        let n = x.len() / k;
        let mut out = vec![0.0; n * p];
        for (row, xi) in out.chunks_exact_mut(p).zip(x.chunks_exact(k)) {
            self.row_into(xi, row);
        }
        out
    }

    /// Prediction b0 + Σ bt·termt(x) for coefficients `coef` (length p, intercept first).
    #[inline]
    pub fn predict(&self, coef: &[f64], x: &[f64]) -> f64 {
        let mut y = coef[0];
        for (b, t) in coef[1..].iter().zip(&self.terms) {
            y += b * t.eval(x);
        }
        y
    }

    /// Gradient ∂y/∂x of the prediction at `x`, written into `grad` (length k). No allocation.
    pub fn gradient_into(&self, coef: &[f64], x: &[f64], grad: &mut [f64]) {
        grad.iter_mut().for_each(|g| *g = 0.0);
        for (b, t) in coef[1..].iter().zip(&self.terms) {
            for (i, g) in grad.iter_mut().enumerate() {
                let pi = t.powers[i];
                if pi == 0 {
                    continue;
                }
                // ∂/∂xi ∏ xj^pj = pi xi^(pi−1) ∏_{j≠i} xj^pj
                let mut v = b * f64::from(pi);
                for (j, (&pj, &xj)) in t.powers.iter().zip(x).enumerate() {
                    let e = if j == i { pj - 1 } else { pj };
                    for _ in 0..e {
                        v *= xj;
                    }
                }
                *g += v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn term_counts_and_names() {
        let f = names(&["A", "B", "C"]);
        let q = ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
        let n: Vec<&str> = q.terms.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(n, ["A", "B", "C", "A:B", "A:C", "B:C", "A^2", "B^2", "C^2"]);
        // p = (k+1)(k+2)/2 for a full quadratic.
        assert_eq!(q.n_params(), 10);
        assert_eq!(ModelSpec::new(ModelKind::TwoFi, &f).unwrap().n_params(), 7);
        assert_eq!(ModelSpec::new(ModelKind::Linear, &f).unwrap().n_params(), 4);
        assert!(ModelSpec::new(ModelKind::Linear, &names(&["A", "A"])).is_err());
    }

    #[test]
    fn gradient_matches_central_differences() {
        let f = names(&["A", "B", "C"]);
        let q = ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
        let coef: Vec<f64> = (0..q.n_params()).map(|i| 0.3 * i as f64 - 1.0).collect();
        let x = [0.3, -0.7, 0.45];
        let mut g = [0.0; 3];
        q.gradient_into(&coef, &x, &mut g);
        for i in 0..3 {
            let h = 1e-6;
            let mut xp = x;
            let mut xm = x;
            xp[i] += h;
            xm[i] -= h;
            let fd = (q.predict(&coef, &xp) - q.predict(&coef, &xm)) / (2.0 * h);
            assert!((fd - g[i]).abs() < 1e-8, "{i}: {fd} vs {}", g[i]);
        }
    }
}
