//! `verify --backend webgl2|webgpu`: the two shaders rendered in headless Chromium instead of
//! on lavapipe, frame for frame with the same inputs and channel textures, and compared the
//! same way (see [`crate::browser`] for how the browser is driven).
//!
//! - **WebGL2** is Shadertoy's own stack: the user's text in Shadertoy's GLSL ES 3.00 wrapper
//!   ([`crate::glsl::webgl2`]), compiled by ANGLE and run on SwiftShader. Neither the harness's
//!   gap passes nor naga touch it, so it checks what they might get wrong.
//! - **WebGPU** takes the WGSL that `emit --target wgsl` writes (harness and naga, as for
//!   lavapipe) and compiles it with Tint (Dawn) for SwiftShader's Vulkan: a second compiler and
//!   driver behind the same front half.
//!
//! The normal probe is not run in the browser (it needs storage buffers written from a
//! fragment shader and compute shaders over the harness, which WebGL2 lacks): the report says
//! so in `not_compared`, and `--backend all` carries lavapipe's probe beside the images.

use std::collections::{BTreeSet, HashMap};
use std::time::Instant;

use super::{Backend, Shader, Timings, VerifyError, VerifyOptions, VerifyReport};
use crate::browser::{BrowserError, Chromium, Served};
use crate::glsl::shadertoy::{FrameInputs, InputLayout, Uniform};
use crate::glsl::webgl2;
use crate::gpu::{self, AdapterSummary, ChannelTexture};
use crate::harness::{self, Entry, HarnessOptions};
use crate::image::compare::{self, Verdict};
use crate::image::RgbaImage;

use super::report::{FrameResult, ShaderTimings};

/// One shader as the page gets it.
struct Prepared {
    source: String,
    channels: Vec<(u8, ChannelTexture)>,
    frames: Vec<FrameInputs>,
    /// WebGPU: the std140 uniform block the WGSL declares (its layout).
    block: Option<InputLayout>,
}

/// The text of the normal probe's absence, in every browser report.
pub const NO_PROBE: &str = "the normal probe runs on lavapipe only (it writes storage buffers from the render and evaluates the normal function in compute shaders); in the browser the images alone were compared";

fn prepare(
    shader: &Shader,
    backend: Backend,
    opts: &VerifyOptions,
) -> Result<Prepared, VerifyError> {
    let mut frames = super::frame_inputs(opts);
    match backend {
        Backend::WebGl2 => {
            let pass = shader.file.text();
            let common = shader.common.as_ref().map(|c| c.text());
            let pass_inputs = harness::webgl2_inputs(pass, common, &opts.channel_kinds);
            let channels = pass_inputs.channels.clone();
            let layout = InputLayout::new(&BTreeSet::new(), channels);
            let channels = gpu::channel_textures(&layout, &opts.channel_files)?;
            gpu::set_channel_resolutions(&mut frames, &channels);
            Ok(Prepared {
                source: webgl2::fragment(pass, common, &pass_inputs),
                channels,
                frames,
                block: None,
            })
        }
        _ => {
            let frag = HarnessOptions {
                channels: opts.channel_kinds.clone(),
                entry: Entry::Fragment,
            };
            let (h, c) = super::compile(&shader.file, shader.common.as_ref(), &frag)?;
            let source = crate::emit::to_wgsl(&c).map_err(|e| VerifyError::Emit {
                file: shader.file.name().to_string(),
                diagnostics: e.diagnostics,
            })?;
            let channels = gpu::channel_textures(&h.layout, &opts.channel_files)?;
            gpu::set_channel_resolutions(&mut frames, &channels);
            Ok(Prepared {
                source,
                channels,
                frames,
                block: Some(h.layout),
            })
        }
    }
}

