//! The engine boundary (issue 15): what the study needs of a backend, at the level of
//! [`World::run`]. The CPU [`World`] implements it; a device backend (`tilth-dem-gpu`'s
//! `GpuWorld`) keeps the whole state on its device between calls and brings its host mirror,
//! a [`World`], up to date only when [`Engine::world`] is asked for (save times, sensors,
//! checkpoints).
//!
//! Two things the study reads between saves without a transfer of the state: the tools' total
//! load summed step by step ([`LoadSum`], [`Engine::run_summing_loads`]: the run loop's mean
//! load of a reading), and, at readings, the particles touching a tool
//! ([`Engine::body_contacts`]: a device backend's mirror does not keep them).

use crate::bodies::BodyContact;
use crate::diagnostics::Diagnosis;
use crate::world::World;
use glam::DVec3;

/// The tools' total load summed over steps, and how many: after each step,
/// Σ over the bodies in order of [`crate::bodies::Body::force`] (N) is added to `force`
/// (`force += Σ_b F_b`, the run loop's mean load of a reading is `force / steps`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadSum {
    /// Σ over the steps of the tools' total force (N·steps).
    pub force: DVec3,
    /// Steps summed.
    pub steps: u64,
}

impl LoadSum {
    /// Adds the load of `bodies` after one step (the order the run loop summed in before the
    /// engine boundary: the bodies' forces summed in order from zero, then added to the sum).
    pub fn add_step(&mut self, bodies: &[crate::bodies::Body]) {
        self.force += bodies.iter().map(|b| b.force()).sum::<DVec3>();
        self.steps += 1;
    }
}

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

    /// As [`Engine::run`], and after each step the tools' total load is added to `loads`
    /// ([`LoadSum::add_step`], bit for bit on every backend). On an error `loads` holds the
    /// sum over the steps made without one (a step that ended in a diagnosis is not summed).
    fn run_summing_loads(
        &mut self,
        dt: f64,
        n: u64,
        loads: &mut LoadSum,
    ) -> Result<(), EngineError>;

    /// The particles in contact with a tool at the last force evaluation, as
    /// [`World::body_contacts`] gives them on the CPU (a device backend's mirror does not keep
    /// them: ask the engine, at readings).
    fn body_contacts(&mut self) -> Result<Vec<BodyContact>, EngineError>;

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

    fn run_summing_loads(
        &mut self,
        dt: f64,
        n: u64,
        loads: &mut LoadSum,
    ) -> Result<(), EngineError> {
        // step by step, as the run loop stepped before the engine boundary
        for _ in 0..n {
            self.step(dt)?;
            loads.add_step(self.bodies());
        }
        Ok(())
    }

    fn body_contacts(&mut self) -> Result<Vec<BodyContact>, EngineError> {
        Ok(World::body_contacts(self).collect())
    }

    fn world(&mut self) -> Result<&World, EngineError> {
        Ok(self)
    }

    fn into_world(self: Box<Self>) -> Result<World, EngineError> {
        Ok(*self)
    }
}
