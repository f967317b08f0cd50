//! What can go wrong on the GPU side, as one enum that also crosses the worker pipe.

use std::fmt;

/// Printed by [`GpuError::NoDevice`]; also what the tests fail with when CI lacks lavapipe.
pub const NO_DEVICE_MESSAGE: &str =
    "no Vulkan device found (install lavapipe: apt-get install mesa-vulkan-drivers)";

/// Every GPU failure. Messages are one line, so the CLI can print them as they are.
///
/// It is serialisable because the watchdog's child process reports its errors through a pipe and
/// the parent must return the same variant (a missing device stays `NoDevice`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum GpuError {
    /// No Vulkan adapter at all.
    NoDevice,
    /// `--adapter NAME` matched none of the adapters present.
    AdapterNotFound {
        wanted: String,
        available: Vec<String>,
    },
    /// The adapter refused to create a device.
    RequestDevice(String),
    /// The job itself is unusable (sizes, bindings, missing channel texture, wrong entry point).
    Input(String),
    /// The module could not be turned into a shader module (naga or wgpu rejected it).
    Shader(String),
    /// wgpu rejected the pipeline (usually: the shader's bindings do not match the layout).
    Pipeline(String),
    /// wgpu reported an error while running frames or dispatches, or reading results back.
    Execution(String),
    /// A channel image could not be loaded.
    Texture { path: String, reason: String },
    /// The watchdog killed the worker.
    Timeout { seconds: f64 },
    /// The worker could not be started, died, or answered something unreadable.
    Worker(String),
}

impl fmt::Display for GpuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GpuError::NoDevice => f.write_str(NO_DEVICE_MESSAGE),
            GpuError::AdapterNotFound { wanted, available } => write!(
                f,
                "no Vulkan adapter name contains '{wanted}' (available: {})",
                available.join(", ")
            ),
            GpuError::RequestDevice(m) => write!(f, "cannot create a device: {m}"),
            GpuError::Input(m) => write!(f, "invalid GPU job: {m}"),
            GpuError::Shader(m) => write!(f, "shader rejected: {m}"),
            GpuError::Pipeline(m) => write!(f, "pipeline rejected: {m}"),
            GpuError::Execution(m) => write!(f, "GPU execution failed: {m}"),
            GpuError::Texture { path, reason } => {
                write!(f, "cannot load channel texture {path}: {reason}")
            }
            GpuError::Timeout { seconds } => write!(
                f,
                "GPU work did not finish within the {seconds} s limit (the shader may not \
                 terminate); the worker was killed"
            ),
            GpuError::Worker(m) => write!(f, "GPU worker failed: {m}"),
        }
    }
}

impl std::error::Error for GpuError {}

/// Collapses a multi-line wgpu/naga report into one line.
pub(crate) use crate::source::collapse_whitespace as one_line;
