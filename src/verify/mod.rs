//! `verify`: renders two shaders (usually a file and the fix the tool would make) on a Vulkan
//! device and shows that nothing visible changed: the images at a list of frames, and the
//! normal functions at the points the scene evaluates them.
//!
//! Everything on the device runs through [`GpuRunner`] (the watchdog worker in the CLI), so a
//! shader that never terminates becomes a timeout error, not a hang.

mod angles;
pub mod grade;
pub mod probe;
mod report;
pub mod signature;

use std::path::PathBuf;
use std::time::Instant;

use crate::analysis::{self, Analysis};
use crate::diagnostic::Diagnostic;
use crate::emit;
use crate::glsl::shadertoy::{ChannelKind, FrameInputs};
use crate::gpu::{self, ComputeJob, Dispatch, GpuError, GpuRunner, RenderJob, StorageBuffer};
use crate::harness::{self, Entry, HarnessOptions, FIRST_FREE_BINDING};
use crate::image::compare::{self, Tolerance, Verdict};
use crate::image::RgbaImage;
use crate::parse;
use crate::source::{compose::compose, SourceFile};

pub use angles::{AngleStats, NormalLimits};
pub use probe::Sphere;
pub use report::{FrameResult, ProbeResult, Timings, VerifyReport};
use signature::Signature;

/// Where the normal probe's points come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProbeMode {
    /// The points where the scene's own render evaluates its normal function.
    Camera,
    /// Rays from a sphere of viewpoints around the origin, traced with the scene's SDF.
    Sphere(Sphere),
    /// No normal probe.
    Off,
}

/// What to render and how to judge it.
#[derive(Debug, Clone)]
pub struct VerifyOptions {
    pub width: u32,
    pub height: u32,
    /// `(iTime, iFrame)` of each compared frame.
    pub frames: Vec<(f32, i32)>,
    /// Channel kinds (`--channel N=2d|cube|3d`) and images (`--channel N=path.png`).
    pub channel_kinds: Vec<(u8, ChannelKind)>,
    pub channel_files: Vec<(u8, PathBuf)>,
    pub tolerance: Tolerance,
    pub probe: ProbeMode,
    pub limits: NormalLimits,
    /// Most probe points used (the capture yields one per pixel per frame).
    pub max_points: usize,
    /// Where to write original, rewritten and difference PNGs; `None` writes them only when a
    /// frame differs, to a directory under the system's temporary directory.
    pub out_dir: Option<PathBuf>,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            width: 320,
            height: 180,
            frames: default_frames(),
            channel_kinds: Vec::new(),
            channel_files: Vec::new(),
            tolerance: Tolerance::default(),
            probe: ProbeMode::Camera,
            limits: NormalLimits::default(),
            max_points: 250_000,
            out_dir: None,
        }
    }
}

/// iTime 0, 1.7 and 4.2 at 60 frames per second.
pub fn default_frames() -> Vec<(f32, i32)> {
    [0.0f32, 1.7, 4.2]
        .iter()
        .map(|&t| (t, (t * 60.0).round() as i32))
        .collect()
}

/// Why verification could not run.
#[derive(Debug)]
pub enum VerifyError {
    /// A shader does not compile (diagnostics in the user's terms).
    Emit {
        file: String,
        diagnostics: Vec<Diagnostic>,
    },
    Harness(String),
    Parse(String),
    Gpu(GpuError),
    Io(String),
    /// `verify FILE`: `fix` would not change the file.
    NothingToVerify(String),
    /// A GPU job ran past the worker's limit and was killed.
    Timeout {
        /// What was running, in the user's terms.
        stage: String,
        /// The limit (`--timeout`), in seconds.
        limit_s: f64,
        /// How long the killed job ran, and the whole verification until then.
        job_s: f64,
        total_s: f64,
        /// What finished before, with its time.
        done: String,
    },
}

