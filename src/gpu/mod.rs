//! The device layer shared by the GPU scorer and the GPU renderer: adapter choice
//! ([`list_adapters`], [`AdapterFilter`]), the device with its limits, error scopes and
//! device loss turned into library errors ([`Gpu`]), and the bind-group helpers both use.

mod adapters;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::error::{Error, Result};
use adapters::{adapters, is_hardware, rank, summary};
pub use adapters::{list_adapters, AdapterFilter, AdapterSummary};

/// How long a submission may run before the device is reported as hung.
const SUBMISSION_TIMEOUT: Duration = Duration::from_secs(600);

/// An open device with its queue, the adapter it came from, and a record of errors the
/// device reported outside an error scope (and of its loss).
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is.
    pub adapter: AdapterSummary,
    /// The limits the device was created with (the adapter's own).
    pub limits: wgpu::Limits,
    failure: Arc<Mutex<Option<String>>>,
}

impl Gpu {
    /// Opens the best adapter that `filter` accepts and whose name contains `name`
    /// (case-insensitive), with the adapter's own limits.
    pub fn open(filter: AdapterFilter, name: Option<&str>) -> Result<Self> {
        let mut candidates: Vec<wgpu::Adapter> = adapters()
            .into_iter()
            .filter(|a| filter == AdapterFilter::Any || is_hardware(&a.get_info()))
            .filter(|a| {
                name.is_none_or(|n| a.get_info().name.to_lowercase().contains(&n.to_lowercase()))
            })
            .collect();
        candidates.sort_by_key(|a| rank(&a.get_info()));
        let Some(adapter) = candidates.into_iter().next() else {
            let what = match (filter, name) {
                (_, Some(n)) => format!("no adapter whose name contains '{n}' (see `graspmap devices`)"),
                (AdapterFilter::Hardware, None) => "no hardware GPU adapter".to_string(),
                (AdapterFilter::Any, None) => "no wgpu adapter on this machine (install a Vulkan driver, e.g. mesa-vulkan-drivers)".to_string(),
            };
            return Err(Error::Gpu(what));
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("graspmap"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&descriptor))
            .map_err(|e| Error::Gpu(format!("{}: cannot open the device: {e}", info.name)))?;
        let failure = Arc::new(Mutex::new(None));
        let lost = failure.clone();
        device.set_device_lost_callback(move |reason, message| {
            *lost.lock().expect("failure lock") =
                Some(format!("device lost ({reason:?}): {message}"));
        });
        let uncaptured = failure.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            uncaptured
                .lock()
                .expect("failure lock")
                .get_or_insert_with(|| e.to_string());
        }));
        Ok(Gpu {
            device,
            queue,
            adapter: summary(&info),
            limits,
            failure,
        })
    }

    /// Runs `f` inside validation and out-of-memory error scopes; an error in either, or a
    /// lost device, becomes [`Error::Gpu`].
    pub fn checked<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T> {
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let errors = [
            pollster::block_on(validation.pop()),
            pollster::block_on(memory.pop()),
        ];
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        self.healthy()?;
        Ok(value)
    }

    /// An error if the device was lost or reported an error outside a scope.
    pub fn healthy(&self) -> Result<()> {
        match self.failure.lock().expect("failure lock").as_ref() {
            Some(message) => Err(Error::Gpu(message.clone())),
            None => Ok(()),
        }
    }

    /// Waits for all submitted work, with a time-out, and reports a lost device.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(SUBMISSION_TIMEOUT),
            })
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
        self.healthy()
    }

    /// A buffer holding `contents`.
    pub fn buffer_init(
        &self,
        label: &str,
        contents: &[u8],
        usage: wgpu::BufferUsages,
    ) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
    }

    /// A bind group of `buffers`, whole, at bindings 0, 1, 2… in order.
    pub fn bind_buffers(
        &self,
        label: &str,
        layout: &wgpu::BindGroupLayout,
        buffers: &[&wgpu::Buffer],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry<'_>> = buffers
            .iter()
            .enumerate()
            .map(|(i, buffer)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &entries,
        })
    }

    /// Copies `size` bytes of `buffer` (which must have `COPY_SRC`) back to the CPU.
    pub fn read_back(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("graspmap read-back"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("read-back"),
            });
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.queue.submit([encoder.finish()]);
        let mapped = Arc::new(Mutex::new(None));
        let done = mapped.clone();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            *done.lock().expect("map lock") = Some(r);
        });
        self.wait()?;
        match mapped.lock().expect("map lock").take() {
            Some(Ok(())) => {}
            Some(Err(e)) => return Err(Error::Gpu(format!("mapping the results: {e}"))),
            None => return Err(Error::Gpu("the results were never mapped".into())),
        }
        let bytes = staging
            .get_mapped_range(..)
            .map_err(|e| Error::Gpu(format!("reading the results: {e}")))?
            .to_vec();
        staging.unmap();
        Ok(bytes)
    }
}

/// A bind group layout entry of a whole buffer at `binding`: a uniform, or a storage buffer
/// (read-only or not), seen by the `visibility` stages.
pub fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// On a headless machine Mesa's window-system probing (libwayland, when wgpu creates its
/// Vulkan instance) prints `XDG_RUNTIME_DIR is invalid or not set in the environment` for
/// every adapter search. When the variable names no folder, point it at a private, empty
/// one of our own (mode 0700), before any thread starts and before the first adapter
/// search: there is no display to find there, and nothing is printed.
pub fn quiet_window_system() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir()) {
            return;
        }
        let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
            return;
        };
        let dir = std::env::temp_dir().join(format!("graspmap-runtime-{uid}"));
        let ready = std::fs::create_dir_all(&dir).is_ok()
            && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
            && std::fs::metadata(&dir).is_ok_and(|m| m.uid() == uid);
        if ready {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}
