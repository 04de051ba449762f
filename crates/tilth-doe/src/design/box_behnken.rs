//! Box-Behnken designs (Box & Behnken 1960, *Technometrics* 2, 455–475): a two-level factorial
//! in m factors at a time, the others at 0, over the blocks of an incomplete block design, plus
//! centre points. m = 2 over all pairs for k = 3, 4, 5 (block order as published / R `rsm::bbd`);
//! for k = 6 the published partially balanced design of 6 blocks of m = 3; for k = 7 the
//! balanced incomplete block design of 7 blocks of 3 (every pair of factors exactly once).
//! Inside a block the 2ᵐ runs are in standard order (first factor of the block changes fastest).
//! Runs: 12 / 24 / 40 / 48 / 56 + centre points for k = 3…7.

use super::{check_factors, Design, PointType};
use crate::error::Result;
use crate::factor::Factor;

/// Blocks (0-based factor indices) for k factors.
pub fn blocks(k: usize) -> Vec<Vec<usize>> {
    let b: &[&[usize]] = match k {
        3 => &[&[0, 1], &[0, 2], &[1, 2]],
        4 => &[&[0, 1], &[2, 3], &[0, 3], &[1, 2], &[0, 2], &[1, 3]],
        5 => &[
            &[0, 1],
            &[0, 2],
            &[2, 3],
            &[3, 4],
            &[1, 4],
            &[0, 3],
            &[0, 4],
            &[1, 2],
            &[1, 3],
            &[2, 4],
        ],
        6 => &[
            &[0, 1, 3],
            &[1, 2, 4],
            &[2, 3, 5],
            &[0, 3, 4],
            &[1, 4, 5],
            &[0, 2, 5],
        ],
        7 => &[
            &[3, 4, 5],
            &[0, 5, 6],
            &[1, 4, 6],
            &[0, 1, 3],
            &[2, 3, 6],
            &[0, 2, 4],
            &[1, 2, 5],
        ],
        _ => &[],
    };
    b.iter().map(|s| s.to_vec()).collect()
}

/// A Box-Behnken design for 3–7 factors with `center` centre points at the end.
pub fn box_behnken(factors: &[Factor], center: usize) -> Result<Design> {
    check_factors(factors, 3, 7, "Box-Behnken")?;
    let k = factors.len();
    let mut coded = Vec::new();
    let mut types = Vec::new();
    for block in blocks(k) {
        let m = block.len();
        for r in 0..(1usize << m) {
            let mut row = vec![0.0; k];
            for (bit, &f) in block.iter().enumerate() {
                row[f] = if r >> bit & 1 == 1 { 1.0 } else { -1.0 };
            }
            coded.extend(row);
            types.push(PointType::Edge);
        }
    }
    for _ in 0..center {
        coded.extend(std::iter::repeat_n(0.0, k));
        types.push(PointType::Center);
    }
    Ok(Design::new(
        "box-behnken",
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
    fn run_counts_match_box_behnken_1960() {
        for (k, n) in [(3, 12), (4, 24), (5, 40), (6, 48), (7, 56)] {
            assert_eq!(
                box_behnken(&unit_factors(k), 0).unwrap().n_runs(),
                n,
                "k={k}"
            );
            assert_eq!(box_behnken(&unit_factors(k), 6).unwrap().n_runs(), n + 6);
        }
        assert!(box_behnken(&unit_factors(2), 3).is_err());
        assert!(box_behnken(&unit_factors(8), 3).is_err());
    }

    #[test]
    fn second_order_moments() {
        // First-order and mixed moments vanish (columns and interactions orthogonal); every
        // factor has the same Σx² and Σx⁴ (balance); Σx⁴ = 3Σxᵢ²xⱼ² (rotatability) holds for
        // k = 4 and 7, where every pair of factors shares the same number of blocks.
        for k in 3..=7 {
            let d = box_behnken(&unit_factors(k), 3).unwrap();
            let n = d.n_runs();
            let p4: Vec<f64> = (0..k)
                .map(|j| (0..n).map(|i| d.row(i)[j].powi(4)).sum())
                .collect();
            for j in 0..k {
                assert_eq!(d.column(j).iter().sum::<f64>(), 0.0);
                assert_eq!(p4[j], p4[0], "k={k}: factor {j} unbalanced");
                for l in 0..j {
                    assert_eq!(dot(&d, j, l), 0.0);
                    let s3: f64 = (0..n).map(|i| d.row(i)[j].powi(3) * d.row(i)[l]).sum();
                    assert_eq!(s3, 0.0);
                    let s22: f64 = (0..n)
                        .map(|i| d.row(i)[j].powi(2) * d.row(i)[l].powi(2))
                        .sum();
                    assert!(s22 > 0.0, "k={k}: pair {j},{l} never varied together");
                    if k == 4 || k == 7 {
                        assert_eq!(p4[j], 3.0 * s22, "k={k} not rotatable");
                    }
                }
            }
            // Every non-centre run lies on the sphere of radius √m.
            let m = blocks(k)[0].len() as f64;
            for i in 0..n - 3 {
                let r2: f64 = d.row(i).iter().map(|x| x * x).sum();
                assert_eq!(r2, m);
            }
        }
    }
}
