//! The wgpu side of the GPU backend: a headless instance (no surface), adapter listing and
//! choice, and a device with the WebGPU default limits clamped to what the adapter offers.

use std::fmt;
use std::sync::{Arc, Mutex};

/// What `devices` prints about one adapter, and what error messages list.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct AdapterSummary {
    /// Position in wgpu's enumeration order.
    pub index: usize,
    pub name: String,
    /// `Vulkan`, `Metal`, `Dx12`, `Gl`, ...
    pub backend: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `VirtualGpu`, `Cpu`, `Other`.
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    /// The adapter can run compute shaders (downlevel flag COMPUTE_SHADERS).
    pub compute: bool,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
    /// Bytes.
    pub max_storage_buffer_binding_size: u64,
    /// Bytes.
    pub max_buffer_size: u64,
    pub max_storage_buffers_per_shader_stage: u32,
    pub subgroup_min_size: u32,
    pub subgroup_max_size: u32,
}

impl AdapterSummary {
    fn of(index: usize, a: &wgpu::Adapter) -> Self {
        let info = a.get_info();
        let l = a.limits();
        let compute = a
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS);
        Self {
            index,
            name: info.name,
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: info.driver,
            driver_info: info.driver_info,
            compute,
            max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_buffer_size: l.max_buffer_size,
            max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
            subgroup_min_size: info.subgroup_min_size,
            subgroup_max_size: info.subgroup_max_size,
        }
    }

    /// Compute shaders and the kernel's storage buffers per stage.
    pub fn can_run_the_kernel(&self) -> bool {
        self.compute
            && self.max_storage_buffers_per_shader_stage
                >= crate::tune::gpu::layout::STORAGE_BUFFERS
    }

    /// `name (backend, type)`.
    pub fn label(&self) -> String {
        format!("{} ({}, {})", self.name, self.backend, self.device_type)
    }

    /// Preference order for `auto`: discrete > integrated > virtual > CPU > other; native
    /// compute APIs (Vulkan, Metal, DX12) before GL.
    fn rank(&self) -> (u8, u8) {
        let t = match self.device_type.as_str() {
            "DiscreteGpu" => 0,
            "IntegratedGpu" => 1,
            "VirtualGpu" => 2,
            "Cpu" => 3,
            _ => 4,
        };
        let b = if self.backend == "Gl" { 1 } else { 0 };
        (b, t)
    }
}

/// Comma-separated adapter labels, or `none` (for error messages).
pub fn list_labels(found: &[AdapterSummary]) -> String {
    if found.is_empty() {
        return "none".into();
    }
    found
        .iter()
        .map(|a| a.label())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why no device could be opened.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AdapterError {
    /// wgpu found no adapter that can run compute shaders.
    NoAdapter { found: Vec<AdapterSummary> },
    /// `--adapter SUBSTRING` matched none of them.
    NoMatch {
        filter: String,
        found: Vec<AdapterSummary>,
    },
    /// The adapter refused to open a device.
    Device { adapter: String, msg: String },
}

impl fmt::Display for AdapterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AdapterError::NoAdapter { found } => write!(
                f,
                "no GPU adapter with compute shaders and {} storage buffers per stage found (adapters seen: {}; on Linux without a GPU install mesa-vulkan-drivers for lavapipe; WGPU_BACKEND restricts the backends)",
                crate::tune::gpu::layout::STORAGE_BUFFERS,
                list_labels(found)
            ),
            AdapterError::NoMatch { filter, found } => write!(
                f,
                "--adapter {filter:?} matches no adapter with compute shaders (found: {})",
                list_labels(found)
            ),
            AdapterError::Device { adapter, msg } => write!(f, "cannot open a device on {adapter}: {msg}"),
        }
    }
}

/// The instance every part of the backend uses: no display handle; `WGPU_BACKEND`,
/// `WGPU_DEBUG`, ... from the environment as wgpu defines them. Without `WGPU_BACKEND` only
/// the native compute APIs (Vulkan, Metal, DX12) are probed: probing GL opens EGL/X11/Wayland
/// connections and prints driver noise on headless machines; `WGPU_BACKEND=gl` opts in.
pub fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if wgpu::Backends::from_env().is_none() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
}

/// Every adapter wgpu can see, with or without compute support, in enumeration order.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let inst = instance();
    let adapters = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()));
    adapters
        .iter()
        .enumerate()
        .map(|(i, a)| AdapterSummary::of(i, a))
        .collect()
}

/// An open device on the chosen adapter.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub summary: AdapterSummary,
    /// Limits the device was opened with (WebGPU defaults clamped to the adapter's).
    pub limits: wgpu::Limits,
    /// Set by wgpu when the device is lost or an uncaptured error happens; checked after
    /// every wait so that a failure becomes [`crate::Error::Backend`] instead of a panic.
    pub fault: Arc<Mutex<Option<String>>>,
}

impl GpuContext {
    /// Opens a device. `filter`: case-insensitive substring of the adapter name or backend
    /// (e.g. `llvmpipe`, `nvidia`, `vulkan`); `None` takes the best-ranked adapter.
    pub fn open(filter: Option<&str>) -> Result<Self, AdapterError> {
        let instance = instance();
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let found: Vec<AdapterSummary> = adapters
            .iter()
            .enumerate()
            .map(|(i, a)| AdapterSummary::of(i, a))
            .collect();
        let mut usable: Vec<usize> = (0..adapters.len())
            .filter(|&i| found[i].can_run_the_kernel())
            .collect();
        if let Some(flt) = filter {
            let needle = flt.to_lowercase();
            usable.retain(|&i| {
                let s = &found[i];
                s.name.to_lowercase().contains(&needle)
                    || s.backend.to_lowercase().contains(&needle)
            });
            if usable.is_empty() {
                return Err(AdapterError::NoMatch {
                    filter: flt.to_string(),
                    found,
                });
            }
        }
        let Some(&pick) = usable.iter().min_by_key(|&&i| (found[i].rank(), i)) else {
            return Err(AdapterError::NoAdapter { found });
        };
        let summary = found[pick].clone();
        let adapter = adapters
            .into_iter()
            .nth(pick)
            .expect("index from enumeration");
        let mut limits = wgpu::Limits::default().or_worse_values_from(&adapter.limits());
        // One more storage buffer than WebGPU's default guarantee (the per-candidate
        // parameters); every adapter kept above offers it.
        limits.max_storage_buffers_per_shader_stage = limits
            .max_storage_buffers_per_shader_stage
            .max(crate::tune::gpu::layout::STORAGE_BUFFERS);
        let desc = wgpu::DeviceDescriptor {
            label: Some("swarmfield sweep"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc)).map_err(|e| {
            AdapterError::Device {
                adapter: summary.label(),
                msg: e.to_string(),
            }
        })?;
        let fault = Arc::new(Mutex::new(None::<String>));
        let f1 = fault.clone();
        device.set_device_lost_callback(move |reason, msg| {
            let mut g = f1.lock().unwrap_or_else(|e| e.into_inner());
            g.get_or_insert_with(|| format!("device lost ({reason:?}): {msg}"));
        });
        let f2 = fault.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut g = f2.lock().unwrap_or_else(|e| e.into_inner());
            g.get_or_insert_with(|| format!("wgpu error: {}", e.to_string().replace('\n', " ")));
        }));
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            summary,
            limits,
            fault,
        })
    }

    /// The first fault wgpu reported, if any.
    pub fn fault(&self) -> Option<String> {
        self.fault.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}
