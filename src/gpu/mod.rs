//! The GPU layer: render harnessed Shadertoy shaders and run compute probes on a Vulkan device
//! (lavapipe by default), with timings.
//!
//! Why it is shaped this way:
//!
//! - Jobs take a validated `naga::Module` rather than GLSL: the harness and the rewriter own the
//!   source, and wgpu takes naga IR directly (`ShaderSource::Naga`), so nothing is re-parsed.
//! - Bindings come from [`crate::glsl::shadertoy::InputLayout`], the same description the harness
//!   declares from, so a binding or offset cannot disagree between the two.
//! - lavapipe compiles with LLVM at the first draw or dispatch, not at pipeline creation, so the
//!   timings separate module creation, pipeline creation, the first frame (compile included)
//!   and later frames (steady state).
//! - A shader that never terminates would hang the driver forever, so [`Worker`] runs a job in
//!   a child process (`sdf-normals __gpu-worker`) and kills it at a deadline. [`Gpu`] runs the
//!   same job in-process for callers that trust their shaders; both implement [`GpuRunner`].
//! - Channel textures are procedural and deterministic so that renders are reproducible on any
//!   machine without asset files.

mod bindings;
mod compute;
mod device;
mod error;
mod job;
mod loops;
mod multipass;
mod progress;
mod render;
mod textures;
mod wire;
mod worker;

pub use compute::workgroup_grid;
pub use device::FULLSCREEN_WGSL;
pub use device::{AdapterSummary, Gpu, GpuOptions, ShaderCache, TempCacheDir};
pub use error::{GpuError, NO_DEVICE_MESSAGE};
pub use job::{
    ComputeJob, ComputeOutput, ComputeTimings, Dispatch, GpuRunner, ImageReadback, RenderJob,
    RenderOutput, RenderTimings, StorageBuffer,
};
pub use loops::{LoopCounts, LoopSummary, LOOP_LIMIT};

/// The SPIR-V options of every module the device runs, and of the sizes `measure` reports:
/// naga's defaults without debug names. naga's default turns the names on in debug builds
/// only, so the same scene's word counts (and the code the driver got) differed between a
/// debug and a release build of this tool, by 10 % on `fixtures/check/forward.glsl`. Without
/// names the words count the code alone. (`emit` writes names on purpose: its output is for
/// reading; see `emit::spirv_options`.)
pub fn spirv_options() -> naga::back::spv::Options<'static> {
    let mut o = naga::back::spv::Options::default();
    o.flags.remove(naga::back::spv::WriterFlags::DEBUG);
    o
}
pub use multipass::{ChannelInput, MultipassJob, MultipassOutput, PassJob};
pub use progress::{NoProgress, Progress};
pub use textures::{channel_textures, parse_channel_arg, set_channel_resolutions, ChannelTexture};
pub use wire::WireFormat;
pub use worker::{serve_worker, Worker, WORKER_ARG};

impl Gpu {
    /// Renders in this process: no watchdog, so only for shaders known to terminate.
    pub fn render(&self, job: &RenderJob) -> Result<RenderOutput, GpuError> {
        render::render(self, job)
    }

    /// Runs a compute job in this process (no watchdog).
    pub fn compute(&self, job: &ComputeJob) -> Result<ComputeOutput, GpuError> {
        compute::compute(self, job)
    }
}

impl GpuRunner for Gpu {
    fn render(&self, job: &RenderJob) -> Result<RenderOutput, GpuError> {
        render::render(self, job)
    }

    fn compute(&self, job: &ComputeJob) -> Result<ComputeOutput, GpuError> {
        compute::compute(self, job)
    }
}
