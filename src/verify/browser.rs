//! `verify --backend webgl2|webgpu`: the two shaders rendered in headless Chromium instead of
//! on lavapipe, frame for frame with the same inputs and channel textures, and compared the
//! same way (see [`crate::browser`] for how the browser is driven).
//!
//! - **WebGL2** is Shadertoy's own stack: the user's text in Shadertoy's GLSL ES 3.00 wrapper
//!   ([`crate::glsl::webgl2`]), compiled by ANGLE and run on SwiftShader. Neither the harness's
//!   gap passes nor naga touch it, so it checks what they might get wrong. It runs the normal
//!   probe too, in fragment shaders: a capture render of the original (the wrapped normal
//!   function keeps its first call's arguments in globals, written to two RGBA32F targets),
//!   then each side's function evaluated at the captured points, one fragment per point,
//!   the normal written to an RGBA32F target and read back as float32.
//! - **WebGPU** takes the WGSL that `emit --target wgsl` writes (harness and naga, as for
//!   lavapipe) and compiles it with Tint (Dawn) for SwiftShader's Vulkan: a second compiler and
//!   driver behind the same front half. Its normal probe is lavapipe's own shaders as WGSL
//!   (a capture render into storage buffers, compute evaluations).
//!
//! Every backend asked for runs in one Chromium, one after the other on the page; each posts its
//! result when it is done, and `--timeout` applies to each. A backend that hangs or crashes the
//! browser is `unverified` with the reason, and the backends after it get a fresh browser.

use std::collections::{BTreeSet, HashMap};
use std::time::Instant;

use super::{Backend, ProbeMode, Shader, Timings, VerifyError, VerifyOptions, VerifyReport};
use crate::browser::{BrowserError, Chromium, Served};
use crate::glsl::shadertoy::{FrameInputs, InputLayout, Uniform};
use crate::glsl::webgl2;
use crate::gpu::{self, AdapterSummary, ChannelTexture};
use crate::harness::{self, Entry, HarnessOptions, FIRST_FREE_BINDING};
use crate::image::compare::{self, Verdict};
use crate::image::RgbaImage;

use super::report::{FrameResult, ProbeResult, ShaderTimings};
use super::{angles, normals, probe};

/// One shader as the page gets it.
struct Prepared {
    source: String,
    channels: Vec<(u8, ChannelTexture)>,
    frames: Vec<FrameInputs>,
    /// WebGPU: the std140 uniform block the WGSL declares (its layout).
    block: Option<InputLayout>,
    /// WebGL2: what the declarations were built from (the probe's shaders declare the same).
    inputs: Option<webgl2::PassInputs>,
}

/// What the browsers do not compare with `--probe sphere`, in their reports' `not_compared`.
pub const NO_SPHERE: &str = "--probe sphere: the browsers trace no probe rays (lavapipe does); in the browser the images alone were compared";

/// Columns of the grid of points the WebGL2 evaluation renders (one fragment per point).
const PROBE_COLUMNS: usize = 256;

/// One function WebGL2's probe compares: its capture shader and both sides' evaluations.
struct ProbeShaders {
    name: String,
    capture: String,
    eval: [String; 2],
}

/// WebGL2's normal probe: the functions it runs and those it cannot, with why.
#[derive(Default)]
struct BrowserProbe {
    functions: Vec<ProbeShaders>,
    skipped: Vec<ProbeResult>,
}

/// A backend's normal probe, as its page runs it.
enum RunProbe {
    WebGl2(BrowserProbe),
    WebGpu(normals::WgslProbe),
}

/// One backend's part of the page's job.
struct Run {
    backend: Backend,
    shaders: [Prepared; 2],
    probe: Option<RunProbe>,
    /// Why the probe was not planned (the pair does not parse for the analysis, say): the
    /// shaders still render, and the browser's own compile log says more than ours.
    probe_error: Option<String>,
    emit_ms: f64,
}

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
                inputs: Some(pass_inputs),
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
                inputs: None,
            })
        }
    }
}

