//! The universal JKR curve (ISSUE 13): one table for every material pair and radius.
//!
//! In units of a₀ = (πγR*²/E*)^{1/3}, the JKR overlap δ(a) = a²/R* − √(4πγa/E*) becomes
//! X = δR*/a₀² = A² − 2√A with A = a/a₀ (since 4πγa₀/E* = 4a₀⁴/R*²). With S = √A:
//!
//! S⁴ − 2S = X,
//!
//! the quartic of [`super::jkr::largest_quartic_root`] with p = 2, q = X. Its stable (largest)
//! root S(X) exists for X ≥ X_f = −3·2^{−4/3}, the fold of the curve at S_f = 2^{−1/3}; the
//! JKR cut-off −δc lies just above it (X ≈ −1.186, S³ ≈ 0.566, see the module notes of
//! [`super::jkr`]). Near the fold S − S_f ∝ √(X − X_f), so the table is laid out in
//! u = √(X − X_f), in which S(u) is smooth: S_f + u/(√6 S_f) + O(u²) at the fold and ≈ √u far
//! from it. It holds S and dS/du at u = k h (h = 1/16, u ≤ 16, i.e. X ≤ 254.8: overlaps far
//! beyond any contact; larger X fall back to Newton's method from the safe start).
//!
//! A lookup is a square root, a cubic Hermite interpolation (error ≤ h⁴/384 · max|S''''|,
//! ≈ 1e-9 here) and one Newton step on S⁴ − 2S − X, which squares the error (the Newton
//! constant K = 6S²/(4S³ − 2) is ≤ 8 on the stable branch inside the cut-off): the result
//! agrees with the iterated solver to machine precision, with no branch on the history and no
//! warm start. The table is 4 KB and read-only; it is built once per process.

use std::sync::OnceLock;

/// Table spacing in u and its inverse.
pub(crate) const H: f64 = 1.0 / 16.0;
pub(crate) const INV_H: f64 = 16.0;
/// Intervals of the table: u ∈ [0, N h] = [0, 16].
pub(crate) const N: usize = 256;

/// The fold of S⁴ − 2S = X: S_f = 2^{−1/3}, X_f = S_f⁴ − 2S_f = −3·2^{−4/3}.
pub const S_FOLD: f64 = 0.793_700_525_984_099_8;
pub const X_FOLD: f64 = -1.190_550_788_976_149_7;

/// S(u) and dS/du at the nodes u = k h, k = 0 … N, interleaved for one cache line per lookup.
pub struct JkrCurve {
    nodes: Vec<[f64; 2]>,
}

/// There is one table per process: two handles are equal when they are the same table.
impl PartialEq for JkrCurve {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self, other)
    }
}

impl std::fmt::Debug for JkrCurve {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "JkrCurve({} nodes, h = {H})", self.nodes.len())
    }
}

impl JkrCurve {
    /// The process-wide table.
    pub fn get() -> &'static JkrCurve {
        static CURVE: OnceLock<JkrCurve> = OnceLock::new();
        CURVE.get_or_init(JkrCurve::build)
    }

    fn build() -> JkrCurve {
        let nodes = (0..=N)
            .map(|k| {
                if k == 0 {
                    // the fold: a double root, S = S_f, dS/du = 1/(√6 S_f)
                    return [S_FOLD, 1.0 / (6f64.sqrt() * S_FOLD)];
                }
                let u = k as f64 * H;
                let s = super::jkr::largest_quartic_root(2.0, X_FOLD + u * u);
                // dS/du = (dS/dX)(dX/du) = 2u / (4S³ − 2)
                [s, 2.0 * u / (4.0 * s * s * s - 2.0)]
            })
            .collect();
        JkrCurve { nodes }
    }

    /// The table's nodes: S and dS/du at u = k [`JkrCurve::SPACING`], k = 0 … 256 (for a
    /// backend that evaluates [`JkrCurve::root`] elsewhere, e.g. on a GPU).
    pub fn nodes(&self) -> &[[f64; 2]] {
        &self.nodes
    }

    /// The spacing h of the nodes in u = √(X − X_f).
    pub const SPACING: f64 = H;

    /// The largest root S of S⁴ − 2S = X for X ≥ X_f (below the fold, where no root exists,
    /// the value at the fold).
    #[inline]
    pub fn root(&self, x: f64) -> f64 {
        let u = (x - X_FOLD).max(0.0).sqrt();
        let t = u * INV_H;
        if t.is_nan() || t >= N as f64 {
            // far out (or NaN): the iterated solver
            return super::jkr::largest_quartic_root(2.0, x);
        }
        let k = t as usize;
        let f = t - k as f64;
        let (a, b) = (self.nodes[k], self.nodes[k + 1]);
        // cubic Hermite basis on [0, 1]
        let g = 1.0 - f;
        let h00 = (1.0 + 2.0 * f) * g * g;
        let h10 = f * g * g;
        let h01 = f * f * (3.0 - 2.0 * f);
        let h11 = f * f * (f - 1.0);
        let s = h00 * a[0] + h01 * b[0] + H * (h10 * a[1] + h11 * b[1]);
        // one Newton step on S⁴ − 2S − X (skipped at the fold itself, where the slope is 0)
        let s3 = s * s * s;
        let slope = 4.0 * s3 - 2.0;
        if slope > 0.0 {
            s - (s3 * s - 2.0 * s - x) / slope
        } else {
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fold_constants_are_those_of_the_curve() {
        let s = 0.5f64.cbrt();
        assert!((S_FOLD - s).abs() <= 1e-16);
        assert!((X_FOLD - (s.powi(4) - 2.0 * s)).abs() <= 4e-16);
        assert!((X_FOLD + 3.0 * 2f64.powf(-4.0 / 3.0)).abs() <= 4e-16);
    }

    #[test]
    fn the_table_reads_the_root_between_its_nodes_to_machine_precision() {
        // from the cut-off (X ≈ −1.186) to deep overlaps, and past the table's end
        let c = JkrCurve::get();
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = -1.186 + (i as f64 / 200_000.0).powi(2) * 300.0;
            let want = super::super::jkr::largest_quartic_root(2.0, x);
            worst = worst.max(((c.root(x) - want) / want).abs());
        }
        assert!(worst <= 1e-14, "worst relative error {worst:e}");
    }
}
