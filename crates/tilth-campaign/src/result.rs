//! The numbers a campaign produces, as written to `result.json` (stable keys, the field names
//! below) and shown in the report. Everything in it is derived from the campaign file and the
//! runs' summaries only (no times, no absolute paths), so a resumed campaign writes the same
//! file as an uninterrupted one.

use crate::config::FactorSpec;
use serde::{Deserialize, Serialize};

/// One term of a fitted model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermResult {
    /// `C`, `C:E`, `C^2`.
    pub name: String,
    /// Effect (2b for main effects and interactions, b for squares), response units.
    pub effect: f64,
    /// Coefficient in coded units, response units.
    pub coefficient: f64,
    /// Partial sum of squares, (response unit)².
    pub sum_of_squares: f64,
    /// % of the corrected total sum of squares.
    pub contribution_percent: f64,
    /// t = b / se.
    pub t_value: Option<f64>,
    /// p-value of the term.
    pub p_value: Option<f64>,
    /// p < α.
    pub significant: bool,
}

/// Fit statistics (Design-Expert's definitions, see `tilth_doe`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitStats {
    /// R².
    pub r_squared: f64,
    /// Adjusted R².
    pub adj_r_squared: f64,
    /// Predicted R² (PRESS), when defined.
    pub pred_r_squared: Option<f64>,
    /// Coefficient of variation, %.
    pub cv_percent: f64,
    /// Adequate precision.
    pub adequate_precision: f64,
    /// √MSE, response units.
    pub std_dev: f64,
    /// Mean response.
    pub mean: f64,
    /// Residual degrees of freedom.
    pub df_residual: usize,
    /// p-value of the model F test.
    pub model_p_value: Option<f64>,
    /// p-value of the lack-of-fit test (replicated points only).
    pub lack_of_fit_p_value: Option<f64>,
}

/// One row of an ANOVA table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnovaLine {
    /// `Model`, a term name, `Residual`, `Lack of fit`, `Pure error`, `Total`.
    pub source: String,
    /// Sum of squares, (response unit)².
    pub sum_of_squares: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// Mean square.
    pub mean_square: Option<f64>,
    /// F value.
    pub f_value: Option<f64>,
    /// p-value.
    pub p_value: Option<f64>,
}

/// One run and its response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Run name (`screening-003`), also its directory under `runs/`.
    pub name: String,
    /// Coded levels of the stage's design factors.
    pub coded: Vec<f64>,
    /// Actual value of every campaign factor, in file order.
    pub values: Vec<f64>,
    /// The response read from its summary.
    pub response: f64,
}

/// The screening stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScreeningResult {
    /// Design kind, e.g. `plackett-burman-12`.
    pub design: String,
    /// Significance level α.
    pub alpha: f64,
    /// Runs in standard order.
    pub runs: Vec<RunResult>,
    /// Main effects of every factor.
    pub terms: Vec<TermResult>,
    /// Intercept (mean of the two-level runs).
    pub intercept: f64,
    /// Fit statistics of the main-effects model.
    pub stats: FitStats,
    /// The ANOVA table (error from the dummy columns).
    pub anova: Vec<AnovaLine>,
    /// The t-value limit t(1 − α/2, df_residual) of the Pareto chart.
    pub t_limit: Option<f64>,
    /// Factors with p < α, most significant first.
    pub significant: Vec<String>,
    /// Factors carried into the response surface (file order).
    pub surface_factors: Vec<String>,
    /// Why the carried factors differ from the significant ones, if they do.
    pub note: Option<String>,
}

/// A factor held constant in a response-surface round (at the middle of its range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldFactor {
    /// Factor name.
    pub name: String,
    /// Value, the factor's unit.
    pub value: f64,
}

/// A range of a factor in a response-surface round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeResult {
    /// Factor name.
    pub name: String,
    /// Actual value of coded −1.
    pub low: f64,
    /// Actual value of coded +1.
    pub high: f64,
}

/// A named coefficient of the equation in actual units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coefficient {
    /// `intercept` or a term name.
    pub name: String,
    /// Value.
    pub value: f64,
}

/// A candidate solution and its verification run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The verification run.
    pub run: String,
    /// Settings of the round's factors, coded units of the round.
    pub coded: Vec<f64>,
    /// Settings of the round's factors, actual units.
    pub actual: Vec<f64>,
    /// Model prediction there (= the target).
    pub predicted: f64,
    /// Response of the verification run.
    pub verified: f64,
    /// |verified − target| / |target|.
    pub relative_error: f64,
}

/// One response-surface round (0: the campaign's design; 1…: refinements).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceRound {
    /// Round number.
    pub round: usize,
    /// Stage name of its design runs (`rsm`, `refine1-rsm`, …).
    pub stage: String,
    /// Design kind.
    pub design: String,
    /// Ranges of the varied factors (coded ±1).
    pub ranges: Vec<RangeResult>,
    /// Factors held at their middle level.
    pub held: Vec<HeldFactor>,
    /// Runs in standard order.
    pub runs: Vec<RunResult>,
    /// Intercept in coded units.
    pub intercept: f64,
    /// Quadratic-model terms (coded units).
    pub terms: Vec<TermResult>,
    /// Fit statistics.
    pub stats: FitStats,
    /// The ANOVA table (partial sums of squares).
    pub anova: Vec<AnovaLine>,
    /// The equation in coded units, e.g. `Q = 3.26 - 0.3*C + …`.
    pub equation_coded: String,
    /// The equation in actual units.
    pub equation_actual: String,
    /// Coefficients in actual units, intercept first.
    pub actual_coefficients: Vec<Coefficient>,
    /// Smallest and largest prediction over the round's box.
    pub reachable: Option<(f64, f64)>,
    /// Verified candidates (empty when the target is unreachable).
    pub candidates: Vec<Candidate>,
}

/// One parameter of the chosen set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Factor name.
    pub name: String,
    /// Scenario path.
    pub path: String,
    /// Value, the factor's unit.
    pub value: f64,
    /// Unit.
    pub unit: String,
}

/// The chosen parameter set: the verified candidate with the smallest relative error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chosen {
    /// Round it comes from.
    pub round: usize,
    /// Its verification run.
    pub run: String,
    /// Every campaign factor (varied ones at the solution, others at their middle level).
    pub parameters: Vec<Parameter>,
    /// Model prediction.
    pub predicted: f64,
    /// Verified response.
    pub verified: f64,
    /// |verified − target| / |target|.
    pub relative_error: f64,
}

/// Everything a finished campaign reports (`result.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignResult {
    /// Campaign name.
    pub campaign: String,
    /// Response key.
    pub response: String,
    /// Its unit.
    pub unit: String,
    /// Measured target, response units.
    pub target: f64,
    /// Accepted relative error.
    pub tolerance: f64,
    /// The campaign's factors.
    pub factors: Vec<FactorSpec>,
    /// Screening.
    pub screening: ScreeningResult,
    /// Response-surface rounds.
    pub rounds: Vec<SurfaceRound>,
    /// The chosen set: the verified candidate nearest the target (when the target is out of the
    /// model's reach, the reachable point nearest it); None when nothing was verified.
    pub chosen: Option<Chosen>,
    /// Whether the chosen set's relative error is within the tolerance.
    pub within_tolerance: bool,
    /// The conclusion in words, with the next step when the tolerance is not met.
    pub conclusion: String,
}
