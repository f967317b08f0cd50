//! The result of a verification, in the shape `--format json` prints and the terminal summary.

use serde::Serialize;

use super::angles::{AngleStats, NormalLimits};
use super::grade::{EstimatorDelta, Grade, ImageGrade, NormalGrade};
use super::VerifyOptions;
use crate::gpu::{AdapterSummary, LoopSummary, RenderTimings, LOOP_LIMIT};
use crate::image::compare::ColourDifference;
use crate::image::compare::{Comparison, Tolerance, Verdict};

/// One compared frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameResult {
    pub time: f32,
    pub frame: i32,
    pub differing_pixels: usize,
    pub max_channel_diff: u8,
    /// Pixels of each image with no match near the same place in the other.
    pub bad_pixels: [usize; 2],
    /// Bad pixels (both directions, counted once) that flip between hit and miss on a
    /// silhouette: isolated, or on a line at most two pixels wide, on an edge.
    pub silhouette_flips: usize,
    /// The other bad pixels: patches shaded differently.
    pub shading_bad: usize,
    /// The images alone would say `different`, but only silhouette flips exceed the tolerance
    /// and the normal probe found the normals the same: the driver's rounding, not the rewrite.
    pub flips_excused: bool,
    #[serde(serialize_with = "verdict_str")]
    pub verdict: Verdict,
    /// Mean absolute RGB difference over every pixel, of 255.
    pub mean_channel_diff: f64,
    /// PSNR of the RGB difference in dB; `null` when the frames are identical.
    pub psnr_db: Option<f64>,
    /// The two renders' loop iterations; `null` when they were not counted.
    pub loops: Option<FrameLoops>,
}

/// Loop iterations of one frame's two renders (original, rewrite), and where lavapipe's limit
/// cut them short (see [`crate::gpu::LoopCounts`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FrameLoops {
    /// The most iterations one pixel's invocation ran, counted in the shader's own loops.
    pub max_iterations: [u32; 2],
    /// Pixels whose group of invocations spent the driver's budget of 65,535.
    pub limited_pixels: [usize; 2],
    /// Bad pixels (either direction, counted once) within the tolerance radius of such a pixel.
    pub bad_near_limit: usize,
}

/// Flips excused in one frame: at most this share of its pixels (the grazing-ray flips seen on
/// correct rewrites are well under it; a rewrite that moves whole outlines is not excused).
pub const MAX_FLIP_SHARE: f64 = 0.01;

impl FrameResult {
    pub fn new(time: f32, frame: i32, c: &Comparison) -> FrameResult {
        FrameResult {
            time,
            frame,
            differing_pixels: c.differing_pixels,
            max_channel_diff: c.max_channel_diff,
            bad_pixels: [c.bad_a_vs_b, c.bad_b_vs_a],
            silhouette_flips: c.silhouette_flips,
            shading_bad: c.shading_bad,
            flips_excused: false,
            verdict: c.verdict,
            mean_channel_diff: 0.0,
            psnr_db: None,
            loops: None,
        }
    }

    /// With the colour difference of the two frames (the grade's per-frame numbers).
    pub fn with_colour(mut self, d: ColourDifference) -> FrameResult {
        self.mean_channel_diff = d.mean;
        self.psnr_db = d.psnr_db;
        self
    }

    /// Whether this frame is `different` only by silhouette flips, few enough to excuse.
    fn only_flips(&self, tol: &Tolerance, pixels: usize) -> bool {
        self.verdict == Verdict::Different
            && self.shading_bad <= tol.allowed_bad
            && self.silhouette_flips as f64 <= MAX_FLIP_SHARE * pixels as f64
    }
}

/// The normal probe of one function.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeResult {
    pub function: String,
    /// `camera` (points the render evaluates) or `sphere` (traced from viewpoints).
    pub source: Option<&'static str>,
    pub stats: Option<AngleStats>,
    /// `same`, `different`, `skipped` with the reason, or `unverified` with the reason (the
    /// evaluation did not finish, or lavapipe's loop limit cut it short where the normals
    /// differ).
    pub verdict: &'static str,
    pub reason: Option<String>,
    /// The two evaluations' loop iterations; `null` when they were not counted.
    pub loops: Option<ProbeLoops>,
}

