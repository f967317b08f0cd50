//! Packing probe inputs into storage buffers and running compute probes.

use super::error::MeasureError;
use super::probe_shader::Probe;
use crate::glsl::shadertoy::FrameInputs;
use crate::gpu::{
    set_channel_resolutions, ChannelTexture, ComputeJob, ComputeOutput, Dispatch, GpuRunner,
    StorageBuffer,
};

/// Width and height of the frame the probes pretend to render (`iResolution`), and of the
/// cost dispatch (one normal per pixel).
pub const FRAME_SIZE: u32 = 256;

/// First binding of the probes' own storage buffers, clear of the uniform block (0) and the
/// channels (1..=8).
pub const FIRST_BINDING: u32 = 16;

pub fn vec4_bytes(data: &[[f32; 4]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() * 16);
    for v in data {
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    if out.is_empty() {
        // wgpu refuses empty buffers; nothing reads this element.
        out.resize(16, 0);
    }
    out
}

pub fn read_vec4s(bytes: &[u8]) -> Vec<[f32; 4]> {
    bytes
        .chunks_exact(16)
        .map(|c| {
            let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
            [f(0), f(4), f(8), f(12)]
        })
        .collect()
}

/// Runs `probe` over `invocations` items with the given buffers, `dispatches` times (the
/// first includes the driver's compile), at time `time`.
pub fn run(
    runner: &dyn GpuRunner,
    probe: &Probe,
    storage: Vec<StorageBuffer>,
    invocations: u64,
    dispatches: usize,
    time: f32,
) -> Result<ComputeOutput, MeasureError> {
    let channels: Vec<(u8, ChannelTexture)> = probe
        .layout
        .channels
        .iter()
        .map(|&(i, kind)| (i, ChannelTexture::procedural(kind)))
        .collect();
    let mut frames: Vec<FrameInputs> = (0..dispatches.max(1))
        .map(|k| FrameInputs::at(time, k as i32, FRAME_SIZE, FRAME_SIZE))
        .collect();
    set_channel_resolutions(&mut frames, &channels);
    let job = ComputeJob {
        module: probe.module.clone(),
        layout: probe.layout.clone(),
        frames,
        channels,
        storage,
        dispatch: Dispatch::Invocations(invocations.max(1)),
    };
    Ok(runner.compute(&job)?)
}
