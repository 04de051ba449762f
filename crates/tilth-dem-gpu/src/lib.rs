//! `tilth-dem-gpu` — the GPU backend of the DEM engine (issue 15), on wgpu with WGSL compute
//! kernels in f64.
//!
//! Today: the device ([`GpuContext`]: adapter choice by `WGPU_BACKEND`, Vulkan by default;
//! `SHADER_F64` required, a missing feature is named in the error) and the contact-law kernel
//! ([`ContactKernel`]), which evaluates the laws of [`tilth_contact::PairLaw`] (Hertz-Mindlin
//! with EDEM damping, JKR `edem`/`hysteretic`, linear cohesion `v1`/`v2`, Mindlin tangential
//! with Coulomb slip and history, CDT rolling; SPEC §3) for a batch of contacts, one thread
//! per contact. Its conformance with the CPU law is `tests/conformance.rs`. And [`GpuWorld`]:
//! a `tilth_dem::World` stepped on the device (spheres, walls, periodic axes, every law; the
//! neighbour lists built on the device except at the builds that sort the particles; moving
//! mesh tools with their candidate lists built on the host, their per-triangle forces and the
//! study's step-by-step sum of their load), an implementation of
//! `tilth_dem::Engine`; its agreement with the CPU engine is `tests/step.rs` (with tools
//! `tests/bodies.rs`), its lists against the host's `tests/neighbours.rs`.
//!
//! Kernel rules (the traps of f64 on Vulkan): only +, −, ×, ÷ and √ on the device; every
//! transcendental (ln e for β, cube roots) is precomputed on the host; no float atomics.
//! Units are SI throughout: m, kg, s, N, Pa, J/m², J/m³.

pub mod contact;
pub mod device;
pub mod error;
pub mod world;

pub use contact::{ContactBatch, ContactKernel, ContactResults, PairTable};
pub use device::{GpuContext, REQUIRED_FEATURES};
pub use error::GpuError;
pub use world::{CandidateBuilds, GpuWorld, ListBuilds};

/// The test policy of issue 15 for tests that need a device: the context, or `None` after
/// printing why the test is skipped. Under `CI=true` a missing device is a failure (panics with
/// the reason), so CI cannot pass by skipping.
pub fn context_or_skip(test: &str) -> Option<GpuContext> {
    skip_policy(
        GpuContext::new(),
        std::env::var("CI").as_deref() == Ok("true"),
        test,
    )
}

/// The decision of [`context_or_skip`] for an opened (or failed) context, `ci` = `CI=true`.
pub fn skip_policy(
    opened: Result<GpuContext, GpuError>,
    ci: bool,
    test: &str,
) -> Option<GpuContext> {
    match opened {
        Ok(ctx) => Some(ctx),
        Err(e) if ci => panic!("{test}: CI=true and no usable GPU adapter: {e}"),
        Err(e) => {
            eprintln!("{test}: skipped, no usable GPU adapter: {e}");
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_adapter() -> Result<GpuContext, GpuError> {
        Err(GpuError::NoAdapter {
            backends: "VULKAN".into(),
            adapter_filter: None,
        })
    }

    #[test]
    #[should_panic(expected = "CI=true and no usable GPU adapter")]
    fn without_an_adapter_a_ci_run_fails() {
        skip_policy(no_adapter(), true, "policy");
    }

    #[test]
    fn without_an_adapter_a_local_run_skips() {
        assert!(skip_policy(no_adapter(), false, "policy").is_none());
    }
}