impl std::fmt::Display for VerifyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            VerifyError::Emit { file, diagnostics } => write!(
                f,
                "{file} does not compile: {}",
                diagnostics
                    .first()
                    .map_or("unknown error", |d| d.message.as_str())
            ),
            VerifyError::Harness(m) | VerifyError::Parse(m) | VerifyError::Io(m) => f.write_str(m),
            VerifyError::Gpu(e) => write!(f, "{e}"),
            VerifyError::NothingToVerify(m) => f.write_str(m),
            VerifyError::Timeout {
                stage,
                limit_s,
                job_s,
                total_s,
                done,
            } => write!(
                f,
                "{stage} did not finish within --timeout {limit_s} s: killed after {job_s:.1} s, {total_s:.1} s into verify{done}; \
                 a shader that terminates but is heavy needs a larger --timeout (default 60 s), one that never terminates needs fixing"
            ),
        }
    }
}

impl std::error::Error for VerifyError {}

/// Runs one GPU job; a timeout becomes [`VerifyError::Timeout`] naming `stage`, how long the
/// job and the whole verification ran, and what finished before (`done`, e.g. "; the original
/// rendered in 2.3 s"), so a heavy shader can be told from a hung one.
fn gpu_job<T>(
    stage: impl FnOnce() -> String,
    started: Instant,
    done: &str,
    job: impl FnOnce() -> Result<T, GpuError>,
) -> Result<T, VerifyError> {
    let t = Instant::now();
    job().map_err(|e| match e {
        GpuError::Timeout { seconds } => VerifyError::Timeout {
            stage: stage(),
            limit_s: seconds,
            job_s: t.elapsed().as_secs_f64(),
            total_s: started.elapsed().as_secs_f64(),
            done: done.to_string(),
        },
        e => VerifyError::Gpu(e),
    })
}

impl From<GpuError> for VerifyError {
    fn from(e: GpuError) -> Self {
        VerifyError::Gpu(e)
    }
}

/// One side of the comparison.
#[derive(Debug, Clone)]
pub struct Shader {
    pub file: SourceFile,
    pub common: Option<SourceFile>,
}

