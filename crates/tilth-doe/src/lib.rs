//! tilth-doe — the Design-Expert half of the paper (Processes 2021, 9, 845): designed
//! experiments and their analysis. It knows nothing of DEM.
//!
//! - [`design`]: Plackett-Burman (12, 20, 24 runs), Box-Behnken (3–7 factors), central
//!   composite (circumscribed, inscribed, face-centred), two-level full and fractional
//!   factorials; coded and actual levels; seeded randomisation.
//! - [`model`], [`fit`]: linear / 2FI / quadratic polynomials in coded units, least squares by QR.
//! - [`anova`], [`analysis`], [`effects`]: partial sums of squares, F and p, lack of fit and pure
//!   error, R², adjusted and predicted R², CV %, adequate precision, screening.
//! - [`units`], [`canonical`]: the equation in actual units; stationary point and eigenvalues.
//! - [`mod@optimize`]: solutions of ŷ = target (and Derringer goals) inside the design region.
//! - [`diagnostics`], [`boxcox`]: studentized residuals, leverage, Cook's distance, DFFITS and
//!   their limits; the Box-Cox plot and the recommended transform.
//! - [`reduce`]: backward elimination by p-value (α_out), keeping the model hierarchical.
//! - [`interval`]: confidence and prediction intervals at a point (confirmation runs).
//! - [`power`]: power of the effect t tests of a replicated two-level design (noncentral t),
//!   the smallest detectable effect and the replicates needed for a stated one.
//! - [`replicate`]: replicated measurements: mean, t interval of the mean, χ² interval of σ.
//! - [`data`], [`report`]: CSV input (`,`, `;` or tab separated, decimal commas with `;`/tab)
//!   with errors naming the column and line, atomic writes, text.
//!
//! Conventions (Design-Expert's, checked against the paper's Tables 4 and 6 to the printed
//! digits):
//! - coded = (actual − mid)/half-range; models are fitted in coded units;
//! - effect = 2b for main effects and interactions (ȳ₊ − ȳ₋ in an orthogonal two-level design),
//!   b for a square;
//! - term sums of squares are partial (Type III): b²/Cⱼⱼ, C = (XᵀX)⁻¹;
//! - % contribution = SS_term / SS_total(corrected) × 100;
//! - a Plackett-Burman error comes from the columns left out of the model (the dummies);
//! - pure error from runs with identical factor settings, lack of fit = residual − pure error;
//! - CV % = √MSE / ȳ × 100; predicted R² = 1 − PRESS/SS_T, PRESS = Σ(eᵢ/(1 − hᵢᵢ))²;
//! - adequate precision = (max ŷ − min ŷ over the design points)/√(p·MSE/n).

pub mod analysis;
pub mod anova;
pub mod boxcox;
pub mod canonical;
pub mod data;
pub mod design;
pub mod diagnostics;
pub mod effects;
pub mod error;
pub mod factor;
pub mod fit;
pub mod interval;
pub mod model;
pub mod optimize;
pub mod power;
pub mod reduce;
pub mod replicate;
pub mod report;
pub mod units;

pub use analysis::{fit_table, Analysis, FitRequest, TermRow, Units};
pub use anova::AnovaRow;
pub use boxcox::{box_cox, BoxCox};
pub use data::{write_atomic, DataTable};
pub use design::{Design, PointType};
pub use diagnostics::{diagnostics, Diagnostics, RunDiagnostic};
pub use error::{DoeError, Result};
pub use factor::Factor;
pub use fit::FittedModel;
pub use interval::PredictionInterval;
pub use model::{ModelKind, ModelSpec, Term};
pub use optimize::{
    locate, optimize, Goal, LevelSetLocation, Optimization, OptimizeOptions, Solution,
};
pub use reduce::{backward_eliminate, Reduction};
pub use replicate::MeanInterval;
