//! Solving a fitted model for a goal inside the design region (Design-Expert's numerical
//! optimisation): many seeded starts, each minimised by projected gradient descent with an
//! Armijo back-tracking line search on the box (Nocedal & Wright, *Numerical Optimization*,
//! §16.7 gradient projection); a target is then polished by projected Newton steps on the
//! scalar equation ŷ(x) = T. Goals are scored by Derringer & Suich (1980, *J. Quality Technology*
//! 12, 214–219) desirability with weight 1, the bounds L, U being the model's reachable
//! minimum and maximum over the region.

use crate::error::{DoeError, Result};
use crate::fit::FittedModel;
use crate::interval::PredictionInterval;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::str::FromStr;

/// What the response should do.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "goal", rename_all = "lowercase")]
pub enum Goal {
    /// Hit the value (response units).
    Target {
        /// The target value.
        value: f64,
    },
    /// As small as possible.
    Minimize,
    /// As large as possible.
    Maximize,
    /// Anywhere in [low, high].
    Range {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
}

impl FromStr for Goal {
    type Err = DoeError;
    /// `min`, `max`, `target:V`, `range:LO:HI`.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            DoeError::invalid(
                "goal",
                s,
                "one of min, max, target:VALUE, range:LOW:HIGH (finite numbers, LOW ≤ HIGH)",
            )
        };
        let num = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        let parts: Vec<&str> = s.split(':').collect();
        match parts.as_slice() {
            ["min" | "minimize" | "minimise"] => Ok(Goal::Minimize),
            ["max" | "maximize" | "maximise"] => Ok(Goal::Maximize),
            ["target", v] => Ok(Goal::Target {
                value: num(v).ok_or_else(bad)?,
            }),
            ["range", lo, hi] => {
                let (low, high) = (num(lo).ok_or_else(bad)?, num(hi).ok_or_else(bad)?);
                if low > high {
                    return Err(bad());
                }
                Ok(Goal::Range { low, high })
            }
            _ => Err(bad()),
        }
    }
}

