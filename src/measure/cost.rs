//! What each form costs in the user's whole shader: each candidate estimator, written as the
//! user would paste it (their function's name and parameters, their SDF call), put in place of
//! their normal function in their pass, and the pass rendered as Shadertoy renders it: SPIR-V
//! size, pipeline creation, the first frame (which holds the driver's compile: LLVM on
//! lavapipe) and the steady frame time, each with a cold shader cache (one fresh worker process
//! per measurement), and each as a ratio to the user's pass as written, measured the same way.
//!
//! The normal alone, as a compute dispatch of one normal per pixel of a 512 x 512 frame at the
//! scene's surface points, is what is measured when the pass cannot take a substitute (no
//! normal function, or one defined in a macro or the Common tab); the JSON says which
//! (`basis`).

use std::ops::Range;

use serde::Serialize;

use super::error::MeasureError;
use super::estimators::{self, EpsilonChoice};
use super::evaluate::PROBE_ZERO;
use super::jobs::{self, vec4_bytes, FIRST_BINDING};
use super::probe_shader::{self, index_prelude, Probe};
use super::progress::Progress;
use super::target::Scene;
use crate::analysis::Estimator;
use crate::glsl::shadertoy::FrameInputs;
use crate::glsl::zero::BODY as ZERO_BODY;
use crate::gpu::{self, GpuRunner, ImageReadback, RenderJob, ShaderCache, StorageBuffer};
use crate::source::SourceFile;

/// Dispatches (or frames) after the first (the steady-state sample).
pub const STEADY_DISPATCHES: usize = 9;

/// Frames after the first in a whole-pass measurement by `measure`: fewer than dispatches,
/// since a frame of a big scene takes hundreds of milliseconds on lavapipe (each round gives
/// its median, and the rounds give the spread).
pub const STEADY_FRAMES: usize = 3;

/// How the whole-pass costs are measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CostPlan {
    /// Rounds, each rendering every variant once (the order rotated each round).
    pub rounds: usize,
    /// Renders at once (each its own worker process). One per core is what the CLI uses, with
    /// one rasterizer thread per worker, so that two renders do not share a core.
    pub parallel: usize,
    /// Compile every variant cold in every round (each with its own empty shader cache: the
    /// benchmark's way, a first-frame sample per round). Otherwise only the first round
    /// compiles; later rounds find the variant's shader in the cache the first round filled
    /// and measure pipeline creation and steady frames again (`measure`'s way: the compile is
    /// most of a render on a big scene).
    pub cold_every_round: bool,
    /// Frames after the first in each render ([`STEADY_FRAMES`] for `measure`).
    pub steady_frames: usize,
    /// What the render before the counted ones (which takes the first cold process's
    /// slowness) renders: the pass itself, a whole compile, as the benchmark does, or a
    /// trivial pass, which pages in the same files (the worker, the driver, LLVM) in a
    /// fraction of a second. `measure` renders the trivial one: its accuracy stages have run
    /// the same worker, driver and LLVM on this pass moments before.
    pub warm_up: WarmUp,
}

/// The render before the counted ones (see [`CostPlan::warm_up`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WarmUp {
    /// The pass as written, a whole cold compile.
    Pass,
    /// A pass that writes its coordinates.
    Trivial,
}

/// Size of a whole-pass measurement frame (the capture render's, so the same pixels).
pub const PASS_WIDTH: u32 = super::camera::WIDTH;
pub const PASS_HEIGHT: u32 = super::camera::HEIGHT;

/// Normals per cost dispatch: one per pixel of a 512 x 512 frame, enough work that a
/// dispatch takes milliseconds and its timing noise stays small against the differences.
pub const COST_PIXELS: usize = 512 * 512;

/// What a cost was measured on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CostBasis {
    /// The user's whole pass with the form in place of their normal function, rendered.
    Pass,
    /// A compute dispatch of the normal alone (the pass could not take a substitute).
    NormalAlone,
}

