//! Getting a device, kept apart from running on one, so that tests and the command line can
//! share a device or bring their own.

use crate::error::{Error, Result};

/// A wgpu device and queue, with what the adapter said about itself.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// The limits the device was created with (the adapter's own, not wgpu's defaults).
    pub limits: wgpu::Limits,
}

impl GpuContext {
    /// Finds an adapter (a real GPU first; a software one such as lavapipe when it is the only
    /// one) and opens a device with the adapter's full limits.
    ///
    /// Errors with [`Error::Gpu`] when no adapter exists: there is no silent fallback.
    pub fn new() -> Result<Self> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
        let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 3,
            wgpu::DeviceType::Cpu => 4,
        };
        let adapter = adapters.into_iter().min_by_key(rank).ok_or_else(|| {
            Error::gpu(
                "no Vulkan adapter found (install a GPU driver, or Mesa lavapipe: \
                 apt-get install mesa-vulkan-drivers libvulkan1)",
            )
        })?;
        Self::from_adapter(adapter)
    }

    /// Opens a device on a given adapter, asking for the adapter's own limits (wgpu's
    /// defaults would cap buffers at 256 MiB).
    pub fn from_adapter(adapter: wgpu::Adapter) -> Result<Self> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("tvdenoise"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::gpu(format!("could not open a device on {}: {e}", info.name)))?;
        Ok(GpuContext {
            device,
            queue,
            info,
            limits,
        })
    }

    /// One line naming the adapter: "NVIDIA H100 (DiscreteGpu, Vulkan)".
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.device_type, self.info.backend
        )
    }

    /// True when the adapter is a CPU implementation such as lavapipe.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }
}

/// For tests: a context, or `None` after a loud message when no adapter exists. With the
/// environment variable `TVDENOISE_REQUIRE_GPU=1` (set by CI) a missing adapter panics, so a
/// CI machine without lavapipe fails instead of passing silently.
pub fn context_for_tests(test: &str) -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var("TVDENOISE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("{test}: TVDENOISE_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("SKIPPED {test}: {e} (set TVDENOISE_REQUIRE_GPU=1 to make this a failure)");
            None
        }
    }
}
