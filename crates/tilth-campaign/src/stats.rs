//! Every call into the DOE library `tilth-doe` lives here, so that a change of its API is
//! adapted in one place. Conventions are Design-Expert's (see `tilth_doe`'s crate docs):
//! coded = (x − mid)/half-range, effect = 2b, partial sums of squares, Plackett-Burman error
//! from the dummy columns.

use crate::config::SurfaceSpec;
use crate::error::{CampaignError, Result};
use statrs::distribution::{ContinuousCDF, StudentsT};
use tilth_doe::design::{box_behnken, central_composite, plackett_burman, CcdType};
use tilth_doe::{
    Analysis, Design, Factor, FittedModel, Goal, ModelKind, ModelSpec, Optimization,
    OptimizeOptions,
};

pub use tilth_doe::DoeError;

/// The actual value of every campaign factor in run `i` of `design`: a factor the design does
/// not vary sits at the middle of its range.
pub fn run_values(factors: &[crate::config::FactorSpec], design: &Design, i: usize) -> Vec<f64> {
    factors
        .iter()
        .map(
            |f| match design.factors.iter().position(|d| d.name == f.name) {
                Some(j) => design.actual(i, j),
                None => 0.5 * (f.low + f.high),
            },
        )
        .collect()
}

/// The Plackett-Burman screening design of `factors` in `runs` runs (standard order; paper
/// Table 3 is this design for the 8 factors of Table 2 in 12 runs, dummies I, J, K).
pub fn screening_design(factors: &[Factor], runs: usize) -> Result<Design> {
    plackett_burman(factors, runs).map_err(CampaignError::doe("screening design"))
}

/// Fewest and most factors the response-surface design takes.
pub fn surface_factor_limits(spec: &SurfaceSpec) -> (usize, usize) {
    match spec.design.as_str() {
        "box-behnken" => (3, 7),
        _ => (2, 10),
    }
}

/// The response-surface design (Box-Behnken or central composite) on `factors`.
pub fn surface_design(factors: &[Factor], spec: &SurfaceSpec) -> Result<Design> {
    let d = match spec.design.as_str() {
        "box-behnken" => box_behnken(factors, spec.center_points),
        _ => {
            let kind: CcdType = spec
                .ccd_type
                .parse()
                .map_err(CampaignError::doe("response_surface.ccd_type"))?;
            central_composite(factors, kind, spec.center_points, &[])
        }
    };
    d.map_err(CampaignError::doe("response-surface design"))
}

/// Number of runs of the response-surface design for `k` factors (None when the design does
/// not take k factors).
pub fn surface_runs(k: usize, spec: &SurfaceSpec) -> Option<usize> {
    let f: Vec<Factor> = (0..k)
        .map(|j| Factor {
            name: format!("X{}", j + 1),
            low: -1.0,
            high: 1.0,
        })
        .collect();
    surface_design(&f, spec).ok().map(|d| d.n_runs())
}

/// The coded levels of the first `k` columns of `design` (its real factors), row-major n × k.
pub fn real_columns(design: &Design) -> Vec<f64> {
    let k = design.factors.len();
    (0..design.n_runs())
        .flat_map(|i| design.row(i)[..k].to_vec())
        .collect()
}

/// Least-squares fit of a `kind` model of `factors` to coded points (n × k) and responses `y`,
/// with the ANOVA at significance level `alpha`. A Plackett-Burman fit with the linear model of
/// the real factors leaves the dummy columns in the residual: that is the screening error.
pub fn fit(
    factors: &[Factor],
    points: Vec<f64>,
    y: Vec<f64>,
    kind: ModelKind,
    response: &str,
    alpha: f64,
    context: &str,
) -> Result<(FittedModel, Analysis)> {
    let names: Vec<String> = factors.iter().map(|f| f.name.clone()).collect();
    let spec = ModelSpec::new(kind, &names).map_err(CampaignError::doe(context))?;
    let m = FittedModel::fit(spec, points, y)
        .and_then(|m| m.with_ranges(factors))
        .map_err(CampaignError::doe(context))?;
    let a = Analysis::new(&m, response, alpha).map_err(CampaignError::doe(context))?;
    Ok((m, a))
}

