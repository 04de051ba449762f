//! `tilth-dem` — the discrete-element engine (SPEC §2–3, §8–9).
//!
//! A library that advances spheres with material-pair contact laws (from `tilth-contact`)
//! under gravity among walls. It knows nothing of files, command lines or tillage.
//!
//! The step ([`World::step`]) reads like a recipe: kick ½ → drift → (rebuild neighbours if any
//! particle moved more than half the skin) → forces (pairs, walls) → kick ½ → diagnostics.
//!
//! Modules are named after the domain ideas they implement:
//! - [`particles`]: struct-of-arrays particle storage; [`size_distribution`]: radii by seed;
//! - [`materials`]: the material table and the symmetric per-pair [`tilth_contact::PairLaw`] table;
//! - [`domain`]: the box and its periodic axes (minimum image, wrapping);
//! - `cells` + [`neighbours`]: linked cells → CSR Verlet list with per-contact history;
//! - [`walls`]: static boundaries (analytic planes now, triangle meshes later);
//! - `forces`, `integrate`: the pair kernel and velocity Verlet;
//! - [`energy`], [`diagnostics`], [`timestep`]: bookkeeping, blow-up checks, Rayleigh step;
//! - [`world`]: the [`World`] that owns all of it; [`bench`]: the standard performance cases;
//! - [`engine`]: the [`Engine`] trait a backend implements (this CPU [`World`], or a device
//!   backend such as `tilth-dem-gpu`'s, which keeps a `World` as its host mirror).

pub mod bench;
pub mod bodies;
mod cells;
pub mod diagnostics;
pub mod domain;
pub mod energy;
pub mod engine;
pub mod error;
mod forces;
mod integrate;
pub mod materials;
pub mod neighbours;
pub mod particles;
pub mod profile;
pub mod size_distribution;
pub mod timestep;
pub mod walls;
pub mod world;

pub use diagnostics::Diagnosis;
pub use domain::Domain;
pub use energy::Energy;
pub use engine::{Engine, EngineError};
pub use error::DemError;
pub use materials::MaterialTable;
pub use particles::Particles;
pub use profile::StageProfile;
pub use size_distribution::SizeDistribution;
pub use timestep::TimeStep;
pub use walls::{Boundary, Plane, PlaneExtent, Wall};
pub use world::{
    default_balance, default_force_change, Checkpoint, ContactInfo, DeviceState, DeviceView, Other,
    Sleep, World, WorldConfig,
};

pub use glam::DVec3;
/// Re-exports of the contact-law contract, so users of the engine need only this crate.
pub use tilth_contact::{
    CohesionArea, ContactHistory, Interaction, JkrVariant, LinearCohesion, Material, NormalModel,
    PairLaw, RollingModel,
};
