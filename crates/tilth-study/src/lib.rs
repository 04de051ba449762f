//! A tillage study (SPEC §5–6): scenario files, validated; later the soil bed, zones, sensors,
//! outputs and the run loop. Knows the engine and the geometry, not the command line.

pub mod backend;
pub mod bed;
pub mod build;
pub mod output;
pub mod patch;
pub mod pictures;
pub mod preflight;
pub mod relax;
pub mod run;
pub mod rundir;
pub mod scenario;
pub mod sensors;
pub mod shipped;
pub mod stability;
pub mod tools;
mod validate;
pub mod zones;

pub use scenario::{FieldError, Scenario, ScenarioError};
