//! The wgpu device and queue every pass is built on, created headless or taken from a window.

use std::sync::{Arc, Mutex};

/// Why the GPU path could not run.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter matched (no GPU, no software Vulkan such as lavapipe).
    #[error("no GPU adapter found (set WGPU_BACKEND, or install a Vulkan driver such as lavapipe)")]
    NoAdapter,
    /// Only software adapters (CPU drivers such as lavapipe, llvmpipe, WARP or SwiftShader),
    /// which a policy of real GPUs only refuses.
    #[error("only a software adapter ({0}), which is slower than the CPU path")]
    SoftwareOnly(String),
    /// The adapter refused the device.
    #[error("could not open the GPU device: {0}")]
    Device(String),
    /// A buffer map or submission failed.
    #[error("GPU operation failed: {0}")]
    Failed(String),
    /// The work does not fit the device's limits.
    #[error("{0}")]
    TooLarge(String),
}

/// Which adapters a caller accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdapterPolicy {
    /// Any adapter, software ones (device type `Cpu`: lavapipe, llvmpipe, WARP, SwiftShader)
    /// included, as `--backend gpu` and the GPU tests want.
    Any,
    /// Real GPUs only: a software adapter runs these passes far slower than the CPU code does,
    /// so `--backend auto` treats it as no GPU.
    HardwareOnly,
}

/// The preference of an adapter of `device_type` under `policy`, lower first: discrete, then
/// integrated, then virtual, then other, then (policy `Any` only) software; `None` when the
/// policy refuses it.
pub fn adapter_rank(device_type: wgpu::DeviceType, policy: AdapterPolicy) -> Option<u8> {
    use wgpu::DeviceType::*;
    match (device_type, policy) {
        (DiscreteGpu, _) => Some(0),
        (IntegratedGpu, _) => Some(1),
        (VirtualGpu, _) => Some(2),
        (Other, _) => Some(3),
        (Cpu, AdapterPolicy::Any) => Some(4),
        (Cpu, AdapterPolicy::HardwareOnly) => None,
    }
}

/// Which of the adapters (`(name, device type)` in enumeration order) to open: the best rank
/// under `policy` among those whose name contains `name_filter` (lower case, as
/// `WGPU_ADAPTER_NAME` selects), the first of equals; `None` when none qualifies.
pub fn choose_adapter(
    adapters: &[(String, wgpu::DeviceType)],
    policy: AdapterPolicy,
    name_filter: Option<&str>,
) -> Option<usize> {
    let filter = name_filter.map(str::to_lowercase);
    adapters
        .iter()
        .enumerate()
        .filter(|(_, (name, _))| filter.as_deref().is_none_or(|f| name.to_lowercase().contains(f)))
        .filter_map(|(i, (_, t))| adapter_rank(*t, policy).map(|r| (r, i)))
        .min()
        .map(|(_, i)| i)
}

/// A device and queue with the adapter's description. Cheap to clone (shared handles).
#[derive(Clone)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says of itself (name, backend, device type).
    pub info: Arc<wgpu::AdapterInfo>,
    /// The first validation or device error wgpu reported, instead of its default panic.
    errors: Arc<Mutex<Option<String>>>,
}

impl GpuContext {
    /// Opens the best adapter headless, software ones included ([`AdapterPolicy::Any`]).
    pub fn new() -> Result<GpuContext, GpuError> {
        Self::with_policy(AdapterPolicy::Any)
    }