/// The campaign's optimiser settings: up to `n` solutions from 200 seeded starts in the box.
fn search_options(m: &FittedModel, n: usize, seed: u64) -> OptimizeOptions {
    let mut opts = OptimizeOptions::new(m.spec.n_factors());
    opts.solutions = n;
    opts.seed = seed;
    opts.starts = 200;
    opts
}

/// Solutions of ŷ(x) = `target` inside the coded box [−1, 1]ᵏ: up to `n` distinct ones from
/// seeded starts, picked farthest point first over the solution set and listed nearest the
/// centre first (Design-Expert's numerical optimisation), each with the model's intervals for
/// the mean of `confirmation_runs` runs at level `confidence`.
pub fn solve_target(
    m: &FittedModel,
    target: f64,
    n: usize,
    seed: u64,
    confirmation_runs: usize,
    confidence: f64,
) -> Result<Optimization> {
    let mut opts = search_options(m, n, seed);
    opts.min_distance = 0.1;
    opts.confirmation_runs = confirmation_runs.max(1);
    opts.interval_alpha = 1.0 - confidence;
    tilth_doe::optimize(m, Goal::Target { value: target }, &opts).map_err(CampaignError::doe(
        "solving the response surface for the target",
    ))
}

/// The point of the coded box [−1, 1]ᵏ where ŷ is nearest an unreachable `target`: the
/// maximum when the target lies above the reachable range, else the minimum (Design-Expert
/// answers a target it cannot reach with the most desirable point, the bound nearest it).
pub fn nearest_to_target(
    m: &FittedModel,
    target: f64,
    reachable: (f64, f64),
    seed: u64,
) -> Result<Optimization> {
    let opts = search_options(m, 1, seed);
    let goal = if target > reachable.1 {
        Goal::Maximize
    } else {
        Goal::Minimize
    };
    tilth_doe::optimize(m, goal, &opts).map_err(CampaignError::doe(
        "finding the reachable point nearest the target",
    ))
}

/// Two-sided critical t value t(1 − α/2, df): the t-value limit of a Pareto chart of effects
/// (Montgomery, *Design and Analysis of Experiments*, §6.5).
pub fn t_critical(alpha: f64, df: usize) -> Option<f64> {
    if df == 0 {
        return None;
    }
    let t = StudentsT::new(0.0, 1.0, df as f64).ok()?;
    Some(t.inverse_cdf(1.0 - alpha / 2.0))
}

/// `DoeError::Unreachable` bounds, when that is the error.
pub fn unreachable_range(e: &CampaignError) -> Option<(f64, f64)> {
    match e {
        CampaignError::Doe {
            source: DoeError::Unreachable { min, max, .. },
            ..
        } => Some((*min, *max)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_critical_matches_the_table() {
        // Student t table (Montgomery, Appendix Table II): t(0.025, 3) = 3.182, t(0.025, 7) = 2.365.
        assert!((t_critical(0.05, 3).unwrap() - 3.182).abs() < 5e-4);
        assert!((t_critical(0.05, 7).unwrap() - 2.365).abs() < 5e-4);
        assert!(t_critical(0.05, 0).is_none());
    }

    #[test]
    fn surface_sizes_match_the_designs() {
        let bbd = SurfaceSpec::default();
        // Box-Behnken: 12 edge points for 3 factors + 5 centre points = 17 (paper Table 5).
        assert_eq!(surface_runs(3, &bbd), Some(17));
        assert_eq!(surface_runs(4, &bbd), Some(24 + 5));
        assert_eq!(surface_runs(2, &bbd), None);
        let ccd = SurfaceSpec {
            design: "central-composite".into(),
            ..SurfaceSpec::default()
        };
        // Central composite: 2^k + 2k + centre.
        assert_eq!(surface_runs(2, &ccd), Some(4 + 4 + 5));
        assert_eq!(surface_runs(3, &ccd), Some(8 + 6 + 5));
    }
}
