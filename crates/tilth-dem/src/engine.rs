//! The engine boundary (issue 15): what the study needs of a backend, at the level of
//! [`World::run`]. The CPU [`World`] implements it; a device backend (`tilth-dem-gpu`'s
//! `GpuWorld`) keeps the whole state on its device between calls and brings its host mirror,
//! a [`World`], up to date only when [`Engine::world`] is asked for (save times, sensors,
//! checkpoints).

use crate::diagnostics::Diagnosis;
use crate::world::World;

/// Why an engine stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    /// The simulation itself stopped (blow-up, overlap, particle lost): the CPU's diagnosis.
    #[error(transparent)]
    Diagnosis(#[from] Diagnosis),
    /// The backend failed (a device lost, a kernel rejected, a transfer failed).
    #[error("{backend} backend: {reason}")]
    Backend {
        /// The backend's name, e.g. "gpu".
        backend: String,
        /// What failed.
        reason: String,
    },
}

/// A DEM backend.
pub trait Engine {
    /// The backend's name: "cpu" or the device backend's.
    fn backend(&self) -> &str;

    /// Advances `n` steps of `dt` (s). Same input, same output, step for step, run to run.
    fn run(&mut self, dt: f64, n: u64) -> Result<(), EngineError>;

    /// The state after the last completed step, as a [`World`] (for a device backend, its
    /// host mirror brought up to date: a transfer, so call it at save times, not every step).
    fn world(&mut self) -> Result<&World, EngineError>;

    /// The world itself, brought up to date, for what only the CPU engine does (adding or
    /// removing particles, tools, saving a bed).
    fn into_world(self: Box<Self>) -> Result<World, EngineError>;
}

impl Engine for World {
    fn backend(&self) -> &str {
        "cpu"
    }

    fn run(&mut self, dt: f64, n: u64) -> Result<(), EngineError> {
        World::run(self, dt, n).map_err(EngineError::from)
    }

    fn world(&mut self) -> Result<&World, EngineError> {
        Ok(self)
    }

    fn into_world(self: Box<Self>) -> Result<World, EngineError> {
        Ok(*self)
    }
}