    /// Opens the best adapter `policy` accepts ([`choose_adapter`]), headless. `WGPU_BACKEND`
    /// (e.g. `vulkan`) limits the backends and `WGPU_ADAPTER_NAME` the names, as in wgpu's own
    /// tools.
    pub fn with_policy(policy: AdapterPolicy) -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::new_async(policy))
    }

    async fn new_async(policy: AdapterPolicy) -> Result<GpuContext, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let mut adapters = instance.enumerate_adapters(backends).await;
        let listed: Vec<(String, wgpu::DeviceType)> = adapters
            .iter()
            .map(|a| {
                let i = a.get_info();
                (i.name, i.device_type)
            })
            .collect();
        let filter = std::env::var("WGPU_ADAPTER_NAME").ok();
        let Some(pick) = choose_adapter(&listed, policy, filter.as_deref()) else {
            return Err(match choose_adapter(&listed, AdapterPolicy::Any, filter.as_deref()) {
                Some(i) => GpuError::SoftwareOnly(listed[i].0.clone()),
                None => GpuError::NoAdapter,
            });
        };
        let adapter = adapters.swap_remove(pick);
        let info = adapter.get_info();
        let limits = adapter.limits();
        let mut features = wgpu::Features::empty();
        if adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("levelsets"),
                required_features: features,
                // Ask for what the adapter has: big storage bindings decide how grids are sliced.
                required_limits: limits,
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self::from_device(device, queue, info))
    }

    /// Wraps a device the window (eframe / egui-wgpu) already created, so both share it.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> GpuContext {
        let errors = Arc::new(Mutex::new(None));
        let sink = errors.clone();
        // wgpu's default handler panics; keep the first error and report it as a GpuError.
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut slot) = sink.lock() {
                slot.get_or_insert_with(|| e.to_string());
            }
        }));
        GpuContext { device, queue, info: Arc::new(info), errors }
    }

    /// The first error wgpu reported since the device opened, if any.
    pub fn check(&self) -> Result<(), GpuError> {
        match self.errors.lock().ok().and_then(|e| e.clone()) {
            Some(e) => Err(GpuError::Failed(e)),
            None => Ok(()),
        }
    }

    /// "NAME (backend, device type)", as the commands print it.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {:?})", self.info.name, self.info.backend, self.info.device_type)
    }

    /// The largest storage buffer binding this device allows, in bytes.
    pub fn max_binding(&self) -> u64 {
        let l = self.device.limits();
        l.max_storage_buffer_binding_size.min(l.max_buffer_size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::DeviceType::{Cpu, DiscreteGpu, IntegratedGpu, Other, VirtualGpu};

    fn list(a: &[(&str, wgpu::DeviceType)]) -> Vec<(String, wgpu::DeviceType)> {
        a.iter().map(|(n, t)| (n.to_string(), *t)).collect()
    }

    #[test]
    fn auto_never_takes_a_software_adapter() {
        use AdapterPolicy::{Any, HardwareOnly};
        let lavapipe = ("llvmpipe (LLVM 15.0.6, 256 bits)", Cpu);
        let intel = ("Intel(R) UHD Graphics 620", IntegratedGpu);
        let nvidia = ("NVIDIA GeForce RTX 4090", DiscreteGpu);
        let virgl = ("virgl (Mesa)", VirtualGpu);
        let warp = ("Microsoft Basic Render Driver", Cpu);
        // (adapters in enumeration order, policy, name filter) -> the index chosen.
        type Row<'a> = (&'a [(&'a str, wgpu::DeviceType)], AdapterPolicy, Option<&'a str>, Option<usize>);
        let table: &[Row] = &[
            (&[lavapipe], HardwareOnly, None, None),
            (&[lavapipe], Any, None, Some(0)),
            (&[lavapipe, warp], HardwareOnly, None, None),
            (&[lavapipe, intel], HardwareOnly, None, Some(1)),
            (&[lavapipe, intel], Any, None, Some(1)),
            (&[intel, nvidia, lavapipe], HardwareOnly, None, Some(1)),
            (&[virgl, intel], HardwareOnly, None, Some(1)),
            (&[virgl, lavapipe], HardwareOnly, None, Some(0)),
            (&[("Unknown", Other), lavapipe], HardwareOnly, None, Some(0)),
            (&[nvidia, ("NVIDIA GeForce RTX 3060", DiscreteGpu)], HardwareOnly, None, Some(0)),
            (&[], Any, None, None),
            (&[intel, nvidia], HardwareOnly, Some("intel"), Some(0)),
            (&[intel, nvidia, lavapipe], Any, Some("LLVMPIPE"), Some(2)),
            (&[intel, nvidia, lavapipe], HardwareOnly, Some("llvmpipe"), None),
        ];
        for (adapters, policy, filter, want) in table {
            assert_eq!(choose_adapter(&list(adapters), *policy, *filter), *want, "{adapters:?} {policy:?} {filter:?}");
        }
    }
}
