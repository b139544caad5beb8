//! The adapters wgpu finds: what `graspmap devices` lists, and which one `auto` prefers
//! (a hardware GPU first, a software adapter such as lavapipe last).

/// What `graspmap devices` lists about an adapter.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. "NVIDIA H100" or "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub name: String,
    /// Vulkan, Metal, Dx12 or Gl.
    pub backend: String,
    /// DiscreteGpu, IntegratedGpu, VirtualGpu, Cpu or Other.
    pub device_type: String,
    /// The driver and its version.
    pub driver: String,
}

/// Which adapters an adapter search accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdapterFilter {
    /// Only hardware GPUs (discrete, integrated, virtual): what `--backend auto` wants.
    Hardware,
    /// Any adapter, software ones included: what `--backend gpu` accepts.
    Any,
}

pub(super) fn summary(info: &wgpu::AdapterInfo) -> AdapterSummary {
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
    }
}

pub(super) fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let device = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (device, backend)
}

pub(super) fn is_hardware(info: &wgpu::AdapterInfo) -> bool {
    matches!(
        info.device_type,
        wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
    )
}

/// The adapters of the primary backends (Vulkan, Metal, DX12), or of GL when those have none.
pub(super) fn adapters() -> Vec<wgpu::Adapter> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let primary = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
    if !primary.is_empty() {
        return primary;
    }
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::GL))
}

/// Every adapter wgpu finds on this machine, best first.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let mut infos: Vec<wgpu::AdapterInfo> = adapters().iter().map(|a| a.get_info()).collect();
    infos.sort_by_key(rank);
    infos.iter().map(summary).collect()
}
