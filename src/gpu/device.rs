//! Opening a Vulkan device, preferring lavapipe, with Mesa's environment prepared first.

use super::error::{one_line, GpuError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// Where Mesa keeps compiled shaders for this device.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ShaderCache {
    /// Whatever the environment says (normally `~/.cache/mesa_shader_cache`): warm runs.
    #[default]
    Default,
    /// A new empty directory, deleted afterwards: the first frame pays the full LLVM compile.
    Fresh,
    /// This directory.
    Dir(PathBuf),
}

/// A triangle covering the whole viewport, so every pixel runs the fragment shader exactly once
/// (a quad's diagonal could make drivers shade some pixels in two triangles' quads).
pub const FULLSCREEN_WGSL: &str = "
@vertex
fn main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}
";

/// How to pick and set up the device.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GpuOptions {
    /// Case-insensitive substring of the adapter name; `None` prefers a CPU adapter (lavapipe)
    /// so that results are reproducible across machines.
    pub adapter: Option<String>,
    pub shader_cache: ShaderCache,
}

/// The adapter a result came from, for reports.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct AdapterSummary {
    pub name: String,
    /// `Cpu`, `DiscreteGpu`, `IntegratedGpu`, `VirtualGpu` or `Other`.
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
}

impl AdapterSummary {
    fn from_info(info: &wgpu::AdapterInfo) -> AdapterSummary {
        AdapterSummary {
            name: info.name.clone(),
            device_type: format!("{:?}", info.device_type),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
        }
    }
}

/// An open device and queue. Create one per process and reuse it; every job builds its own
/// pipeline and buffers.
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    adapter: AdapterSummary,
    created_ms: f64,
    /// Errors raised outside an error scope; wgpu would panic on them by default.
    stray_errors: Arc<Mutex<Vec<String>>>,
    // Dropped after the device, so Mesa is done with the directory when it is removed.
    _fresh_cache: Option<TempDir>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("adapter", &self.adapter)
            .finish()
    }
}

impl Gpu {
    /// Opens the device. Sets `XDG_RUNTIME_DIR` (when unset) and, if asked,
    /// `MESA_SHADER_CACHE_DIR` in this process's environment before creating the instance,
    /// because Mesa reads them then. Changing the environment is process-wide: create devices
    /// from one thread at a time, or use the worker (which sets them on a child process only).
    pub fn new(options: &GpuOptions) -> Result<Gpu, GpuError> {
        let start = Instant::now();
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            let dir = private_runtime_dir()?;
            std::env::set_var("XDG_RUNTIME_DIR", dir);
        }
        let fresh_cache = apply_shader_cache(&options.shader_cache)?;

        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        // Not the build-dependent default: debug builds would add debug info to every shader and
        // time differently from release builds. WGPU_DEBUG / WGPU_VALIDATION still work.
        desc.flags = wgpu::InstanceFlags::empty().with_env();
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
        let adapter = pick_adapter(adapters, options.adapter.as_deref())?;
        let summary = AdapterSummary::from_info(&adapter.get_info());

        // Everything the adapter offers: large storage buffers for probes, and storage buffers
        // in fragment shaders for capture.
        let desc = wgpu::DeviceDescriptor {
            label: Some("sdf-normals"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| GpuError::RequestDevice(one_line(&e.to_string())))?;
        let stray_errors = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&stray_errors);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(one_line(&e.to_string()));
            }
        }));
        Ok(Gpu {
            device,
            queue,
            adapter: summary,
            created_ms: start.elapsed().as_secs_f64() * 1e3,
            stray_errors,
            _fresh_cache: fresh_cache,
        })
    }

    pub fn adapter(&self) -> &AdapterSummary {
        &self.adapter
    }

    /// Milliseconds `new` took (instance, adapter, device).
    pub fn created_ms(&self) -> f64 {
        self.created_ms
    }

    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Runs `f` inside error scopes and returns its value with the first error it raised.
    /// Hands a validated naga module to the device as it is (no re-parse) and times it.
    pub(crate) fn naga_shader(
        &self,
        label: &str,
        module: &naga::Module,
    ) -> Result<(wgpu::ShaderModule, f64), GpuError> {
        let module = module.clone();
        let t = Instant::now();
        let (shader, err) = self.scoped(|| {
            self.device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
                })
        });
        let ms = t.elapsed().as_secs_f64() * 1e3;
        match err {
            Some(e) => Err(GpuError::Shader(e)),
            None => Ok((shader, ms)),
        }
    }

    /// The vertex shader every fragment job draws its one full-screen triangle with.
    pub(crate) fn fullscreen_vertex(&self) -> wgpu::ShaderModule {
        self.device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fullscreen triangle"),
                source: wgpu::ShaderSource::Wgsl(std::borrow::Cow::Borrowed(FULLSCREEN_WGSL)),
            })
    }

    /// A pipeline that runs `fragment`'s `main` over the full-screen triangle of `vertex`
    /// into one `format` target, unblended: what Shadertoy's passes are drawn with.
    pub(crate) fn fullscreen_pipeline(
        &self,
        label: &str,
        layout: &wgpu::PipelineLayout,
        vertex: &wgpu::ShaderModule,
        fragment: &wgpu::ShaderModule,
        format: wgpu::TextureFormat,
    ) -> wgpu::RenderPipeline {
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: vertex,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: fragment,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
    }

    /// The pipeline layout of the one bind group every job uses.
    pub(crate) fn pipeline_layout(
        &self,
        label: &str,
        group: &wgpu::BindGroupLayout,
    ) -> wgpu::PipelineLayout {
        self.device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(group)],
                immediate_size: 0,
            })
    }

    pub(crate) fn scoped<T>(&self, f: impl FnOnce() -> T) -> (T, Option<String>) {
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let internal = self.device.push_error_scope(wgpu::ErrorFilter::Internal);
        let value = f();
        let errors = [internal.pop(), memory.pop(), validation.pop()]
            .into_iter()
            .filter_map(pollster::block_on)
            .map(|e| one_line(&e.to_string()))
            .collect::<Vec<_>>();
        (value, errors.into_iter().next())
    }

    /// Errors that escaped every scope since the last call.
    pub(crate) fn take_stray_errors(&self) -> Option<String> {
        let mut v = self.stray_errors.lock().ok()?;
        let first = v.first().cloned();
        v.clear();
        first
    }

    /// Blocks until the queue is idle.
    pub(crate) fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Execution(one_line(&e.to_string())))
    }
}

