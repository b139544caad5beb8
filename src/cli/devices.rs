//! `graspmap devices`: the wgpu adapters on this machine.

/// Runs `graspmap devices`.
pub(super) fn run() -> anyhow::Result<()> {
    let adapters = graspmap::gpu::list_adapters();
    if adapters.is_empty() {
        println!("no wgpu adapter found (install a Vulkan driver, e.g. mesa-vulkan-drivers); the CPU backend still works");
    }
    for a in adapters {
        println!(
            "{:<40} {:<8} {:<14} {}",
            a.name, a.backend, a.device_type, a.driver
        );
    }
    Ok(())
}
