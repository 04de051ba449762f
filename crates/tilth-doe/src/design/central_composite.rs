//! Central composite designs (Box & Wilson 1951; Montgomery §11.4.2): a two-level (full or
//! fractional) factorial cube of n_f points, 2k axial points at ±α on each axis, and centre
//! points. Types:
//! - circumscribed: α = n_f^{1/4} (rotatable; = (2ᵏ)^{1/4} for a full factorial), axial points
//!   outside the ±1 cube;
//! - inscribed: the circumscribed design scaled by 1/α so that the axial points sit at ±1 and
//!   the cube at ±1/α;
//! - face-centred: α = 1.

use super::factorial::{factorial_rows, Generator};
use super::{check_factors, Design, PointType};
use crate::error::{DoeError, Result};
use crate::factor::Factor;
use std::str::FromStr;

/// Where the axial points go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CcdType {
    /// α = n_f^{1/4}.
    Circumscribed,
    /// Circumscribed scaled into the cube.
    Inscribed,
    /// α = 1.
    Face,
}

impl FromStr for CcdType {
    type Err = DoeError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "circumscribed" | "ccc" | "rotatable" => Ok(CcdType::Circumscribed),
            "inscribed" | "cci" => Ok(CcdType::Inscribed),
            "face" | "ccf" | "face-centred" | "face-centered" => Ok(CcdType::Face),
            _ => Err(DoeError::invalid(
                "ccd-type",
                s,
                "one of circumscribed, inscribed, face",
            )),
        }
    }
}

impl CcdType {
    fn name(self) -> &'static str {
        match self {
            CcdType::Circumscribed => "circumscribed",
            CcdType::Inscribed => "inscribed",
            CcdType::Face => "face",
        }
    }
}

/// Axial distance α (in the coded units of the cube) for n_f factorial points.
pub fn alpha(kind: CcdType, n_factorial: usize) -> f64 {
    match kind {
        CcdType::Face => 1.0,
        _ => (n_factorial as f64).powf(0.25),
    }
}

/// A central composite design for 2–10 factors with `center` centre points; `generators`
/// make the cube a fraction (empty: full factorial).
pub fn central_composite(
    factors: &[Factor],
    kind: CcdType,
    center: usize,
    generators: &[Generator],
) -> Result<Design> {
    check_factors(factors, 2, 10, "central composite")?;
    let k = factors.len();
    let mut coded = factorial_rows(k, generators);
    let nf = coded.len() / k;
    let a = alpha(kind, nf);
    let mut types = vec![PointType::Factorial; nf];
    for j in 0..k {
        for s in [-1.0, 1.0] {
            let mut row = vec![0.0; k];
            row[j] = s * a;
            coded.extend(row);
            types.push(PointType::Axial);
        }
    }
    for _ in 0..center {
        coded.extend(std::iter::repeat_n(0.0, k));
        types.push(PointType::Center);
    }
    if kind == CcdType::Inscribed {
        coded.iter_mut().for_each(|v| *v /= a);
    }
    Ok(Design::new(
        format!("ccd-{}", kind.name()),
        factors.to_vec(),
        factors.iter().map(|f| f.name.clone()).collect(),
        coded,
        types,
    ))
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{dot, unit_factors};
    use super::*;

    #[test]
    fn circumscribed_is_rotatable() {
        // Rotatability (Box & Hunter 1957): odd moments vanish and Σxᵢ⁴ = 3Σxᵢ²xⱼ².
        for k in 2..=5 {
            let d = central_composite(&unit_factors(k), CcdType::Circumscribed, 4, &[]).unwrap();
            assert_eq!(d.n_runs(), (1 << k) + 2 * k + 4);
            let a = (2f64.powi(k as i32)).powf(0.25);
            let n = d.n_runs();
            for j in 0..k {
                let p4: f64 = (0..n).map(|i| d.row(i)[j].powi(4)).sum();
                for l in 0..j {
                    assert!(dot(&d, j, l).abs() < 1e-12);
                    let s22: f64 = (0..n).map(|i| (d.row(i)[j] * d.row(i)[l]).powi(2)).sum();
                    assert!((p4 - 3.0 * s22).abs() < 1e-9, "k={k}: {p4} vs {s22}");
                }
                let max = d.column(j).iter().fold(0f64, |m, v| m.max(v.abs()));
                assert!((max - a).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn inscribed_and_face_stay_in_the_cube() {
        let d = central_composite(&unit_factors(3), CcdType::Inscribed, 2, &[]).unwrap();
        let a = 8f64.powf(0.25);
        assert!((d.row(0)[0] + 1.0 / a).abs() < 1e-12);
        assert!(d.coded.iter().all(|v| v.abs() <= 1.0 + 1e-12));
        let d = central_composite(&unit_factors(3), CcdType::Face, 2, &[]).unwrap();
        assert!(d.coded.iter().all(|v| [-1.0, 0.0, 1.0].contains(v)));
        assert_eq!(d.n_runs(), 8 + 6 + 2);
    }
}