/// The job the page fetches, and the texture levels it fetches by name.
fn served(backend: Backend, shaders: &[Prepared], opts: &VerifyOptions) -> Served {
    let mut blobs = HashMap::new();
    let mut list = Vec::new();
    for (s, p) in shaders.iter().enumerate() {
        let mut channels = Vec::new();
        for (i, t) in &p.channels {
            for (l, level) in t.levels.iter().enumerate() {
                blobs.insert(format!("s{s}c{i}l{l}"), level.clone());
            }
            channels.push(serde_json::json!({
                "index": i, "kind": t.kind.as_str(), "width": t.width, "height": t.height,
                "layers": t.layers, "levels": t.levels.len(),
            }));
        }
        let frames: Vec<_> = p
            .frames
            .iter()
            .map(|f| match &p.block {
                Some(layout) => serde_json::json!({ "block": layout.uniform_bytes(f) }),
                None => serde_json::json!({
                    "uniforms": Uniform::ALL.iter().map(|&u| serde_json::json!({
                        "name": u.name(), "fn": webgl2::setter(u.ty()), "values": f.value(u),
                    })).collect::<Vec<_>>(),
                }),
            })
            .collect();
        list.push(serde_json::json!({
            "source": p.source,
            "channels": channels,
            "block_size": p.block.as_ref().map_or(0, |l| l.block_size),
            "frames": frames,
        }));
    }
    let job = serde_json::json!({
        "backend": backend.name(),
        "width": opts.width,
        "height": opts.height,
        "vertex": match backend {
            Backend::WebGl2 => webgl2::VERTEX,
            _ => gpu::FULLSCREEN_WGSL,
        },
        "shaders": list,
    });
    Served {
        job: job.to_string(),
        blobs,
    }
}

/// The browser's compile log in the user's terms: WebGL2's `ERROR: 1:12:` is line 12 of the
/// pass (`#line` numbers it so), `2:` the Common tab.
fn user_log(log: &str, shader: &Shader, backend: Backend) -> String {
    let lines: Vec<String> = log
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            if backend != Backend::WebGl2 {
                return l.to_string();
            }
            let common = shader.common.as_ref().map_or("Common", |c| c.name());
            for (n, name) in [
                (webgl2::PASS_SOURCE, shader.file.name()),
                (webgl2::COMMON_SOURCE, common),
            ] {
                for level in ["ERROR", "WARNING"] {
                    if let Some(rest) = l.strip_prefix(&format!("{level}: {n}:")) {
                        return format!("{name}:{rest}");
                    }
                }
            }
            l.to_string()
        })
        .collect();
    lines.join("\n")
}

