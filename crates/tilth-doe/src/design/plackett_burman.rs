//! Plackett-Burman designs (Plackett & Burman 1946, *Biometrika* 33, 305–325): N runs in N − 1
//! two-level columns, built from the published generator row by cyclic shifts (row i+1 is row i
//! shifted one place to the right), plus a last row of all −1. Columns are mutually orthogonal.
//! Columns beyond the real factors are dummies whose contrasts estimate the error.

use super::{check_factors, letter, Design, PointType};
use crate::error::{DoeError, Result};
use crate::factor::Factor;

/// Generator rows (+ = +1, − = −1), Plackett & Burman 1946 Table (N = 12, 20, 24).
const GEN_12: &str = "++-+++---+-";
const GEN_20: &str = "++--++++-+-+----++-";
const GEN_24: &str = "+++++-+-++--++--+-+----";

/// The generator row for `runs` ∈ {12, 20, 24}.
pub fn generator(runs: usize) -> Result<Vec<f64>> {
    let g = match runs {
        12 => GEN_12,
        20 => GEN_20,
        24 => GEN_24,
        _ => {
            return Err(DoeError::invalid(
                "runs",
                runs,
                "a Plackett-Burman design has 12, 20 or 24 runs",
            ))
        }
    };
    Ok(g.chars()
        .map(|c| if c == '+' { 1.0 } else { -1.0 })
        .collect())
}

/// A Plackett-Burman design with `runs` runs for the given real factors (at most runs − 1). The
/// remaining columns are dummies named by their column letter (the paper's I, J, K for 8 real
/// factors in 12 runs), or `dummy_<n>` where that letter is already a real factor's name.
pub fn plackett_burman(factors: &[Factor], runs: usize) -> Result<Design> {
    let g = generator(runs)?;
    let m = runs - 1;
    check_factors(factors, 1, m, &format!("{runs}-run Plackett-Burman"))?;
    let mut columns: Vec<String> = factors.iter().map(|f| f.name.clone()).collect();
    for j in factors.len()..m {
        let l = letter(j);
        let name = if columns.contains(&l) {
            format!("dummy_{}", j - factors.len() + 1)
        } else {
            l
        };
        columns.push(name);
    }
    let mut coded = Vec::with_capacity(runs * m);
    for i in 0..m {
        for j in 0..m {
            // Row i is the generator shifted right by i: x[i][j] = g[(j − i) mod m].
            coded.push(g[(j + m - i) % m]);
        }
    }
    coded.extend(std::iter::repeat_n(-1.0, m));
    Ok(Design::new(
        format!("plackett-burman-{runs}"),
        factors.to_vec(),
        columns,
        coded,
        vec![PointType::Factorial; runs],
    ))
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{dot, unit_factors};
    use super::*;

    #[test]
    fn columns_are_balanced_and_orthogonal_for_12_20_24() {
        for n in [12, 20, 24] {
            let d = plackett_burman(&unit_factors(3), n).unwrap();
            assert_eq!(d.n_runs(), n);
            assert_eq!(d.n_columns(), n - 1);
            for j in 0..n - 1 {
                let s: f64 = d.column(j).iter().sum();
                assert_eq!(s, 0.0, "N={n} column {j} unbalanced");
                for l in 0..j {
                    assert_eq!(dot(&d, j, l), 0.0, "N={n} columns {j},{l}");
                }
            }
        }
    }

    #[test]
    fn dummies_are_named_after_the_real_factors() {
        let d = plackett_burman(&unit_factors(8), 12).unwrap();
        assert_eq!(&d.columns[8..], ["I", "J", "K"]);
        let f = vec![Factor::new("B", 0.0, 1.0).unwrap()];
        let d = plackett_burman(&f, 12).unwrap();
        assert_eq!(d.columns[1], "dummy_1");
        assert_eq!(d.columns[2], "C");
        assert!(plackett_burman(&unit_factors(12), 12).is_err());
        assert!(plackett_burman(&unit_factors(3), 16).is_err());
    }
}
