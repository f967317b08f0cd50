//! The measurement, end to end: trace surface points, compute reference normals, run every
//! estimator at every epsilon on the device, measure costs, test the extremes, recommend.

use super::candidates::{self, Candidate};
use super::cost::{self, FormCost};
use super::error::MeasureError;
use super::estimators::{self, EpsilonChoice, FORMS};
use super::evaluate::{evaluate, evaluate_function, evaluate_map, Task};
use super::extremes::{self, DISTANCES};
use super::geometry::{angle_deg, f64s, sub, V3};
use super::interp::{InterpError, InterpErrorKind};
use super::progress::Progress;
use super::rays::probe_rays;
use super::recommend;
use super::reference::{self, CpuSdf, RefNormal};
use super::reference_gpu;
use super::report::{CurrentReport, EstimatorRow, ExtremeRow, Report};
use super::stats::Summary;
use super::target::Scene;
use super::trace::{self, Hit};
use crate::analysis::Estimator;
use crate::gpu::GpuRunner;
use crate::shadertoy::FrameInputs;

/// Which reference to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceChoice {
    /// f64 on the CPU when the interpreter can run the SDF, else the GPU fit.
    #[default]
    Auto,
    Cpu,
    Gpu,
}

#[derive(Debug, Clone)]
pub struct MeasureOptions {
    /// Surface points to measure at.
    pub points: usize,
    /// Fixed epsilons swept.
    pub epsilons: Vec<f64>,
    /// Coefficients `k` of the adaptive epsilons `k * t`.
    pub adaptive_k: Vec<f64>,
    /// The accuracy the recommendation must meet: p99 angular error, degrees.
    pub max_error_deg: f64,
    /// `iTime` of the frame measured.
    pub time: f32,
    /// Radius of the sphere of viewpoints the probe rays start from.
    pub view_distance: f64,
    /// Radius of the ball at the origin the rays aim into.
    pub target_radius: f64,
    pub extremes: bool,
    /// Points per translated or synthetic extremes case.
    pub extreme_points: usize,
    /// Measure compile and run time (cold, one worker per measurement).
    pub cost: bool,
    pub cost_rounds: usize,
    pub reference: ReferenceChoice,
}

impl Default for MeasureOptions {
    fn default() -> MeasureOptions {
        MeasureOptions {
            points: 512,
            epsilons: candidates::default_sweep(),
            adaptive_k: candidates::DEFAULT_ADAPTIVE_K.to_vec(),
            max_error_deg: 0.5,
            time: 0.0,
            view_distance: 6.0,
            target_radius: 1.5,
            extremes: true,
            extreme_points: 64,
            cost: true,
            cost_rounds: 3,
            reference: ReferenceChoice::Auto,
        }
    }
}

/// Where GPU work runs: `eval` for the accuracy probes, `cold` for cost measurements (a fresh
/// shader cache per job, e.g. a [`Worker`](crate::gpu::Worker) with `ShaderCache::Fresh`).
#[derive(Clone, Copy)]
pub struct Runners<'a> {
    pub eval: &'a dyn GpuRunner,
    pub cold: &'a dyn GpuRunner,
}

fn check_options(o: &MeasureOptions) -> Result<(), MeasureError> {
    let bad = |m: String| Err(MeasureError::Options(m));
    if o.points == 0 || o.points > 100_000 {
        return bad(format!("--points must be 1..=100000, not {}", o.points));
    }
    if o.epsilons.is_empty() && o.adaptive_k.is_empty() {
        return bad("no epsilons to sweep".into());
    }
    if let Some(e) = o
        .epsilons
        .iter()
        .chain(&o.adaptive_k)
        .find(|e| !(e.is_finite() && **e > 0.0 && **e < 1e3))
    {
        return bad(format!("epsilon {e} is not a positive offset"));
    }
    if !(o.max_error_deg.is_finite() && o.max_error_deg > 0.0) {
        return bad(format!(
            "--max-error must be positive, not {}",
            o.max_error_deg
        ));
    }
    if !(o.view_distance.is_finite() && o.view_distance > 0.0) {
        return bad(format!(
            "--view-distance must be positive, not {}",
            o.view_distance
        ));
    }
    Ok(())
}