/// Renders `file` as it is and as `outcome` rewrote it (named `NAME (label)`), comparing the
/// normal functions the edits touched.
pub fn verify_outcome(
    file: &SourceFile,
    common: Option<&SourceFile>,
    outcome: &crate::fix::FixOutcome,
    label: &str,
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<VerifyReport, VerifyError> {
    let functions: Vec<String> = outcome
        .edits
        .iter()
        .filter(|e| !e.function.is_empty())
        .map(|e| e.function.clone())
        .collect();
    let a = Shader {
        file: file.clone(),
        common: common.cloned(),
    };
    let b = Shader {
        file: SourceFile::new(format!("{} ({label})", file.name()), outcome.text.clone()),
        common: common.cloned(),
    };
    verify_pair(&a, &b, Some(&functions), opts, runner)
}

/// Verifies the rewrite `fix` would make of `file` (with `--unsafe-fixes` when `unsafe_fixes`).
pub fn verify_fix(
    file: &SourceFile,
    common: Option<&SourceFile>,
    unsafe_fixes: bool,
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<VerifyReport, VerifyError> {
    let outcome = crate::fix::fix_file(file, common, unsafe_fixes)
        .map_err(|e| VerifyError::Parse(format!("{}: {e}", file.name())))?;
    if !outcome.changed() {
        // Not a pass: no rewrite exists, so no image or normal was compared. Typical after an
        // in-place `fix` (the file is already the loop form); say so and what to run instead.
        let mut m = format!(
            "{}: nothing was compared: `fix` makes no change to this file, so there is nothing to verify",
            file.name()
        );
        for s in &outcome.skipped {
            m.push_str(&format!(
                "\n  {} `{}` not rewritten: {}",
                s.code, s.function, s.reason
            ));
        }
        m.push_str("\n  to check a rewrite already written, compare it with the committed version: `sdf-normals verify FILE --against` (or `verify ORIGINAL REWRITTEN`)");
        return Err(VerifyError::NothingToVerify(m));
    }
    verify_outcome(file, common, &outcome, "fixed", opts, runner)
}

/// Compares two shaders. `functions` limits the normal probe to these names (default: the
/// normal functions both shaders have, or the only one of each).
pub fn verify_pair(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<VerifyReport, VerifyError> {
    let start = Instant::now();
    let mut timings = Timings::default();

    let t = Instant::now();
    let frag = HarnessOptions {
        channels: opts.channel_kinds.clone(),
        entry: Entry::Fragment,
    };
    let ca = compile(&a.file, a.common.as_ref(), &frag)?;
    let cb = compile(&b.file, b.common.as_ref(), &frag)?;
    timings.emit_ms = ms(t);

    let frames_n = opts.frames.len();
    let plural = if frames_n == 1 { "" } else { "s" };
    let job_a = render_job(&ca, opts)?;
    let ra = gpu_job(
        || format!("rendering {} ({frames_n} frame{plural})", a.file.name()),
        start,
        "",
        || runner.render(&job_a),
    )?;
    let done = format!("; the original rendered in {:.1} s", ms(start) / 1e3);
    let job_b = render_job(&cb, opts)?;
    let rb = gpu_job(
        || format!("rendering {} ({frames_n} frame{plural})", b.file.name()),
        start,
        &done,
        || runner.render(&job_b),
    )?;
    timings.original = ra.timings.clone().into();
    timings.rewritten = rb.timings.clone().into();

    let mut frames = Vec::new();
    for (i, &(time, frame)) in opts.frames.iter().enumerate() {
        let (ia, ib) = (&ra.images[i], &rb.images[i]);
        let c = compare::compare(ia, ib, &opts.tolerance)
            .map_err(|e| VerifyError::Io(e.to_string()))?;
        frames
            .push(FrameResult::new(time, frame, &c).with_colour(grade::colour_difference(ia, ib)));
    }
    let differs = frames.iter().any(|f| f.verdict == Verdict::Different);
    let images = if opts.out_dir.is_some() || differs {
        let dir = opts
            .out_dir
            .clone()
            .unwrap_or_else(|| default_out_dir(&a.file));
        Some(write_images(&dir, &ra.images, &rb.images)?)
    } else {
        None
    };

    let t = Instant::now();
    let probes = match opts.probe {
        ProbeMode::Off => Vec::new(),
        mode => {
            let done = format!("; both shaders rendered in {:.1} s", ms(start) / 1e3);
            probe_normals(a, b, functions, mode, opts, runner).map_err(|e| match e {
                VerifyError::Gpu(GpuError::Timeout { seconds }) => VerifyError::Timeout {
                    stage: "the normal probe".into(),
                    limit_s: seconds,
                    job_s: seconds,
                    total_s: ms(start) / 1e3,
                    done,
                },
                e => e,
            })?
        }
    };
    timings.probe_ms = ms(t);
    timings.total_ms = ms(start);
    let estimator_changes = grade::estimator_changes(a, b, functions);
    let mut report = VerifyReport::new(
        a.file.name(),
        b.file.name(),
        &ra.adapter,
        (opts.width, opts.height),
        frames,
        probes,
        images,
        timings,
        opts,
    );
    report.grade.estimator_changes = estimator_changes;
    Ok(report)
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn compile(
    file: &SourceFile,
    common: Option<&SourceFile>,
    opts: &HarnessOptions,
) -> Result<(harness::Harness, emit::Compiled), VerifyError> {
    let mut h =
        harness::build(file, common, opts).map_err(|e| VerifyError::Harness(e.to_string()))?;
    let c = emit::compile(&mut h).map_err(|e| VerifyError::Emit {
        file: file.name().to_string(),
        diagnostics: e.diagnostics,
    })?;
    Ok((h, c))
}

fn frame_inputs(opts: &VerifyOptions) -> Vec<FrameInputs> {
    opts.frames
        .iter()
        .map(|&(t, f)| FrameInputs::at(t, f, opts.width, opts.height))
        .collect()
}

fn render_job(
    compiled: &(harness::Harness, emit::Compiled),
    opts: &VerifyOptions,
) -> Result<RenderJob, VerifyError> {
    let (h, c) = compiled;
    let mut job = RenderJob::new(c.module.clone(), h.layout.clone(), opts.width, opts.height);
    job.channels = gpu::channel_textures(&h.layout, &opts.channel_files)?;
    job.frames = frame_inputs(opts);
    gpu::set_channel_resolutions(&mut job.frames, &job.channels);
    Ok(job)
}

fn default_out_dir(file: &SourceFile) -> PathBuf {
    let stem = std::path::Path::new(file.name())
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "shader".into());
    std::env::temp_dir()
        .join("sdf-normals-verify")
        .join(format!("{stem}-{}", std::process::id()))
}

fn write_images(
    dir: &std::path::Path,
    a: &[RgbaImage],
    b: &[RgbaImage],
) -> Result<Vec<String>, VerifyError> {
    std::fs::create_dir_all(dir).map_err(|e| VerifyError::Io(format!("{}: {e}", dir.display())))?;
    let mut written = Vec::new();
    for (i, (ia, ib)) in a.iter().zip(b).enumerate() {
        let diff = compare::difference_image(ia, ib).map_err(|e| VerifyError::Io(e.to_string()))?;
        for (name, img) in [("original", ia), ("rewritten", ib), ("difference", &diff)] {
            let p = dir.join(format!("frame{i}_{name}.png"));
            img.write_png(&p)
                .map_err(|e| VerifyError::Io(e.to_string()))?;
            written.push(p.display().to_string());
        }
    }
    Ok(written)
}

/// Parses and analyses one shader (on a thread with room for deep trees).
fn analyse<T: Send + 'static>(
    shader: &Shader,
    f: impl FnOnce(&Analysis<'_>) -> T + Send + 'static,
) -> Result<T, VerifyError> {
    let (file, common) = (shader.file.clone(), shader.common.clone());
    parse::with_large_stack(move || {
        let unit = parse::parse(compose(&file, common.as_ref()))
            .map_err(|e| VerifyError::Parse(format!("{}: {}", file.name(), e.message)))?;
        Ok(f(&analysis::analyze(&unit)))
    })
}

/// The normal functions to probe: `(name in a, signature in a, signature in b)`, or why not.
type Pairs = Vec<(
    String,
    Result<(Signature, Signature, crate::analysis::NormalFunction), String>,
)>;

/// The pairs to probe, and the names `a` declares at file scope (globals and macros, which a
/// traced probe ray may use in an SDF call), from one analysis of each shader.
fn pairs(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
) -> Result<(Pairs, Vec<String>), VerifyError> {
    let (na, globals) = analyse(a, |an| {
        let normals: Vec<_> = an
            .normals
            .iter()
            .map(|n| (n.clone(), Signature::of(an, n)))
            .collect();
        let mut globals: Vec<String> = an.program.globals.keys().cloned().collect();
        globals.extend(an.program.unit.macros.iter().map(|m| m.name.clone()));
        (normals, globals)
    })?;
    let nb = analyse(b, |an| {
        an.normals
            .iter()
            .map(|n| (n.name.clone(), Signature::of(an, n)))
            .collect::<Vec<_>>()
    })?;
    let mut names: Vec<(String, String)> = match functions {
        Some(f) => f.iter().map(|n| (n.clone(), n.clone())).collect(),
        None => na
            .iter()
            .filter(|(n, _)| nb.iter().any(|(m, _)| *m == n.name))
            .map(|(n, _)| (n.name.clone(), n.name.clone()))
            .collect(),
    };
    if names.is_empty() && na.len() == 1 && nb.len() == 1 {
        names.push((na[0].0.name.clone(), nb[0].0.clone()));
    }
    names.dedup();
    let pairs = names
        .into_iter()
        .map(|(an, bn)| {
            let sa = na.iter().find(|(n, _)| n.name == an);
            let sb = nb.iter().find(|(n, _)| *n == bn);
            let r = match (sa, sb) {
                (Some((n, Ok(x))), Some((_, Ok(y)))) => Ok((x.clone(), y.clone(), n.clone())),
                (Some((_, Err(e))), _) | (_, Some((_, Err(e)))) => Err(e.clone()),
                _ => Err(format!("`{an}` is not a normal function in both shaders")),
            };
            (an, r)
        })
        .collect();
    Ok((pairs, globals))
}

fn probe_normals(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
    mode: ProbeMode,
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<Vec<ProbeResult>, VerifyError> {
    let (pairs, globals) = pairs(a, b, functions)?;
    let usable: Vec<(
        String,
        Signature,
        Signature,
        crate::analysis::NormalFunction,
    )> = pairs
        .iter()
        .filter_map(|(n, r)| {
            r.as_ref()
                .ok()
                .map(|(x, y, nf)| (n.clone(), x.clone(), y.clone(), nf.clone()))
        })
        .collect();
    let mut results: Vec<ProbeResult> = pairs
        .iter()
        .filter_map(|(n, r)| r.as_ref().err().map(|e| ProbeResult::skipped(n, e)))
        .collect();
    if usable.is_empty() {
        return Ok(results);
    }

    // Points for each function.
    let sigs_a: Vec<Signature> = usable.iter().map(|u| u.1.clone()).collect();
    let mut points: Vec<Vec<[f32; 8]>> = vec![Vec::new(); usable.len()];
    let mut source: Vec<&'static str> = vec!["camera"; usable.len()];
    let mut no_points: Vec<Option<String>> = vec![None; usable.len()];
    if mode == ProbeMode::Camera {
        let text = probe::instrument(a.file.text(), &sigs_a, opts.width, FIRST_FREE_BINDING);
        let instrumented = SourceFile::new(a.file.name(), text);
        let frag = HarnessOptions {
            channels: opts.channel_kinds.clone(),
            entry: Entry::Fragment,
        };
        let compiled = compile(&instrumented, a.common.as_ref(), &frag)?;
        let pixel_bytes = opts.width as usize * opts.height as usize * 32;
        for &(time, frame) in &opts.frames {
            let mut job = render_job(&compiled, opts)?;
            job.frames = vec![FrameInputs::at(time, frame, opts.width, opts.height)];
            gpu::set_channel_resolutions(&mut job.frames, &job.channels);
            job.readback = gpu::ImageReadback::None;
            job.storage = (0..usable.len())
                .map(|k| {
                    StorageBuffer::zeroed(
                        probe::capture_binding(FIRST_FREE_BINDING, k),
                        pixel_bytes,
                    )
                })
                .collect();
            let out = runner.render(&job)?;
            for (k, buf) in out.storage.iter().enumerate() {
                points[k].extend(probe::hits(buf));
            }
        }
    }
    let sphere = match mode {
        ProbeMode::Sphere(s) => s,
        _ => Sphere {
            radius: 4.0,
            rays: 65_536,
        },
    };
    let is_global = |id: &str| {
        globals.iter().any(|g| g == id) || crate::glsl::shadertoy::Uniform::from_name(id).is_some()
    };
    for (k, (_, sig, _, nf)) in usable.iter().enumerate() {
        if !points[k].is_empty() {
            continue;
        }
        // Not called by the render (or sphere mode asked for): trace rays instead.
        source[k] = "sphere";
        match probe::trace_entry(nf, sig, sphere, FIRST_FREE_BINDING, is_global) {
            Ok((declarations, main_body)) => {
                let opts_c = HarnessOptions {
                    channels: opts.channel_kinds.clone(),
                    entry: Entry::Compute {
                        declarations,
                        main_body,
                        local_size: probe::LOCAL_SIZE,
                    },
                };
                let (h, c) = match compile(&a.file, a.common.as_ref(), &opts_c) {
                    Ok(x) => x,
                    Err(VerifyError::Emit { diagnostics, .. }) => {
                        no_points[k] = Some(format!(
                            "the render never calls it and the ray tracer does not compile as a compute shader ({}); compared the images only",
                            diagnostics.first().map_or("unknown error", |d| d.message.as_str())
                        ));
                        continue;
                    }
                    Err(e) => return Err(e),
                };
                let (bind, _) = probe::eval_bindings(FIRST_FREE_BINDING);
                let out = runner.compute(&compute_job(
                    &h,
                    &c,
                    opts,
                    vec![StorageBuffer::zeroed(bind, sphere.rays as usize * 32)],
                    sphere.rays as u64,
                )?)?;
                points[k] = probe::hits(&out.storage[0]);
            }
            Err(why) => no_points[k] = Some(format!("the render never calls it and {why}")),
        }
    }

    for (k, (name, sig_a, sig_b, _)) in usable.iter().enumerate() {
        let pts = thin(&points[k], opts.max_points);
        if pts.is_empty() {
            let why = no_points[k]
                .clone()
                .unwrap_or_else(|| "no ray hit the surface".into());
            results.push(ProbeResult::skipped(name, &why));
            continue;
        }
        let (na, nb) = match (
            evaluate(a, sig_a, &pts, opts, runner),
            evaluate(b, sig_b, &pts, opts, runner),
        ) {
            (Ok(na), Ok(nb)) => (na, nb),
            // The probe's compute entry point cannot hold what a fragment shader can (an
            // implicit-LOD `texture()` in the SDF): the images still compare the two.
            (Err(VerifyError::Emit { diagnostics, .. }), _)
            | (_, Err(VerifyError::Emit { diagnostics, .. })) => {
                let why = diagnostics
                    .first()
                    .map_or("unknown error".to_string(), |d| d.message.clone());
                results.push(ProbeResult::skipped(
                    name,
                    &format!(
                        "`{name}` does not compile as a compute shader ({why}); an SDF that calls `texture()` needs the implicit LOD of a fragment shader; compared the images only"
                    ),
                ));
                continue;
            }
            (Err(e), _) | (_, Err(e)) => return Err(e),
        };
        let stats = angles::compare(&na, &nb);
        results.push(ProbeResult::new(name, source[k], stats, &opts.limits));
    }
    results.sort_by(|x, y| x.function.cmp(&y.function));
    Ok(results)
}

/// Every `step`-th point, so that at most `max` remain, spread over the whole set.
fn thin(points: &[[f32; 8]], max: usize) -> Vec<[f32; 8]> {
    if points.len() <= max || max == 0 {
        return points.to_vec();
    }
    let step = points.len().div_ceil(max);
    points.iter().step_by(step).copied().collect()
}

fn compute_job(
    h: &harness::Harness,
    c: &emit::Compiled,
    opts: &VerifyOptions,
    storage: Vec<StorageBuffer>,
    n: u64,
) -> Result<ComputeJob, VerifyError> {
    let channels = gpu::channel_textures(&h.layout, &opts.channel_files)?;
    let (t, f) = opts.frames.first().copied().unwrap_or((0.0, 0));
    let mut frames = vec![FrameInputs::at(t, f, opts.width, opts.height)];
    gpu::set_channel_resolutions(&mut frames, &channels);
    Ok(ComputeJob {
        module: c.module.clone(),
        layout: h.layout.clone(),
        frames,
        channels,
        storage,
        dispatch: Dispatch::Invocations(n),
    })
}

/// Evaluates `sig`'s function of `shader` at `points`.
fn evaluate(
    shader: &Shader,
    sig: &Signature,
    points: &[[f32; 8]],
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<Vec<[f32; 3]>, VerifyError> {
    let (declarations, main_body) = probe::eval_entry(sig, &sig.name, FIRST_FREE_BINDING);
    let hopts = HarnessOptions {
        channels: opts.channel_kinds.clone(),
        entry: Entry::Compute {
            declarations,
            main_body,
            local_size: probe::LOCAL_SIZE,
        },
    };
    let (h, c) = compile(&shader.file, shader.common.as_ref(), &hopts)?;
    let (pb, nb) = probe::eval_bindings(FIRST_FREE_BINDING);
    let storage = vec![
        StorageBuffer {
            binding: pb,
            data: probe::points_bytes(points),
        },
        StorageBuffer::zeroed(nb, points.len() * 16),
    ];
    let out = runner.compute(&compute_job(&h, &c, opts, storage, points.len() as u64)?)?;
    Ok(probe::normals(&out.storage[1]))
}
