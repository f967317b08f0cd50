//! Progress reporting: the GPU layer's (see [`crate::gpu::Progress`]), which `verify` shares.

pub use crate::gpu::{NoProgress, Progress};