/// References for the points: how they were computed, one per point.
#[derive(Debug, Clone)]
pub struct References {
    pub method: String,
    pub refs: Vec<RefNormal>,
    /// Computed in f64 on the CPU (else fitted to f32 samples on the GPU).
    pub cpu: bool,
    pub warnings: Vec<String>,
}

/// Seconds of CPU reference computation accepted before falling back to the GPU fit.
const CPU_BUDGET_S: f64 = 180.0;

fn cpu_references(
    scene: &Scene,
    hits: &[Hit],
    frame: &FrameInputs,
    insist: bool,
    progress: &dyn Progress,
) -> Result<Result<Vec<RefNormal>, String>, MeasureError> {
    let probe = reference::cpu_module(scene)?;
    let sdf = match CpuSdf::new(&probe, frame) {
        Ok(s) => s,
        Err(e) => return Ok(Err(e.message)),
    };
    // The f64 function must be the f32 one without its rounding: code that depends on f32
    // rounding (hashes of sin(x) * 43758.5) evaluates to something else in f64.
    let mut mismatched = 0;
    let checked = hits.len().min(64);
    let started = std::time::Instant::now();
    for h in &hits[..checked] {
        let p = f64s(h.p);
        match sdf.eval(p) {
            Ok(d) => {
                let tol = 1e-4 * super::geometry::length(p).max(1.0);
                // A NaN on either side is a mismatch too.
                let close = (d - h.d as f64).abs() <= tol;
                mismatched += usize::from(!close);
            }
            Err(e) => return Ok(Err(e.message)),
        }
    }
    if mismatched * 20 > checked {
        return Ok(Err(format!(
            "the SDF evaluates differently in f64 at {mismatched} of {checked} points (code \
             that depends on f32 rounding, such as a sin-based hash)"
        )));
    }
    // Each reference takes 18 evaluations (more where the step shrinks), the extremes add
    // some: past a few minutes the interpreter is the wrong tool for this SDF.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let per_eval = started.elapsed().as_secs_f64() / checked.max(1) as f64;
    let estimate = per_eval * 18.0 * hits.len() as f64 / threads;
    if estimate > CPU_BUDGET_S && !insist {
        return Ok(Err(format!(
            "the f64 interpreter would need about {estimate:.0} s for this SDF (--reference cpu \
             insists)"
        )));
    }
    let points: Vec<V3> = hits.iter().map(|h| f64s(h.p)).collect();
    let results = reference::references(&sdf, &points, &|| progress.advance(1));
    let mut refs = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Ok(r) => refs.push(r),
            Err(InterpError {
                kind: InterpErrorKind::Unsupported | InterpErrorKind::Limit,
                message,
            }) => return Ok(Err(message)),
            Err(e) => return Err(MeasureError::Internal(e.message)),
        }
    }
    Ok(Ok(refs))
}

/// Reference normals at the surface points.
pub fn references(
    scene: &Scene,
    runner: &dyn GpuRunner,
    hits: &[Hit],
    opts: &MeasureOptions,
    progress: &dyn Progress,
) -> Result<References, MeasureError> {
    let frame = FrameInputs::at(
        opts.time,
        0,
        super::jobs::FRAME_SIZE,
        super::jobs::FRAME_SIZE,
    );
    let mut warnings = Vec::new();
    if opts.reference != ReferenceChoice::Gpu {
        let insist = opts.reference == ReferenceChoice::Cpu;
        match cpu_references(scene, hits, &frame, insist, progress)? {
            Ok(refs) => {
                return Ok(References {
                    method: format!(
                        "4th-order central difference of the SDF in f64 (CPU interpreter), \
                         h = {:e} x max(1, |p|), self-checked against 2nd order",
                        reference::STEP
                    ),
                    refs,
                    cpu: true,
                    warnings,
                })
            }
            Err(why) if opts.reference == ReferenceChoice::Cpu => {
                return Err(MeasureError::Options(format!("--reference cpu: {why}")))
            }
            Err(why) => warnings.push(format!(
                "reference falls back to an f32 fit on the GPU: {why}; errors below about \
                 1e-4 degrees are not resolved"
            )),
        }
    }
    let points: Vec<[f32; 3]> = hits.iter().map(|h| h.p).collect();
    let refs = reference_gpu::gpu_references(scene, runner, &points, opts.time)?;
    progress.advance(hits.len() as u64);
    Ok(References {
        method: format!(
            "least-squares cubic fit to 1025 f32 samples per point (GPU), radius {} x max(1, |p|) \
             (down to {} where the SDF is not smooth), exact offsets; error bound 3 sigma",
            reference_gpu::FIT_STEP,
            reference_gpu::FIT_RADII[reference_gpu::FIT_RADII.len() - 1]
        ),
        refs,
        cpu: false,
        warnings,
    })
}