/// Loop iterations of the original's and the rewrite's evaluation of a probed function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ProbeLoops {
    /// The most iterations one point's evaluation ran.
    pub max_iterations: [u32; 2],
    /// Points whose group of invocations spent the driver's budget of 65,535.
    pub limited_points: [u32; 2],
}

impl ProbeLoops {
    pub fn new(a: LoopSummary, b: LoopSummary) -> ProbeLoops {
        ProbeLoops {
            max_iterations: [a.max_iterations, b.max_iterations],
            limited_points: [a.limited_invocations, b.limited_invocations],
        }
    }
}

impl ProbeResult {
    pub fn new(
        function: &str,
        source: &'static str,
        stats: AngleStats,
        limits: &NormalLimits,
    ) -> ProbeResult {
        // No point with a usable normal in both shaders is no evidence either way (the usual
        // cause: the SDF reads globals the caller sets before calling it, which the probe
        // does not replay, so one side divides by zero): the probe could not run.
        if stats.compared == 0 {
            let reason = format!(
                "the probe compared 0 of {} points: no point has a finite, non-zero normal in both shaders (NaN/Inf {}/{} in the original, {}/{} in the rewrite); the function probably reads state the caller sets (a global written in mainImage), which the probe does not replay; judge by the images",
                stats.points,
                stats.nan_original,
                stats.inf_original,
                stats.nan_rewritten,
                stats.inf_rewritten
            );
            return ProbeResult {
                function: function.to_string(),
                source: Some(source),
                verdict: "skipped",
                reason: Some(reason),
                stats: Some(stats),
                loops: None,
            };
        }
        let same = stats.within(limits);
        ProbeResult {
            function: function.to_string(),
            source: Some(source),
            verdict: if same { "same" } else { "different" },
            reason: None,
            stats: Some(stats),
            loops: None,
        }
    }

    /// With the evaluations' loop counts: normals that differ where lavapipe cut an evaluation
    /// short are `unverified`, not `different` (the two forms are cut at different points).
    pub fn with_loops(mut self, loops: Option<ProbeLoops>) -> ProbeResult {
        if let Some(l) = loops {
            if self.verdict == "different" && l.limited_points.iter().any(|&n| n > 0) {
                self.verdict = "unverified";
                self.reason = Some(format!(
                    "the normals differ, but lavapipe cut the loops short at {} of the original's evaluations and {} of the rewrite's ({LOOP_LIMIT} loop iterations per invocation, all loops together), so they are not comparable",
                    l.limited_points[0], l.limited_points[1]
                ));
            }
        }
        self.loops = loops;
        self
    }

    /// A probe that could not be completed (`reason`: what did not finish).
    pub fn unverified(function: &str, reason: &str) -> ProbeResult {
        ProbeResult {
            function: function.to_string(),
            source: None,
            stats: None,
            verdict: "unverified",
            reason: Some(reason.to_string()),
            loops: None,
        }
    }

    pub fn skipped(function: &str, reason: &str) -> ProbeResult {
        ProbeResult {
            function: function.to_string(),
            source: None,
            stats: None,
            verdict: "skipped",
            reason: Some(reason.to_string()),
            loops: None,
        }
    }
}

/// Device time of one shader's render.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ShaderTimings {
    pub pipeline_ms: f64,
    /// Includes lavapipe's LLVM compile of the shader.
    pub first_frame_ms: f64,
    pub later_frames_ms: Vec<f64>,
}

impl From<RenderTimings> for ShaderTimings {
    fn from(t: RenderTimings) -> Self {
        ShaderTimings {
            pipeline_ms: t.pipeline_ms,
            first_frame_ms: t.first_frame_ms,
            later_frames_ms: t.later_frames_ms,
        }
    }
}