/// A cost ratio with its spread: the ratio of the medians, the lowest and highest ratio the
/// rounds allow (`lo_a/hi_b .. hi_a/lo_b`), widened by the noise the self-check measured (the
/// pass as written against itself), and whether that range leaves out 1. Identical code measured
/// twice came out at 1.33x first frame on a loaded machine: a ratio is stated only as far as
/// its spread allows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ratio {
    pub ratio: f64,
    pub range: [f64; 2],
    pub significant: bool,
}

impl Ratio {
    /// `a` over `b` from their medians and ranges, the range widened by the factor `noise`
    /// (>= 1) on both sides. `None` when a number is missing.
    pub fn between(
        a: f64,
        a_range: [f64; 2],
        b: f64,
        b_range: [f64; 2],
        noise: f64,
    ) -> Option<Ratio> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !(ok(a) && ok(b) && a_range.iter().chain(&b_range).all(|&x| ok(x))) {
            return None;
        }
        let noise = if noise.is_finite() {
            noise.max(1.0)
        } else {
            1.0
        };
        let range = [
            a_range[0] / b_range[1] / noise,
            a_range[1] / b_range[0] * noise,
        ];
        Some(Ratio {
            ratio: a / b,
            range,
            significant: range[0] > 1.0 || range[1] < 1.0,
        })
    }

    /// `0.61x (0.55-0.66x)`, or `no measurable difference (0.93-1.08x)` when the range holds 1.
    pub fn text(&self) -> String {
        let range = format!("{:.2}-{:.2}x", self.range[0], self.range[1]);
        if self.significant {
            format!("{:.2}x ({range})", self.ratio)
        } else {
            format!("no measurable difference ({range})")
        }
    }

    /// The factor by which this ratio strays from 1 at most (>= 1): the noise a self-check
    /// shows.
    pub fn deviation(&self) -> f64 {
        let d = |x: f64| if x >= 1.0 { x } else { 1.0 / x };
        d(self.range[0]).max(d(self.range[1]))
    }
}

/// The three ratios of one form to another (or to the pass as written).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ratios {
    pub pipeline: Option<Ratio>,
    pub first_frame: Option<Ratio>,
    pub frame: Option<Ratio>,
}

/// The noise factors of the self-check: pipeline, first frame, frame (1 without one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    pub pipeline: f64,
    pub first_frame: f64,
    pub frame: f64,
}

impl Default for Noise {
    fn default() -> Noise {
        Noise {
            pipeline: 1.0,
            first_frame: 1.0,
            frame: 1.0,
        }
    }
}

impl Noise {
    /// From the self-check's ratios (none: no widening).
    pub fn of(check: Option<&Ratios>) -> Noise {
        let d = |r: Option<Ratio>| r.map_or(1.0, |r| r.deviation());
        check.map_or_else(Noise::default, |c| Noise {
            pipeline: d(c.pipeline),
            first_frame: d(c.first_frame),
            frame: d(c.frame),
        })
    }
}

