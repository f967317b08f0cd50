//! Degenerate gradients, on two synthetic SDFs every estimator is run on: a clamped distance
//! (zero gradient, so every sample is equal) and the seam inside a union (two gradients that
//! cancel).

use super::error::MeasureError;
use super::estimators::FORMS;
use super::evaluate::{evaluate_map, Task};
use super::extremes;
use super::geometry::{angle_deg, f64s, normalize, sub, V3};
use super::jobs;
use super::options::MeasureOptions;
use super::rays::fibonacci_sphere;
use super::report::ExtremeRow;
use super::target::Scene;
use crate::gpu::GpuRunner;

/// The probe SDF of the degenerate cases: `sn_case` 0 is a sphere's distance clamped to 4 (as
/// `min(d, far)` clamps: constant, zero gradient, beyond radius 5), 1 is the union of two unit
/// spheres whose centres are 1 apart.
pub const SYNTHETIC_MAP: &str = "(sn_case < 0.5) ? min(length(sn_q) - 1.0, 4.0) \
    : (min(length(sn_q - vec3(0.5, 0.0, 0.0)), length(sn_q + vec3(0.5, 0.0, 0.0))) - 1.0)";

pub const FLAT_CASE: f32 = 0.0;
pub const UNION_CASE: f32 = 1.0;

/// Points of the flat case: on a sphere of radius 6, where the clamp holds.
pub fn flat_points(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| fibonacci_sphere(i, n).map(|c| (c * 6.0) as f32))
        .collect()
}

/// Points of the union case: the centre of the seam (where the two spheres' gradients are
/// opposite) and a sunflower disk of radius 0.3 on the seam plane x = 0.
pub fn union_points(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let r = 0.3 * (i as f64 / n.max(1) as f64).sqrt();
            let a = i as f64 * 2.399_963_229_728_653;
            [0.0, (r * a.cos()) as f32, (r * a.sin()) as f32]
        })
        .collect()
}

/// At the seam the normal is either sphere's; an estimate is judged against the nearer one.
pub fn union_error(p: [f32; 3], n: V3) -> f64 {
    let q = f64s(p);
    let g1 = normalize(sub(q, [0.5, 0.0, 0.0]));
    let g2 = normalize(sub(q, [-0.5, 0.0, 0.0]));
    angle_deg(n, g1).min(angle_deg(n, g2))
}

/// The degenerate-gradient cases, on their own synthetic SDFs.
pub fn synthetic(
    scene: &Scene,
    runner: &dyn GpuRunner,
    opts: &MeasureOptions,
) -> Result<Vec<ExtremeRow>, MeasureError> {
    let n = opts.extreme_points.clamp(1, 256);
    let flat = flat_points(n);
    let seam = union_points(n);
    let mut tasks = Vec::new();
    for &eps in &opts.epsilons {
        for (pts, case) in [(&flat, FLAT_CASE), (&seam, UNION_CASE)] {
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
    // One small dispatch per form, mostly the worker's round trip: side by side, as the sweep.
    let outputs = jobs::in_parallel(&FORMS, jobs::parallel_jobs(), |&form| {
        evaluate_map(scene, runner, form, SYNTHETIC_MAP, &tasks, opts.time)
    })?;
    let mut rows = Vec::new();
    for (form, out) in FORMS.into_iter().zip(outputs) {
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
                .map(|(e, p)| finite(e).then(|| union_error(*p, f64s([e[0], e[1], e[2]]))))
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
