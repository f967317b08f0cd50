//! What can stop a measurement, as one-line messages with the user's file positions.

use crate::gpu::GpuError;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum MeasureError {
    /// The file does not parse, or names something that is not there.
    Source(String),
    /// No SDF to measure: no normal function and no `map(vec3)`.
    NoSdf(String),
    /// naga rejected the probe shader built from the user's code.
    Shader(String),
    Gpu(GpuError),
    /// No probe ray hit the scene.
    NoSurface(String),
    /// Bad options (point counts, epsilons).
    Options(String),
    Internal(String),
}

impl fmt::Display for MeasureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeasureError::Source(m)
            | MeasureError::NoSdf(m)
            | MeasureError::Shader(m)
            | MeasureError::NoSurface(m)
            | MeasureError::Options(m) => f.write_str(m),
            MeasureError::Gpu(e) => write!(f, "{e}"),
            MeasureError::Internal(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl std::error::Error for MeasureError {}

impl From<GpuError> for MeasureError {
    fn from(e: GpuError) -> MeasureError {
        MeasureError::Gpu(e)
    }
}
