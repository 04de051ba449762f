//! Contact mechanics of spheres (SPEC §2–3), as pure functions with no notion of particles,
//! neighbour lists or files. The engine (`tilth-dem`) builds one [`PairLaw`] per material pair and
//! calls [`PairLaw::compute`] for every candidate contact in its hot loop.
//!
//! Modules, like LAMMPS `pair granular`: [`material`], [`equivalent`] (E*, G*, R*, m*),
//! [`normal`] ([`normal::hertz`], [`normal::jkr`]), [`cohesion`] (linear cohesion), [`damping`]
//! (EDEM restitution damping), [`tangential`] (Mindlin spring with history, Coulomb), [`rolling`]
//! (CDT), [`timestep`] (Rayleigh), [`law`] (the composed [`PairLaw`]).
//!
//! Units are SI throughout: m, kg, s, N, Pa, J/m², J/m³.

pub mod cohesion;
pub mod damping;
pub mod equivalent;
pub mod error;
pub mod law;
pub mod material;
pub mod normal;
pub mod rolling;
pub mod tangential;
pub mod timestep;

pub use cohesion::{CohesionArea, LinearCohesion};
pub use equivalent::{equivalent_mass, equivalent_radius};
pub use error::ContactError;
pub use law::{
    ContactForces, ContactGeometry, ContactHistory, Interaction, PairLaw, RadiusCache, LANES,
};
pub use material::Material;
pub use normal::jkr::{Jkr, JkrCoefficients};
pub use normal::{JkrVariant, NormalModel};
pub use rolling::RollingModel;
pub use timestep::{check_step_fraction, rayleigh_time_step, StepFraction};
