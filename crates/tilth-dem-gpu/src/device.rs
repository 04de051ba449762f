//! The wgpu device the kernels run on: adapter choice, required features, and the error that
//! says what is missing.
//!
//! Adapter choice: the backends named by `WGPU_BACKEND` (wgpu's comma list, e.g. `vulkan`),
//! Vulkan when it is unset; among their adapters the ones whose name contains
//! `WGPU_ADAPTER_NAME` (case-insensitive) when that is set; then a discrete GPU before an
//! integrated one, a virtual one, and a CPU driver (Mesa's lavapipe) last. The adapter must offer
//! every feature of [`REQUIRED_FEATURES`]; the kernels compute in f64 (`SHADER_F64`).

use std::fmt;

use crate::error::GpuError;

/// Features every kernel of this crate needs: `SHADER_F64` (all state and arithmetic in f64).
/// The contact kernel needs no 64-bit integers and no atomics (one thread per contact).
pub const REQUIRED_FEATURES: wgpu::Features = wgpu::Features::SHADER_F64;

/// What was chosen, for logs and bench output.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub info: wgpu::AdapterInfo,
    pub features: wgpu::Features,
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = &self.info;
        write!(
            f,
            "{} ({:?}, {:?}, driver {} {})",
            i.name, i.backend, i.device_type, i.driver, i.driver_info
        )
    }
}

/// A wgpu device and queue with [`REQUIRED_FEATURES`] enabled.
pub struct GpuContext {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    summary: AdapterSummary,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.summary.to_string())
            .finish()
    }
}

/// The backends to try: `WGPU_BACKEND` when set, Vulkan otherwise.
pub fn backends_from_env() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN)
}

/// The features of `required` that `available` lacks (empty when all are present).
pub fn missing_features(available: wgpu::Features, required: wgpu::Features) -> wgpu::Features {
    required - (available & required)
}

/// Rank of a device type: lower is preferred.
fn type_rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

impl GpuContext {
    /// Opens a device with [`REQUIRED_FEATURES`] (see the module notes for the adapter choice).
    pub fn new() -> Result<Self, GpuError> {
        Self::with_features(wgpu::Features::empty())
    }

    /// As [`GpuContext::new`], also requiring `extra` features (e.g. `SHADER_INT64` for
    /// fixed-point force sums).
    pub fn with_features(extra: wgpu::Features) -> Result<Self, GpuError> {
        let required = REQUIRED_FEATURES | extra;
        let backends = backends_from_env();
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        if let Ok(name) = std::env::var("WGPU_ADAPTER_NAME") {
            let name = name.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&name));
        }
        if adapters.is_empty() {
            return Err(GpuError::NoAdapter {
                backends: format!("{backends:?}"),
                adapter_filter: std::env::var("WGPU_ADAPTER_NAME").ok(),
            });
        }
        adapters.sort_by_key(|a| type_rank(a.get_info().device_type));
        let Some(adapter) = adapters
            .iter()
            .find(|a| missing_features(a.features(), required).is_empty())
        else {
            let best = &adapters[0];
            return Err(GpuError::MissingFeatures {
                adapter: best.get_info().name,
                missing: feature_names(missing_features(best.features(), required)),
            });
        };
        let summary = AdapterSummary {
            info: adapter.get_info(),
            features: adapter.features(),
        };
        let limits = wgpu::Limits {
            // the conformance batches bind a few tens of MB; take what the adapter allows
            max_storage_buffer_binding_size: adapter.limits().max_storage_buffer_binding_size,
            max_buffer_size: adapter.limits().max_buffer_size,
            // the step kernels bind 13 storage buffers, the neighbour build 15
            // (crate::world::STEP_STORAGE_BUFFERS, LIST_STORAGE_BUFFERS)
            max_storage_buffers_per_shader_stage: adapter
                .limits()
                .max_storage_buffers_per_shader_stage
                .min(16),
            ..wgpu::Limits::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("tilth-dem-gpu"),
            required_features: required,
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| GpuError::RequestDevice {
            adapter: summary.info.name.clone(),
            reason: e.to_string(),
        })?;
        Ok(GpuContext {
            device,
            queue,
            summary,
        })
    }

    /// The adapter in use and all its features.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.summary
    }

    /// The wgpu device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The wgpu queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }
}

/// Every adapter of the backends [`backends_from_env`] names, with its features, one line
/// each (for bench output; `bench/gpu.sh`).
pub fn list_adapters() -> Vec<String> {
    let backends = backends_from_env();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.enumerate_adapters(backends))
        .iter()
        .map(|a| {
            let s = AdapterSummary {
                info: a.get_info(),
                features: a.features(),
            };
            format!("{s}: {}", feature_names(s.features))
        })
        .collect()
}

/// The names of a feature set, e.g. `SHADER_F64 | SHADER_INT64`.
pub fn feature_names(f: wgpu::Features) -> String {
    let names: Vec<&str> = f.iter_names().map(|(n, _)| n).collect();
    names.join(" | ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_feature_is_named_in_the_error() {
        let missing = missing_features(
            wgpu::Features::SHADER_INT64,
            REQUIRED_FEATURES | wgpu::Features::SHADER_INT64,
        );
        assert_eq!(missing, wgpu::Features::SHADER_F64);
        let e = GpuError::MissingFeatures {
            adapter: "llvmpipe".into(),
            missing: feature_names(missing),
        };
        let msg = e.to_string();
        assert!(
            msg.contains("SHADER_F64") && msg.contains("llvmpipe"),
            "{msg}"
        );
        assert!(!msg.contains("SHADER_INT64"), "{msg}");
        assert!(missing_features(wgpu::Features::all(), REQUIRED_FEATURES).is_empty());
    }

    #[test]
    fn discrete_gpus_come_before_cpu_drivers() {
        assert!(type_rank(wgpu::DeviceType::DiscreteGpu) < type_rank(wgpu::DeviceType::Cpu));
        assert!(
            type_rank(wgpu::DeviceType::IntegratedGpu) < type_rank(wgpu::DeviceType::VirtualGpu)
        );
    }
}
