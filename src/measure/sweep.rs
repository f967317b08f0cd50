//! Every estimator form at every epsilon on the device: the main sweep at the scene's points,
//! plus the translated copies of the extremes, one GPU job per form.

use super::candidates::{self, Candidate};
use super::error::MeasureError;
use super::estimators::{self, EpsilonChoice, FORMS};
use super::evaluate::{evaluate, Task};
use super::extremes;
use super::geometry::{angle_deg, f64s};
use super::jobs;
use super::options::MeasureOptions;
use super::progress::Progress;
use super::reference::RefNormal;
use super::report::{EpsilonField, EstimatorRow, ExtremeRow};
use super::stats::Summary;
use super::target::Scene;
use super::trace::Hit;
use super::translate::Translated;
use crate::analysis::Estimator;
use crate::gpu::GpuRunner;

/// The estimator rows, and the extremes rows of the distance and sharp-edge cases.
pub struct Swept {
    pub rows: Vec<EstimatorRow>,
    pub extremes: Vec<ExtremeRow>,
}

/// Runs every form. `valid` are the points with a reference, `far` the translated copies of
/// the first of them, `current` the user's form and epsilon when it joins the sweep.
pub fn sweep(
    scene: &Scene,
    runner: &dyn GpuRunner,
    valid: &[(Hit, RefNormal)],
    far: &[Translated],
    current: Option<(Estimator, EpsilonChoice)>,
    opts: &MeasureOptions,
    progress: &dyn Progress,
) -> Result<Swept, MeasureError> {
    let translated = far;
    let per = translated.first().map_or(0, |t| t.world.len());
    let mut rows: Vec<EstimatorRow> = Vec::new();
    let mut extreme_rows: Vec<ExtremeRow> = Vec::new();
    let sharp: Vec<usize> = (0..valid.len()).filter(|&i| valid[i].1.sharp).collect();
    // One job per form, independent of each other: run them on every core, then read the
    // results in the forms' order, as before.
    let outputs = jobs::in_parallel(&FORMS, jobs::parallel_jobs(), |&form| {
        let tasks = form_tasks(form, valid, translated, current, opts);
        let out = evaluate(scene, runner, form, &tasks, opts.time);
        progress.advance(1);
        out
    })?;
    for (form, out) in FORMS.into_iter().zip(outputs) {
        let cands = candidates::for_form(form, &opts.epsilons, &opts.adaptive_k, current);
        let main_len = cands.len() * valid.len();
        let (main, far) = out.split_at(main_len.min(out.len()));
        for (k, c) in cands.iter().enumerate() {
            let block = &main[k * valid.len()..(k + 1) * valid.len()];
            let errors: Vec<Option<f64>> = block
                .iter()
                .zip(valid)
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
    }
    Ok(Swept {
        rows,
        extremes: extreme_rows,
    })
}

/// The tasks of `form`: every candidate at every valid point, then every fixed epsilon at every
/// translated copy's points.
fn form_tasks(
    form: Estimator,
    valid: &[(Hit, RefNormal)],
    translated: &[Translated],
    current: Option<(Estimator, EpsilonChoice)>,
    opts: &MeasureOptions,
) -> Vec<Task> {
    let cands = candidates::for_form(form, &opts.epsilons, &opts.adaptive_k, current);
    let mut tasks: Vec<Task> = Vec::new();
    for c in &cands {
        for (h, _) in valid {
            tasks.push(Task {
                p: h.p,
                h: c.h(h.t),
                offset: [0.0; 3],
                case: 0.0,
            });
        }
    }
    for tr in translated {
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
    tasks
}

pub fn row_of(c: &Candidate, errors: &[Option<f64>], bound: f64) -> EstimatorRow {
    let s = Summary::of(errors);
    let eps = EpsilonField(c.epsilon);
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
        frame_ms_range: None,
        compile_ms: None,
        pipeline_ratio: None,
        frame_ratio: None,
        compile_ratio: None,
        current: c.current,
        meets_bound: s.meets(bound),
    }
}

/// The angle to the reference, `None` for a non-finite estimate.
pub fn error_of(est: [f32; 4], r: &RefNormal) -> Option<f64> {
    let n = [est[0], est[1], est[2]];
    n.iter()
        .all(|c| c.is_finite())
        .then(|| angle_deg(f64s(n), r.n))
}
