//! Running one estimator form on the GPU over many (point, epsilon, offset) tasks.

use super::error::MeasureError;
use super::estimators;
use super::jobs::{self, read_vec4s, vec4_bytes, FIRST_BINDING};
use super::probe_shader::{self, index_prelude};
use super::target::{ProbeCall, Scene, SdfCall};

use crate::analysis::Estimator;
use crate::glsl::zero::BODY as ZERO_BODY;
use crate::gpu::{GpuRunner, StorageBuffer};

/// One normal to estimate: at world point `p` with offset scale `h`, in a copy of the scene
/// translated by `offset` (the SDF is read at `q - offset`, in f32, as a scene placed far from
/// the origin would read it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    pub p: [f32; 3],
    pub h: f32,
    pub offset: [f32; 3],
    /// Selects the SDF in probes with several (see [`evaluate_map`]).
    pub case: f32,
}

/// The macro the probes' loop form starts from: the same runtime zero as `ZERO`, under a name
/// the user's own `#define`s cannot clash with.
pub const PROBE_ZERO: &str = "SN_ZERO";

/// The SDF the probe reads at `sn_q`: the scene's, shifted by the task's offset.
pub fn scene_map(call: &SdfCall) -> String {
    call.call("sn_q - sn_offset")
}

/// `map` is the body of `float sn_map(vec3 sn_q)`: an expression that may read the task's
/// `sn_offset` and `sn_case` (the w of its second vector, for probes with several SDFs).
/// `est` defines `vec4 sn_est(vec3 p, float h)`.
fn shader(map: &str, est: &str) -> String {
    let b = FIRST_BINDING;
    format!(
        "#define {PROBE_ZERO} {ZERO_BODY}
layout(std430, set = 0, binding = {b}) buffer SnTasks {{ vec4 sn_tasks[]; }};
layout(std430, set = 0, binding = {}) buffer SnOut {{ vec4 sn_out[]; }};
vec3 sn_offset;
float sn_case;
float sn_map(vec3 sn_q) {{ return {map}; }}
{est}
void main() {{
    {}
    vec4 a = sn_tasks[2u * sn_i];
    vec4 b = sn_tasks[2u * sn_i + 1u];
    sn_offset = b.xyz;
    sn_case = b.w;
    sn_out[sn_i] = sn_est(a.xyz, a.w);
}}
",
        b + 1,
        index_prelude("sn_out.length()"),
    )
}

/// The estimates (normal in xyz, edge value in w) of the scene's SDF for every task, in order.
pub fn evaluate(
    scene: &Scene,
    runner: &dyn GpuRunner,
    form: Estimator,
    tasks: &[Task],
    time: f32,
) -> Result<Vec<[f32; 4]>, MeasureError> {
    evaluate_map(scene, runner, form, &scene_map(&scene.sdf), tasks, time)
}

/// [`evaluate`] with another SDF expression, which may read `sn_offset` and `sn_case`.
pub fn evaluate_map(
    scene: &Scene,
    runner: &dyn GpuRunner,
    form: Estimator,
    map: &str,
    tasks: &[Task],
    time: f32,
) -> Result<Vec<[f32; 4]>, MeasureError> {
    let est = estimators::probe_function(form, "sn_est", &|q| format!("sn_map({q})"), PROBE_ZERO);
    run(scene, runner, &shader(map, &est), tasks, time)
}

/// The user's own normal function, called as `call` says, at every task (`h` carries the ray
/// distance). It reads the SDF itself, so task offsets do not apply.
pub fn evaluate_function(
    scene: &Scene,
    runner: &dyn GpuRunner,
    call: &ProbeCall,
    tasks: &[Task],
    time: f32,
) -> Result<Vec<[f32; 4]>, MeasureError> {
    let est = format!(
        "vec4 sn_est(vec3 p, float h) {{ return vec4({}, 0.0); }}\n",
        call.render("p", "h")
    );
    run(
        scene,
        runner,
        &shader(&scene_map(&scene.sdf), &est),
        tasks,
        time,
    )
}

fn run(
    scene: &Scene,
    runner: &dyn GpuRunner,
    code: &str,
    tasks: &[Task],
    time: f32,
) -> Result<Vec<[f32; 4]>, MeasureError> {
    let probe = probe_shader::build(scene, code, true)?;
    let mut packed = Vec::with_capacity(tasks.len() * 2);
    for t in tasks {
        packed.push([t.p[0], t.p[1], t.p[2], t.h]);
        packed.push([t.offset[0], t.offset[1], t.offset[2], t.case]);
    }
    let storage = vec![
        StorageBuffer {
            binding: FIRST_BINDING,
            data: vec4_bytes(&packed),
        },
        StorageBuffer::zeroed(FIRST_BINDING + 1, tasks.len().max(1) * 16),
    ];
    let out = jobs::run(runner, &probe, storage, tasks.len() as u64, 1, time)?;
    let mut v = read_vec4s(&out.storage[1]);
    v.truncate(tasks.len());
    Ok(v)
}
