//! What a caller asks the GPU to do and what comes back. The same types serve the in-process
//! [`Gpu`](super::Gpu) and the watchdog [`Worker`](super::Worker).

use super::device::{AdapterSummary, ShaderCache};
use super::error::GpuError;
use super::loops::{LoopCounts, LoopSummary};
use super::textures::{set_channel_resolutions, ChannelTexture};
use crate::glsl::shadertoy::{FrameInputs, InputLayout};
use crate::image::RgbaImage;

/// A std430 storage buffer the shader reads and writes (`layout(std430, set = 0, binding = N)
/// buffer`). It starts with `data` (its size is `data.len()`, a nonzero multiple of 4), keeps its
/// contents across all frames or dispatches of a job, and is read back after the last one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StorageBuffer {
    pub binding: u32,
    pub data: Vec<u8>,
}

impl StorageBuffer {
    /// A zero-filled buffer of `bytes` bytes.
    pub fn zeroed(binding: u32, bytes: usize) -> StorageBuffer {
        StorageBuffer {
            binding,
            data: vec![0; bytes],
        }
    }
}

/// Which frames of a render are read back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ImageReadback {
    #[default]
    All,
    Last,
    /// Timing runs: nothing is copied off the render target.
    None,
}

/// Render a harnessed fragment shader offscreen.
#[derive(Debug, Clone)]
pub struct RenderJob {
    /// A module with a fragment entry point `main` writing `layout(location = 0) out vec4`.
    pub module: naga::Module,
    /// The bindings it declares; exactly these are bound.
    pub layout: InputLayout,
    pub width: u32,
    pub height: u32,
    /// One frame each, rendered in order. At least one.
    pub frames: Vec<FrameInputs>,
    /// A texture for every channel in `layout` (see [`channel_textures`](super::channel_textures)).
    pub channels: Vec<(u8, ChannelTexture)>,
    /// Storage buffers visible to the fragment shader, for capturing per-pixel values.
    pub storage: Vec<StorageBuffer>,
    /// Every frame starts its storage buffers from their `data` and reads them back after it
    /// (so one job captures several frames); otherwise they keep their contents across frames
    /// and are read back once, after the last.
    pub storage_per_frame: bool,
    pub readback: ImageReadback,
    /// Count every invocation's loop iterations and whether the driver's loop limit cut them
    /// short, per pixel and frame (see [`LoopCounts`]).
    pub count_loops: bool,
    /// Mesa's shader cache for this job instead of the runner's: the watchdog
    /// [`Worker`](super::Worker) gives it to the child process; the in-process
    /// [`Gpu`](super::Gpu), whose cache is its process's, refuses anything but `Default`.
    pub shader_cache: Option<ShaderCache>,
}

impl RenderJob {
    /// One frame at time 0 with procedural channel textures (and their `iChannelResolution`),
    /// every image read back.
    pub fn new(module: naga::Module, layout: InputLayout, width: u32, height: u32) -> RenderJob {
        let channels: Vec<_> = layout
            .channels
            .iter()
            .map(|&(i, kind)| (i, ChannelTexture::procedural(kind)))
            .collect();
        let mut frames = vec![FrameInputs::at(0.0, 0, width, height)];
        set_channel_resolutions(&mut frames, &channels);
        RenderJob {
            module,
            layout,
            width,
            height,
            frames,
            channels,
            storage: Vec::new(),
            storage_per_frame: false,
            readback: ImageReadback::All,
            count_loops: false,
            shader_cache: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderTimings {
    /// `create_shader_module`: wgpu's validation of the module.
    pub shader_module_ms: f64,
    /// `create_render_pipeline`: SPIR-V generation and the driver's pipeline object. lavapipe
    /// does not compile here.
    pub pipeline_ms: f64,
    /// The first frame, submit to completion, including lavapipe's LLVM compile (unless the
    /// shader was in Mesa's disk cache).
    pub first_frame_ms: f64,
    /// Every later frame, submit to completion.
    pub later_frames_ms: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RenderOutput {
    pub adapter: AdapterSummary,
    pub timings: RenderTimings,
    /// In display orientation, row 0 = top of the picture as Shadertoy shows it. The harness
    /// flips y in its `main` (Shadertoy's `fragCoord` has y up, Vulkan's framebuffer has y
    /// down), so framebuffer row 0 already is the top and is returned as is. One image per
    /// frame for `ImageReadback::All`, the last frame's only for `Last`, none for `None`.
    pub images: Vec<RgbaImage>,
    /// Final contents of `RenderJob::storage`, in the same order; with
    /// `RenderJob::storage_per_frame`, every frame's, frame after frame.
    pub storage: Vec<Vec<u8>>,
    /// With `RenderJob::count_loops`: one per frame, or why the counting build could not be
    /// made (the frames were rendered without it). `None` when not asked.
    pub loops: Option<Result<Vec<LoopCounts>, String>>,
}

/// How many compute invocations to launch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Dispatch {
    /// At least this many invocations of a module whose workgroup size is `(X, 1, 1)`. Beyond
    /// the device's per-dimension limit (65,535 workgroups) the grid becomes 2D, so a shader
    /// must compute its index as
    /// `gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * X` and return
    /// when it is `>= n` (the grid is rounded up to whole workgroups and rows).
    Invocations(u64),
    /// Exactly this grid of workgroups.
    Workgroups([u32; 3]),
}

/// Run a compute shader (a probe evaluating functions over many inputs).
#[derive(Debug, Clone)]
pub struct ComputeJob {
    /// A module with a compute entry point `main`.
    pub module: naga::Module,
    pub layout: InputLayout,
    /// One dispatch each, in order; their uniform values. At least one.
    pub frames: Vec<FrameInputs>,
    pub channels: Vec<(u8, ChannelTexture)>,
    pub storage: Vec<StorageBuffer>,
    pub dispatch: Dispatch,
    /// Count every invocation's loop iterations and whether the driver's loop limit cut them
    /// short, over all dispatches (see [`LoopSummary`]).
    pub count_loops: bool,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ComputeTimings {
    pub shader_module_ms: f64,
    pub pipeline_ms: f64,
    /// Includes lavapipe's LLVM compile.
    pub first_dispatch_ms: f64,
    pub later_dispatches_ms: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ComputeOutput {
    pub adapter: AdapterSummary,
    pub timings: ComputeTimings,
    /// The grid actually dispatched.
    pub workgroups: [u32; 3],
    /// Final contents of `ComputeJob::storage`, in the same order.
    pub storage: Vec<Vec<u8>>,
    /// With `ComputeJob::count_loops`: the loop counts, or why the counting build could not be
    /// made. `None` when not asked.
    pub loops: Option<Result<LoopSummary, String>>,
}

/// Anything that runs jobs: the in-process [`Gpu`](super::Gpu) or the watchdog
/// [`Worker`](super::Worker). `Sync`, so that independent jobs (the original's and the
/// rewrite's renders) can run at once, each on a thread of its own.
pub trait GpuRunner: Sync {
    fn render(&self, job: &RenderJob) -> Result<RenderOutput, GpuError>;
    fn compute(&self, job: &ComputeJob) -> Result<ComputeOutput, GpuError>;
}
