//! The numbers a campaign produces, as written to `result.json` (stable keys, the field names
//! below) and shown in the report. Everything in it is derived from the campaign file and the
//! runs' summaries only (no times, no absolute paths), so a resumed campaign writes the same
//! file as an uninterrupted one.

use crate::config::FactorSpec;
use serde::{Deserialize, Serialize};
use tilth_doe::{MeanInterval, PredictionInterval};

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
    /// How and when the simulator read the response (its summary's `response` object; absent
    /// in older summaries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest: Option<RestRecord>,
}

/// How and when a run's response was read: the `response` object of the simulator's
/// `summary.json` (SPEC §10). Fields the summary lacks are `None`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RestRecord {
    /// `end`, `final_mean` or `at_rest`.
    pub rule: String,
    /// Time of the reading, s.
    pub read_at_s: Option<f64>,
    /// Whether the tools had stopped and the loose soil was at rest when the response was read.
    pub at_rest: bool,
    /// Since when the soil has been at rest, s.
    pub rest_since_s: Option<f64>,
    /// RMS speed of the adhered and airborne soil at the reading, m/s.
    pub loose_speed_m_s: Option<f64>,
    /// Change of the adhered mass over the final window, kg.
    pub adhered_mass_drift_kg: Option<f64>,
}

/// One line of the noise stage's replicate table: r replicates of every screening run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseLine {
    /// Replicates of every screening run.
    pub replicates: usize,
    /// Screening runs in all.
    pub runs: usize,
    /// Residual degrees of freedom of the screening analysis.
    pub df: usize,
    /// Smallest effect (ȳ₊ − ȳ₋) detected at α with the requested power, response units.
    pub detectable_effect: f64,
    /// The same, % of the centre mean.
    pub detectable_percent: f64,
    /// Power to detect the stated effect (when one is stated).
    pub power: Option<f64>,
}

/// The noise stage: replicate runs at the centre point, the run-to-run standard deviation,
/// and what the screening can detect with it (see [`tilth_doe::power`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseResult {
    /// The centre-point runs.
    pub runs: Vec<RunResult>,
    /// Their mean, response units.
    pub mean: f64,
    /// Their standard deviation σ̂ (n − 1), response units.
    pub std_dev: f64,
    /// 95 % χ² interval of σ, low end.
    pub std_dev_low: f64,
    /// 95 % χ² interval of σ, high end.
    pub std_dev_high: f64,
    /// σ̂ / mean × 100.
    pub cv_percent: f64,
    /// Degrees of freedom of σ̂ (runs − 1).
    pub df: usize,
    /// The screening's α.
    pub alpha: f64,
    /// The requested power.
    pub power: f64,
    /// Runs of the screening design (one replicate).
    pub screening_runs: usize,
    /// Parameters of the screening model (factors + 1).
    pub params: usize,
    /// The effect to detect, as a fraction of the centre mean (`noise.detectable_effect`).
    pub stated_effect: Option<f64>,
    /// The same in response units.
    pub stated_effect_abs: Option<f64>,
    /// Replicates of every screening run, chosen (or as given).
    pub replicates: usize,
    /// The cap on replicates.
    pub max_replicates: usize,
    /// Whether the screening resolves the stated effect with the requested power at the
    /// chosen replicates (None when no effect is stated).
    pub resolved: Option<bool>,
    /// Power to detect the stated effect at the chosen replicates.
    pub power_at_choice: Option<f64>,
    /// Smallest detectable effect at the chosen replicates, response units.
    pub detectable_at_choice: f64,
    /// r = 1 … the cap.
    pub table: Vec<NoiseLine>,
    /// The finding in words (also in the plan's terms): σ, the detectable effect, the
    /// replicates chosen, or that the design cannot resolve the stated effect.
    pub statement: String,
}

/// The target as the campaign resolved it (SPEC §10): a value, a measured mean with its
/// uncertainty, or the mean of replicated runs at known parameters (a twin experiment).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetResult {
    /// `value`, `measured` (mean, sd, n), `replicates` (measurements) or `twin`.
    pub kind: String,
    /// The target: the value or the mean, response units.
    pub mean: f64,
    /// The replicate values (measurements or twin runs).
    pub values: Vec<f64>,
    /// Standard deviation of the individual values, when known.
    pub std_dev: Option<f64>,
    /// Number of values behind the mean, when known.
    pub n: Option<usize>,
    /// Confidence interval of the target mean (the verification's confidence level).
    pub interval: Option<MeanInterval>,
    /// Twin: every campaign factor at its known value (those not named at the middle level).
    pub parameters: Vec<Parameter>,
    /// Twin: the runs at the known parameters.
    pub runs: Vec<RunResult>,
}