/// Where the time went.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Harness and naga for both shaders.
    pub emit_ms: f64,
    pub original: ShaderTimings,
    pub rewritten: ShaderTimings,
    /// The normal probe after the renders: tracing (when needed) and both evaluations (in a
    /// browser: the evaluations, on the page's clock).
    pub probe_ms: f64,
    /// The probe's capture render, which runs beside the two renders (in a browser: after
    /// them, on the page's clock).
    pub capture_ms: f64,
    pub total_ms: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyReport {
    pub original: String,
    pub rewritten: String,
    pub adapter: String,
    pub device_type: String,
    pub size: [u32; 2],
    pub tolerance: Tolerance,
    pub normal_limits: NormalLimits,
    pub frames: Vec<FrameResult>,
    pub normals: Vec<ProbeResult>,
    /// `identical`, `within tolerance` or `different`.
    #[serde(serialize_with = "verdict_str")]
    pub verdict: Verdict,
    /// PNGs written (original, rewritten, difference per frame), if any.
    pub images: Option<Vec<String>>,
    /// Why a frame with bad pixels still counts as within tolerance, if one does.
    pub note: Option<String>,
    /// Why the verdict is `unverified` (what could not be compared, and why), and the way out.
    pub unverified: Option<String>,
    /// The renders' loop iterations over every frame; `null` when they were not counted.
    pub loops: Option<LoopReport>,
    pub timings: Timings,
    /// How much the images and normals changed; with `estimator_changes`, a deliberate
    /// estimator change graded rather than judged.
    pub grade: Grade,
    /// Where the shaders were rendered: `lavapipe`, `webgl2`, `webgpu`, or `all` (then
    /// `backends` holds each one's verdict).
    pub backend: &'static str,
    /// What this backend did not compare, and why (`--probe sphere` in a browser, say).
    pub not_compared: Option<String>,
    /// `--backend all`: each backend's verdict, in the order lavapipe, webgl2, webgpu; the
    /// reports other than the one this report is.
    pub backends: Option<Vec<BackendResult>>,
    /// `--backend all`: the backends that fall on different sides (same, different,
    /// unverified, error), named.
    pub disagreement: Option<String>,
}

/// One backend's outcome under `--backend all`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BackendResult {
    pub backend: &'static str,
    /// Its verdict (`identical`, `within tolerance`, `different`, `unverified`), or `error`.
    pub verdict: String,
    /// The renderer it ran on.
    pub adapter: Option<String>,
    /// Why it gave no report (a shader it does not compile, say).
    pub error: Option<String>,
    /// Its wall time.
    pub seconds: f64,
    /// Its full report; `null` for the backend whose report is the enclosing one.
    pub report: Option<Box<VerifyReport>>,
}

/// The renders' loop iterations over every compared frame (original, rewrite).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LoopReport {
    /// lavapipe's budget per group of invocations, all loops together.
    pub limit: u32,
    /// The most iterations one pixel's invocation ran in any frame.
    pub max_iterations: [u32; 2],
    /// The most pixels one frame had cut short.
    pub limited_pixels: [usize; 2],
}

impl LoopReport {
    fn of(frames: &[FrameResult]) -> Option<LoopReport> {
        let loops: Vec<&FrameLoops> = frames.iter().filter_map(|f| f.loops.as_ref()).collect();
        if loops.is_empty() {
            return None;
        }
        Some(LoopReport {
            limit: LOOP_LIMIT,
            max_iterations: [0, 1]
                .map(|k| loops.iter().map(|l| l.max_iterations[k]).max().unwrap_or(0)),
            limited_pixels: [0, 1]
                .map(|k| loops.iter().map(|l| l.limited_pixels[k]).max().unwrap_or(0)),
        })
    }
}

fn verdict_str<S: serde::Serializer>(v: &Verdict, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&v.to_string())
}