/// The translated copies of the extremes: per distance, the world points, the offset and
/// each point's reference.
struct Translated {
    distance: f64,
    offset: [f32; 3],
    world: Vec<[f32; 3]>,
    refs: Vec<RefNormal>,
}

fn translated(
    scene: &Scene,
    base: &[(Hit, RefNormal)],
    refs: &References,
    opts: &MeasureOptions,
) -> Result<Vec<Translated>, MeasureError> {
    let frame = FrameInputs::at(
        opts.time,
        0,
        super::jobs::FRAME_SIZE,
        super::jobs::FRAME_SIZE,
    );
    let probe = if refs.cpu {
        Some(reference::cpu_module(scene)?)
    } else {
        None
    };
    let sdf = match &probe {
        Some(p) => Some(CpuSdf::new(p, &frame).map_err(|e| MeasureError::Internal(e.message))?),
        None => None,
    };
    let mut out = Vec::new();
    for &distance in DISTANCES.iter().filter(|&&d| d > 1.0) {
        let offset = extremes::offset(distance);
        let o = f64s(offset);
        let world: Vec<[f32; 3]> = base
            .iter()
            .map(|(h, _)| [0, 1, 2].map(|i| (h.p[i] as f64 + o[i]) as f32))
            .collect();
        let refs = match &sdf {
            // The world point rounded to f32 is where the estimators are evaluated; its exact
            // local coordinates (a difference of f32 values, exact in f64) carry the reference.
            Some(sdf) => world
                .iter()
                .zip(base)
                .map(|(w, (_, fallback))| {
                    let local = sub(f64s(*w), o);
                    reference::reference_at(&|q| sdf.eval(q), local).unwrap_or(*fallback)
                })
                .collect(),
            // An f32 reference cannot be computed far away: use the untranslated point's.
            None => base.iter().map(|(_, r)| *r).collect(),
        };
        out.push(Translated {
            distance,
            offset,
            world,
            refs,
        });
    }
    Ok(out)
}

fn error_of(est: [f32; 4], r: &RefNormal) -> Option<f64> {
    let n = [est[0], est[1], est[2]];
    n.iter()
        .all(|c| c.is_finite())
        .then(|| angle_deg(f64s(n), r.n))
}

/// Up to `opts.points` surface points, the adapter's name and the number of rays traced.
pub fn surface_points(
    scene: &Scene,
    runner: &dyn GpuRunner,
    opts: &MeasureOptions,
) -> Result<(Vec<Hit>, String, usize), MeasureError> {
    check_options(opts)?;
    let rays = probe_rays(
        (opts.points * 4).clamp(64, 1 << 18),
        opts.view_distance,
        opts.target_radius,
    );
    let (traced, adapter) = trace::trace(scene, runner, &rays, opts.time)?;
    let hits: Vec<Hit> = traced.into_iter().flatten().take(opts.points).collect();
    if hits.is_empty() {
        return Err(MeasureError::NoSurface(format!(
            "{}: none of {} probe rays from distance {} hit the scene (try --view-distance)",
            scene.file.name(),
            rays.len(),
            opts.view_distance
        )));
    }
    Ok((hits, adapter, rays.len()))
}

