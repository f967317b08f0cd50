//! The user's own normal function beside the candidates: run as written when a probe can call
//! it (so a broken estimator shows its real error), else as its form at its epsilon.

use super::cost::Costs;
use super::estimators::{self, EpsilonChoice, FORMS};
use super::evaluate::{evaluate_function, Task};
use super::options::MeasureOptions;
use super::reference::RefNormal;
use super::report::{CurrentReport, EstimatorRow};
use super::stats::Summary;
use super::sweep::error_of;
use super::target::Scene;
use super::trace::Hit;
use crate::analysis::Estimator;
use crate::gpu::GpuRunner;

/// The user's form and epsilon, when it is a correct instance of one of the six forms (a
/// broken one, say with a tetrahedron vertex missing, is only measured as written).
pub fn as_candidate(scene: &Scene) -> Option<(Estimator, EpsilonChoice)> {
    let c = scene.current.as_ref()?;
    let scaled = c.scaled_by_caller.as_ref();
    super::candidates::current_epsilon(&c.epsilon, scaled.map(|(name, _)| name.as_str()))
        // `1.73*h` with every call passing `h = 0.0002*t` is `3.46e-4*t`.
        .map(|e| match (e, scaled) {
            (EpsilonChoice::Adaptive(k), Some((_, by))) => EpsilonChoice::Adaptive(k * by),
            (e, _) => e,
        })
        .filter(|_| {
            FORMS.contains(&c.estimator)
                && c.consistent
                && c.samples == estimators::samples(c.estimator)
        })
        .map(|e| match e {
            EpsilonChoice::Fixed(d) => {
                (c.estimator, EpsilonChoice::Fixed(code_step(c.estimator, d)))
            }
            adaptive => (c.estimator, adaptive),
        })
}

pub use crate::fix::estimator::code_step;

/// Runs the current normal as written at the points, when a probe can call it; problems go
/// to `warnings`. Apart from [`report`] because it needs the device and not the costs: it runs
/// beside the other accuracy probes, before the cost renders take both cores.
pub fn run_as_written(
    scene: &Scene,
    runner: &dyn GpuRunner,
    valid: &[(Hit, RefNormal)],
    opts: &MeasureOptions,
    warnings: &mut Vec<String>,
) -> Option<Summary> {
    let call = scene.current.as_ref().and_then(|c| c.call.as_ref())?;
    let tasks: Vec<Task> = valid
        .iter()
        .map(|(h, _)| Task {
            p: h.p,
            h: h.t,
            offset: [0.0; 3],
            case: 0.0,
        })
        .collect();
    match evaluate_function(scene, runner, call, &tasks, opts.time) {
        Ok(out) => {
            let errors: Vec<Option<f64>> = out
                .iter()
                .zip(valid)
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

/// Describes the current normal: its errors as written (from [`run_as_written`]) or as its
/// form, and its cost; problems go to `warnings`.
pub fn report(
    scene: &Scene,
    as_written: Option<Summary>,
    rows: &[EstimatorRow],
    costs: &Costs,
    warnings: &mut Vec<String>,
) -> Option<CurrentReport> {
    let current_choice = as_candidate(scene);
    let current = scene.current.as_ref().map(|c| {
        let row = rows.iter().find(|r| r.current);
        // The pass as written where it was measured, else the form's own cost.
        let cost = costs
            .as_written
            .as_ref()
            .or_else(|| costs.forms.iter().find(|k| k.estimator == c.estimator));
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
    current
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_is_the_authors_number() {
        // `vec2(1,-1) * 0.5773 * 0.0005`: samples 0.000499956 away, as `check` reports it.
        assert_eq!(code_step(Estimator::Tetrahedron, 0.000499956), 0.0005);
        assert_eq!(code_step(Estimator::TetrahedronLoop, 0.000499956), 0.0005);
        assert_eq!(code_step(Estimator::Central, 0.001), 0.001);
        // Not a round number: kept as measured.
        let odd = code_step(Estimator::Forward, 0.00123456);
        assert_eq!(odd, 0.00123456);
        assert_eq!(
            estimators::glsl_float(code_step(Estimator::Tetrahedron, 0.000499956)),
            "0.0005"
        );
    }

    #[test]
    fn an_epsilon_the_callers_scale_by_the_ray_distance_is_that_many_times_it() {
        // `nrm(pos, 0.0002*t)`: the current epsilon, written in `h` (`1.73*h`: the `k.xyy*h`
        // samples lie that far away), is 0.0002 times that times the ray distance.
        let src = "float map(vec3 p) { return length(p) - 1.0; }\n\
             vec3 nrm(vec3 p, float h) {\n\
                 vec2 k = vec2(1.0, -1.0);\n\
                 return normalize(k.xyy * map(p + k.xyy * h) + k.yyx * map(p + k.yyx * h) +\n\
                                  k.yxy * map(p + k.yxy * h) + k.xxx * map(p + k.xxx * h));\n\
             }\n\
             void mainImage(out vec4 c, in vec2 u) {\n\
                 vec3 ro = vec3(0.0, 0.0, 3.0), rd = normalize(vec3(u / iResolution.xy - 0.5, -1.5));\n\
                 float t = 0.0;\n\
                 for (int i = 0; i < 64; i++) { float d = map(ro + rd * t); if (d < 0.001) break; t += d; }\n\
                 c = vec4(nrm(ro + rd * t, 0.0002 * t), 1.0);\n\
             }\n"
        .to_string();
        let scene = super::super::target::load_scene(
            &crate::source::SourceFile::new("a.glsl", src),
            None,
            &super::super::target::SdfChoice::default(),
        )
        .expect("loads");
        let (_, by) = scene
            .current
            .as_ref()
            .and_then(|c| c.scaled_by_caller.clone())
            .expect("h is scaled by the caller");
        assert_eq!(by as f32, 0.0002);
        let Some((_, EpsilonChoice::Adaptive(k))) = as_candidate(&scene) else {
            panic!("the current epsilon is adaptive")
        };
        let own = match super::super::candidates::current_epsilon(
            &scene.current.as_ref().unwrap().epsilon,
            Some("h"),
        ) {
            Some(EpsilonChoice::Adaptive(own)) => own,
            other => panic!("{other:?}"),
        };
        // 0.0002 as the f32 the shader holds.
        assert!((k - own * 0.0002).abs() < 1e-6 * k, "{k} vs {own}");
    }
}