fn pick_adapter(
    adapters: Vec<wgpu::Adapter>,
    wanted: Option<&str>,
) -> Result<wgpu::Adapter, GpuError> {
    if adapters.is_empty() {
        return Err(GpuError::NoDevice);
    }
    if let Some(wanted) = wanted {
        let needle = wanted.to_lowercase();
        let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        return match names
            .iter()
            .position(|n| n.to_lowercase().contains(&needle))
        {
            Some(i) => Ok(adapters.into_iter().nth(i).ok_or(GpuError::NoDevice)?),
            None => Err(GpuError::AdapterNotFound {
                wanted: wanted.to_string(),
                available: names,
            }),
        };
    }
    let cpu = adapters
        .iter()
        .position(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
        .unwrap_or(0);
    adapters.into_iter().nth(cpu).ok_or(GpuError::NoDevice)
}

/// Points Mesa's shader cache where asked. Returns the directory to delete later, if fresh.
fn apply_shader_cache(cache: &ShaderCache) -> Result<Option<TempDir>, GpuError> {
    // The value the process started with, so `Default` after `Fresh` means the default again.
    // The environment is only written when it must change: other threads (Mesa's included) may
    // be reading it.
    static ORIGINAL: OnceLock<Option<std::ffi::OsString>> = OnceLock::new();
    static CHANGED: AtomicBool = AtomicBool::new(false);
    let original = ORIGINAL.get_or_init(|| std::env::var_os("MESA_SHADER_CACHE_DIR"));
    match cache {
        ShaderCache::Default => {
            if CHANGED.swap(false, Ordering::SeqCst) {
                match original {
                    Some(v) => std::env::set_var("MESA_SHADER_CACHE_DIR", v),
                    None => std::env::remove_var("MESA_SHADER_CACHE_DIR"),
                }
            }
            Ok(None)
        }
        ShaderCache::Dir(dir) => {
            CHANGED.store(true, Ordering::SeqCst);
            std::env::set_var("MESA_SHADER_CACHE_DIR", dir);
            Ok(None)
        }
        ShaderCache::Fresh => {
            let dir = TempDir::new("shader-cache")?;
            CHANGED.store(true, Ordering::SeqCst);
            std::env::set_var("MESA_SHADER_CACHE_DIR", dir.path());
            Ok(Some(dir))
        }
    }
}

/// A private (0700) per-user directory for `XDG_RUNTIME_DIR`, which Mesa complains about when
/// unset. Shared by all runs of one user, so nothing piles up in the temp directory.
pub(crate) fn private_runtime_dir() -> Result<PathBuf, GpuError> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let uid = std::fs::metadata("/proc/self").map(|m| m.uid()).ok();
    let name = match uid {
        Some(uid) => format!("sdf-normals-runtime-{uid}"),
        None => format!("sdf-normals-runtime-pid{}", std::process::id()),
    };
    let dir = std::env::temp_dir().join(name);
    let fail = |e: std::io::Error| {
        GpuError::RequestDevice(format!(
            "cannot create runtime directory {}: {e}",
            dir.display()
        ))
    };
    match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let meta = std::fs::symlink_metadata(&dir).map_err(fail)?;
            let ours = uid.is_none_or(|u| meta.uid() == u);
            if !meta.is_dir() || !ours || meta.permissions().mode() & 0o077 != 0 {
                // Someone else's or too open: use a new one of our own instead.
                return Ok(TempDir::new("runtime")?.keep());
            }
        }
        Err(e) => return Err(fail(e)),
    }
    Ok(dir)
}

/// An empty Mesa shader cache directory, removed on drop: for jobs that share one cache of
/// their own (see [`RenderJob::shader_cache`](super::RenderJob::shader_cache)).
#[derive(Debug)]
pub struct TempCacheDir(TempDir);

impl TempCacheDir {
    pub fn new() -> Result<TempCacheDir, GpuError> {
        Ok(TempCacheDir(TempDir::new("shader-cache")?))
    }

    pub fn path(&self) -> &Path {
        self.0.path()
    }
}

/// A uniquely named 0700 directory under the temp directory, removed on drop.
#[derive(Debug)]
pub(crate) struct TempDir {
    path: Option<PathBuf>,
}

impl TempDir {
    pub(crate) fn new(purpose: &str) -> Result<TempDir, GpuError> {
        use std::os::unix::fs::DirBuilderExt;
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let path = std::env::temp_dir().join(format!(
            "sdf-normals-{purpose}-{}-{nanos}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::DirBuilder::new()
            .mode(0o700)
            .create(&path)
            .map_err(|e| {
                GpuError::RequestDevice(format!("cannot create {}: {e}", path.display()))
            })?;
        Ok(TempDir { path: Some(path) })
    }

    pub(crate) fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new(""))
    }

    /// Keeps the directory on disk and returns its path.
    fn keep(mut self) -> PathBuf {
        self.path.take().unwrap_or_default()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if let Some(p) = &self.path {
            let _ = std::fs::remove_dir_all(p);
        }
    }
}
