//! The engine a phase of the study runs on ([`Backend`], `[performance] backend`): the CPU
//! [`World`], or the GPU's [`tilth_dem_gpu::GpuWorld`] where it can run the phase (spheres,
//! walls and moving mesh tools, per-triangle tool forces included, without sleeping particles:
//! the bed's settling and relaxation, and the tillage of `tilth run`, whose world
//! [`tillage_world`] makes). A phase the GPU backend cannot run stays on the CPU, and the
//! progress line (and the run log, [`engine_noted`]) says why.

use crate::bed::{progress, Bed};
use crate::run::RunError;
pub use crate::scenario::Backend;
use crate::Scenario;
use tilth_dem::{Engine, EngineError, World};

/// `world` on `backend` for the phase `what` (named in the progress line when the GPU backend
/// was asked for).
pub fn engine(world: World, backend: Backend, what: &str) -> Result<Box<dyn Engine>, EngineError> {
    let (engine, note) = engine_noted(world, backend, what)?;
    if backend != Backend::Cpu {
        progress::say(|| note);
    }
    Ok(engine)
}

/// As [`engine`], with the line that says which backend steps the phase `what` and, when the
/// GPU backend was asked for and cannot run it, why not (for the run log).
pub fn engine_noted(
    world: World,
    backend: Backend,
    what: &str,
) -> Result<(Box<dyn Engine>, String), EngineError> {
    if backend == Backend::Cpu {
        return Ok((Box::new(world), format!("{what}: on the CPU backend")));
    }
    if let Some(why) = world.device_unsupported() {
        let note = format!("{what}: on the CPU, not the GPU backend: {why}");
        return Ok((Box::new(world), note));
    }
    let fail = |e: tilth_dem_gpu::GpuError| EngineError::Backend {
        backend: "gpu".into(),
        reason: e.to_string(),
    };
    let ctx = tilth_dem_gpu::GpuContext::new().map_err(fail)?;
    let note = format!("{what}: on the GPU backend, adapter {}", ctx.adapter());
    let gpu = tilth_dem_gpu::GpuWorld::new(ctx, world).map_err(fail)?;
    Ok((Box::new(gpu), note))
}

/// The world of a run's tillage phase at t = 0, as a fresh run builds it: the scenario's bin,
/// walls and explicit particles, `bed` (already relaxed) when given, and the tools as moving
/// bodies (recording per-triangle forces when `output.vtk` is on). For stepping a tillage on
/// either backend through [`engine`] (the bench's GPU tillage cases, the backends' tests).
pub fn tillage_world(s: &Scenario, bed: Option<&Bed>) -> Result<World, RunError> {
    let mut world = crate::build::world(s)?;
    if let Some(bed) = bed {
        let material = s
            .bed
            .as_ref()
            .map_or(bed.material.as_str(), |b| b.material.as_str());
        bed.add_to(&mut world, crate::build::material_index(s, material))?;
    }
    let tools = crate::tools::build(s).map_err(|e| RunError::Invalid(e.to_string()))?;
    for mut b in tools.bodies {
        b.record_triangle_forces = s.output.vtk;
        world.add_body(b)?;
    }
    Ok(world)
}
