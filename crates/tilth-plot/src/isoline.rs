//! Isolines of a function sampled on a regular grid, by marching squares
//! (Lorensen & Cline 1987 in 2-D; W. E. Lorensen, *Marching Squares*, the 16-case table
//! below), with linear interpolation of the crossing along each cell edge and the saddle
//! cases (5, 10) resolved by the cell-centre average.

use std::collections::HashMap;

/// A function sampled on a regular nx × ny grid over x ∈ [x.0, x.1], y ∈ [y.0, y.1].
#[derive(Debug, Clone)]
pub struct Grid {
    /// x range (lo, hi), in the units of the chart's x axis.
    pub x: (f64, f64),
    /// y range (lo, hi), in the units of the chart's y axis.
    pub y: (f64, f64),
    /// Number of nodes along x (≥ 2).
    pub nx: usize,
    /// Number of nodes along y (≥ 2).
    pub ny: usize,
    /// Row-major node values: `values[j * nx + i]` = f(x_i, y_j).
    pub values: Vec<f64>,
}

impl Grid {
    /// Samples `f` at the nx × ny nodes (nx, ny ≥ 2) spanning the two ranges.
    pub fn sample(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        f: &dyn Fn(f64, f64) -> f64,
    ) -> Grid {
        assert!(nx >= 2 && ny >= 2, "a grid needs at least 2 × 2 nodes");
        let mut g = Grid {
            x,
            y,
            nx,
            ny,
            values: Vec::with_capacity(nx * ny),
        };
        for j in 0..ny {
            for i in 0..nx {
                let v = f(g.x_at(i), g.y_at(j));
                g.values.push(v);
            }
        }
        g
    }

    /// Node spacing along x.
    pub fn dx(&self) -> f64 {
        (self.x.1 - self.x.0) / (self.nx - 1) as f64
    }

    /// Node spacing along y.
    pub fn dy(&self) -> f64 {
        (self.y.1 - self.y.0) / (self.ny - 1) as f64
    }

    /// x of node column `i`.
    pub fn x_at(&self, i: usize) -> f64 {
        if i + 1 == self.nx {
            self.x.1
        } else {
            self.x.0 + i as f64 * self.dx()
        }
    }

    /// y of node row `j`.
    pub fn y_at(&self, j: usize) -> f64 {
        if j + 1 == self.ny {
            self.y.1
        } else {
            self.y.0 + j as f64 * self.dy()
        }
    }

    fn v(&self, i: usize, j: usize) -> f64 {
        self.values[j * self.nx + i]
    }

    /// Bilinear interpolation of the node values at (x, y) (clamped to the grid). On cell
    /// edges it equals the linear interpolation marching squares uses, so a fill coloured by
    /// this value agrees with the isolines.
    pub fn interpolate(&self, x: f64, y: f64) -> f64 {
        let s = ((x - self.x.0) / self.dx()).clamp(0.0, (self.nx - 1) as f64);
        let t = ((y - self.y.0) / self.dy()).clamp(0.0, (self.ny - 1) as f64);
        let i = (s as usize).min(self.nx - 2);
        let j = (t as usize).min(self.ny - 2);
        let (fs, ft) = (s - i as f64, t - j as f64);
        let bottom = self.v(i, j) * (1.0 - fs) + self.v(i + 1, j) * fs;
        let top = self.v(i, j + 1) * (1.0 - fs) + self.v(i + 1, j + 1) * fs;
        bottom * (1.0 - ft) + top * ft
    }

    /// (min, max) of the node values (NaN-free input assumed).
    pub fn min_max(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Number of horizontal edges (between (i, j) and (i + 1, j)).
    fn n_horizontal_edges(&self) -> usize {
        self.ny * (self.nx - 1)
    }

    /// Unique id of one of the four edges of cell (i, j): 0 bottom, 1 right, 2 top, 3 left.
    fn edge_id(&self, i: usize, j: usize, side: u8) -> usize {
        let h = |i: usize, j: usize| j * (self.nx - 1) + i;
        let v = |i: usize, j: usize| self.n_horizontal_edges() + j * self.nx + i;
        match side {
            0 => h(i, j),
            1 => v(i + 1, j),
            2 => h(i, j + 1),
            _ => v(i, j),
        }
    }

    /// Where `level` crosses edge `side` of cell (i, j), by linear interpolation.
    fn crossing(&self, i: usize, j: usize, side: u8, level: f64) -> (f64, f64) {
        let (a, b) = match side {
            0 => ((i, j), (i + 1, j)),
            1 => ((i + 1, j), (i + 1, j + 1)),
            2 => ((i, j + 1), (i + 1, j + 1)),
            _ => ((i, j), (i, j + 1)),
        };
        let (va, vb) = (self.v(a.0, a.1), self.v(b.0, b.1));
        let t = if vb != va {
            (level - va) / (vb - va)
        } else {
            0.5
        };
        let (xa, ya) = (self.x_at(a.0), self.y_at(a.1));
        let (xb, yb) = (self.x_at(b.0), self.y_at(b.1));
        (xa + t * (xb - xa), ya + t * (yb - ya))
    }
}

/// One straight piece of an isoline inside one grid cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end (x, y), on a cell edge.
    pub a: (f64, f64),
    /// Second end (x, y), on another edge of the same cell.
    pub b: (f64, f64),
    edges: (usize, usize),
}