impl VerifyReport {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        original: &str,
        rewritten: &str,
        adapter: &AdapterSummary,
        size: (u32, u32),
        mut frames: Vec<FrameResult>,
        normals: Vec<ProbeResult>,
        images: Option<Vec<String>>,
        timings: Timings,
        opts: &VerifyOptions,
        unfinished: Option<String>,
    ) -> VerifyReport {
        // Hit/miss flips on a silhouette are excused only with evidence that the normals agree
        // everywhere the probe looked: every probed function `same`, none skipped.
        let normals_same = !normals.is_empty() && normals.iter().all(|p| p.verdict == "same");
        let pixels = size.0 as usize * size.1 as usize;
        let mut note = None;
        if normals_same {
            let mut flips = 0;
            for f in frames
                .iter_mut()
                .filter(|f| f.only_flips(&opts.tolerance, pixels))
            {
                f.flips_excused = true;
                f.verdict = Verdict::WithinTolerance;
                flips = flips.max(f.silhouette_flips);
            }
            if flips > 0 {
                note = Some(format!(
                    "up to {flips} pixel{} per frame flip between surface and background on a silhouette (isolated or in a line at most two pixels wide) while the normals are the same: the driver's rounding on grazing rays, not the rewrite",
                    if flips == 1 { "" } else { "s" }
                ));
            }
        }
        let image_verdict = frames
            .iter()
            .map(|f| f.verdict)
            .fold(Verdict::Identical, worst);
        let normals_differ = normals.iter().any(|p| p.verdict == "different");
        // What was proven different stays different; anything not compared makes the rest
        // unverified, never a pass.
        let mut reasons: Vec<String> = unfinished.into_iter().collect();
        if let Some(why) = limit_reason(&frames) {
            reasons.push(why);
        }
        for p in normals.iter().filter(|p| p.verdict == "unverified") {
            reasons.push(format!(
                "normals of `{}`: {}",
                p.function,
                p.reason.as_deref().unwrap_or("not compared")
            ));
        }
        let verdict = if normals_differ || image_verdict == Verdict::Different {
            Verdict::Different
        } else if !reasons.is_empty() {
            Verdict::Unverified
        } else {
            image_verdict
        };
        let unverified = (verdict == Verdict::Unverified).then(|| reasons.join("; "));
        let loops = LoopReport::of(&frames);
        let grade = Grade::new(&frames, &normals, pixels, Vec::new());
        VerifyReport {
            original: original.to_string(),
            rewritten: rewritten.to_string(),
            adapter: adapter.name.clone(),
            device_type: adapter.device_type.clone(),
            size: [size.0, size.1],
            tolerance: opts.tolerance,
            normal_limits: opts.limits,
            frames,
            normals,
            verdict,
            images,
            note,
            unverified,
            loops,
            timings,
            grade,
            backend: "lavapipe",
            not_compared: None,
            backends: None,
            disagreement: None,
        }
    }

    /// Silhouette flips excused on the evidence of lavapipe's normal probe, for a browser
    /// report whose own probe gave none (a function it skipped, or `--probe sphere`; under
    /// `--backend all`): the same rule as [`VerifyReport::new`], every probed function `same`
    /// there, none skipped. Only a `different` report changes, and not one whose own probe
    /// found the normals different or could not finish: that is its own finding.
    pub(super) fn excuse_flips_by(&mut self, evidence: &[ProbeResult], tol: &Tolerance) {
        let same = !evidence.is_empty() && evidence.iter().all(|p| p.verdict == "same");
        let own = self
            .normals
            .iter()
            .any(|p| p.verdict == "different" || p.verdict == "unverified");
        if !same || own || self.verdict != Verdict::Different {
            return;
        }
        let pixels = self.size[0] as usize * self.size[1] as usize;
        let mut flips = 0;
        for f in self.frames.iter_mut().filter(|f| f.only_flips(tol, pixels)) {
            f.flips_excused = true;
            f.verdict = Verdict::WithinTolerance;
            flips = flips.max(f.silhouette_flips);
        }
        if flips == 0 {
            return;
        }
        self.note = Some(format!(
            "up to {flips} pixel{} per frame flip between surface and background on a silhouette (isolated or in a line at most two pixels wide) while lavapipe's normal probe found the normals the same: the driver's rounding on grazing rays, not the rewrite",
            if flips == 1 { "" } else { "s" }
        ));
        // What is left of a browser report is its frames: its probe is `same` or skipped, it
        // has no loop limit, and a cut job leaves no frames.
        self.verdict = self
            .frames
            .iter()
            .map(|f| f.verdict)
            .fold(Verdict::Identical, worst);
    }

    /// The terminal summary.
    pub fn human(&self) -> String {
        let mut s = format!(
            "verify {} against {} on {} ({}), {}x{}\n",
            self.rewritten,
            self.original,
            self.adapter,
            self.device_type,
            self.size[0],
            self.size[1]
        );
        for f in &self.frames {
            s.push_str(&format!(
                "  frame {:>4} (iTime {:>5.2}): {:<16} {:>6} pixels differ, max {}/255, {} / {} bad (±{} px, {}/255){}\n",
                f.frame,
                f.time,
                f.verdict.to_string(),
                f.differing_pixels,
                f.max_channel_diff,
                f.bad_pixels[0],
                f.bad_pixels[1],
                self.tolerance.radius,
                self.tolerance.channel,
                if f.silhouette_flips + f.shading_bad == 0 {
                    String::new()
                } else {
                    format!(
                        ": {} silhouette flip{}, {} shading{}",
                        f.silhouette_flips,
                        if f.silhouette_flips == 1 { "" } else { "s" },
                        f.shading_bad,
                        if f.flips_excused { " (flips excused)" } else { "" }
                    )
                }
            ));
        }
        for p in &self.normals {
            match &p.stats {
                Some(st) => s.push_str(&format!(
                    "  normals of `{}` at {} {} points: {}; angle p50 {:.4}°, p99 {:.4}°, max {:.4}°, mean {:.4}°; NaN/Inf {}/{} -> {}/{}\n",
                    p.function,
                    st.compared,
                    p.source.unwrap_or(""),
                    // Another estimator is meant to move the normals: graded, not broken.
                    if self.grade.is_estimator_change() && p.verdict == "different" {
                        "changed (graded)"
                    } else {
                        p.verdict
                    },
                    st.p50_deg,
                    st.p99_deg,
                    st.max_deg,
                    st.mean_deg,
                    st.nan_original,
                    st.inf_original,
                    st.nan_rewritten,
                    st.inf_rewritten
                )),
                None => s.push_str(&format!(
                    "  normals of `{}`: {} ({})\n",
                    p.function,
                    p.verdict,
                    p.reason.as_deref().unwrap_or("")
                )),
            }
        }
        if let Some(l) = &self.loops {
            let cut = if l.limited_pixels == [0, 0] {
                format!("none reached lavapipe's limit of {}", l.limit)
            } else {
                format!(
                    "lavapipe's limit of {} cut them short at up to {} / {} pixels per frame",
                    l.limit, l.limited_pixels[0], l.limited_pixels[1]
                )
            };
            s.push_str(&format!(
                "  loops: at most {} / {} iterations per pixel (original / rewrite); {cut}\n",
                l.max_iterations[0], l.max_iterations[1]
            ));
        }
        if self.grade.is_estimator_change() {
            s.push_str(&self.grade.human(false));
        }
        let t = &self.timings;
        let later = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(0.0)
        };
        // A browser reports the page's own clock (the rest of the total is mostly Chromium
        // starting) and compiles where lavapipe builds a pipeline; the line is otherwise one.
        let browser = matches!(self.backend, "webgl2" | "webgpu");
        let (prepare, renders, compile) = if browser {
            ("prepare", "in the browser: ", "compile")
        } else {
            ("emit", "", "pipeline")
        };
        let form = |name: &str, f: &ShaderTimings| {
            format!(
                "{name} {compile} {:.0} ms, first frame {:.0} ms, later {:.1} ms",
                f.pipeline_ms,
                f.first_frame_ms,
                later(&f.later_frames_ms)
            )
        };
        let probe = if browser {
            format!(
                "probe capture {:.0} ms, evaluations {:.0} ms",
                t.capture_ms, t.probe_ms
            )
        } else {
            format!(
                "probe capture {:.0} ms (beside the renders), then normal probe {:.0} ms",
                t.capture_ms, t.probe_ms
            )
        };
        s.push_str(&format!(
            "  time: {:.0} ms total; {prepare} {:.0} ms; {renders}{}; {}; {probe}\n",
            t.total_ms,
            t.emit_ms,
            form("original", &t.original),
            form("rewritten", &t.rewritten),
        ));
        if let Some(images) = &self.images {
            if let Some(first) = images.first() {
                let dir = std::path::Path::new(first)
                    .parent()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default();
                s.push_str(&format!("  images: {dir}\n"));
            }
        }
        if let Some(n) = &self.note {
            s.push_str(&format!("  note: {n}\n"));
        }
        if let Some(n) = &self.not_compared {
            s.push_str(&format!("  not compared: {n}\n"));
        }
        for b in self.backends.iter().flatten() {
            match (&b.report, &b.error) {
                (_, Some(e)) => s.push_str(&format!(
                    "  [{}] error: {}\n",
                    b.backend,
                    e.replace('\n', "\n      ")
                )),
                (Some(r), _) => {
                    s.push_str(&format!(
                        "  [{}] {} in {:.1} s:\n",
                        b.backend, b.verdict, b.seconds
                    ));
                    for line in r.human().lines() {
                        s.push_str(&format!("    {line}\n"));
                    }
                }
                (None, None) => s.push_str(&format!(
                    "  [{}] {} in {:.1} s (the lines above)\n",
                    b.backend, b.verdict, b.seconds
                )),
            }
        }
        if let Some(d) = &self.disagreement {
            s.push_str(&format!("  {d}\n"));
        }
        if let Some(u) = &self.unverified {
            s.push_str(&format!("  unverified: {u}\n"));
        }
        if self.grade.is_estimator_change() {
            s.push_str(&format!(
                "verdict: {} (an intended estimator change: see the graded change above)\n",
                self.verdict
            ));
        } else {
            s.push_str(&format!("verdict: {}\n", self.verdict));
        }
        s
    }
}

