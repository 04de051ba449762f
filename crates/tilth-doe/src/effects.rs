//! Effects and significance screening.
//!
//! Effect convention (Design-Expert / Montgomery §6.2): the change of the predicted response when
//! the term goes from its low to its high coded level. For a main effect or an interaction the
//! term runs from −1 to +1, so effect = 2b (in an orthogonal two-level design this equals
//! ȳ₊ − ȳ₋, the Plackett-Burman contrast of Table 4). For a pure square the term xᵢ² runs from 0
//! to 1, so effect = b.

use crate::model::Term;
use serde::Serialize;

/// Effect of a term with coded coefficient `b` (see the module doc for the convention).
pub fn effect(term: &Term, b: f64) -> f64 {
    if term.is_square() {
        b
    } else {
        2.0 * b
    }
}

/// A term found significant, with its p-value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Significant {
    /// Term name (`C`, `A:B`, `A^2`).
    pub name: String,
    /// Its p-value.
    pub p_value: f64,
    /// 1 = smallest p.
    pub rank: usize,
}

/// Terms with p < α, ranked by p ascending (ties keep model order). Input: (name, p) pairs.
pub fn screen<'a>(
    terms: impl IntoIterator<Item = (&'a str, Option<f64>)>,
    alpha: f64,
) -> Vec<Significant> {
    let mut v: Vec<(String, f64)> = terms
        .into_iter()
        .filter_map(|(n, p)| p.filter(|&p| p < alpha).map(|p| (n.to_string(), p)))
        .collect();
    v.sort_by(|a, b| a.1.total_cmp(&b.1));
    v.into_iter()
        .enumerate()
        .map(|(i, (name, p_value))| Significant {
            name,
            p_value,
            rank: i + 1,
        })
        .collect()
}

/// Ranking of all terms by p-value (1 = most significant), in model order; `None` where p is
/// undefined. Table 4's "significance ranking" column.
pub fn significance_ranks(p_values: &[Option<f64>]) -> Vec<Option<usize>> {
    let mut idx: Vec<usize> = (0..p_values.len())
        .filter(|&i| p_values[i].is_some())
        .collect();
    idx.sort_by(|&a, &b| p_values[a].unwrap().total_cmp(&p_values[b].unwrap()));
    let mut out = vec![None; p_values.len()];
    for (r, i) in idx.into_iter().enumerate() {
        out[i] = Some(r + 1);
    }
    out
}
