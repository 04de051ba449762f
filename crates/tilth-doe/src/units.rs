//! Conversion of a coded-unit polynomial to actual units. With cᵢ = (Xᵢ − mᵢ)/hᵢ
//! (SPEC §7; mᵢ the mid-point, hᵢ the half-range), each coded monomial ∏ cᵢ^eᵢ expands by the
//! binomial theorem into ∏ hᵢ^−eᵢ Σₖ C(eᵢ,k) Xᵢᵏ (−mᵢ)^(eᵢ−k); collecting equal monomials gives
//! the actual-unit coefficients. Linear, 2FI and quadratic models are hierarchical, so every
//! monomial produced is already a term of the model.

use crate::error::{DoeError, Result};
use crate::factor::Factor;
use crate::model::ModelSpec;

fn binomial(n: u8, k: u8) -> f64 {
    let mut c = 1.0;
    for i in 0..k {
        c *= f64::from(n - i) / f64::from(i + 1);
    }
    c
}

/// Coefficients in actual units, intercept first, in the order of `spec.terms`.
/// `coef` are the coded coefficients (length p); `ranges` the model's factors in
/// `spec.factors` order.
pub fn actual_coefficients(spec: &ModelSpec, coef: &[f64], ranges: &[Factor]) -> Result<Vec<f64>> {
    let k = spec.n_factors();
    if ranges.len() != k {
        return Err(DoeError::invalid(
            "ranges",
            ranges.len(),
            format!("one range per model factor ({k})"),
        ));
    }
    let mut powers: Vec<Vec<u8>> = vec![vec![0; k]];
    powers.extend(spec.terms.iter().map(|t| t.powers.clone()));
    let mut out = vec![0.0; powers.len()];
    for (b, e) in coef.iter().zip(&powers) {
        // Enumerate every exponent vector kv with 0 ≤ kvᵢ ≤ eᵢ.
        let mut kv = vec![0u8; k];
        loop {
            let mut c = *b;
            for i in 0..k {
                let (m, h) = (ranges[i].mid(), ranges[i].half_range());
                c *= binomial(e[i], kv[i]) * (-m).powi(i32::from(e[i] - kv[i]))
                    / h.powi(i32::from(e[i]));
            }
            let idx = powers.iter().position(|p| *p == kv).ok_or_else(|| {
                DoeError::invalid(
                    "model",
                    spec.kind,
                    "a hierarchical model (linear, 2fi, quadratic)",
                )
            })?;
            out[idx] += c;
            // Next exponent vector (odometer).
            let mut i = 0;
            while i < k && kv[i] == e[i] {
                kv[i] = 0;
                i += 1;
            }
            if i == k {
                break;
            }
            kv[i] += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelKind;

    #[test]
    fn actual_equation_predicts_the_same_as_coded() {
        let f = vec!["C".to_string(), "E".to_string(), "G".to_string()];
        let spec = ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
        let coef: Vec<f64> = (0..spec.n_params())
            .map(|i| (i as f64 * 0.7).sin())
            .collect();
        let ranges = [
            Factor::new("C", 0.01, 0.41).unwrap(),
            Factor::new("E", 0.1, 1.1).unwrap(),
            Factor::new("G", 50.0, 100.0).unwrap(),
        ];
        let act = actual_coefficients(&spec, &coef, &ranges).unwrap();
        for xa in [[0.09, 0.81, 61.55], [0.41, 0.1, 100.0], [0.2, 0.5, 70.0]] {
            let xc: Vec<f64> = ranges.iter().zip(xa).map(|(r, v)| r.to_coded(v)).collect();
            let y_coded = spec.predict(&coef, &xc);
            let y_actual = spec.predict(&act, &xa);
            assert!((y_coded - y_actual).abs() < 1e-9, "{y_coded} vs {y_actual}");
        }
    }
}
