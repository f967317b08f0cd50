//! `verify`: renders two shaders (usually a file and the fix the tool would make) on a Vulkan
//! device and shows that nothing visible changed: the images at a list of frames, and the
//! normal functions at the points the scene evaluates them.
//!
//! Everything on the device runs through [`GpuRunner`] (the watchdog worker in the CLI), so a
//! shader that never terminates becomes a timeout error, not a hang.

mod angles;
mod browser;
pub mod grade;
mod limit;
pub mod multipass;
mod normals;
pub mod probe;
mod report;
pub mod signature;

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::time::Instant;

use crate::analysis::{self, Analysis};
use crate::diagnostic::Diagnostic;
use crate::emit;
use crate::glsl::shadertoy::{ChannelKind, FrameInputs};
use crate::gpu::{self, GpuError, GpuRunner, RenderJob, RenderOutput};
use crate::harness::{self, Entry, HarnessOptions};
use crate::image::compare::{self, Tolerance, Verdict};
use crate::image::RgbaImage;
use crate::parse;
use crate::source::{compose::compose, SourceFile};

pub use angles::{AngleStats, NormalLimits};
pub use browser::{BrowserFault, NO_SPHERE};
pub use probe::Sphere;
pub use report::{
    BackendResult, FrameLoops, FrameResult, ProbeLoops, ProbeResult, Timings, VerifyReport,
};

/// A shader through the harness and naga.
type Compiled = (harness::Harness, emit::Compiled);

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

/// Where the two shaders are rendered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// wgpu on Vulkan, preferring the CPU adapter: the harness, naga, then lavapipe.
    #[default]
    Lavapipe,
    /// Headless Chromium's WebGL2: the user's text as Shadertoy compiles it (ANGLE,
    /// SwiftShader), no naga.
    WebGl2,
    /// Headless Chromium's WebGPU: the WGSL `emit` writes, through Dawn, Tint and SwiftShader.
    WebGpu,
    /// All three, one verdict each and one overall.
    All,
}

impl Backend {
    /// The three single backends, in the order `--backend all` reports them.
    pub const EACH: [Backend; 3] = [Backend::Lavapipe, Backend::WebGl2, Backend::WebGpu];

    /// The name `--backend` takes and the JSON's `backend` field holds.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Lavapipe => "lavapipe",
            Backend::WebGl2 => "webgl2",
            Backend::WebGpu => "webgpu",
            Backend::All => "all",
        }
    }

    /// What the backend is, for the report's device line.
    pub fn label(self) -> &'static str {
        match self {
            Backend::Lavapipe => "wgpu on Vulkan",
            Backend::WebGl2 => "WebGL2 in headless Chromium",
            Backend::WebGpu => "WebGPU in headless Chromium",
            Backend::All => "lavapipe, WebGL2 and WebGPU",
        }
    }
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
    /// Where the stages of a long verification are reported (default: nowhere).
    pub progress: ProgressSink,
    /// Where the shaders are rendered (default lavapipe).
    pub backend: Backend,
    /// The Chromium executable for the browser backends (`--chromium`); `None` looks in
    /// `$SDF_NORMALS_CHROMIUM`, then on `PATH`.
    pub chromium: Option<PathBuf>,
    /// How long one backend's run in the browser (both shaders, every frame and the probe) may
    /// take, counted from the previous backend's result, before Chromium is killed
    /// and the backend's verdict is `unverified`.
    pub browser_timeout: std::time::Duration,
    /// A fault the browser page injects, for tests of how it is reported (no CLI option).
    #[doc(hidden)]
    pub browser_fault: Option<BrowserFault>,
}

/// A [`gpu::Progress`] to report to, shareable between the threads a verification runs on.
#[derive(Clone)]
pub struct ProgressSink(pub std::sync::Arc<dyn gpu::Progress + Send + Sync>);

impl Default for ProgressSink {
    fn default() -> Self {
        ProgressSink(std::sync::Arc::new(gpu::NoProgress))
    }
}

impl std::fmt::Debug for ProgressSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ProgressSink")
    }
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
            progress: ProgressSink::default(),
            backend: Backend::default(),
            chromium: None,
            browser_timeout: std::time::Duration::from_secs(60),
            browser_fault: None,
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
    /// The browser backends cannot run: no Chromium, or it could not be started.
    Browser(String),
    /// A shader the browser does not compile, with its log in the user's line numbers.
    BrowserCompile {
        backend: &'static str,
        file: String,
        log: String,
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
            VerifyError::NothingToVerify(m) | VerifyError::Browser(m) => f.write_str(m),
            VerifyError::BrowserCompile { backend, file, log } => {
                write!(f, "{file} does not compile in {backend}: {log}")
            }
        }
    }
}

