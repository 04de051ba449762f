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
/// Advice for an overlap beyond the limit: a step too long for the contact stiffness, or a
/// particle wedged by a tool (soft soil, G ≈ 1 MPa, under tool loads overlaps reach 0.5–1 R).
pub(crate) const ADVICE_OVERLAP: &str = "if the time step is the cause (check with a smaller fraction: 5 % of the Rayleigh step is a safe start), reduce it; if the overlap stays at a smaller step it is physical — soft particles under tool loads, or a particle wedged in a gap narrower than its diameter between a tool and a wall: widen the gap, stiffen the particles, or raise the limit";
pub(crate) const ADVICE_DT: &str =
    "reduce the time step fraction (5 % of the Rayleigh step is a safe start) or check the contact stiffness and initial overlaps";