/// WebGL2's probe shaders for the functions the lavapipe probe would compare, from the same
/// pairing and signatures: the original's text with the function wrapped to keep its first
/// call's arguments, and each side's text with an evaluating `main`.
fn plan_probe(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
    inputs: [&webgl2::PassInputs; 2],
) -> Result<BrowserProbe, VerifyError> {
    let (pairs, _) = normals::pairs(a, b, functions)?;
    let mut plan = BrowserProbe::default();
    for (name, r) in pairs {
        let (sig_a, sig_b) = match r {
            Ok((sa, sb, _, _)) => (sa, sb),
            Err(why) => {
                plan.skipped.push(ProbeResult::skipped(&name, &why));
                continue;
            }
        };
        let common = |s: &Shader| s.common.as_ref().map(|c| c.text().to_string());
        let (position, arguments) = probe::CAPTURE_GLOBALS;
        let capture = webgl2::fragment_with(
            &probe::instrument_globals(a.file.text(), &sig_a),
            common(a).as_deref(),
            inputs[0],
            &webgl2::Main::Capture {
                position: position.into(),
                arguments: arguments.into(),
            },
        );
        let eval = [(a, &sig_a, inputs[0]), (b, &sig_b, inputs[1])].map(|(s, sig, inp)| {
            webgl2::fragment_with(
                s.file.text(),
                common(s).as_deref(),
                inp,
                &webgl2::Main::Evaluate {
                    call: sig.call(
                        &sig.name,
                        webgl2::EVALUATE_POSITION,
                        webgl2::EVALUATE_ARGUMENTS,
                    ),
                },
            )
        });
        plan.functions.push(ProbeShaders {
            name,
            capture,
            eval,
        });
    }
    Ok(plan)
}

fn prepare_run(
    a: &Shader,
    b: &Shader,
    backend: Backend,
    functions: Option<&[String]>,
    opts: &VerifyOptions,
) -> Result<Run, VerifyError> {
    let t = Instant::now();
    let shaders = [prepare(a, backend, opts)?, prepare(b, backend, opts)?];
    let probe = match (&shaders[0].inputs, &shaders[1].inputs, opts.probe) {
        (_, _, ProbeMode::Off | ProbeMode::Sphere(_)) => Ok(None),
        (Some(ia), Some(ib), ProbeMode::Camera) => {
            plan_probe(a, b, functions, [ia, ib]).map(|p| Some(RunProbe::WebGl2(p)))
        }
        // The lavapipe probe's own shaders, compiled as for lavapipe, written as WGSL.
        _ => normals::Plan::new(a, b, functions, ProbeMode::Camera, opts)
            .and_then(|p| p.wgsl(opts))
            .map(|p| Some(RunProbe::WebGpu(p))),
    };
    let (probe, probe_error) = match probe {
        Ok(p) => (p, None),
        Err(e) => (None, Some(format!("the normal probe did not run: {e}"))),
    };
    Ok(Run {
        backend,
        shaders,
        probe,
        probe_error,
        emit_ms: super::ms(t),
    })
}