impl std::error::Error for VerifyError {}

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
///
/// The original's render, the rewrite's and the probe's capture render are independent, so
/// they run at once (each in its own worker process: lavapipe compiles a shader on one core),
/// and so do the two evaluations of each probed function. A job that runs past the runner's
/// limit makes the report `unverified`, with what was compared before; it is not an error.
pub fn verify_pair(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<VerifyReport, VerifyError> {
    match opts.backend {
        Backend::Lavapipe => verify_lavapipe(a, b, functions, opts, runner),
        Backend::WebGl2 | Backend::WebGpu => browser::verify(a, b, opts.backend, functions, opts),
        Backend::All => verify_all(a, b, functions, opts, runner),
    }
}

/// Every backend on the same pair: lavapipe beside the two browser runs (one Chromium, the two
/// one after the other on its page). The report is the first backend's that produced one
/// (lavapipe's, unless naga rejects a shader), with `backends` holding each verdict and the
/// other reports, and `verdict` the overall one: `different` when any backend proves a
/// difference, else `unverified` when any could not compare (or failed), else the worst of
/// the rest. Backends whose verdicts fall on different sides are named in `disagreement`.
fn verify_all(
    a: &Shader,
    b: &Shader,
    functions: Option<&[String]>,
    opts: &VerifyOptions,
    runner: &dyn GpuRunner,
) -> Result<VerifyReport, VerifyError> {
    let start = Instant::now();
    // A missing browser is the run's error, not two backends' findings.
    crate::browser::Chromium::find(opts.chromium.as_deref())
        .map_err(|e| VerifyError::Browser(e.to_string()))?;
    let (lava, browsers) = both(
        || verify_lavapipe(a, b, functions, opts, runner),
        || {
            let each = [Backend::WebGl2, Backend::WebGpu];
            each.into_iter()
                .zip(browser::verify_each(a, b, &each, functions, opts))
                .collect::<Vec<_>>()
        },
    );
    // A browser's probe may give no evidence where lavapipe's does (a function the render
    // never calls, which lavapipe traces rays for; `--probe sphere`): lavapipe's, of the same
    // functions, then lets their silhouette flips be excused, as lavapipe's own are.
    let evidence = lava.as_ref().map(|r| r.normals.clone()).unwrap_or_default();
    let mut results: Vec<(Backend, Result<VerifyReport, VerifyError>)> =
        vec![(Backend::Lavapipe, lava)];
    results.extend(browsers.into_iter().map(|(backend, r)| {
        (
            backend,
            r.map(|mut report| {
                report.excuse_flips_by(&evidence, &opts.tolerance);
                report
            }),
        )
    }));
    let Some(top) = results.iter().position(|(_, r)| r.is_ok()) else {
        let (_, first) = results.swap_remove(0);
        return first;
    };
    let mut entries = Vec::new();
    let mut reasons = Vec::new();
    let mut verdicts = Vec::new();
    let mut primary = None;
    for (i, (backend, r)) in results.into_iter().enumerate() {
        match r {
            Ok(report) => {
                verdicts.push((backend, report.verdict.to_string(), Some(report.verdict)));
                if let Some(u) = &report.unverified {
                    reasons.push(format!("{}: {u}", backend.name()));
                }
                let entry = BackendResult {
                    backend: backend.name(),
                    verdict: report.verdict.to_string(),
                    adapter: Some(report.adapter.clone()),
                    error: None,
                    seconds: report.timings.total_ms / 1e3,
                    report: None,
                };
                if i == top {
                    primary = Some(report);
                    entries.push(entry);
                } else {
                    entries.push(BackendResult {
                        report: Some(Box::new(report)),
                        ..entry
                    });
                }
            }
            Err(e) => {
                let m = e.to_string();
                reasons.push(format!("{}: {m}", backend.name()));
                verdicts.push((backend, "error".to_string(), None));
                entries.push(BackendResult {
                    backend: backend.name(),
                    verdict: "error".to_string(),
                    adapter: None,
                    error: Some(m),
                    seconds: 0.0,
                    report: None,
                });
            }
        }
    }
    let mut report = primary.expect("the first backend with a report");
    let same = |v: &Option<Verdict>| {
        matches!(v, Some(Verdict::Identical) | Some(Verdict::WithinTolerance))
    };
    let overall = if verdicts
        .iter()
        .any(|(_, _, v)| *v == Some(Verdict::Different))
    {
        Verdict::Different
    } else if verdicts.iter().all(|(_, _, v)| same(v)) {
        verdicts
            .iter()
            .filter_map(|(_, _, v)| *v)
            .max_by_key(|v| v.rank())
            .unwrap_or(Verdict::Identical)
    } else {
        Verdict::Unverified
    };
    // Sides, not verdicts: identical on one backend and within tolerance on another agree.
    let side = |v: &Option<Verdict>| match v {
        _ if same(v) => "same",
        Some(Verdict::Different) => "different",
        Some(_) => "unverified",
        None => "error",
    };
    let sides: BTreeSet<&str> = verdicts.iter().map(|(_, _, v)| side(v)).collect();
    report.disagreement = (sides.len() > 1).then(|| {
        format!(
            "the backends disagree: {}",
            verdicts
                .iter()
                .map(|(b, v, _)| format!("{} {v}", b.name()))
                .collect::<Vec<_>>()
                .join(", ")
        )
    });
    report.unverified = (overall == Verdict::Unverified).then(|| reasons.join("; "));
    report.verdict = overall;
    report.backend = Backend::All.name();
    report.backends = Some(entries);
    report.timings.total_ms = ms(start);
    Ok(report)
}

/// [`verify_pair`] on lavapipe.
fn verify_lavapipe(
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
    // Everything the probe compiles, before the device work, so its capture runs beside the
    // renders.
    let plan = match opts.probe {
        ProbeMode::Off => None,
        mode => Some(normals::Plan::new(a, b, functions, mode, opts)?),
    };
    timings.emit_ms = ms(t);

    let frames_n = opts.frames.len();
    let plural = if frames_n == 1 { "" } else { "s" };
    let job_a = render_job(&ca, opts)?;
    let job_b = render_job(&cb, opts)?;
    let capture_job = match &plan {
        Some(p) => p.capture_job(opts)?,
        None => None,
    };
    let progress = &*opts.progress.0;
    progress.stage(
        if capture_job.is_some() {
            "rendering both shaders and the probe's capture"
        } else {
            "rendering both shaders"
        },
        2 + u64::from(capture_job.is_some()),
    );
    let render = |job: &RenderJob| {
        let r = Timed::run(|| runner.render(job));
        progress.advance(1);
        r
    };
    let ((ra, rb), rc) = both(
        || both(|| render(&job_a), || render(&job_b)),
        || capture_job.as_ref().map(render),
    );

    // What finished, and what ran out of time, for the report.
    let mut done = Vec::new();
    let mut unfinished_jobs = Vec::new();
    let mut settle = |r: Timed<RenderOutput>,
                      what: String,
                      done_as: &str|
     -> Result<Option<RenderOutput>, VerifyError> {
        match r.result {
            Ok(out) => {
                done.push(format!("{done_as} in {:.1} s", r.seconds));
                Ok(Some(out))
            }
            Err(GpuError::Timeout { seconds }) => {
                unfinished_jobs.push(unfinished(&what, seconds));
                Ok(None)
            }
            Err(e) => Err(e.into()),
        }
    };
    let ra = settle(
        ra,
        format!("rendering {} ({frames_n} frame{plural})", a.file.name()),
        "the original rendered",
    )?;
    let rb = settle(
        rb,
        format!("rendering {} ({frames_n} frame{plural})", b.file.name()),
        "the rewrite rendered",
    )?;
    timings.capture_ms = rc.as_ref().map_or(0.0, |r| r.seconds * 1e3);
    let rc = match rc {
        Some(r) => Some(settle(
            r,
            format!(
                "the normal probe's capture render of {} ({frames_n} frame{plural})",
                a.file.name()
            ),
            "the probe's capture rendered",
        )?),
        None => None,
    };
    if let Some(r) = &ra {
        timings.original = r.timings.clone().into();
    }
    if let Some(r) = &rb {
        timings.rewritten = r.timings.clone().into();
    }

    let mut frames = Vec::new();
    let mut images = None;
    if let (Some(ra), Some(rb)) = (&ra, &rb) {
        let (la, lb) = (loop_counts(ra), loop_counts(rb));
        for (i, &(time, frame)) in opts.frames.iter().enumerate() {
            let (ia, ib) = (&ra.images[i], &rb.images[i]);
            let c = compare::compare(ia, ib, &opts.tolerance)
                .map_err(|e| VerifyError::Io(e.to_string()))?;
            let mut f =
                FrameResult::new(time, frame, &c).with_colour(grade::colour_difference(ia, ib));
            if let (Some(la), Some(lb)) = (la.get(i), lb.get(i)) {
                f = limit::judge(f, ia, ib, [la, lb], &opts.tolerance)
                    .map_err(|e| VerifyError::Io(e.to_string()))?;
            }
            frames.push(f);
        }
        let differs = frames
            .iter()
            .any(|f| f.verdict != Verdict::Identical && f.verdict != Verdict::WithinTolerance);
        if opts.out_dir.is_some() || differs {
            let dir = opts
                .out_dir
                .clone()
                .unwrap_or_else(|| default_out_dir(&a.file));
            images = Some(write_images(&dir, &ra.images, &rb.images)?);
        }
    }

    let t = Instant::now();
    let probes = match plan {
        None => Vec::new(),
        Some(plan) => {
            let capture = rc.as_ref().map(|r| {
                r.as_ref().ok_or_else(|| {
                    unfinished_jobs
                        .iter()
                        .find(|m| m.contains("capture render"))
                        .cloned()
                        .unwrap_or_default()
                })
            });
            plan.finish(a, opts, capture, runner)?
        }
    };
    timings.probe_ms = ms(t);
    timings.total_ms = ms(start);
    let estimator_changes = grade::estimator_changes(a, b, functions);
    let adapter = [&ra, &rb, rc.as_ref().unwrap_or(&None)]
        .into_iter()
        .flatten()
        .map(|r| r.adapter.clone())
        .next()
        .unwrap_or_else(|| gpu::AdapterSummary {
            name: "(no job finished)".into(),
            device_type: "unknown".into(),
            driver: String::new(),
            driver_info: String::new(),
        });
    let unfinished_note = (!unfinished_jobs.is_empty()).then(|| {
        let mut m = unfinished_jobs.join("; ");
        if done.is_empty() {
            m.push_str("; nothing finished before");
        } else {
            m.push_str(&format!("; {} before", done.join(", ")));
        }
        if frames.is_empty() {
            m.push_str("; the images were not compared");
        }
        m.push_str(&format!(
            " ({:.1} s into verify). A shader that terminates but is heavy needs a larger --timeout (default 60 s), a smaller --size or fewer frames (--time), or a GPU (--adapter NAME); one that never terminates needs fixing",
            ms(start) / 1e3
        ));
        m
    });
    let mut report = VerifyReport::new(
        a.file.name(),
        b.file.name(),
        &adapter,
        (opts.width, opts.height),
        frames,
        probes,
        images,
        timings,
        opts,
        unfinished_note,
    );
    report.grade.estimator_changes = estimator_changes;
    Ok(report)
}

/// A job's outcome and how long it took.
struct Timed<T> {
    result: Result<T, GpuError>,
    seconds: f64,
}

impl<T> Timed<T> {
    fn run(job: impl FnOnce() -> Result<T, GpuError>) -> Timed<T> {
        let t = Instant::now();
        let result = job();
        Timed {
            result,
            seconds: t.elapsed().as_secs_f64(),
        }
    }
}

/// Runs `fa` here and `fb` on a thread of its own, and returns both results.
pub(crate) fn both<A: Send, B: Send>(
    fa: impl FnOnce() -> A + Send,
    fb: impl FnOnce() -> B + Send,
) -> (A, B) {
    std::thread::scope(|s| {
        let hb = s.spawn(fb);
        let a = fa();
        let b = hb
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (a, b)
    })
}

/// What a job killed at the limit is called in the report.
fn unfinished(what: &str, limit_s: f64) -> String {
    format!("{what} did not finish within --timeout {limit_s} s")
}

/// The loop counts of each frame of a render, when it kept them.
fn loop_counts(out: &RenderOutput) -> Vec<gpu::LoopCounts> {
    match &out.loops {
        Some(Ok(frames)) => frames.clone(),
        _ => Vec::new(),
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn compile(
    file: &SourceFile,
    common: Option<&SourceFile>,
    opts: &HarnessOptions,
) -> Result<Compiled, VerifyError> {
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

/// A render of every compared frame, counting its loops (see [`gpu::LoopCounts`]).
fn render_job(compiled: &Compiled, opts: &VerifyOptions) -> Result<RenderJob, VerifyError> {
    let (h, c) = compiled;
    let mut job = RenderJob::new(c.module.clone(), h.layout.clone(), opts.width, opts.height);
    job.channels = gpu::channel_textures(&h.layout, &opts.channel_files)?;
    job.frames = frame_inputs(opts);
    gpu::set_channel_resolutions(&mut job.frames, &job.channels);
    job.count_loops = true;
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
