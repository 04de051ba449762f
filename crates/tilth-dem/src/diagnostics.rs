//! Blow-up diagnosis (SPEC §8): a run stops with the time, the particle, what happened and
//! what to change, instead of producing garbage.

/// Why a step was refused or a run was stopped.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, thiserror::Error)]
#[error("simulation stopped at t = {time:.6e} s (step {step}){}: {cause}. Advice: {advice}", particle_text(.particle_id))]
pub struct Diagnosis {
    /// Simulated time (s) when the problem was seen.
    pub time: f64,
    /// Number of completed steps when the problem was seen.
    pub step: u64,
    /// Stable id of the particle concerned, if one is.
    pub particle_id: Option<u32>,
    /// What happened, e.g. "position is NaN".
    pub cause: String,
    /// What to change, e.g. "reduce the time step fraction".
    pub advice: String,
}

fn particle_text(id: &Option<u32>) -> String {
    match id {
        Some(id) => format!(", particle id {id}"),
        None => String::new(),
    }
}

/// Advice for anything that looks like an unstable integration.
pub(crate) const ADVICE_DT: &str =
    "reduce the time step fraction (5 % of the Rayleigh step is a safe start) or check the contact stiffness and initial overlaps";