/// Pairs of cell sides (0 bottom, 1 right, 2 top, 3 left) cut by the level, per case
/// (bit k set when corner k ≥ level; corners 0 = (i, j), 1 = (i+1, j), 2 = (i+1, j+1),
/// 3 = (i, j+1)). Saddles 5 and 10 are handled in [`segments`].
const CASES: [&[(u8, u8)]; 16] = [
    &[],
    &[(3, 0)],
    &[(0, 1)],
    &[(3, 1)],
    &[(1, 2)],
    &[], // saddle
    &[(0, 2)],
    &[(3, 2)],
    &[(2, 3)],
    &[(0, 2)],
    &[], // saddle
    &[(1, 2)],
    &[(1, 3)],
    &[(0, 1)],
    &[(3, 0)],
    &[],
];

/// All segments of the isoline f = `level` over the grid.
pub fn segments(grid: &Grid, level: f64) -> Vec<Segment> {
    let mut out = Vec::new();
    for j in 0..grid.ny - 1 {
        for i in 0..grid.nx - 1 {
            let c = [
                grid.v(i, j),
                grid.v(i + 1, j),
                grid.v(i + 1, j + 1),
                grid.v(i, j + 1),
            ];
            let case = c
                .iter()
                .enumerate()
                .fold(0usize, |acc, (k, &v)| acc | (usize::from(v >= level) << k));
            let centre_above = 0.25 * (c[0] + c[1] + c[2] + c[3]) >= level;
            let pairs: &[(u8, u8)] = match (case, centre_above) {
                // Corners 0 and 2 above: joined through an above centre, else cut off.
                (5, true) => &[(0, 1), (2, 3)],
                (5, false) => &[(3, 0), (1, 2)],
                // Corners 1 and 3 above.
                (10, true) => &[(3, 0), (1, 2)],
                (10, false) => &[(0, 1), (2, 3)],
                _ => CASES[case],
            };
            for &(s, t) in pairs {
                out.push(Segment {
                    a: grid.crossing(i, j, s, level),
                    b: grid.crossing(i, j, t, level),
                    edges: (grid.edge_id(i, j, s), grid.edge_id(i, j, t)),
                });
            }
        }
    }
    out
}

/// A connected isoline: a polyline through the grid, closed when it returns to its start.
#[derive(Debug, Clone, PartialEq)]
pub struct Isoline {
    /// The level f = `level`.
    pub level: f64,
    /// The vertices (x, y) in order; for a closed line the first is repeated at the end.
    pub points: Vec<(f64, f64)>,
    /// Whether the line is a closed loop (else both ends lie on the grid boundary).
    pub closed: bool,
}

impl Isoline {
    /// Length of the polyline (units of x and y; assumes both share a unit or the caller
    /// has scaled them).
    pub fn length(&self) -> f64 {
        self.points
            .windows(2)
            .map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt())
            .sum()
    }
}