/// The job the page fetches (one run per backend), and the texture levels it fetches by name
/// (`{backend}-s{shader}c{channel}l{level}`).
fn served(runs: &[&Run], opts: &VerifyOptions) -> Served {
    let mut blobs = HashMap::new();
    let mut list = Vec::new();
    for run in runs {
        let backend = run.backend;
        let mut shaders = Vec::new();
        for (s, p) in run.shaders.iter().enumerate() {
            let mut channels = Vec::new();
            for (i, t) in &p.channels {
                for (l, level) in t.levels.iter().enumerate() {
                    blobs.insert(format!("{}-s{s}c{i}l{l}", backend.name()), level.clone());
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
            shaders.push(serde_json::json!({
                "source": p.source,
                "channels": channels,
                "block_size": p.block.as_ref().map_or(0, |l| l.block_size),
                "frames": frames,
            }));
        }
        let probe = match &run.probe {
            Some(RunProbe::WebGl2(p)) if !p.functions.is_empty() => Some(serde_json::json!({
                "max_points": opts.max_points,
                "cols": PROBE_COLUMNS,
                "functions": p.functions.iter().map(|f| serde_json::json!({
                    "capture": f.capture, "eval": f.eval,
                })).collect::<Vec<_>>(),
            })),
            Some(RunProbe::WebGpu(p)) => p
                .capture
                .as_ref()
                .ok()
                .filter(|_| !p.functions.is_empty())
                .map(|c| {
                    let shader = |w: &normals::WgslShader| {
                        serde_json::json!({
                            "source": w.source, "block_size": w.block_size, "blocks": w.blocks,
                        })
                    };
                    let (points, normals) = probe::eval_bindings(FIRST_FREE_BINDING);
                    let mut capture = shader(c);
                    capture["bindings"] = (0..p.functions.len())
                        .map(|k| probe::capture_binding(FIRST_FREE_BINDING, k))
                        .collect::<Vec<_>>()
                        .into();
                    capture["bytes"] = (opts.width as usize * opts.height as usize * 32).into();
                    serde_json::json!({
                        "max_points": opts.max_points,
                        "capture": capture,
                        "functions": p.functions.iter().map(|f| serde_json::json!({
                            "eval": f.eval.as_ref().ok().map(|e| [shader(&e[0]), shader(&e[1])]),
                            "points_binding": points,
                            "normals_binding": normals,
                        })).collect::<Vec<_>>(),
                    })
                }),
            _ => None,
        };
        list.push(serde_json::json!({
            "backend": backend.name(),
            "width": opts.width,
            "height": opts.height,
            "vertex": match backend {
                Backend::WebGl2 => webgl2::VERTEX,
                _ => gpu::FULLSCREEN_WGSL,
            },
            "shaders": shaders,
            "probe": probe,
            "lose_context": backend == Backend::WebGl2 && opts.browser_fault == Some(BrowserFault::LoseContext),
        }));
    }
    Served {
        job: serde_json::json!({ "runs": list }).to_string(),
        blobs,
    }
}

/// A fault the page injects, for tests of how a backend that meets it is reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrowserFault {
    /// WebGL2 loses its context (`WEBGL_lose_context`) after the first shader's frames, before
    /// the second compiles.
    LoseContext,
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

/// Renders `a` and `b` in one browser backend and compares them.
pub(super) fn verify(
    a: &Shader,
    b: &Shader,
    backend: Backend,
    functions: Option<&[String]>,
    opts: &VerifyOptions,
) -> Result<VerifyReport, VerifyError> {
    verify_each(a, b, &[backend], functions, opts)
        .pop()
        .expect("one result per backend")
}

/// Renders `a` and `b` in every browser backend of `backends`, all in one Chromium, and
/// compares them: one result per backend, in order.
pub(super) fn verify_each(
    a: &Shader,
    b: &Shader,
    backends: &[Backend],
    functions: Option<&[String]>,
    opts: &VerifyOptions,
) -> Vec<Result<VerifyReport, VerifyError>> {
    let start = Instant::now();
    let chromium = match Chromium::find(opts.chromium.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            return backends
                .iter()
                .map(|_| Err(VerifyError::Browser(e.to_string())))
                .collect()
        }
    };
    let mut results: Vec<Option<Result<VerifyReport, VerifyError>>> =
        backends.iter().map(|_| None).collect();
    let mut runs = Vec::new();
    for (i, &backend) in backends.iter().enumerate() {
        match prepare_run(a, b, backend, functions, opts) {
            Ok(r) => runs.push((i, r)),
            Err(e) => results[i] = Some(Err(e)),
        }
    }
    let progress = &*opts.progress.0;
    let mut pending: Vec<usize> = (0..runs.len()).collect();
    while !pending.is_empty() {
        let these: Vec<&Run> = pending.iter().map(|&k| &runs[k].1).collect();
        let names: Vec<&str> = these.iter().map(|r| r.backend.label()).collect();
        progress.stage(
            &format!("rendering both shaders in {}", names.join(", then ")),
            1,
        );
        let t = Instant::now();
        let session = chromium.run_stages(served(&these, opts), opts.browser_timeout, |n| {
            n.ends_with("-result")
        });
        progress.advance(1);
        let session_ms = super::ms(t);
        let mut left = Vec::new();
        let mut seen = 0;
        let mut last_s = 0.0;
        for &k in &pending {
            let (i, run) = &runs[k];
            let key = format!("{}-result", run.backend.name());
            match session
                .posts
                .get(&key)
                .and_then(|b| serde_json::from_slice::<serde_json::Value>(b).ok())
            {
                Some(done) => {
                    // From the browser's start (the first run) or the run before's result.
                    let at = session
                        .stages_s
                        .get(seen)
                        .copied()
                        .unwrap_or(session_ms / 1e3);
                    let browser_ms = (at - last_s) * 1e3;
                    (seen, last_s) = (seen + 1, at);
                    results[*i] = Some(finish(
                        a,
                        b,
                        run,
                        &done,
                        &session.posts,
                        opts,
                        run.emit_ms + browser_ms,
                    ));
                }
                None => left.push(k),
            }
        }
        let Some((&first, rest)) = left.split_first() else {
            break;
        };
        let run = &runs[first].1;
        let elapsed = super::ms(start);
        let why = match &session.outcome {
            Ok(done) => format!(
                "the page sent no result for it{}",
                done["error"]
                    .as_str()
                    .map(|e| format!(": {e}"))
                    .unwrap_or_default()
            ),
            Err(e @ BrowserError::Timeout { .. }) => format!("{e}. A shader that terminates but is heavy needs a larger --timeout (default 60 s), a smaller --size or fewer frames (--time); one that never terminates needs fixing"),
            Err(e @ BrowserError::Crashed(_)) => e.to_string(),
            Err(e) => {
                // Not this backend's fault: the browser could not run at all.
                for &k in &left {
                    results[runs[k].0] = Some(Err(VerifyError::Browser(e.to_string())));
                }
                break;
            }
        };
        let mut timings = Timings {
            emit_ms: run.emit_ms,
            ..Timings::default()
        };
        timings.total_ms = session_ms - last_s * 1e3 + run.emit_ms;
        let adapter = no_result(run.backend);
        results[runs[first].0] = Some(Ok(unfinished(
            a, b, run, &why, &adapter, timings, opts, elapsed,
        )));
        // The backends after it start again in a fresh browser.
        pending = rest.to_vec();
    }
    results
        .into_iter()
        .map(|r| r.expect("every backend settled"))
        .collect()
}

fn no_result(backend: Backend) -> AdapterSummary {
    AdapterSummary {
        name: "(no result)".into(),
        device_type: backend.label().into(),
        driver: String::new(),
        driver_info: String::new(),
    }
}

/// A report of a backend that compared nothing: `unverified`, with why.
#[allow(clippy::too_many_arguments)]
fn unfinished(
    a: &Shader,
    b: &Shader,
    run: &Run,
    why: &str,
    adapter: &AdapterSummary,
    timings: Timings,
    opts: &VerifyOptions,
    elapsed_ms: f64,
) -> VerifyReport {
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
            run.backend.name(),
            elapsed_ms / 1e3
        )),
    );
    r.backend = run.backend.name();
    r.not_compared = not_compared(Some(run), opts);
    r
}

