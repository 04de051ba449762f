//! The engine a phase of the study runs on ([`Backend`], `[performance] backend`): the CPU
//! [`World`], or the GPU's [`tilth_dem_gpu::GpuWorld`] where it can run the phase (spheres and
//! walls, no tools, no sleeping particles: the bed's settling). A phase the GPU backend cannot
//! run stays on the CPU, and the progress line says why.

use crate::bed::progress;
pub use crate::scenario::Backend;
use tilth_dem::{Engine, EngineError, World};

/// `world` on `backend` for the phase `what` (named in the progress line).
pub fn engine(world: World, backend: Backend, what: &str) -> Result<Box<dyn Engine>, EngineError> {
    if backend == Backend::Cpu {
        return Ok(Box::new(world));
    }
    if let Some(why) = world.device_unsupported() {
        progress::say(|| format!("{what}: on the CPU, not the GPU backend: {why}"));
        return Ok(Box::new(world));
    }
    let fail = |e: tilth_dem_gpu::GpuError| EngineError::Backend {
        backend: "gpu".into(),
        reason: e.to_string(),
    };
    let ctx = tilth_dem_gpu::GpuContext::new().map_err(fail)?;
    progress::say(|| format!("{what}: on the GPU backend, adapter {}", ctx.adapter()));
    Ok(Box::new(
        tilth_dem_gpu::GpuWorld::new(ctx, world).map_err(fail)?,
    ))
}
