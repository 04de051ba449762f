//! Errors of the GPU backend, each naming what is missing and what to do.

/// What can go wrong opening a device or running a kernel.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found for backends {backends}{}: install a Vulkan driver (on Debian \
         `apt-get install mesa-vulkan-drivers libvulkan1` gives the CPU driver lavapipe) or set \
         WGPU_BACKEND to a backend this machine has",
        .adapter_filter.as_ref().map(|n| format!(" with a name containing {n:?} (WGPU_ADAPTER_NAME)")).unwrap_or_default()
    )]
    NoAdapter {
        backends: String,
        adapter_filter: Option<String>,
    },
    #[error(
        "GPU adapter {adapter:?} lacks the required feature(s) {missing}: the kernels compute in \
         f64; use a driver that exposes them (Mesa's lavapipe does) or another adapter \
         (WGPU_ADAPTER_NAME)"
    )]
    MissingFeatures { adapter: String, missing: String },
    #[error("GPU adapter {adapter:?} refused the device: {reason}")]
    RequestDevice { adapter: String, reason: String },
    #[error("GPU kernel {kernel}: {reason}")]
    Kernel {
        kernel: &'static str,
        reason: String,
    },
    #[error("GPU input: {0}")]
    Input(String),
}