/// Derringer–Suich desirability d ∈ [0, 1] of response `y` for `goal`, with `lo`/`hi` the
/// smallest / largest achievable response (weight 1: linear ramps).
pub fn desirability(goal: Goal, y: f64, lo: f64, hi: f64) -> f64 {
    let ramp = |num: f64, den: f64| {
        if den <= 0.0 {
            1.0
        } else {
            (num / den).clamp(0.0, 1.0)
        }
    };
    match goal {
        Goal::Maximize => ramp(y - lo, hi - lo),
        Goal::Minimize => ramp(hi - y, hi - lo),
        Goal::Target { value } => {
            if y <= value {
                ramp(y - lo, value - lo)
            } else {
                ramp(hi - y, hi - value)
            }
        }
        Goal::Range { low, high } => {
            if (low..=high).contains(&y) {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// Search settings.
#[derive(Debug, Clone)]
pub struct OptimizeOptions {
    /// How many distinct solutions to return at most.
    pub solutions: usize,
    /// Number of seeded random starts.
    pub starts: usize,
    /// Seed of the start points (ChaCha8).
    pub seed: u64,
    /// Lower corner of the search box, coded units (default −1 for every factor).
    pub lower: Vec<f64>,
    /// Upper corner, coded units (default +1).
    pub upper: Vec<f64>,
    /// Two solutions closer than this (Euclidean, coded units) count as one.
    pub min_distance: f64,
    /// Number m of confirmation runs whose mean each solution's prediction interval covers.
    pub confirmation_runs: usize,
    /// α of the solutions' intervals (0.05: 95 %).
    pub interval_alpha: f64,
}

impl OptimizeOptions {
    /// Defaults for k factors: 5 solutions, 200 starts, seed 1, box [−1, 1]ᵏ, distance 0.1,
    /// 95 % intervals for one confirmation run.
    pub fn new(k: usize) -> Self {
        OptimizeOptions {
            solutions: 5,
            starts: 200,
            seed: 1,
            lower: vec![-1.0; k],
            upper: vec![1.0; k],
            min_distance: 0.1,
            confirmation_runs: 1,
            interval_alpha: 0.05,
        }
    }
}

/// One solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Solution {
    /// Factor settings, coded units.
    pub coded: Vec<f64>,
    /// Factor settings, actual units (when ranges are known).
    pub actual: Option<Vec<f64>>,
    /// Predicted response there.
    pub predicted: f64,
    /// Derringer desirability of the prediction.
    pub desirability: f64,
    /// Confidence interval of the mean and prediction interval of the mean of
    /// [`OptimizeOptions::confirmation_runs`] confirmation runs there
    /// ([`FittedModel::interval_coded`]).
    pub interval: Option<PredictionInterval>,
}

/// The answer of [`optimize`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Optimization {
    /// Factor names (order of `coded` / `actual`).
    pub factors: Vec<String>,
    /// The goal.
    pub goal: Goal,
    /// Smallest predicted response over the box.
    pub reachable_min: f64,
    /// Largest predicted response over the box.
    pub reachable_max: f64,
    /// Where the minimum is, coded.
    pub argmin_coded: Vec<f64>,
    /// Where the maximum is, coded.
    pub argmax_coded: Vec<f64>,
    /// Distinct solutions, best first (for target / range goals, closest to the centre first).
    pub solutions: Vec<Solution>,
    /// How many distinct points of the solution set the starts found (the pool the solutions
    /// were picked from, farthest point first, for target and range goals).
    pub found: usize,
    /// Smallest distance between two solutions, coded units (None for fewer than 2).
    pub min_spacing: Option<f64>,
}

/// Where a point lies relative to the level set ŷ = T ([`locate`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelSetLocation {
    /// The point, coded units.
    pub coded: Vec<f64>,
    /// ŷ there.
    pub predicted: f64,
    /// The point of the level set reached from it by minimal-norm Newton steps on ŷ(x) = T,
    /// projected on the box: to first order the nearest point of the level set (None when the
    /// steps do not reach it, e.g. T out of reach).
    pub nearest: Option<Vec<f64>>,
    /// Distance to `nearest`, coded units.
    pub distance: Option<f64>,
}

/// Locate coded point `x` relative to the level set ŷ = `target` inside the box [lo, hi]
/// (see [`LevelSetLocation`]).
pub fn locate(m: &FittedModel, x: &[f64], target: f64, lo: &[f64], hi: &[f64]) -> LevelSetLocation {
    let k = x.len();
    let mut p: Vec<f64> = (0..k).map(|i| x[i].clamp(lo[i], hi[i])).collect();
    let mut grad = vec![0.0; k];
    let tol = 1e-10 * (1.0 + target.abs());
    let mut reached = false;
    for _ in 0..200 {
        let r = m.predict_coded(&p) - target;
        if r.abs() < tol {
            reached = true;
            break;
        }
        m.gradient_coded(&p, &mut grad);
        // Only the free coordinates (not pinned at a bound the step pushes past) move.
        for i in 0..k {
            let step = -r * grad[i];
            if (p[i] <= lo[i] && step < 0.0) || (p[i] >= hi[i] && step > 0.0) {
                grad[i] = 0.0;
            }
        }
        let g2: f64 = grad.iter().map(|v| v * v).sum();
        if g2 == 0.0 {
            break;
        }
        for i in 0..k {
            p[i] = (p[i] - r * grad[i] / g2).clamp(lo[i], hi[i]);
        }
    }
    let predicted = m.predict_coded(x);
    let (nearest, distance) = if reached {
        let d = dist(x, &p);
        (Some(p), Some(d))
    } else {
        (None, None)
    };
    LevelSetLocation {
        coded: x.to_vec(),
        predicted,
        nearest,
        distance,
    }
}

/// Smallest pairwise distance among `points` (None for fewer than 2).
pub fn min_spacing(points: &[Vec<f64>]) -> Option<f64> {
    let mut best: Option<f64> = None;
    for (i, a) in points.iter().enumerate() {
        for b in &points[..i] {
            let d = dist(a, b);
            best = Some(best.map_or(d, |x: f64| x.min(d)));
        }
    }
    best
}

/// Projected-gradient minimisation of `f` (value and gradient) on the box [lo, hi] from `x`.
/// Returns the final value. Stops when a step moves less than 1e−13 or after 2000 iterations.
fn minimize_box(
    f: &dyn Fn(&[f64], &mut [f64]) -> f64,
    x: &mut [f64],
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    let k = x.len();
    let mut g = vec![0.0; k];
    let mut g_new = vec![0.0; k];
    let mut trial = vec![0.0; k];
    let mut fx = f(x, &mut g);
    let mut step = 1.0;
    for _ in 0..2000 {
        let mut accepted = false;
        let mut t = step * 2.0;
        while t > 1e-18 {
            for i in 0..k {
                trial[i] = (x[i] - t * g[i]).clamp(lo[i], hi[i]);
            }
            let decrease: f64 = (0..k).map(|i| g[i] * (x[i] - trial[i])).sum();
            let ft = f(&trial, &mut g_new);
            if ft <= fx - 1e-4 * decrease && decrease > 0.0 {
                accepted = true;
                step = t;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            break;
        }
        let moved = (0..k).map(|i| (trial[i] - x[i]).abs()).fold(0.0, f64::max);
        x.copy_from_slice(&trial);
        fx = f(x, &mut g);
        if moved < 1e-13 {
            break;
        }
    }
    fx
}

fn random_point(rng: &mut ChaCha8Rng, lo: &[f64], hi: &[f64]) -> Vec<f64> {
    lo.iter()
        .zip(hi)
        .map(|(&a, &b)| rng.gen_range(a..=b))
        .collect()
}

/// Start points: the centre, every vertex (k ≤ 10), and `n` seeded random points.
fn start_points(n: usize, seed: u64, lo: &[f64], hi: &[f64]) -> Vec<Vec<f64>> {
    let k = lo.len();
    let mut pts = vec![lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect()];
    if k <= 10 {
        for v in 0..(1usize << k) {
            pts.push(
                (0..k)
                    .map(|i| if v >> i & 1 == 1 { hi[i] } else { lo[i] })
                    .collect(),
            );
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    pts.extend((0..n).map(|_| random_point(&mut rng, lo, hi)));
    pts
}

/// Smallest and largest prediction over the box and where they are: (min, argmin, max, argmax).
pub fn reachable_range(m: &FittedModel, opts: &OptimizeOptions) -> (f64, Vec<f64>, f64, Vec<f64>) {
    let lo = &opts.lower;
    let hi = &opts.upper;
    let fmin = |x: &[f64], g: &mut [f64]| {
        m.gradient_coded(x, g);
        m.predict_coded(x)
    };
    let fmax = |x: &[f64], g: &mut [f64]| {
        m.gradient_coded(x, g);
        g.iter_mut().for_each(|v| *v = -*v);
        -m.predict_coded(x)
    };
    let (mut best_lo, mut best_hi) = ((f64::INFINITY, vec![]), (f64::NEG_INFINITY, vec![]));
    for s in start_points(opts.starts.min(50), opts.seed ^ 0x5eed, lo, hi) {
        let mut x = s.clone();
        let v = minimize_box(&fmin, &mut x, lo, hi);
        if v < best_lo.0 {
            best_lo = (v, x);
        }
        let mut x = s;
        let v = -minimize_box(&fmax, &mut x, lo, hi);
        if v > best_hi.0 {
            best_hi = (v, x);
        }
    }
    (best_lo.0, best_lo.1, best_hi.0, best_hi.1)
}

/// First-order distance, in coded units, from coded point `x` to the level set ŷ = `target`:
/// |ŷ(x) − T| / |∇ŷ(x)|.
pub fn level_set_distance(m: &FittedModel, x: &[f64], target: f64) -> f64 {
    let mut g = vec![0.0; x.len()];
    m.gradient_coded(x, &mut g);
    let gn = g.iter().map(|v| v * v).sum::<f64>().sqrt();
    (m.predict_coded(x) - target).abs() / gn
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Solve the fitted model for `goal` inside the box of `opts`. A target (or range) outside
/// the reachable range is an [`DoeError::Unreachable`] naming that range.
pub fn optimize(m: &FittedModel, goal: Goal, opts: &OptimizeOptions) -> Result<Optimization> {
    let k = m.spec.n_factors();
    if opts.lower.len() != k || opts.upper.len() != k {
        return Err(DoeError::invalid(
            "bounds",
            opts.lower.len(),
            format!("one bound per factor ({k})"),
        ));
    }
    if opts
        .lower
        .iter()
        .zip(&opts.upper)
        .any(|(a, b)| a.partial_cmp(b) != Some(std::cmp::Ordering::Less))
    {
        return Err(DoeError::invalid(
            "bounds",
            "lower ≥ upper",
            "lower < upper for every factor",
        ));
    }
    if opts.solutions == 0 || opts.starts == 0 {
        return Err(DoeError::invalid(
            "solutions / starts",
            format!("{} / {}", opts.solutions, opts.starts),
            "at least 1",
        ));
    }
    let (ymin, xmin, ymax, xmax) = reachable_range(m, opts);
    let eps = 1e-9 * (1.0 + (ymax - ymin).abs());
    match goal {
        Goal::Target { value } if value < ymin - eps || value > ymax + eps => {
            return Err(DoeError::Unreachable {
                target: value,
                min: ymin,
                max: ymax,
            })
        }
        Goal::Range { low, high } if high < ymin - eps || low > ymax + eps => {
            return Err(DoeError::Unreachable {
                target: if high < ymin { high } else { low },
                min: ymin,
                max: ymax,
            })
        }
        _ => {}
    }
    let (lo, hi) = (&opts.lower, &opts.upper);
    let objective = |x: &[f64], g: &mut [f64]| -> f64 {
        m.gradient_coded(x, g);
        let y = m.predict_coded(x);
        let (r, sign) = match goal {
            Goal::Target { value } => (y - value, 2.0),
            Goal::Range { low, high } => (y - y.clamp(low, high), 2.0),
            Goal::Minimize => (y, 1.0),
            Goal::Maximize => (-y, -1.0),
        };
        if sign == 2.0 {
            g.iter_mut().for_each(|v| *v *= 2.0 * r);
            r * r
        } else {
            g.iter_mut().for_each(|v| *v *= sign);
            r
        }
    };
    let mut candidates: Vec<Vec<f64>> = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut grad = vec![0.0; k];
    for _ in 0..opts.starts {
        let mut x = random_point(&mut rng, lo, hi);
        minimize_box(&objective, &mut x, lo, hi);
        if let Goal::Target { value } = goal {
            // Projected Newton on ŷ(x) = T: x ← P(x − r∇ŷ/|∇ŷ|²).
            for _ in 0..60 {
                let r = m.predict_coded(&x) - value;
                if r.abs() < 1e-13 * (1.0 + value.abs()) {
                    break;
                }
                m.gradient_coded(&x, &mut grad);
                let g2: f64 = grad.iter().map(|v| v * v).sum();
                if g2 == 0.0 {
                    break;
                }
                for i in 0..k {
                    x[i] = (x[i] - r * grad[i] / g2).clamp(lo[i], hi[i]);
                }
            }
        }
        let y = m.predict_coded(&x);
        let ok = match goal {
            Goal::Target { value } => (y - value).abs() <= 1e-9 * (1.0 + value.abs()),
            Goal::Range { low, high } => y >= low - 1e-12 && y <= high + 1e-12,
            _ => true,
        };
        if ok && candidates.iter().all(|c| dist(c, &x) >= opts.min_distance) {
            candidates.push(x);
        }
    }
    // Choose the solutions: best desirability first; among equals (targets, ranges) start with
    // the candidate nearest the centre, then add the one farthest from those chosen (maximin),
    // so the solutions spread over the whole level set.
    let centre: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
    let score = |x: &[f64]| desirability(goal, m.predict_coded(x), ymin, ymax);
    let best = candidates.iter().map(|c| score(c)).fold(0.0, f64::max);
    let mut pool: Vec<Vec<f64>> = match goal {
        Goal::Minimize | Goal::Maximize => {
            candidates.sort_by(|a, b| score(b).total_cmp(&score(a)));
            candidates
        }
        _ => candidates
            .into_iter()
            .filter(|c| score(c) >= best - 1e-9)
            .collect(),
    };
    let found = pool.len();
    let mut chosen: Vec<Vec<f64>> = Vec::new();
    if matches!(goal, Goal::Minimize | Goal::Maximize) {
        chosen = pool.into_iter().take(opts.solutions).collect();
    } else {
        while chosen.len() < opts.solutions && !pool.is_empty() {
            let idx = if chosen.is_empty() {
                (0..pool.len())
                    .min_by(|&a, &b| dist(&pool[a], &centre).total_cmp(&dist(&pool[b], &centre)))
                    .unwrap()
            } else {
                (0..pool.len())
                    .max_by(|&a, &b| {
                        let da = chosen
                            .iter()
                            .map(|c| dist(c, &pool[a]))
                            .fold(f64::INFINITY, f64::min);
                        let db = chosen
                            .iter()
                            .map(|c| dist(c, &pool[b]))
                            .fold(f64::INFINITY, f64::min);
                        da.total_cmp(&db)
                    })
                    .unwrap()
            };
            chosen.push(pool.swap_remove(idx));
        }
        chosen.sort_by(|a, b| dist(a, &centre).total_cmp(&dist(b, &centre)));
    }
    let spacing = min_spacing(&chosen);
    let solutions = chosen
        .into_iter()
        .map(|x| {
            let y = m.predict_coded(&x);
            Solution {
                actual: m
                    .ranges
                    .as_ref()
                    .map(|r| r.iter().zip(&x).map(|(f, &c)| f.to_actual(c)).collect()),
                predicted: y,
                desirability: desirability(goal, y, ymin, ymax),
                interval: m
                    .interval_coded(&x, opts.confirmation_runs, opts.interval_alpha)
                    .ok(),
                coded: x,
            }
        })
        .collect();
    Ok(Optimization {
        factors: m.spec.factors.clone(),
        goal,
        reachable_min: ymin,
        reachable_max: ymax,
        argmin_coded: xmin,
        argmax_coded: xmax,
        solutions,
        found,
        min_spacing: spacing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelKind, ModelSpec};

    /// y = 1 + A + 2B − A² on a 3×3 grid, fitted exactly.
    fn model() -> FittedModel {
        let f = vec!["A".to_string(), "B".to_string()];
        let spec = ModelSpec::new(ModelKind::Quadratic, &f).unwrap();
        let truth = [1.0, 1.0, 2.0, 0.0, -1.0, 0.0];
        let mut pts = Vec::new();
        let mut y = Vec::new();
        for a in [-1.0, 0.0, 1.0] {
            for b in [-1.0, 0.0, 1.0] {
                pts.extend([a, b]);
                y.push(spec.predict(&truth, &[a, b]) + 0.01 * (a * b + a * a * b));
            }
        }
        FittedModel::fit(spec, pts, y).unwrap()
    }

    #[test]
    fn extremes_of_a_known_surface() {
        // Exact surface y = 1 + A + 2B − A² (+ small ab terms fitted away): on the box the
        // maximum is at A = 0.5 (∂y/∂A = 1 − 2A = 0), B = 1: y = 3.25; min at A = −1, B = −1: −3.
        let m = model();
        let (lo, _, hi, xhi) = reachable_range(&m, &OptimizeOptions::new(2));
        let exact_hi = m.predict_coded(&xhi);
        assert!((hi - exact_hi).abs() < 1e-12);
        // The fit is close to the exact surface: bounds within 0.02 of the analytic ones.
        assert!((hi - 3.25).abs() < 0.02, "{hi}");
        assert!((lo + 3.0).abs() < 0.02, "{lo}");
        assert!((xhi[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn target_solutions_hit_the_target_and_are_distinct() {
        let m = model();
        let mut o = OptimizeOptions::new(2);
        o.solutions = 6;
        let r = optimize(&m, Goal::Target { value: 1.5 }, &o).unwrap();
        assert_eq!(r.solutions.len(), 6);
        for (i, s) in r.solutions.iter().enumerate() {
            assert!((s.predicted - 1.5).abs() < 1e-9);
            assert!(s.coded.iter().all(|c| c.abs() <= 1.0));
            assert!((s.desirability - 1.0).abs() < 1e-6);
            for t in &r.solutions[..i] {
                assert!(dist(&s.coded, &t.coded) >= 0.1);
            }
        }
        // Deterministic by seed.
        assert_eq!(r, optimize(&m, Goal::Target { value: 1.5 }, &o).unwrap());
    }

    #[test]
    fn unreachable_target_names_the_range() {
        let m = model();
        let e = optimize(&m, Goal::Target { value: 10.0 }, &OptimizeOptions::new(2)).unwrap_err();
        match e {
            DoeError::Unreachable { min, max, .. } => {
                assert!(min < -2.9 && max > 3.2);
            }
            other => panic!("{other:?}"),
        }
        assert!(optimize(
            &m,
            Goal::Range {
                low: 5.0,
                high: 6.0
            },
            &OptimizeOptions::new(2)
        )
        .is_err());
    }

    #[test]
    fn maximise_finds_the_top_and_desirability_is_one_there() {
        let m = model();
        let r = optimize(&m, Goal::Maximize, &OptimizeOptions::new(2)).unwrap();
        let s = &r.solutions[0];
        assert!((s.predicted - r.reachable_max).abs() < 1e-9);
        assert!((s.desirability - 1.0).abs() < 1e-9);
        let r = optimize(
            &m,
            Goal::Range {
                low: 0.0,
                high: 0.5,
            },
            &OptimizeOptions::new(2),
        )
        .unwrap();
        assert!(r
            .solutions
            .iter()
            .all(|s| (0.0..=0.5).contains(&s.predicted)));
        assert!(r.solutions.len() > 1);
    }

    #[test]
    fn goal_parsing() {
        assert_eq!("min".parse::<Goal>().unwrap(), Goal::Minimize);
        assert_eq!(
            "range:1:2".parse::<Goal>().unwrap(),
            Goal::Range {
                low: 1.0,
                high: 2.0
            }
        );
        assert!("range:2:1".parse::<Goal>().is_err());
        assert!("best".parse::<Goal>().is_err());
        // Derringer ramps.
        assert_eq!(desirability(Goal::Maximize, 1.5, 1.0, 2.0), 0.5);
        assert_eq!(
            desirability(Goal::Target { value: 2.0 }, 1.5, 1.0, 3.0),
            0.5
        );
        assert_eq!(
            desirability(Goal::Target { value: 2.0 }, 2.5, 1.0, 3.0),
            0.5
        );
    }
}
