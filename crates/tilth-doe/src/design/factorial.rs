//! Two-level full factorials 2ᵏ in standard (Yates) order — the first factor changes fastest —
//! and fractional factorials 2ᵏ⁻ᵖ built from generators such as `D=ABC` (Montgomery,
//! *Design and Analysis of Experiments*, ch. 8): the base factors (those not generated) form a
//! full factorial; each generated column is the product of its word's columns (times −1 for
//! `D=-ABC`). The resolution is the length of the shortest word of the defining relation.

use super::{check_factors, Design, PointType};
use crate::error::{DoeError, Result};
use crate::factor::Factor;

/// A generator `target = ± word`: column `target` = sign · ∏ columns of `word`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Generator {
    /// Index of the generated factor.
    pub target: usize,
    /// Indices of the base factors multiplied.
    pub word: Vec<usize>,
    /// `true` for `D=-ABC`.
    pub negative: bool,
}

/// Parse `"D=ABC,E=AC"` against the factor names. Words are letters run together when every
/// factor name is one character, otherwise names joined by `*` (`dose=temp*time`).
pub fn parse_generators(spec: &str, names: &[String]) -> Result<Vec<Generator>> {
    let single = names.iter().all(|n| n.chars().count() == 1);
    let index = |n: &str| -> Result<usize> {
        names.iter().position(|m| m == n).ok_or_else(|| {
            DoeError::invalid(
                "generators",
                spec,
                format!("`{n}` is not a factor; factors are {}", names.join(", ")),
            )
        })
    };
    let mut gens: Vec<Generator> = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (lhs, rhs) = part.split_once('=').ok_or_else(|| {
            DoeError::invalid("generators", part, "expected TARGET=WORD, e.g. D=ABC")
        })?;
        let target = index(lhs.trim())?;
        let mut rhs = rhs.trim();
        let negative = rhs.starts_with('-');
        if negative || rhs.starts_with('+') {
            rhs = &rhs[1..];
        }
        let parts: Vec<String> = if rhs.contains('*') || !single {
            rhs.split('*').map(|s| s.trim().to_string()).collect()
        } else {
            rhs.chars().map(|c| c.to_string()).collect()
        };
        let mut word = parts.iter().map(|p| index(p)).collect::<Result<Vec<_>>>()?;
        word.sort_unstable();
        if word.len() < 2 || word.windows(2).any(|w| w[0] == w[1]) || word.contains(&target) {
            return Err(DoeError::invalid(
                "generators",
                part,
                "a word of at least two distinct factors other than the target",
            ));
        }
        if gens.iter().any(|g| g.target == target) {
            return Err(DoeError::invalid(
                "generators",
                part,
                "each factor may be generated only once",
            ));
        }
        gens.push(Generator {
            target,
            word,
            negative,
        });
    }
    for g in &gens {
        if let Some(w) = g.word.iter().find(|w| gens.iter().any(|h| h.target == **w)) {
            return Err(DoeError::invalid(
                "generators",
                spec,
                format!(
                    "`{}` is generated, so it cannot appear in a word",
                    names[*w]
                ),
            ));
        }
    }
    Ok(gens)
}

/// Coded rows of a 2ᵏ factorial in standard order, row-major.
pub(crate) fn two_level_rows(k: usize) -> Vec<f64> {
    let n = 1usize << k;
    let mut out = Vec::with_capacity(n * k);
    for r in 0..n {
        for j in 0..k {
            out.push(if r >> j & 1 == 1 { 1.0 } else { -1.0 });
        }
    }
    out
}

/// Coded rows (row-major, k columns) of the full or fractional factorial for `k` factors.
pub(crate) fn factorial_rows(k: usize, gens: &[Generator]) -> Vec<f64> {
    let base: Vec<usize> = (0..k)
        .filter(|j| gens.iter().all(|g| g.target != *j))
        .collect();
    let b = base.len();
    let base_rows = two_level_rows(b);
    let mut out = Vec::with_capacity((1 << b) * k);
    for br in base_rows.chunks_exact(b) {
        let mut row = vec![0.0; k];
        for (i, &j) in base.iter().enumerate() {
            row[j] = br[i];
        }
        for g in gens {
            let prod: f64 = g.word.iter().map(|&w| row[w]).product();
            row[g.target] = if g.negative { -prod } else { prod };
        }
        out.extend(row);
    }
    out
}

