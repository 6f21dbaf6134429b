//! The wgpu device and queue every pass is built on, created headless or taken from a window.

use std::sync::{Arc, Mutex};

/// Why the GPU path could not run.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter matched (no GPU, no software Vulkan such as lavapipe).
    #[error("no GPU adapter found (set WGPU_BACKEND, or install a Vulkan driver such as lavapipe)")]
    NoAdapter,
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
    /// Opens the best adapter headless. `WGPU_BACKEND` (e.g. `vulkan`) and `WGPU_ADAPTER_NAME`
    /// choose among several, as in wgpu's own tools.
    pub fn new() -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::new_async())
    }

    async fn new_async() -> Result<GpuContext, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = match wgpu::util::initialize_adapter_from_env(&instance, None).await {
            Ok(a) => a,
            Err(_) => instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                })
                .await
                .map_err(|_| GpuError::NoAdapter)?,
        };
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
