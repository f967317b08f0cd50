//! The reference normal against exact normals of analytic scenes: it must be far more accurate
//! than the best any estimator achieves on the same points.

mod measure_support;

use measure_support::*;
use sdf_normals::measure::estimators::FORMS;
use sdf_normals::measure::evaluate::{evaluate, Task};
use sdf_normals::measure::geometry::{angle_deg, f64s, V3};
use sdf_normals::measure::run::surface_points;
use sdf_normals::measure::select_reference::references;
use sdf_normals::measure::{candidates, NoProgress, ReferenceChoice};

struct Check {
    /// Largest reference error against the exact normal, degrees.
    reference_max: f64,
    /// Per form, the lowest mean error over the epsilon sweep, degrees.
    best_means: Vec<f64>,
    used: usize,
}

fn check(path: &str, exact: fn(V3) -> V3, reference: ReferenceChoice) -> Check {
    let scene = scene(path);
    let w = worker();
    let opts = sdf_normals::measure::MeasureOptions {
        reference,
        ..quick(48)
    };
    let (hits, _, _) = surface_points(&scene, &w, &opts).unwrap();
    let refs = references(&scene, &w, &hits, &opts, &NoProgress).unwrap();
    assert_eq!(
        refs.cpu,
        reference != ReferenceChoice::Gpu,
        "{:?}",
        refs.warnings
    );
    let used: Vec<usize> = (0..hits.len())
        .filter(|&i| refs.refs[i].converged)
        .collect();
    assert!(
        used.len() * 10 >= hits.len() * 9,
        "{path}: only {} of {} points have a reference",
        used.len(),
        hits.len()
    );
    let reference_max = used
        .iter()
        .map(|&i| angle_deg(refs.refs[i].n, exact(f64s(hits[i].p))))
        .fold(0.0, f64::max);
    let sweep = candidates::default_sweep();
    let mut best_means = Vec::new();
    for form in FORMS {
        let tasks: Vec<Task> = sweep
            .iter()
            .flat_map(|&h| used.iter().map(move |&i| (i, h)))
            .map(|(i, h)| Task {
                p: hits[i].p,
                h: h as f32,
                offset: [0.0; 3],
                case: 0.0,
            })
            .collect();
        let out = evaluate(&scene, &w, form, &tasks, 0.0).unwrap();
        let mut best = f64::INFINITY;
        for k in 0..sweep.len() {
            let errs: Vec<f64> = used
                .iter()
                .enumerate()
                .map(|(j, &i)| {
                    let e = out[k * used.len() + j];
                    angle_deg(f64s([e[0], e[1], e[2]]), exact(f64s(hits[i].p)))
                })
                .collect();
            if errs.iter().all(|e| e.is_finite()) {
                best = best.min(errs.iter().sum::<f64>() / errs.len() as f64);
            }
        }
        best_means.push(best);
    }
    Check {
        reference_max,
        best_means,
        used: used.len(),
    }
}

fn assert_far_below(path: &str, c: &Check, factor: f64) {
    let best = c.best_means.iter().cloned().fold(f64::INFINITY, f64::min);
    eprintln!(
        "{path}: {} points, reference max error {:.3e} deg, best estimator mean errors {:?}",
        c.used,
        c.reference_max,
        c.best_means
            .iter()
            .map(|x| format!("{x:.2e}"))
            .collect::<Vec<_>>()
    );
    assert!(
        c.reference_max * factor < best,
        "{path}: reference error {:e} deg is not {factor}x below the best estimator's {best:e}",
        c.reference_max
    );
}

#[test]
fn f64_reference_on_a_sphere() {
    let c = check(
        "fixtures/measure/sphere.glsl",
        sphere_normal,
        ReferenceChoice::Cpu,
    );
    assert!(c.reference_max < 1e-7, "{}", c.reference_max);
    assert_far_below("sphere", &c, 1e4);
}

#[test]
fn f64_reference_on_a_box_with_sharp_edges() {
    let c = check(
        "fixtures/measure/box.glsl",
        box_normal,
        ReferenceChoice::Cpu,
    );
    assert!(c.reference_max < 1e-6, "{}", c.reference_max);
    assert_far_below("box", &c, 1e3);
}

#[test]
fn f64_reference_on_a_torus() {
    let c = check(
        "fixtures/measure/torus.glsl",
        torus_normal,
        ReferenceChoice::Cpu,
    );
    assert!(c.reference_max < 1e-6, "{}", c.reference_max);
    assert_far_below("torus", &c, 1e3);
}

#[test]
fn f64_reference_on_a_smooth_union() {
    let c = check(
        "fixtures/measure/smooth_union.glsl",
        smooth_union_normal,
        ReferenceChoice::Cpu,
    );
    assert!(c.reference_max < 1e-6, "{}", c.reference_max);
    assert_far_below("smooth union", &c, 1e3);
}

/// The fallback is limited by f32 samples, but still beats the best f32 estimator.
#[test]
fn gpu_fit_reference_beats_the_estimators_on_smooth_scenes() {
    for (path, exact) in [
        (
            "fixtures/measure/sphere.glsl",
            sphere_normal as fn(V3) -> V3,
        ),
        ("fixtures/measure/torus.glsl", torus_normal),
    ] {
        let c = check(path, exact, ReferenceChoice::Gpu);
        assert!(c.reference_max < 1e-4, "{path}: {}", c.reference_max);
        assert_far_below(path, &c, 5.0);
    }
}