/// Runs the whole measurement.
pub fn measure(
    scene: &Scene,
    opts: &MeasureOptions,
    runners: Runners<'_>,
    progress: &dyn Progress,
) -> Result<Report, MeasureError> {
    check_options(opts)?;
    let mut warnings = Vec::new();

    progress.stage("tracing surface points", 1);
    let (hits, adapter, rays) = surface_points(scene, runners.eval, opts)?;
    progress.advance(1);
    if hits.len() < opts.points {
        warnings.push(format!(
            "only {} of {rays} probe rays hit the scene",
            hits.len()
        ));
    }

    progress.stage("reference normals", hits.len() as u64);
    let refs = references(scene, runners.eval, &hits, opts, progress)?;
    warnings.extend(refs.warnings.iter().cloned());
    let valid: Vec<(Hit, RefNormal)> = hits
        .iter()
        .zip(&refs.refs)
        .filter(|(_, r)| r.converged)
        .map(|(h, r)| (*h, *r))
        .collect();
    if valid.is_empty() {
        return Err(MeasureError::NoSurface(format!(
            "{}: no surface point has a reliable reference normal (the SDF may be \
             discontinuous or have no gradient at its surface)",
            scene.file.name()
        )));
    }

    // The user's form at their epsilon joins the sweep when it is a correct instance of the
    // form (a broken one, say a missing tetrahedron vertex, is measured as written below).
    let current_choice = scene.current.as_ref().and_then(|c| {
        candidates::current_epsilon(&c.epsilon, None)
            .filter(|_| {
                FORMS.contains(&c.estimator)
                    && c.consistent
                    && c.samples == estimators::samples(c.estimator)
            })
            .map(|e| (c.estimator, e))
    });

    let ext_base: Vec<(Hit, RefNormal)> = valid
        .iter()
        .take(opts.extreme_points.max(1))
        .copied()
        .collect();
    let translated = if opts.extremes {
        translated(scene, &ext_base, &refs, opts)?
    } else {
        Vec::new()
    };

    progress.stage(
        "estimators on the device",
        (FORMS.len() + usize::from(opts.extremes)) as u64,
    );
    let mut rows: Vec<EstimatorRow> = Vec::new();
    let mut extreme_rows: Vec<ExtremeRow> = Vec::new();
    let sharp: Vec<usize> = (0..valid.len()).filter(|&i| valid[i].1.sharp).collect();
    for form in FORMS {
        let cands = candidates::for_form(form, &opts.epsilons, &opts.adaptive_k, current_choice);
        let mut tasks: Vec<Task> = Vec::new();
        for c in &cands {
            for (h, _) in &valid {
                tasks.push(Task {
                    p: h.p,
                    h: c.h(h.t),
                    offset: [0.0; 3],
                    case: 0.0,
                });
            }
        }
        let main_len = tasks.len();
        for tr in &translated {
            for &eps in &opts.epsilons {
                for w in &tr.world {
                    tasks.push(Task {
                        p: *w,
                        h: eps as f32,
                        offset: tr.offset,
                        case: 0.0,
                    });
                }
            }
        }
        let out = evaluate(scene, runners.eval, form, &tasks, opts.time)?;
        let (main, far) = out.split_at(main_len.min(out.len()));
        for (k, c) in cands.iter().enumerate() {
            let block = &main[k * valid.len()..(k + 1) * valid.len()];
            let errors: Vec<Option<f64>> = block
                .iter()
                .zip(&valid)
                .map(|(e, (_, r))| error_of(*e, r))
                .collect();
            rows.push(row_of(c, &errors, opts.max_error_deg));
            if opts.extremes {
                if let EpsilonChoice::Fixed(h) = c.epsilon {
                    if opts.epsilons.contains(&h) {
                        let world: Vec<[f32; 3]> = valid.iter().map(|(h, _)| h.p).collect();
                        extreme_rows.push(extremes::row(
                            "distance", 1.0, &world, form, h, &errors, true,
                        ));
                        if !sharp.is_empty() {
                            let sw: Vec<[f32; 3]> = sharp.iter().map(|&i| valid[i].0.p).collect();
                            let se: Vec<Option<f64>> = sharp.iter().map(|&i| errors[i]).collect();
                            extreme_rows.push(extremes::row(
                                "sharp_edges",
                                1.0,
                                &sw,
                                form,
                                h,
                                &se,
                                true,
                            ));
                        }
                    }
                }
            }
        }
        let per = ext_base.len();
        for (t, tr) in translated.iter().enumerate() {
            for (k, &eps) in opts.epsilons.iter().enumerate() {
                let at = (t * opts.epsilons.len() + k) * per;
                let block = &far[at..at + per];
                let errors: Vec<Option<f64>> = block
                    .iter()
                    .zip(&tr.refs)
                    .map(|(e, r)| error_of(*e, r))
                    .collect();
                extreme_rows.push(extremes::row(
                    "distance",
                    tr.distance,
                    &tr.world,
                    form,
                    eps,
                    &errors,
                    true,
                ));
            }
        }
        progress.advance(1);
    }
    if opts.extremes {
        extreme_rows.extend(synthetic(scene, runners.eval, opts)?);
        progress.advance(1);
    }
    // Group extremes by case and distance, then estimator, for reading.
    extreme_rows.sort_by(|a, b| {
        case_rank(&a.case)
            .cmp(&case_rank(&b.case))
            .then(a.distance.total_cmp(&b.distance))
            .then(form_rank(a.estimator).cmp(&form_rank(b.estimator)))
            .then(a.epsilon.total_cmp(&b.epsilon))
    });

    let costs: Vec<FormCost> = if opts.cost {
        progress.stage(
            "cost (cold compiles)",
            (FORMS.len() * opts.cost_rounds.max(1)) as u64,
        );
        let h = match current_choice {
            Some((_, EpsilonChoice::Fixed(h))) => h,
            _ => 1e-3,
        };
        let pts: Vec<[f32; 4]> = valid
            .iter()
            .map(|(hit, _)| [hit.p[0], hit.p[1], hit.p[2], h as f32])
            .collect();
        cost::measure_costs(
            scene,
            runners.cold,
            &pts,
            opts.cost_rounds,
            opts.time,
            progress,
        )?
    } else {
        Vec::new()
    };
    attach_costs(&mut rows, &costs);

    let as_written = match scene.current.as_ref().and_then(|c| c.call.as_ref()) {
        Some(call) => {
            let tasks: Vec<Task> = valid
                .iter()
                .map(|(h, _)| Task {
                    p: h.p,
                    h: h.t,
                    offset: [0.0; 3],
                    case: 0.0,
                })
                .collect();
            match evaluate_function(scene, runners.eval, call, &tasks, opts.time) {
                Ok(out) => {
                    let errors: Vec<Option<f64>> = out
                        .iter()
                        .zip(&valid)
                        .map(|(e, (_, r))| error_of(*e, r))
                        .collect();
                    Some(Summary::of(&errors))
                }
                Err(e) => {
                    warnings.push(format!(
                        "the current normal could not be run as written: {e}"
                    ));
                    None
                }
            }
        }
        None => None,
    };
    let current = scene.current.as_ref().map(|c| {
        let row = rows.iter().find(|r| r.current);
        let cost = costs.iter().find(|k| k.estimator == c.estimator);
        let (error_deg, nan, measured) = match (&as_written, row) {
            (Some(s), _) => (Some(s.error), Some(s.non_finite), "as_written"),
            (None, Some(r)) => (Some(r.error_deg), Some(r.nan), "as_form"),
            (None, None) => (None, None, "no"),
        };
        CurrentReport {
            measured: measured.to_string(),
            spirv_words: cost.map(|k| k.spirv_words),
            pipeline_ms: cost.map(|k| k.pipeline_ms),
            compile_ms: cost.map(|k| k.compile_ms),
            frame_ms: cost.map(|k| k.frame_ms),
            function: c.function.clone(),
            line: c.line,
            estimator: c.estimator,
            epsilon: c.epsilon.expr.clone(),
            samples: c.samples,
            error_deg,
            nan,
        }
    });
    if let Some(c) = &scene.current {
        if !c.consistent || !FORMS.contains(&c.estimator) {
            warnings.push(format!(
                "the current normal `{}` is not a correct {} estimator (see `sdf-normals \
                 check`); {}",
                c.function,
                c.estimator.as_str(),
                if as_written.is_some() {
                    "it was measured as written"
                } else {
                    "it could not be measured"
                }
            ));
        } else if as_written.is_none() && current_choice.is_none() {
            warnings.push(format!(
                "the current normal `{}` could not be measured: it takes arguments a probe \
                 cannot supply and its epsilon `{}` is not a constant or k*t",
                c.function, c.epsilon.expr
            ));
        }
    }
    let recommendation =
        recommend::recommend(&rows, opts.max_error_deg, &scene.sdf, current.as_ref());
    let bounds: Vec<Option<f64>> = valid.iter().map(|(_, r)| Some(r.error_bound_deg)).collect();
    Ok(Report {
        scene: scene.file.name().to_string(),
        sdf: scene.sdf.call("p"),
        points: valid.len(),
        excluded_points: hits.len() - valid.len(),
        sharp_points: sharp.len(),
        reference: refs.method,
        reference_error_deg: Summary::of(&bounds).error,
        adapter,
        ray_distance: extremes::median(valid.iter().map(|(h, _)| h.t as f64).collect()),
        max_error_deg: opts.max_error_deg,
        current,
        estimators: rows,
        costs,
        extremes: extreme_rows,
        recommendation,
        warnings,
    })
}