/// What a browser backend's report says it did not compare.
fn not_compared(run: Option<&Run>, opts: &VerifyOptions) -> Option<String> {
    match (run.and_then(|r| r.probe_error.clone()), opts.probe) {
        (Some(e), _) => Some(e),
        (None, ProbeMode::Sphere(_)) => Some(NO_SPHERE.to_string()),
        _ => None,
    }
}

/// The probe's results from the page's report of it and the normals it posted.
fn probe_results(
    run: &Run,
    done: &serde_json::Value,
    posts: &HashMap<String, Vec<u8>>,
    opts: &VerifyOptions,
    timings: &mut Timings,
) -> Vec<ProbeResult> {
    let backend = run.backend.name();
    // Per function the page was given (by its index there): its name, or why it was not run.
    let (mut results, functions): (Vec<ProbeResult>, Vec<(String, Option<String>)>) =
        match &run.probe {
            None => return Vec::new(),
            Some(RunProbe::WebGl2(p)) => (
                p.skipped.clone(),
                p.functions.iter().map(|f| (f.name.clone(), None)).collect(),
            ),
            Some(RunProbe::WebGpu(p)) => (
                p.skipped.clone(),
                p.functions
                    .iter()
                    .map(|f| {
                        let why = p.capture.as_ref().err().or(f.eval.as_ref().err());
                        (f.name.clone(), why.cloned())
                    })
                    .collect(),
            ),
        };
    let page = done["probe"].as_array().cloned().unwrap_or_default();
    for (k, (name, not_run)) in functions.iter().enumerate() {
        if let Some(why) = not_run {
            results.push(ProbeResult::skipped(name, why));
            continue;
        }
        if let Some(e) = done["probe_error"].as_str() {
            results.push(ProbeResult::skipped(name, &format!("{backend}: {e}")));
            continue;
        }
        let Some(r) = page.get(k) else {
            results.push(ProbeResult::skipped(
                name,
                &format!("{backend}: the page did not run the probe"),
            ));
            continue;
        };
        timings.capture_ms += r["capture_ms"].as_f64().unwrap_or(0.0);
        timings.probe_ms += r["eval_ms"].as_f64().unwrap_or(0.0);
        if let Some(e) = r["error"].as_str() {
            results.push(ProbeResult::skipped(name, &format!("{backend}: {e}")));
            continue;
        }
        if r["points"].as_u64().unwrap_or(0) == 0 {
            results.push(ProbeResult::skipped(
                name,
                "the render never calls it, and the browsers trace no probe rays (lavapipe does); compared the images only",
            ));
            continue;
        }
        let side = |s: usize| {
            posts
                .get(&format!("{backend}-n{k}s{s}"))
                .map(|b| probe::normals(b))
        };
        match (side(0), side(1)) {
            (Some(na), Some(nb)) => {
                let stats = angles::compare(&na, &nb);
                results.push(ProbeResult::new(name, "camera", stats, &opts.limits));
            }
            _ => results.push(ProbeResult::skipped(
                name,
                &format!("{backend}: the page sent no normals"),
            )),
        }
    }
    results.sort_by(|x, y| x.function.cmp(&y.function));
    results
}

