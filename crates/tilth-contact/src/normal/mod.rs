//! Normal elastic sub-models: Hertz (SPEC §3) and JKR (SPEC §3, paper Eqs. 1–2).

pub mod hertz;
pub mod jkr;
pub mod jkr_curve;

/// Variant of the JKR law (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum JkrVariant {
    /// Non-hysteretic: force is a function of δ alone, attraction also on approach for δ ≥ −δc.
    #[default]
    Edem,
    /// A contact forms only at δ ≥ 0 and persists until δ < −δc (EDEM JKR V2 / LAMMPS).
    Hysteretic,
}

/// Normal elastic sub-model.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum NormalModel {
    /// Fₙ = (4/3) E* √R* δ^{3/2}.
    Hertz,
    /// JKR with surface energy γ (J/m²).
    Jkr {
        surface_energy: f64,
        variant: JkrVariant,
    },
}