fn case_rank(case: &str) -> u8 {
    match case {
        "distance" => 0,
        "sharp_edges" => 1,
        "flat" => 2,
        _ => 3,
    }
}

fn form_rank(e: Estimator) -> usize {
    FORMS.iter().position(|&f| f == e).unwrap_or(FORMS.len())
}

fn row_of(c: &Candidate, errors: &[Option<f64>], bound: f64) -> EstimatorRow {
    let s = Summary::of(errors);
    let eps = super::report::EpsilonField(c.epsilon);
    EstimatorRow {
        estimator: c.estimator,
        epsilon: eps,
        adaptive_k: eps.adaptive_k(),
        samples: estimators::samples(c.estimator),
        error_deg: s.error,
        nan: s.non_finite,
        spirv_words: None,
        pipeline_ms: None,
        frame_ms: None,
        compile_ms: None,
        pipeline_ratio: None,
        frame_ratio: None,
        compile_ratio: None,
        current: c.current,
        meets_bound: s.meets(bound),
    }
}

fn attach_costs(rows: &mut [EstimatorRow], costs: &[FormCost]) {
    if costs.is_empty() {
        return;
    }
    let min = |f: fn(&FormCost) -> f64| {
        costs
            .iter()
            .map(f)
            .filter(|x| x.is_finite() && *x > 0.0)
            .fold(f64::INFINITY, f64::min)
    };
    let (pmin, cmin, fmin) = (
        min(|c| c.pipeline_ms),
        min(|c| c.compile_ms),
        min(|c| c.frame_ms),
    );
    let ratio = |x: f64, m: f64| (m.is_finite() && x.is_finite()).then(|| x / m);
    for r in rows {
        if let Some(c) = costs.iter().find(|c| c.estimator == r.estimator) {
            r.spirv_words = Some(c.spirv_words);
            r.pipeline_ms = Some(c.pipeline_ms);
            r.compile_ms = Some(c.compile_ms);
            r.frame_ms = Some(c.frame_ms);
            r.pipeline_ratio = ratio(c.pipeline_ms, pmin);
            r.compile_ratio = ratio(c.compile_ms, cmin);
            r.frame_ratio = ratio(c.frame_ms, fmin);
        }
    }
}