impl FormCost {
    /// This form's costs over `other`'s, each with its spread widened by `noise`.
    pub fn ratios(&self, other: &FormCost, noise: Noise) -> Ratios {
        Ratios {
            pipeline: Ratio::between(
                self.pipeline_ms,
                self.pipeline_ms_range,
                other.pipeline_ms,
                other.pipeline_ms_range,
                noise.pipeline,
            ),
            first_frame: Ratio::between(
                self.first_frame_ms,
                self.first_frame_ms_range,
                other.first_frame_ms,
                other.first_frame_ms_range,
                noise.first_frame,
            ),
            frame: Ratio::between(
                self.frame_ms,
                self.frame_ms_range,
                other.frame_ms,
                other.frame_ms_range,
                noise.frame,
            ),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FormCost {
    pub estimator: Estimator,
    pub samples: usize,
    /// SPIR-V size of what was run (the whole fragment shader, or the compute probe).
    pub spirv_words: usize,
    /// Pipeline creation, median over rounds.
    pub pipeline_ms: f64,
    /// First frame (or dispatch) minus a steady one: the driver's compile (LLVM on lavapipe).
    pub compile_ms: f64,
    /// The first frame or dispatch (named for the dispatch it first was; see `first_frame_ms`).
    pub first_dispatch_ms: f64,
    /// Median steady frame (or dispatch).
    pub frame_ms: f64,
    /// The lowest and highest of the rounds' steady times: the spread a difference between two
    /// forms must clear before it counts (see `recommend`).
    pub frame_ms_range: [f64; 2],
    pub rounds: usize,
    pub basis: CostBasis,
    /// The first frame, submit to completion, with the compile it holds (= `first_dispatch_ms`).
    pub first_frame_ms: f64,
    /// Lowest and highest first frame over the rounds.
    pub first_frame_ms_range: [f64; 2],
    /// Ratios to the user's pass as written, measured the same way in the same rounds
    /// (`basis` `pass` only): above 1 costs more than what they have.
    pub pipeline_vs_current: Option<f64>,
    pub first_frame_vs_current: Option<f64>,
    pub frame_vs_current: Option<f64>,
    /// Lowest and highest pipeline creation over the rounds.
    pub pipeline_ms_range: [f64; 2],
    /// The three ratios to the pass as written with their spread (widened by the self-check's
    /// noise) and whether each is a measurable difference (`basis` `pass` only).
    pub vs_current: Option<Ratios>,
    /// Not rendered apart: the pass as written already is this form at this epsilon (the
    /// user's function is a correct instance of it at the epsilon the costs use, or the form's
    /// pass compiles to the very SPIR-V of the pass as written), so its numbers are the
    /// self-check copy's, a second measurement of the pass as written in the same rounds. A
    /// third render of that pass would measure only the noise the self-check measures, at a
    /// whole cold compile.
    pub measured_as_written: bool,
}

/// The costs measured: per form, and the user's pass as written (`basis` `pass`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Costs {
    pub forms: Vec<FormCost>,
    pub as_written: Option<FormCost>,
    /// What makes the numbers less than they seem (lavapipe's loop limit cut renders short).
    pub warnings: Vec<String>,
    /// The pass as written measured a second time in the same rounds, over the first: the
    /// noise, which every other ratio's range is widened by. Identical code, so a measurable
    /// difference here means the numbers are noise (`basis` `pass` only).
    pub self_check: Option<Ratios>,
}

/// The cost probe: the estimator reading the user's SDF directly (as their shader would), run
/// once per pixel.
pub fn cost_probe(scene: &Scene, form: Estimator) -> Result<Probe, MeasureError> {
    let call = scene.sdf.clone();
    let est = estimators::probe_function(form, "sn_est", &|q| call.call(q), PROBE_ZERO);
    let b = FIRST_BINDING;
    let code = format!(
        "#define {PROBE_ZERO} {ZERO_BODY}
layout(std430, set = 0, binding = {b}) buffer SnPoints {{ vec4 sn_points[]; }};
layout(std430, set = 0, binding = {}) buffer SnOut {{ float sn_out[]; }};
{est}
void main() {{
    {}
    vec4 a = sn_points[sn_i % uint(sn_points.length())];
    vec4 n = sn_est(a.xyz, a.w);
    sn_out[sn_i] = dot(n.xyz, vec3(0.577)) + n.w;
}}
",
        b + 1,
        index_prelude("sn_out.length()"),
    );
    probe_shader::build(scene, &code, true)
}

/// Timings of one measurement: pipeline, first frame or dispatch, median steady one.
#[derive(Debug, Clone, Copy)]
struct Sample {
    pipeline: f64,
    first: f64,
    steady: f64,
    /// Pixels of the worst frame lavapipe's loop limit cut short (0 when not counted).
    limited_pixels: usize,
    /// The first frame held the driver's compile (an empty cache); a warm one did not, and
    /// says nothing about compile time.
    cold: bool,
}

/// One form's samples over the rounds, as a [`FormCost`].
fn summarize(
    estimator: Estimator,
    spirv_words: usize,
    samples: &[Sample],
    basis: CostBasis,
) -> FormCost {
    let col = |f: fn(&Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
    let cold_col = |f: fn(&Sample) -> f64| {
        samples
            .iter()
            .filter(|s| s.cold)
            .map(f)
            .collect::<Vec<f64>>()
    };
    let first = median(&mut cold_col(|s| s.first));
    FormCost {
        estimator,
        samples: estimators::samples(estimator),
        spirv_words,
        pipeline_ms: median(&mut col(|s| s.pipeline)),
        compile_ms: median(&mut cold_col(|s| (s.first - s.steady).max(0.0))),
        first_dispatch_ms: first,
        frame_ms: median(&mut col(|s| s.steady)),
        frame_ms_range: range(&col(|s| s.steady)),
        rounds: samples.len(),
        basis,
        first_frame_ms: first,
        first_frame_ms_range: range(&cold_col(|s| s.first)),
        pipeline_vs_current: None,
        first_frame_vs_current: None,
        frame_vs_current: None,
        pipeline_ms_range: range(&col(|s| s.pipeline)),
        vs_current: None,
        measured_as_written: false,
    }
}

/// Measures `forms` side by side as a compute dispatch of the normal alone: `rounds` rounds,
/// each running every form once in turn, so drift in the machine's load hits every form alike.
/// `points` are (position, h).
pub fn measure_costs(
    scene: &Scene,
    cold: &dyn GpuRunner,
    forms: &[Estimator],
    points: &[[f32; 4]],
    rounds: usize,
    time: f32,
    progress: &dyn Progress,
) -> Result<Vec<FormCost>, MeasureError> {
    let probes: Vec<Probe> = forms
        .iter()
        .map(|&f| cost_probe(scene, f))
        .collect::<Result<_, _>>()?;
    let words: Vec<usize> = probes
        .iter()
        .map(Probe::spirv_words)
        .collect::<Result<_, _>>()?;
    let pixels = COST_PIXELS;
    let mut samples: Vec<Vec<Sample>> = vec![Vec::new(); forms.len()];
    for _ in 0..rounds.max(1) {
        for (k, probe) in probes.iter().enumerate() {
            let storage = vec![
                StorageBuffer {
                    binding: FIRST_BINDING,
                    data: vec4_bytes(points),
                },
                StorageBuffer::zeroed(FIRST_BINDING + 1, pixels * 4),
            ];
            let out = jobs::run(
                cold,
                probe,
                storage,
                pixels as u64,
                1 + STEADY_DISPATCHES,
                time,
            )?;
            let mut steady = out.timings.later_dispatches_ms.clone();
            samples[k].push(Sample {
                pipeline: out.timings.pipeline_ms,
                first: out.timings.first_dispatch_ms,
                steady: median(&mut steady),
                limited_pixels: 0,
                cold: true,
            });
            progress.advance(1);
        }
    }
    Ok(forms
        .iter()
        .zip(&samples)
        .zip(words)
        .map(|((&e, s), w)| summarize(e, w, s, CostBasis::NormalAlone))
        .collect())
}

/// The user's pass with `form` (at `eps`) in place of their normal function, written as
/// `measure` would print it, or why the pass cannot take one.
pub fn pass_with(scene: &Scene, form: Estimator, eps: EpsilonChoice) -> Result<SourceFile, String> {
    let sig = scene.signature.as_ref().map_err(Clone::clone)?;
    let definition: Range<usize> = sig.definition.clone();
    let text = scene.file.text();
    if definition.end > text.len() || !text.is_char_boundary(definition.start) {
        return Err(format!(
            "`{}` is not where its definition was found",
            sig.name
        ));
    }
    let sdf = &scene.sdf;
    // An `out` local of the user's function becomes a file-scope variable, as in the probes.
    let function = format!(
        "{}{}",
        sdf.declarations(),
        estimators::user_function(form, &|q| sdf.call(q), eps, &scene.paste)
    );
    let mut out = String::with_capacity(text.len() + function.len());
    out.push_str(&text[..definition.start]);
    out.push_str(&function);
    out.push_str(&text[definition.end..]);
    Ok(SourceFile::new(scene.file.name(), out))
}

/// One render of `probe` in a fresh process: pipeline creation, the first frame and the median
/// later one. `cache`: the shader cache to use instead of the runner's (fresh) one.
fn render_once(
    probe: &Probe,
    cold: &dyn GpuRunner,
    time: f32,
    cache: Option<&ShaderCache>,
    steady_frames: usize,
) -> Result<Sample, MeasureError> {
    let mut job = RenderJob::new(
        probe.module.clone(),
        probe.layout.clone(),
        PASS_WIDTH,
        PASS_HEIGHT,
    );
    job.frames = (0..1 + steady_frames.max(1))
        .map(|k| FrameInputs::at(time, k as i32, PASS_WIDTH, PASS_HEIGHT))
        .collect();
    gpu::set_channel_resolutions(&mut job.frames, &job.channels);
    job.readback = ImageReadback::None;
    job.count_loops = true;
    job.shader_cache = cache.cloned();
    let out = cold.render(&job)?;
    let mut later = out.timings.later_frames_ms.clone();
    let limited_pixels = match &out.loops {
        Some(Ok(frames)) => frames
            .iter()
            .map(gpu::LoopCounts::limited_pixels)
            .max()
            .unwrap_or(0),
        _ => 0,
    };
    Ok(Sample {
        pipeline: out.timings.pipeline_ms,
        first: out.timings.first_frame_ms,
        steady: median(&mut later),
        limited_pixels,
        cold: true,
    })
}

/// The stage of the progress the whole-pass cost renders are counted in.
pub const PASS_COST_STAGE: &str = "cost (cold compiles of your pass)";

/// Measures the user's pass as written and with each of `forms` in its normal function's
/// place, side by side, as `plan` says: rounds of every variant once, each render in a fresh
/// process (`cold` gives each an empty shader cache unless the plan reuses the first round's).
/// `as_written_form`: the form the user's function is at `eps`, if it is one; it and any form
/// whose pass is the very SPIR-V of the pass as written are not rendered apart (see
/// [`FormCost::measured_as_written`]). Progress: the stage [`PASS_COST_STAGE`], one step per
/// render. `Ok(Err(why))` when the pass cannot take a substitute (the caller measures the
/// normal alone instead and says why).
// Each input is one the measurement reads: the scene, the runner, which forms at which epsilon
// (and which of them the pass already is), the plan, the frame's time and the progress.
#[allow(clippy::too_many_arguments)]
pub fn measure_pass_costs(
    scene: &Scene,
    cold: &dyn GpuRunner,
    forms: &[Estimator],
    eps: EpsilonChoice,
    as_written_form: Option<Estimator>,
    plan: CostPlan,
    time: f32,
    progress: &dyn Progress,
) -> Result<Result<Costs, String>, MeasureError> {
    let mut variants: Vec<(Option<Estimator>, Probe)> = Vec::new();
    match probe_shader::build_fragment(scene) {
        // Twice: the second copy is the self-check (identical code, its own cache).
        Ok(p) => {
            variants.push((None, p.clone()));
            variants.push((None, p));
        }
        Err(MeasureError::Shader(m)) => return Ok(Err(format!("the pass does not compile: {m}"))),
        Err(e) => return Err(e),
    }
    for &form in forms {
        let file = match pass_with(scene, form, eps) {
            Ok(f) => f,
            Err(why) => return Ok(Err(why)),
        };
        match probe_shader::build_fragment_of(scene, &file) {
            Ok(p) => variants.push((Some(form), p)),
            Err(MeasureError::Shader(m)) => {
                return Ok(Err(format!(
                    "the pass with {} in place of its normal does not compile: {m}",
                    form.as_str()
                )))
            }
            Err(e) => return Err(e),
        }
    }
    let spirv: Vec<Vec<u32>> = variants
        .iter()
        .map(|(_, p)| p.spirv_of(naga::ShaderStage::Fragment))
        .collect::<Result<_, _>>()?;
    // Which variant's renders each variant's numbers are: its own, or, for a form the pass as
    // written already is, the self-check copy's.
    let source: Vec<usize> = (0..variants.len())
        .map(|k| {
            let is_written = k >= 2
                && (variants[k].0 == as_written_form.filter(|&f| f != Estimator::Unknown)
                    || spirv[k] == spirv[0]);
            if is_written {
                1
            } else {
                k
            }
        })
        .collect();
    let rendered: Vec<usize> = (0..variants.len()).filter(|&k| source[k] == k).collect();
    let rounds = plan.rounds.max(1);
    progress.stage(PASS_COST_STAGE, (rendered.len() * rounds) as u64);
    // The first cold process of a measurement ran 20-50% slower than the rest (the worker's
    // files not yet in the page cache): one render, not counted, takes that.
    match plan.warm_up {
        WarmUp::Pass => {
            render_once(&variants[0].1, cold, time, None, plan.steady_frames)?;
        }
        WarmUp::Trivial => {
            let trivial = SourceFile::new(
                "warm-up",
                "void mainImage(out vec4 c, in vec2 f) { c = vec4(f, 0.0, 1.0); }\n",
            );
            render_once(
                &probe_shader::build_fragment_of(scene, &trivial)?,
                cold,
                time,
                None,
                1,
            )?;
        }
    }
    // When the first round's compiles are reused, each variant gets a cache of its own: one
    // shared by all would let a variant that compiles to the same code as another (the
    // tetrahedron as the user wrote it and as `measure` writes it) skip its compile.
    let dirs: Vec<crate::gpu::TempCacheDir> = if plan.cold_every_round {
        Vec::new()
    } else {
        (0..variants.len())
            .map(|_| crate::gpu::TempCacheDir::new())
            .collect::<Result<_, _>>()
            .map_err(|e| MeasureError::Internal(format!("a shader cache directory: {e}")))?
    };
    let caches: Vec<ShaderCache> = dirs
        .iter()
        .map(|d| ShaderCache::Dir(d.path().to_path_buf()))
        .collect();
    // Each round starts at the next variant, so what drift remains does not always fall on
    // one variant.
    let n = rendered.len();
    let order = |round: usize| -> Vec<(usize, usize)> {
        (0..n).map(|i| (round, rendered[(i + round) % n])).collect()
    };
    let render = |&(round, k): &(usize, usize)| {
        let mut s = render_once(
            &variants[k].1,
            cold,
            time,
            caches.get(k),
            plan.steady_frames,
        )?;
        s.cold = plan.cold_every_round || round == 0;
        progress.advance(1);
        Ok((k, s))
    };
    let mut samples: Vec<Vec<Sample>> = vec![Vec::new(); variants.len()];
    if plan.cold_every_round {
        // Every render is independent (its own process and empty cache): one queue of all
        // rounds keeps every core busy to the end, where a wait at the end of each round left
        // one idle for most of a render whenever the variants do not divide among the cores.
        let all: Vec<(usize, usize)> = (0..rounds).flat_map(order).collect();
        for (k, s) in jobs::in_parallel(&all, plan.parallel, render)? {
            samples[k].push(s);
        }
    } else {
        // A later round reads the cache its variant's first round filled: rounds in turn.
        for round in 0..rounds {
            for (k, s) in jobs::in_parallel(&order(round), plan.parallel, render)? {
                samples[k].push(s);
            }
        }
    }
    for k in 0..variants.len() {
        if source[k] != k {
            samples[k] = samples[source[k]].clone();
        }
    }
    let words: Vec<usize> = spirv.iter().map(Vec::len).collect();
    let estimator_of_current = scene
        .current
        .as_ref()
        .map_or(Estimator::Unknown, |c| c.estimator);
    let as_written = summarize(estimator_of_current, words[0], &samples[0], CostBasis::Pass);
    let again = summarize(estimator_of_current, words[1], &samples[1], CostBasis::Pass);
    let self_check = again.ratios(&as_written, Noise::default());
    let noise = Noise::of(Some(&self_check));
    let ratio = |a: f64, b: f64| (a.is_finite() && b.is_finite() && b > 0.0).then(|| a / b);
    let forms = variants
        .iter()
        .zip(&samples)
        .zip(&words)
        .zip(&source)
        .skip(2)
        .map(|((((form, _), s), &w), &from)| {
            let mut c = summarize(
                form.expect("forms follow the pass as written"),
                w,
                s,
                CostBasis::Pass,
            );
            c.pipeline_vs_current = ratio(c.pipeline_ms, as_written.pipeline_ms);
            c.first_frame_vs_current = ratio(c.first_frame_ms, as_written.first_frame_ms);
            c.frame_vs_current = ratio(c.frame_ms, as_written.frame_ms);
            c.vs_current = Some(c.ratios(&as_written, noise));
            c.measured_as_written = from == 1;
            c
        })
        .collect();
    let cut: Vec<String> = variants
        .iter()
        .zip(&samples)
        .zip(&source)
        // The self-check's copy, and forms measured as it, are the pass as written again.
        .filter(|(_, &from)| from != 1)
        .filter_map(|(((form, _), s), _)| {
            let most = s.iter().map(|x| x.limited_pixels).max().unwrap_or(0);
            (most > 0).then(|| {
                format!(
                    "{} at {most} pixels",
                    form.map_or("your pass as written", |f| f.as_str())
                )
            })
        })
        .collect();
    let warnings = if cut.is_empty() {
        Vec::new()
    } else {
        vec![format!(
            "lavapipe cut the loops of the cost renders short ({}; {} loop iterations per group of invocations, all loops together): their frame times are of shortened renders, not of your scene as a GPU runs it",
            cut.join(", "),
            gpu::LOOP_LIMIT
        )]
    };
    Ok(Ok(Costs {
        forms,
        as_written: Some(as_written),
        warnings,
        self_check: Some(self_check),
    }))
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The lowest and highest value (NaN for none).
fn range(v: &[f64]) -> [f64; 2] {
    if v.is_empty() {
        return [f64::NAN; 2];
    }
    [
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ]
}

#[cfg(test)]
mod tests {
    use super::{median, Ratio};

    #[test]
    fn overlapping_ranges_are_no_measurable_difference() {
        // Identical code, measured 1.33x apart by medians, but its rounds overlap.
        let r = Ratio::between(1.33, [0.9, 1.5], 1.0, [0.95, 1.4], 1.0).unwrap();
        assert!(!r.significant);
        assert_eq!(r.text(), "no measurable difference (0.64-1.58x)");
        // Apart in every round: a difference, with its range.
        let r = Ratio::between(0.6, [0.55, 0.65], 1.0, [0.95, 1.05], 1.0).unwrap();
        assert!(r.significant);
        assert_eq!(r.text(), "0.60x (0.52-0.68x)");
        // The same, widened by a self-check that put identical code 1.6x apart: noise.
        let r = Ratio::between(0.6, [0.55, 0.65], 1.0, [0.95, 1.05], 1.6).unwrap();
        assert!(!r.significant, "{}", r.text());
        assert!((r.deviation() - 1.05 / 0.55 * 1.6).abs() < 1e-9);
    }

    #[test]
    fn medians() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