/// The isolines f = `level`, with segments joined into polylines through their shared
/// cell edges (each crossing point is computed once per edge, so the joints are exact).
pub fn isolines(grid: &Grid, level: f64) -> Vec<Isoline> {
    let segs = segments(grid, level);
    // Edge id → the (at most two) segments ending on it.
    let mut on_edge: HashMap<usize, Vec<usize>> = HashMap::with_capacity(segs.len() * 2);
    for (k, s) in segs.iter().enumerate() {
        on_edge.entry(s.edges.0).or_default().push(k);
        on_edge.entry(s.edges.1).or_default().push(k);
    }
    let mut used = vec![false; segs.len()];
    let mut lines = Vec::new();
    // Open lines first (starting at a boundary end: an edge with one segment), then loops.
    let starts: Vec<(usize, usize)> = segs
        .iter()
        .enumerate()
        .flat_map(|(k, s)| [(k, s.edges.0), (k, s.edges.1)])
        .filter(|(_, e)| on_edge[e].len() == 1)
        .chain((0..segs.len()).map(|k| (k, segs[k].edges.0)))
        .collect();
    for (first, start_edge) in starts {
        if used[first] {
            continue;
        }
        let mut points = Vec::new();
        let (mut k, mut entry) = (first, start_edge);
        loop {
            used[k] = true;
            let s = &segs[k];
            let (p_in, p_out, exit) = if s.edges.0 == entry {
                (s.a, s.b, s.edges.1)
            } else {
                (s.b, s.a, s.edges.0)
            };
            if points.is_empty() {
                points.push(p_in);
            }
            points.push(p_out);
            match on_edge[&exit].iter().find(|&&n| !used[n]) {
                Some(&n) => {
                    k = n;
                    entry = exit;
                }
                None => break,
            }
        }
        let closed = points.len() > 2 && on_edge[&start_edge].len() == 2 && {
            let (p, q) = (points[0], points[points.len() - 1]);
            p == q
        };
        lines.push(Isoline {
            level,
            points,
            closed,
        });
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paraboloid(n: usize) -> Grid {
        Grid::sample((-1.0, 1.0), (-1.0, 1.0), n, n, &|x, y| x * x + y * y)
    }

    #[test]
    fn circle_isoline_lies_on_the_circle() {
        let n = 41;
        let g = paraboloid(n);
        let h = g.dx(); // 0.05
        for r in [0.3, 0.55, 0.8] {
            let segs = segments(&g, r * r);
            let mut max_err: f64 = 0.0;
            for s in &segs {
                for p in [s.a, s.b] {
                    let d = (p.0 * p.0 + p.1 * p.1).sqrt();
                    max_err = max_err.max((d - r).abs());
                }
            }
            // Linear interpolation of x² along an edge errs by at most h²/4 in f, i.e.
            // h²/(8 r) in radius to first order (5 % slack for the second): well inside the
            // grid resolution h. Measured: 1.031e-3 at r = 0.3 (bound 1.042e-3), h = 0.05.
            assert!(
                max_err < 1.05 * h * h / (8.0 * r),
                "r = {r}: max error {max_err}"
            );
            assert!(max_err < h);
            // A circle of perimeter L crosses between L/(√2 h) cells (diagonal steps) and
            // 4L/(π h) + 4 cells (mean |cos| + |sin| per unit length, plus the ends).
            let l = 2.0 * std::f64::consts::PI * r;
            let count = segs.len() as f64;
            assert!(
                count >= l / (std::f64::consts::SQRT_2 * h)
                    && count <= 4.0 * l / (std::f64::consts::PI * h) + 4.0,
                "r = {r}: {count} segments"
            );
            // Joined: exactly one closed loop, whose length is the perimeter to 1 %
            // (the inscribed polygon is shorter by O(h²/r²)).
            let lines = isolines(&g, r * r);
            assert_eq!(lines.len(), 1, "r = {r}");
            assert!(lines[0].closed);
            assert_eq!(lines[0].points.len(), segs.len() + 1);
            let rel = (lines[0].length() - l).abs() / l;
            assert!(rel < 0.01, "r = {r}: perimeter error {rel}");
        }
    }

    #[test]
    fn linear_function_gives_straight_isolines() {
        let (a, b) = (0.7, -1.3);
        let g = Grid::sample((0.0, 2.0), (0.0, 1.0), 23, 17, &|x, y| a * x + b * y);
        for c in [-0.9, -0.2, 0.0, 0.35, 0.8, 1.2] {
            let lines = isolines(&g, c);
            assert_eq!(lines.len(), 1, "level {c}");
            let line = &lines[0];
            assert!(
                !line.closed,
                "a straight line across the box ends on its boundary"
            );
            // Linear interpolation is exact for a linear function: every vertex is on the
            // line a x + b y = c.
            for p in &line.points {
                assert!((a * p.0 + b * p.1 - c).abs() < 1e-12, "level {c}: {p:?}");
            }
            // Both ends on the boundary of the box.
            for p in [line.points[0], line.points[line.points.len() - 1]] {
                let on_edge = p.0.abs() < 1e-12
                    || (p.0 - 2.0).abs() < 1e-12
                    || p.1.abs() < 1e-12
                    || (p.1 - 1.0).abs() < 1e-12;
                assert!(on_edge, "level {c}: end {p:?} not on the boundary");
            }
        }
        // A level outside the range of f has no isoline.
        assert!(segments(&g, 5.0).is_empty());
    }

    #[test]
    fn saddle_gives_two_lines_per_level() {
        // f = x y on [-1, 1]²: the level 0.25 is two hyperbola branches, each open.
        let g = Grid::sample((-1.0, 1.0), (-1.0, 1.0), 30, 30, &|x, y| x * y);
        let lines = isolines(&g, 0.25);
        assert_eq!(lines.len(), 2);
        for l in &lines {
            assert!(!l.closed);
            for p in &l.points {
                // Along an edge one coordinate is fixed, so x·y is exactly linear there.
                assert!((p.0 * p.1 - 0.25).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bilinear_interpolation_reproduces_nodes_and_bilinear_functions() {
        let f = |x: f64, y: f64| 1.0 + 2.0 * x - 3.0 * y + 0.5 * x * y;
        let g = Grid::sample((-2.0, 1.0), (0.0, 4.0), 7, 9, &f);
        for &(x, y) in &[(-2.0, 0.0), (1.0, 4.0), (-0.3, 2.7), (0.99, 0.01)] {
            assert!((g.interpolate(x, y) - f(x, y)).abs() < 1e-12);
        }
    }
}