/// Full 2ᵏ factorial (1 ≤ k ≤ 15).
pub fn full_factorial(factors: &[Factor]) -> Result<Design> {
    check_factors(factors, 1, 15, "full factorial")?;
    let k = factors.len();
    Ok(Design::new(
        "factorial",
        factors.to_vec(),
        factors.iter().map(|f| f.name.clone()).collect(),
        two_level_rows(k),
        vec![PointType::Factorial; 1 << k],
    ))
}

/// Fractional factorial 2ᵏ⁻ᵖ with p = `generators.len()` (a full factorial when empty).
pub fn fractional_factorial(factors: &[Factor], generators: &[Generator]) -> Result<Design> {
    check_factors(factors, 1, 31, "fractional factorial")?;
    let k = factors.len();
    if k - generators.len() > 15 {
        return Err(DoeError::invalid(
            "number of base factors",
            k - generators.len(),
            "at most 15 (32768 runs)",
        ));
    }
    let n = 1usize << (k - generators.len());
    Ok(Design::new(
        if generators.is_empty() {
            "factorial"
        } else {
            "fractional-factorial"
        },
        factors.to_vec(),
        factors.iter().map(|f| f.name.clone()).collect(),
        factorial_rows(k, generators),
        vec![PointType::Factorial; n],
    ))
}

/// Resolution of the fraction: the shortest word of the defining relation, found over all
/// 2ᵖ − 1 products of the generator words (`None` for a full factorial).
pub fn resolution(generators: &[Generator]) -> Option<usize> {
    if generators.is_empty() {
        return None;
    }
    let words: Vec<u64> = generators
        .iter()
        .map(|g| g.word.iter().fold(1u64 << g.target, |m, &w| m | 1 << w))
        .collect();
    (1u64..(1 << words.len()))
        .map(|s| {
            words
                .iter()
                .enumerate()
                .filter(|(i, _)| s >> i & 1 == 1)
                .fold(0u64, |m, (_, w)| m ^ w)
                .count_ones() as usize
        })
        .min()
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{dot, unit_factors};
    use super::*;

    fn names(k: usize) -> Vec<String> {
        unit_factors(k).into_iter().map(|f| f.name).collect()
    }

    #[test]
    fn full_factorial_is_every_corner_once_in_yates_order() {
        let d = full_factorial(&unit_factors(3)).unwrap();
        assert_eq!(d.n_runs(), 8);
        assert_eq!(d.row(0), [-1.0, -1.0, -1.0]);
        assert_eq!(d.row(1), [1.0, -1.0, -1.0]);
        assert_eq!(d.row(2), [-1.0, 1.0, -1.0]);
        let mut rows: Vec<Vec<i64>> = (0..8)
            .map(|i| d.row(i).iter().map(|&v| v as i64).collect())
            .collect();
        rows.sort();
        rows.dedup();
        assert_eq!(rows.len(), 8);
    }

    #[test]
    fn half_fraction_d_abc_is_resolution_iv_and_aliases_d_with_abc() {
        let f = unit_factors(4);
        let g = parse_generators("D=ABC", &names(4)).unwrap();
        let d = fractional_factorial(&f, &g).unwrap();
        assert_eq!(d.n_runs(), 8);
        assert_eq!(resolution(&g), Some(4));
        for i in 0..8 {
            let r = d.row(i);
            assert_eq!(r[3], r[0] * r[1] * r[2]);
        }
        // Main effects mutually orthogonal.
        for j in 0..4 {
            for l in 0..j {
                assert_eq!(dot(&d, j, l), 0.0);
            }
        }
    }

    #[test]
    fn quarter_fraction_resolution_iii_and_v() {
        let g = parse_generators("D=AB,E=AC", &names(5)).unwrap();
        assert_eq!(resolution(&g), Some(3));
        let g = parse_generators("E=-ABCD", &names(5)).unwrap();
        assert!(g[0].negative);
        assert_eq!(resolution(&g), Some(5));
        let d = fractional_factorial(&unit_factors(5), &g).unwrap();
        for i in 0..d.n_runs() {
            let r = d.row(i);
            assert_eq!(r[4], -r[0] * r[1] * r[2] * r[3]);
        }
    }

    #[test]
    fn bad_generators_are_named() {
        let n = names(4);
        for bad in ["D=ABZ", "D=A", "D", "D=ABD", "D=ABC,D=AB", "C=AB,D=AC"] {
            let e = parse_generators(bad, &n).unwrap_err().to_string();
            assert!(e.contains("generators"), "{bad}: {e}");
        }
        let long: Vec<String> = ["temp", "time", "dose"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let g = parse_generators("dose=temp*time", &long).unwrap();
        assert_eq!(g[0].target, 2);
        assert_eq!(g[0].word, vec![0, 1]);
    }
}