/// Where the known parameters of a twin experiment lie relative to a round's solution set
/// {x in the box : |ŷ(x) − T| ≤ tolerance·|T|}.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TwinLocation {
    /// The known parameters in the round's coded units (its varied factors).
    pub coded: Vec<f64>,
    /// Whether they lie in the round's box.
    pub inside_box: bool,
    /// Held factors whose known value is not the value they are held at (the model cannot
    /// contain the known parameters then).
    pub held_elsewhere: Vec<String>,
    /// ŷ at the known parameters (varied factors; held ones where they are held).
    pub predicted: f64,
    /// (ŷ − T)/|T|.
    pub relative_deviation: f64,
    /// Inside the box, no held factor elsewhere, |ŷ − T| ≤ tolerance·|T|.
    pub in_solution_set: bool,
    /// Distance (coded) to the level set ŷ = T ([`tilth_doe::locate`]).
    pub level_set_distance: Option<f64>,
    /// The verification candidate nearest them.
    pub nearest_candidate: Option<String>,
    /// Its distance, coded units.
    pub nearest_candidate_distance: Option<f64>,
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
    /// Replicates of every design run (the pure error of the analysis when > 1).
    #[serde(default = "one")]
    pub replicates: usize,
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
    /// Response of the verification run (the mean of its replicates).
    pub verified: f64,
    /// |verified − target| / |target|.
    pub relative_error: f64,
    /// Every verification run of this candidate (the first is `run`).
    #[serde(default)]
    pub runs: Vec<String>,
    /// Their responses.
    #[serde(default)]
    pub values: Vec<f64>,
    /// Confidence interval of the verified mean (from the replicates' own scatter, or from
    /// the noise stage's σ for a single run).
    #[serde(default)]
    pub interval: Option<MeanInterval>,
    /// Where `interval`'s standard deviation comes from.
    #[serde(default)]
    pub interval_source: Option<String>,
    /// Whether the target lies in `interval`.
    #[serde(default)]
    pub target_in_interval: Option<bool>,
    /// The model's intervals there: confidence of the mean and prediction of the mean of the
    /// verification runs.
    #[serde(default)]
    pub prediction: Option<PredictionInterval>,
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
    /// Distinct points of the solution set the optimiser found (the candidates were picked
    /// from them farthest point first).
    #[serde(default)]
    pub solutions_found: usize,
    /// Smallest distance between two candidates, coded units.
    #[serde(default)]
    pub candidate_spacing: Option<f64>,
    /// Twin experiment: where the known parameters lie relative to the solution set.
    #[serde(default)]
    pub twin: Option<TwinLocation>,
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
    /// Verified response (the mean of its replicates).
    pub verified: f64,
    /// |verified − target| / |target|.
    pub relative_error: f64,
    /// The verification runs' responses.
    #[serde(default)]
    pub values: Vec<f64>,
    /// Confidence interval of the verified mean.
    #[serde(default)]
    pub interval: Option<MeanInterval>,
    /// Whether the target lies in it.
    #[serde(default)]
    pub target_in_interval: Option<bool>,
    /// The model's prediction interval of the mean of the verification runs.
    #[serde(default)]
    pub prediction: Option<PredictionInterval>,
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
    /// The noise stage, when the campaign has one.
    #[serde(default)]
    pub noise: Option<NoiseResult>,
    /// The target with its uncertainty (and the twin runs).
    #[serde(default)]
    pub target_detail: Option<TargetResult>,
    /// Runs whose response was not read at rest (their summary says `at_rest: false`).
    #[serde(default)]
    pub not_at_rest: Vec<String>,
    /// How the response follows `[tracking] reference` over the screening runs.
    #[serde(default)]
    pub tracking: Option<crate::tracking::TrackingResult>,
}

fn one() -> usize {
    1
}
