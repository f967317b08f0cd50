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
        count_loops: false,
    };
    Ok(runner.compute(&job)?)
}

/// How many device jobs run at once: one per core (lavapipe compiles a shader on one core).
pub fn parallel_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `f` over `items` on up to `threads` threads, the results in the items' order; the first
/// error (in that order) if any. Device jobs are independent processes, so running them at
/// once changes no result, only how long they take.
pub fn in_parallel<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> Result<R, MeasureError> + Sync,
) -> Result<Vec<R>, MeasureError> {
    each_on_threads(items, threads, f)
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(MeasureError::Internal("a parallel job was lost".into()))))
        .collect()
}

/// `f` over `items` on up to `threads` threads, each taking the next item when it is free
/// (items differ in cost, and fixed shares left a core idle), the results in the items'
/// order: `None` for an item whose thread panicked, which takes only that item down.
pub fn each_on_threads<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<Option<R>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.clamp(1, items.len().max(1)))
            .map(|_| {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    if let Ok(mut slot) = slots[i].lock() {
                        *slot = Some(r);
                    }
                })
            })
            .collect();
        // Joined here, a thread that panicked leaves its item without a result instead of
        // taking the scope, and the whole run, down.
        for h in handles {
            let _ = h.join();
        }
    });
    slots
        .into_iter()
        .map(|m| m.into_inner().ok().flatten())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_results_keep_their_order_and_the_first_error_wins() {
        let items: Vec<u32> = (0..20).collect();
        let out = in_parallel(&items, 3, |&i| Ok(i * 2)).unwrap();
        assert_eq!(out, items.iter().map(|i| i * 2).collect::<Vec<_>>());
        let e = in_parallel(&items, 4, |&i| {
            if i % 7 == 5 {
                Err(MeasureError::Internal(format!("item {i}")))
            } else {
                Ok(i)
            }
        })
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            MeasureError::Internal("item 5".into()).to_string()
        );
        assert!(in_parallel(&Vec::<u32>::new(), 2, |&i| Ok(i))
            .unwrap()
            .is_empty());
    }
}
