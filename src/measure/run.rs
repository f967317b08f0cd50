//! The measurement, end to end: trace surface points, compute reference normals, run every
//! estimator at every epsilon on the device, measure costs, test the extremes, recommend.

use super::camera;
use super::cost::{self, Costs, FormCost};
use super::current;
use super::degenerate;
use super::error::MeasureError;
use super::estimators::{EpsilonChoice, FORMS};
use super::extremes;
use super::options::check_options;
pub use super::options::{MeasureOptions, PointsSource, ReferenceChoice};
use super::progress::Progress;
use super::rays::probe_rays;
use super::recommend;
use super::reference::RefNormal;
use super::report::{EstimatorRow, Report};
use super::select_reference;
use super::stats::Summary;
use super::sweep;
use super::target::Scene;
use super::trace::{self, Hit};
use super::translate;
use crate::analysis::Estimator;
use crate::gpu::GpuRunner;

/// Where GPU work runs: `eval` for the accuracy probes, `cold` for cost measurements (a fresh
/// shader cache per job, e.g. a [`Worker`](crate::gpu::Worker) with `ShaderCache::Fresh`).
#[derive(Clone, Copy)]
pub struct Runners<'a> {
    pub eval: &'a dyn GpuRunner,
    pub cold: &'a dyn GpuRunner,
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
    if let Some(t) = &scene.threaded {
        warnings.push(format!(
            "measured with `{}` passed the ray distance `{}` its callers have (SN103), so that k*t epsilons are measured at the scene's own t; a k*t recommendation lists the calls to change",
            t.function, t.param
        ));
    }

    progress.stage("surface points", 1);
    let mut points_source = PointsSource::Sphere;
    let mut camera = None;
    if opts.points_source == PointsSource::Camera {
        match camera::capture(scene, runners.eval, opts)? {
            Ok(c) => {
                warnings.extend(c.loop_warning.clone());
                camera = Some(c)
            }
            Err(why) => warnings.push(format!(
                "measured on probe rays from a sphere of viewpoints, not the scene's camera: {why}"
            )),
        }
    }
    let (hits, adapter, adaptive_k) = match camera {
        Some(c) => {
            points_source = PointsSource::Camera;
            let adaptive_k = if c.has_ray_distance {
                opts.adaptive_k.clone()
            } else {
                if !opts.adaptive_k.is_empty() {
                    warnings.push(
                        "adaptive k*t epsilons were not measured: the normal function takes no \
                         ray distance, so the camera points have no t"
                            .to_string(),
                    );
                }
                Vec::new()
            };
            (c.hits, c.adapter, adaptive_k)
        }
        None => {
            let (hits, adapter, rays) = surface_points(scene, runners.eval, opts)?;
            if hits.len() < opts.points {
                warnings.push(format!(
                    "only {} of {rays} probe rays hit the scene",
                    hits.len()
                ));
            }
            (hits, adapter, opts.adaptive_k.clone())
        }
    };
    let owned_opts = MeasureOptions {
        adaptive_k,
        ..opts.clone()
    };
    let opts = &owned_opts;
    progress.advance(1);

    progress.stage("reference normals", hits.len() as u64);
    let refs = select_reference::references(scene, runners.eval, &hits, opts, progress)?;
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

    let current_choice = current::as_candidate(scene);

    let ext_base: Vec<(Hit, RefNormal)> = valid
        .iter()
        .take(opts.extreme_points.max(1))
        .copied()
        .collect();
    let translated = if opts.extremes {
        translate::translated(scene, &ext_base, &refs, opts)?
    } else {
        Vec::new()
    };

    progress.stage(
        "estimators on the device",
        (FORMS.len() + usize::from(opts.extremes)) as u64,
    );
    let swept = sweep::sweep(
        scene,
        runners.eval,
        &valid,
        &translated,
        current_choice,
        opts,
        progress,
    )?;
    let mut rows = swept.rows;
    let mut extreme_rows = swept.extremes;
    let sharp_points = valid.iter().filter(|(_, r)| r.sharp).count();
    if opts.extremes {
        extreme_rows.extend(degenerate::synthetic(scene, runners.eval, opts)?);
        progress.advance(1);
    }
    // Its warnings keep their place in the report, after the costs'.
    let mut current_warnings = Vec::new();
    let as_written =
        current::run_as_written(scene, runners.eval, &valid, opts, &mut current_warnings);
    // Group extremes by case and distance, then estimator, for reading.
    extreme_rows.sort_by(|a, b| {
        case_rank(&a.case)
            .cmp(&case_rank(&b.case))
            .then(a.distance.total_cmp(&b.distance))
            .then(form_rank(a.estimator).cmp(&form_rank(b.estimator)))
            .then(a.epsilon.total_cmp(&b.epsilon))
    });

    // Only the forms whose cost can matter are costed (each cold render of a big pass pays the
    // driver's whole compile): what the choice weighs, the user's form and the tetrahedron in
    // both spellings; `--cost-all` costs every form. Without costs, none is left out.
    let mut not_costed = Vec::new();
    let costs: Costs = if opts.cost {
        let cost_forms = if opts.cost_all {
            FORMS.to_vec()
        } else {
            let (forms, left_out) = recommend::forms_to_cost(
                &rows,
                opts.epsilon_bounds,
                &scene.paste,
                current_choice
                    .map(|(e, _)| e)
                    .or_else(|| scene.current.as_ref().map(|c| c.estimator)),
            );
            not_costed = left_out;
            forms
        };
        let rounds = opts.cost_rounds.max(1);
        // The epsilon changes no cost; the user's own keeps the pass as close to theirs as can be.
        let eps = match current_choice {
            Some((_, EpsilonChoice::Adaptive(k))) if scene.paste.ray_distance.is_some() => {
                EpsilonChoice::Adaptive(k)
            }
            Some((_, EpsilonChoice::Fixed(h))) => EpsilonChoice::Fixed(h),
            _ => EpsilonChoice::Fixed(1e-3),
        };
        let plan = cost::CostPlan {
            rounds,
            parallel: opts.cost_parallel.max(1),
            // Every round compiles cold: a first frame measured once has no spread, and one
            // cold sample per variant put identical code 1.33x apart (issue 27). The rounds
            // give each ratio its range, which the text states (see `cost::Ratio`).
            cold_every_round: true,
            steady_frames: cost::STEADY_FRAMES,
            // The capture render and the probes have just run this worker, lavapipe and LLVM
            // on this pass: a trivial render is enough to take what is left of a first
            // process's slowness, where the pass itself cost a whole compile on one core while
            // the other waited.
            warm_up: cost::WarmUp::Trivial,
        };
        // The user's function is its form at `eps` when that is its own epsilon.
        let as_written_form = current_choice.filter(|&(_, e)| e == eps).map(|(f, _)| f);
        match cost::measure_pass_costs(
            scene,
            runners.cold,
            &cost_forms,
            eps,
            as_written_form,
            plan,
            opts.time,
            progress,
        )? {
            Ok(c) => {
                warnings.extend(c.warnings.iter().cloned());
                c
            }
            Err(why) => {
                warnings.push(format!(
                    "costs are of the normal alone (a compute dispatch), not of your whole pass: {why}"
                ));
                progress.stage(
                    "cost (cold compiles of the normal alone)",
                    (cost_forms.len() * rounds) as u64,
                );
                let h = match current_choice {
                    Some((_, EpsilonChoice::Fixed(h))) => h,
                    _ => 1e-3,
                };
                let pts: Vec<[f32; 4]> = valid
                    .iter()
                    .map(|(hit, _)| [hit.p[0], hit.p[1], hit.p[2], h as f32])
                    .collect();
                Costs {
                    forms: cost::measure_costs(
                        scene,
                        runners.cold,
                        &cost_forms,
                        &pts,
                        rounds,
                        opts.time,
                        progress,
                    )?,
                    as_written: None,
                    warnings: Vec::new(),
                    self_check: None,
                }
            }
        }
    } else {
        Costs::default()
    };
    attach_costs(&mut rows, &costs.forms);

    warnings.extend(current_warnings);
    let current = current::report(scene, as_written, &rows, &costs, &mut warnings);
    let mut recommendation = recommend::recommend(
        &rows,
        opts.max_error_deg,
        opts.epsilon_bounds,
        &scene.sdf,
        &scene.paste,
        scene.threaded.as_ref().map(|t| recommend::AsWritten {
            paste: &scene.paste_as_written,
            threading: t,
        }),
        current.as_ref(),
        super::cost::Noise::of(costs.self_check.as_ref()),
    );
    let clauses = recommend::cost_clauses(&costs, recommendation.estimator);
    recommendation.reason.push_str(&clauses);
    let bounds: Vec<Option<f64>> = valid.iter().map(|(_, r)| Some(r.error_bound_deg)).collect();
    Ok(Report {
        scene: scene.file.name().to_string(),
        pass: None,
        sdf: scene.sdf.call("p"),
        points: valid.len(),
        points_source,
        excluded_points: hits.len() - valid.len(),
        sharp_points,
        reference: refs.method,
        reference_error_deg: Summary::of(&bounds).error,
        adapter,
        ray_distance: extremes::median(valid.iter().map(|(h, _)| h.t as f64).collect()),
        max_error_deg: opts.max_error_deg,
        current,
        estimators: rows,
        costs: costs.forms,
        cost_as_written: costs.as_written,
        cost_self_check: costs.self_check,
        not_costed,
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
            r.frame_ms_range = Some(c.frame_ms_range);
            r.pipeline_ratio = ratio(c.pipeline_ms, pmin);
            r.compile_ratio = ratio(c.compile_ms, cmin);
            r.frame_ratio = ratio(c.frame_ms, fmin);
        }
    }
}