fn worst(a: Verdict, b: Verdict) -> Verdict {
    if b.rank() > a.rank() {
        b
    } else {
        a
    }
}

/// Why the frames the loop limit explains are unverified, with the way out; `None` when none
/// is.
fn limit_reason(frames: &[FrameResult]) -> Option<String> {
    let cut: Vec<&FrameResult> = frames
        .iter()
        .filter(|f| f.verdict == Verdict::Unverified)
        .collect();
    let loops: Vec<&FrameLoops> = cut.iter().filter_map(|f| f.loops.as_ref()).collect();
    if loops.is_empty() {
        return None;
    }
    let most = |k: usize| loops.iter().map(|l| l.limited_pixels[k]).max().unwrap_or(0);
    let names: Vec<String> = cut.iter().map(|f| f.frame.to_string()).collect();
    Some(format!(
        "frame{} {}: the images differ only where lavapipe cut the loops short, at up to {} pixels of the original and {} of the rewrite (it allows {LOOP_LIMIT} loop iterations for all loops of a group of invocations together, and the loop form spends iterations of its own, so the two are cut at different points): they are not comparable there. \
         The normal probe compares the functions on its own; to compare the images, render on a driver without this limit (`--adapter NAME`, a GPU) or shorten the scene's loops for the check",
        if names.len() == 1 { "" } else { "s" },
        names.join(", "),
        most(0),
        most(1)
    ))
}

