//! Canonical analysis of a second-order model (Myers & Montgomery, *Response Surface
//! Methodology*, §6.3; R `rsm::canonical`): write ŷ = b₀ + xᵀb + xᵀBx with Bᵢᵢ = bᵢᵢ and
//! Bᵢⱼ = bᵢⱼ/2; the stationary point is xₛ = −½B⁻¹b, the response there ŷₛ = b₀ + ½xₛᵀb, and the
//! eigenvalues of B tell a maximum (all < 0), a minimum (all > 0) or a saddle (mixed signs).

use crate::fit::FittedModel;
use crate::model::ModelKind;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Result of the canonical analysis, in coded units (and actual where ranges are known).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Canonical {
    /// Stationary point xₛ, coded units.
    pub stationary_point_coded: Vec<f64>,
    /// Stationary point in actual units, when ranges are known.
    pub stationary_point_actual: Option<Vec<f64>>,
    /// Predicted response at xₛ.
    pub stationary_response: f64,
    /// Eigenvalues of B, descending.
    pub eigenvalues: Vec<f64>,
    /// `maximum`, `minimum` or `saddle`.
    pub nature: String,
    /// Whether xₛ lies inside the coded box [−1, 1]ᵏ.
    pub inside_region: bool,
}

/// Canonical analysis of a quadratic fit; `None` for other models or a singular B.
pub fn canonical(m: &FittedModel) -> Option<Canonical> {
    if m.spec.kind != ModelKind::Quadratic {
        return None;
    }
    let k = m.spec.n_factors();
    let mut b = DVector::zeros(k);
    let mut bm = DMatrix::zeros(k, k);
    for (t, &c) in m.spec.terms.iter().zip(&m.coefficients[1..]) {
        let idx = t.factor_indices();
        match (idx.as_slice(), t.is_square()) {
            ([i], false) => b[*i] = c,
            ([i], true) => bm[(*i, *i)] = c,
            ([i, j], _) => {
                bm[(*i, *j)] = 0.5 * c;
                bm[(*j, *i)] = 0.5 * c;
            }
            _ => {}
        }
    }
    let inv = bm.clone().try_inverse()?;
    let xs = -0.5 * (&inv * &b);
    let stationary_response = m.coefficients[0] + 0.5 * xs.dot(&b);
    let mut eig: Vec<f64> = bm.symmetric_eigen().eigenvalues.iter().copied().collect();
    eig.sort_by(|a, b| b.total_cmp(a));
    let nature = if eig.iter().all(|&e| e < 0.0) {
        "maximum"
    } else if eig.iter().all(|&e| e > 0.0) {
        "minimum"
    } else {
        "saddle"
    };
    let coded: Vec<f64> = xs.iter().copied().collect();
    let actual = m
        .ranges
        .as_ref()
        .map(|r| r.iter().zip(&coded).map(|(f, &c)| f.to_actual(c)).collect());
    Some(Canonical {
        inside_region: coded.iter().all(|c| c.abs() <= 1.0),
        stationary_point_coded: coded,
        stationary_point_actual: actual,
        stationary_response,
        eigenvalues: eig,
        nature: nature.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelSpec;

    #[test]
    fn known_bowl_has_its_minimum_where_the_gradient_vanishes() {
        // y = 1 + (A − 0.2)² + 2(B + 0.4)² + 0.5 (A − 0.2)(B + 0.4): a minimum at (0.2, −0.4), y = 1.
        let f = vec!["A".to_string(), "B".to_string()];
        let spec = ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
        let truth = |a: f64, b: f64| {
            let (u, v) = (a - 0.2, b + 0.4);
            1.0 + u * u + 2.0 * v * v + 0.5 * u * v
        };
        let mut pts = Vec::new();
        let mut y = Vec::new();
        for a in [-1.0, 0.0, 1.0] {
            for b in [-1.0, 0.0, 1.0] {
                pts.extend([a, b]);
                y.push(truth(a, b));
            }
        }
        let m = FittedModel::fit(spec, pts, y).unwrap();
        let c = canonical(&m).unwrap();
        assert!((c.stationary_point_coded[0] - 0.2).abs() < 1e-10);
        assert!((c.stationary_point_coded[1] + 0.4).abs() < 1e-10);
        assert!((c.stationary_response - 1.0).abs() < 1e-10);
        assert_eq!(c.nature, "minimum");
        // Eigenvalues of [[1, 0.25], [0.25, 2]]: 1.5 ± √(0.25 + 0.0625).
        let d = (0.25f64 + 0.0625).sqrt();
        assert!((c.eigenvalues[0] - (1.5 + d)).abs() < 1e-10);
        assert!((c.eigenvalues[1] - (1.5 - d)).abs() < 1e-10);
    }
}
