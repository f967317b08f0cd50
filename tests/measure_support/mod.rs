//! Shared helpers for the `measure` tests. They run on the real device (lavapipe in CI) and
//! fail, never skip, when there is none.

#![allow(dead_code)]

use sdf_normals::gpu::{GpuOptions, ShaderCache, Worker};
use sdf_normals::measure::geometry::V3;
use sdf_normals::measure::{load_scene, MeasureOptions, Scene, SdfChoice};
use sdf_normals::source::SourceFile;

pub fn worker() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

pub fn cold_worker() -> Worker {
    worker().with_options(GpuOptions {
        adapter: None,
        shader_cache: ShaderCache::Fresh,
    })
}

pub fn scene(path: &str) -> Scene {
    let file = SourceFile::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    load_scene(&file, None, &SdfChoice::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Few points, no cost rounds, no extremes: the accuracy part only.
/// The sphere probe: these tests' expected numbers are for points spread over the whole
/// surface (camera points are tested in `measure_cli`).
pub fn quick(points: usize) -> MeasureOptions {
    MeasureOptions {
        points,
        points_source: sdf_normals::measure::PointsSource::Sphere,
        cost: false,
        extremes: false,
        ..MeasureOptions::default()
    }
}

fn len(v: V3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn unit(v: V3) -> V3 {
    let l = len(v);
    v.map(|c| c / l)
}

fn f(x: f64) -> f64 {
    // The shaders' constants are f32: the exact normal is that of the f32-valued scene.
    x as f32 as f64
}

pub fn sphere_normal(p: V3) -> V3 {
    unit(p)
}

/// The box fixture's rotation, column-major as in the GLSL.
const BOX_R: [f64; 9] = [
    0.8253356, 0.0000000, -0.5646425, 0.2198821, 0.9210610, 0.3214008, 0.5200702, -0.3894183,
    0.7601844,
];

pub fn box_normal(p: V3) -> V3 {
    let r = BOX_R.map(f);
    // q = R p, column-major: q_i = sum_j R[j*3 + i] p_j.
    let q = [0, 1, 2].map(|i| (0..3).map(|j| r[j * 3 + i] * p[j]).sum::<f64>());
    let n = box_local_normal(q);
    // The gradient is R^T n.
    unit([0, 1, 2].map(|j| (0..3).map(|i| r[j * 3 + i] * n[i]).sum::<f64>()))
}

fn box_local_normal(p: V3) -> V3 {
    let b = [f(0.8), f(0.6), f(0.5)];
    let q = [0, 1, 2].map(|i| p[i].abs() - b[i]);
    let s = p.map(|c| if c < 0.0 { -1.0 } else { 1.0 });
    if q.iter().any(|&c| c > 0.0) {
        let m = q.map(|c| c.max(0.0));
        unit([0, 1, 2].map(|i| s[i] * m[i]))
    } else {
        let i = (0..3).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap();
        let mut n = [0.0; 3];
        n[i] = s[i];
        n
    }
}

pub fn torus_normal(p: V3) -> V3 {
    let r = (p[0] * p[0] + p[2] * p[2]).sqrt();
    let qx = r - f(1.0);
    unit([qx * p[0] / r, p[1], qx * p[2] / r])
}

pub fn smooth_union_normal(p: V3) -> V3 {
    let c1 = [f(-0.45), 0.0, 0.0];
    let c2 = [f(0.5), f(0.15), 0.0];
    let d1 = [p[0] - c1[0], p[1] - c1[1], p[2] - c1[2]];
    let d2 = [p[0] - c2[0], p[1] - c2[1], p[2] - c2[2]];
    let a = len(d1) - f(0.6);
    let b = len(d2) - f(0.5);
    let k = f(0.3);
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    let (ga, gb) = (unit(d1), unit(d2));
    unit([0, 1, 2].map(|i| gb[i] * (1.0 - h) + ga[i] * h))
}

/// Byte range of the definition of `name` starting on 1-based `line`: from the line's start to
/// the brace closing its body.
pub fn definition(text: &str, name: &str, line: usize) -> std::ops::Range<usize> {
    let start: usize = text
        .split_inclusive('\n')
        .take(line - 1)
        .map(str::len)
        .sum();
    let sig = start
        + text[start..]
            .find(name)
            .expect("the function's name on its line");
    let line_start = text[..sig].rfind('\n').map_or(0, |i| i + 1);
    let open = sig + text[sig..].find('{').unwrap();
    let mut depth = 0;
    for (i, c) in text[open..].char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return line_start..open + i + 1;
                }
            }
            _ => {}
        }
    }
    panic!("unbalanced braces in {name}");
}