/// A grade reads the frames and probes this report holds: it is built here, so that the
/// grade's module does not name the report's (a file-level import loop, `tests/layering.rs`).
impl Grade {
    pub fn new(
        frames: &[FrameResult],
        probes: &[ProbeResult],
        pixels_per_frame: usize,
        estimator_changes: Vec<EstimatorDelta>,
    ) -> Grade {
        let pixels = pixels_per_frame * frames.len();
        let pixels_changed = frames.iter().map(|f| f.differing_pixels).sum();
        let image = ImageGrade {
            pixels_changed,
            pixels,
            changed_share: if pixels == 0 {
                0.0
            } else {
                pixels_changed as f64 / pixels as f64
            },
            max_channel_diff: frames.iter().map(|f| f.max_channel_diff).max().unwrap_or(0),
            mean_channel_diff: if frames.is_empty() {
                0.0
            } else {
                frames.iter().map(|f| f.mean_channel_diff).sum::<f64>() / frames.len() as f64
            },
            psnr_db: frames
                .iter()
                .filter_map(|f| f.psnr_db)
                .min_by(f64::total_cmp),
        };
        let normals = probes
            .iter()
            .filter_map(|p| {
                let s = p.stats.as_ref().filter(|s| s.compared > 0)?;
                Some(NormalGrade {
                    function: p.function.clone(),
                    points: s.compared,
                    mean_deg: s.mean_deg,
                    p99_deg: s.p99_deg,
                    max_deg: s.max_deg,
                })
            })
            .collect();
        Grade {
            estimator_changes,
            image,
            normals,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_compared_point_is_skipped_not_different() {
        // Every rewritten normal NaN and every original one zero: nothing to compare.
        let stats = AngleStats {
            points: 19_041,
            compared: 0,
            nan_rewritten: 19_041,
            new_nonfinite: 19_041,
            ..AngleStats::default()
        };
        let p = ProbeResult::new("getNormal", "camera", stats, &NormalLimits::default());
        assert_eq!(p.verdict, "skipped");
        let reason = p.reason.unwrap();
        assert!(reason.contains("compared 0 of 19041 points"), "{reason}");
        assert!(
            reason.contains("0/0 in the original, 19041/0 in the rewrite"),
            "{reason}"
        );
        // With points compared, the limits decide as before.
        let stats = AngleStats {
            points: 10,
            compared: 10,
            p99_deg: 5.0,
            p50_deg: 1.0,
            max_deg: 5.0,
            ..AngleStats::default()
        };
        let p = ProbeResult::new("getNormal", "camera", stats, &NormalLimits::default());
        assert_eq!(p.verdict, "different");
    }

    fn frame(flips: usize, shading: usize) -> FrameResult {
        FrameResult {
            time: 0.0,
            frame: 0,
            differing_pixels: 100,
            max_channel_diff: 100,
            bad_pixels: [flips + shading, 0],
            silhouette_flips: flips,
            shading_bad: shading,
            flips_excused: false,
            verdict: Verdict::Different,
            mean_channel_diff: 0.0,
            psnr_db: None,
            loops: None,
        }
    }

    fn report(frames: Vec<FrameResult>, probe: &'static str) -> VerifyReport {
        let normals = vec![ProbeResult {
            function: "calcNormal".into(),
            source: Some("camera"),
            stats: None,
            verdict: probe,
            reason: None,
            loops: None,
        }];
        let adapter = AdapterSummary {
            name: "test".into(),
            device_type: "Cpu".into(),
            driver: String::new(),
            driver_info: String::new(),
        };
        VerifyReport::new(
            "a",
            "b",
            &adapter,
            (320, 180),
            frames,
            normals,
            None,
            Timings::default(),
            &VerifyOptions::default(),
            None,
        )
    }

    #[test]
    fn flips_are_excused_only_alone_few_and_with_the_normals_the_same() {
        let r = report(vec![frame(20, 0)], "same");
        assert_eq!(r.verdict, Verdict::WithinTolerance);
        assert!(r.frames[0].flips_excused);
        assert!(r.note.as_deref().unwrap().contains("up to 20 pixels"));
        // One shading pixel, normals that differ or were not probed, or flips over 1 % of
        // the 57,600 pixels: the images' verdict stands.
        for r in [
            report(vec![frame(20, 1)], "same"),
            report(vec![frame(20, 0)], "different"),
            report(vec![frame(20, 0)], "skipped"),
            report(vec![frame(577, 0)], "same"),
        ] {
            assert_eq!(r.verdict, Verdict::Different, "{r:?}");
            assert!(!r.frames[0].flips_excused && r.note.is_none());
        }
    }

    #[test]
    fn lavapipes_evidence_excuses_flips_only_where_the_reports_own_probe_found_nothing() {
        let same = report(vec![frame(20, 0)], "same").normals;
        let tol = Tolerance::default();
        // A browser whose probe skipped the function: lavapipe's `same` excuses its flips.
        let mut r = report(vec![frame(20, 0)], "skipped");
        r.excuse_flips_by(&same, &tol);
        assert_eq!(r.verdict, Verdict::WithinTolerance);
        assert!(r
            .note
            .as_deref()
            .unwrap()
            .contains("lavapipe's normal probe"));
        // One whose own probe found the normals different (or could not finish) keeps its
        // verdict: lavapipe's evidence does not outvote it.
        for own in ["different", "unverified"] {
            let mut r = report(vec![frame(20, 0)], own);
            let before = r.verdict;
            r.excuse_flips_by(&same, &tol);
            assert_eq!(r.verdict, before, "{own}");
            assert!(!r.frames[0].flips_excused, "{own}");
        }
    }
}