/// Renders `a` and `b` in the browser and compares the images.
pub(super) fn verify(
    a: &Shader,
    b: &Shader,
    backend: Backend,
    opts: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    let start = Instant::now();
    let chromium = Chromium::find(opts.chromium.as_deref())
        .map_err(|e| VerifyError::Browser(e.to_string()))?;
    let mut timings = Timings::default();
    let t = Instant::now();
    let shaders = [prepare(a, backend, opts)?, prepare(b, backend, opts)?];
    timings.emit_ms = super::ms(t);
    let progress = &*opts.progress.0;
    progress.stage(&format!("rendering both shaders in {}", backend.label()), 1);
    let outcome = chromium.run(served(backend, &shaders, opts), opts.browser_timeout);
    progress.advance(1);
    let mut adapter = AdapterSummary {
        name: "(no result)".into(),
        device_type: backend.label().into(),
        driver: String::new(),
        driver_info: String::new(),
    };
    let unfinished = |why: String, adapter: &AdapterSummary, timings: Timings| {
        let mut r = VerifyReport::new(
            a.file.name(),
            b.file.name(),
            adapter,
            (opts.width, opts.height),
            Vec::new(),
            Vec::new(),
            None,
            timings,
            opts,
            Some(format!(
                "{}: {why}; the images were not compared ({:.1} s into verify)",
                backend.name(),
                super::ms(start) / 1e3
            )),
        );
        r.backend = backend.name();
        r.not_compared = Some(NO_PROBE.to_string());
        r
    };
    let received = match outcome {
        Ok(r) => r,
        Err(e @ (BrowserError::Timeout { .. } | BrowserError::Crashed(_))) => {
            let why = match e {
                BrowserError::Timeout { .. } => format!("{e}. A shader that terminates but is heavy needs a larger --timeout (default 60 s), a smaller --size or fewer frames (--time); one that never terminates needs fixing"),
                _ => e.to_string(),
            };
            timings.total_ms = super::ms(start);
            return Ok(unfinished(why, &adapter, timings));
        }
        Err(e) => return Err(VerifyError::Browser(e.to_string())),
    };
    let done = &received.done;
    if let Some(r) = done["renderer"].as_str().filter(|r| !r.is_empty()) {
        adapter.name = r.to_string();
    }
    let results = done["shaders"].as_array().cloned().unwrap_or_default();
    for (i, shader) in [a, b].into_iter().enumerate() {
        if let Some(log) = results.get(i).and_then(|r| r["error"].as_str()) {
            return Err(VerifyError::BrowserCompile {
                backend: backend.name(),
                file: shader.file.name().to_string(),
                log: user_log(log, shader, backend),
            });
        }
    }
    for (i, side) in [&mut timings.original, &mut timings.rewritten]
        .into_iter()
        .enumerate()
    {
        let Some(r) = results.get(i) else { continue };
        let ms: Vec<f64> = r["frame_ms"]
            .as_array()
            .map(|v| v.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default();
        *side = ShaderTimings {
            pipeline_ms: r["compile_ms"].as_f64().unwrap_or(0.0),
            first_frame_ms: ms.first().copied().unwrap_or(0.0),
            later_frames_ms: ms.iter().skip(1).copied().collect(),
        };
    }
    if let Some(e) = done["error"].as_str() {
        timings.total_ms = super::ms(start);
        return Ok(unfinished(e.to_string(), &adapter, timings));
    }
    let mut images: [Vec<RgbaImage>; 2] = [Vec::new(), Vec::new()];
    for (s, out) in images.iter_mut().enumerate() {
        for f in 0..opts.frames.len() {
            let Some(bytes) = received.posts.get(&format!("s{s}f{f}")) else {
                timings.total_ms = super::ms(start);
                return Ok(unfinished(
                    format!("the page sent no image for frame {f} of shader {s}"),
                    &adapter,
                    timings,
                ));
            };
            let img = RgbaImage::new(opts.width, opts.height, bytes.clone())
                .map_err(|e| VerifyError::Io(format!("{}: {e}", backend.name())))?;
            // WebGL reads rows from the bottom; WebGPU, like Vulkan, from the top.
            out.push(match backend {
                Backend::WebGl2 => img.flipped_vertically(),
                _ => img,
            });
        }
    }
    let mut frames = Vec::new();
    for (i, &(time, frame)) in opts.frames.iter().enumerate() {
        let (ia, ib) = (&images[0][i], &images[1][i]);
        let c = compare::compare(ia, ib, &opts.tolerance)
            .map_err(|e| VerifyError::Io(e.to_string()))?;
        frames.push(
            FrameResult::new(time, frame, &c).with_colour(compare::colour_difference(ia, ib)),
        );
    }
    let differs = frames
        .iter()
        .any(|f| f.verdict != Verdict::Identical && f.verdict != Verdict::WithinTolerance);
    let written = if opts.out_dir.is_some() || differs {
        let dir = opts
            .out_dir
            .clone()
            .unwrap_or_else(|| super::default_out_dir(&a.file))
            .join(backend.name());
        Some(super::write_images(&dir, &images[0], &images[1])?)
    } else {
        None
    };
    timings.total_ms = super::ms(start);
    let mut report = VerifyReport::new(
        a.file.name(),
        b.file.name(),
        &adapter,
        (opts.width, opts.height),
        frames,
        Vec::new(),
        written,
        timings,
        opts,
        None,
    );
    report.backend = backend.name();
    report.not_compared = Some(NO_PROBE.to_string());
    report.grade.estimator_changes = super::grade::estimator_changes(a, b, None);
    Ok(report)
}
