//! `verify` of a whole shader: the passes the Image pass needs, original and fixed, rendered
//! the way Shadertoy renders them ([`MultipassJob`]: the buffers in order into float
//! targets each frame, feedback from the previous frame) over consecutive frames from a reset,
//! and the Image output compared at chosen frames.
//!
//! What it models and what it does not: channels that read a buffer get that buffer; every
//! other channel gets the procedural stand-in of single-pass verification. The frames start
//! at iFrame 0 with zeroed buffers and step 1/60 s. The render runs in this process (no
//! watchdog: a pass that does not terminate hangs it), and the normal probe is not run here
//! (single-pass verification of the pass that owns the function does that).

use crate::diagnostic::SourceSet;
use crate::emit;
use crate::fix;
use crate::glsl::shadertoy::{ChannelKind, FrameInputs};
use crate::gpu::{ChannelInput, ChannelTexture, Gpu, GpuOptions, MultipassJob, PassJob};
use crate::harness::{self, HarnessOptions};
use crate::image::compare::{self, Verdict};
use crate::multipass::{Shader, Source};
use crate::source::SourceFile;

/// One compared frame of the Image output.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FrameResult {
    pub frame: usize,
    pub verdict: Verdict,
    pub differing_pixels: usize,
    pub max_channel_diff: u8,
    pub bad_pixels: [usize; 2],
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct ShaderReport {
    /// The passes rendered, in frame order, with whether `fix` changed each.
    pub passes: Vec<(String, bool)>,
    pub frames_rendered: usize,
    pub frames: Vec<FrameResult>,
    pub verdict: Verdict,
    /// Wall time of the two renders, compiles included.
    pub render_ms: f64,
}

/// Consecutive frames rendered, and the ones compared, by default: Shadertoy's first frame,
/// one in the middle, the last.
pub const DEFAULT_FRAMES: u16 = 16;

/// Renders `shader`'s required passes as they are and as `fix` would write them (with
/// `unsafe_fixes`, as `fix --unsafe-fixes` would), `frames`
/// frames from a reset at `width`x`height`, and compares the Image output at frames 0,
/// `frames / 2` and `frames - 1`. `sources` holds each pass's code by index; `Ok(None)` when
/// `fix` changes none of the passes rendered.
pub fn verify_shader(
    shader: &Shader,
    sources: &[SourceFile],
    (width, height): (u32, u32),
    frames: usize,
    tolerance: &compare::Tolerance,
    unsafe_fixes: bool,
) -> Result<Option<ShaderReport>, String> {
    let common = shader.common().map(|c| &sources[c.index]);
    let order = shader.required();
    let mut fixed = Vec::new();
    let mut passes = Vec::new();
    for &i in &order {
        let file = &sources[i];
        // The same fix as single-pass verification makes of the pass.
        let outcome = fix::fix_file(file, common, unsafe_fixes)
            .map_err(|e| format!("{}: {e}", file.name()))?;
        passes.push((shader.passes[i].name.clone(), outcome.changed()));
        fixed.push(SourceFile::new(file.name(), outcome.text));
    }
    if passes.iter().all(|(_, changed)| !changed) {
        return Ok(None);
    }
    let originals: Vec<SourceFile> = order.iter().map(|&i| sources[i].clone()).collect();
    let a = job(shader, &order, &originals, common, (width, height), frames)?;
    let b = job(shader, &order, &fixed, common, (width, height), frames)?;
    let t = std::time::Instant::now();
    let gpu = Gpu::new(&GpuOptions::default()).map_err(|e| e.to_string())?;
    let ra = gpu.render_multipass(&a).map_err(|e| e.to_string())?;
    let rb = gpu.render_multipass(&b).map_err(|e| e.to_string())?;
    let render_ms = t.elapsed().as_secs_f64() * 1e3;
    let mut results = Vec::new();
    for ((frame, ia), ib) in a.read.iter().zip(&ra.images).zip(&rb.images) {
        let c = compare::compare(ia, ib, tolerance).map_err(|e| e.to_string())?;
        results.push(FrameResult {
            frame: *frame,
            verdict: c.verdict,
            differing_pixels: c.differing_pixels,
            max_channel_diff: c.max_channel_diff,
            bad_pixels: [c.bad_a_vs_b, c.bad_b_vs_a],
        });
    }
    let verdict = results
        .iter()
        .map(|f| f.verdict)
        .max_by_key(|v| v.rank())
        .unwrap_or(Verdict::Identical);
    Ok(Some(ShaderReport {
        passes,
        frames_rendered: frames,
        frames: results,
        verdict,
        render_ms,
    }))
}

/// The job for one version of the passes (`texts`, in `order`).
fn job(
    shader: &Shader,
    order: &[usize],
    texts: &[SourceFile],
    common: Option<&SourceFile>,
    (width, height): (u32, u32),
    frames: usize,
) -> Result<MultipassJob, String> {
    let mut passes = Vec::new();
    for (&i, text) in order.iter().zip(texts) {
        let pass = &shader.passes[i];
        // A channel that reads a buffer is a 2D texture whatever the sampling looks like.
        let kinds: Vec<(u8, ChannelKind)> = pass
            .channels
            .iter()
            .filter(|c| matches!(c.source, Source::Pass(_)))
            .map(|c| (c.channel, ChannelKind::Texture2D))
            .collect();
        let opts = HarnessOptions {
            channels: kinds,
            ..HarnessOptions::default()
        };
        let mut h = harness::build(text, common, &opts).map_err(|e| e.to_string())?;
        let compiled = emit::compile(&mut h).map_err(|e| {
            let set = SourceSet::new(text, common);
            let first = e
                .diagnostics
                .first()
                .map(|d| {
                    let p = set.position(&d.span);
                    format!("{}:{}:{}: {}", text.name(), p.line, p.column, d.message)
                })
                .unwrap_or_else(|| format!("{}: does not compile", text.name()));
            first
        })?;
        let channels = h
            .layout
            .channels
            .iter()
            .map(|&(n, kind)| {
                let bound = pass.channels.iter().find(|c| c.channel == n);
                let input = match bound.map(|c| &c.source) {
                    Some(Source::Pass(j)) => {
                        let at = order.iter().position(|k| k == j).ok_or_else(|| {
                            format!("{}: iChannel{n} reads a pass not rendered", text.name())
                        })?;
                        ChannelInput::Buffer(at)
                    }
                    _ => ChannelInput::Texture(ChannelTexture::procedural(kind)),
                };
                Ok((n, input))
            })
            .collect::<Result<Vec<_>, String>>()?;
        passes.push(PassJob {
            module: compiled.module,
            layout: h.layout.clone(),
            channels,
        });
    }
    if frames == 0 {
        return Err("a whole shader needs at least one frame".into());
    }
    // Each pass's iChannelResolution is set from what it binds, in the job.
    let inputs: Vec<FrameInputs> = (0..frames)
        .map(|k| FrameInputs::at(k as f32 / 60.0, k as i32, width, height))
        .collect();
    let read = {
        let mut r = vec![0, frames / 2, frames - 1];
        r.dedup();
        r
    };
    Ok(MultipassJob {
        passes,
        width,
        height,
        frames: inputs,
        read,
    })
}