/// The degenerate-gradient cases, on their own synthetic SDFs.
fn synthetic(
    scene: &Scene,
    runner: &dyn GpuRunner,
    opts: &MeasureOptions,
) -> Result<Vec<ExtremeRow>, MeasureError> {
    let n = opts.extreme_points.clamp(1, 256);
    let flat = extremes::flat_points(n);
    let seam = extremes::union_points(n);
    let mut rows = Vec::new();
    for form in FORMS {
        let mut tasks = Vec::new();
        for &eps in &opts.epsilons {
            for (pts, case) in [(&flat, extremes::FLAT_CASE), (&seam, extremes::UNION_CASE)] {
                for &p in pts.iter() {
                    tasks.push(Task {
                        p,
                        h: eps as f32,
                        offset: [0.0; 3],
                        case,
                    });
                }
            }
        }
        let out = evaluate_map(
            scene,
            runner,
            form,
            extremes::SYNTHETIC_MAP,
            &tasks,
            opts.time,
        )?;
        for (k, &eps) in opts.epsilons.iter().enumerate() {
            let base = k * 2 * n;
            let finite = |e: &[f32; 4]| e[..3].iter().all(|c| c.is_finite());
            let flat_err: Vec<Option<f64>> = out[base..base + n]
                .iter()
                .map(|e| finite(e).then_some(f64::NAN))
                .collect();
            rows.push(extremes::row(
                "flat", 6.0, &flat, form, eps, &flat_err, false,
            ));
            let seam_err: Vec<Option<f64>> = out[base + n..base + 2 * n]
                .iter()
                .zip(&seam)
                .map(|(e, p)| {
                    finite(e).then(|| extremes::union_error(*p, f64s([e[0], e[1], e[2]])))
                })
                .collect();
            rows.push(extremes::row(
                "union_inside",
                0.0,
                &seam,
                form,
                eps,
                &seam_err,
                true,
            ));
        }
    }
    Ok(rows)
}