/// One backend's report from what its run on the page posted.
#[allow(clippy::too_many_arguments)]
fn finish(
    a: &Shader,
    b: &Shader,
    run: &Run,
    done: &serde_json::Value,
    posts: &HashMap<String, Vec<u8>>,
    opts: &VerifyOptions,
    total_ms: f64,
) -> Result<VerifyReport, VerifyError> {
    let backend = run.backend;
    let mut timings = Timings {
        emit_ms: run.emit_ms,
        total_ms,
        ..Timings::default()
    };
    let mut adapter = no_result(backend);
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
        return Ok(unfinished(a, b, run, e, &adapter, timings, opts, total_ms));
    }
    let mut images: [Vec<RgbaImage>; 2] = [Vec::new(), Vec::new()];
    for (s, out) in images.iter_mut().enumerate() {
        for f in 0..opts.frames.len() {
            let Some(bytes) = posts.get(&format!("{}-s{s}f{f}", backend.name())) else {
                return Ok(unfinished(
                    a,
                    b,
                    run,
                    &format!("the page sent no image for frame {f} of shader {s}"),
                    &adapter,
                    timings,
                    opts,
                    total_ms,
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
    let normals = probe_results(run, done, posts, opts, &mut timings);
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
    let mut report = VerifyReport::new(
        a.file.name(),
        b.file.name(),
        &adapter,
        (opts.width, opts.height),
        frames,
        normals,
        written,
        timings,
        opts,
        None,
    );
    report.backend = backend.name();
    report.not_compared = not_compared(Some(run), opts);
    report.grade.estimator_changes = super::grade::estimator_changes(a, b, None);
    Ok(report)
}
