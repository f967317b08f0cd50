//! The fallback reference, for SDFs the f64 interpreter cannot run (texture reads, derivatives)
//! or that evaluate differently in f64 (hash noise built on f32 rounding).
//!
//! The SDF is sampled in f32 on the GPU at 1025 points around each surface point (the centre,
//! and 256 directions times two radii times both signs), and a full cubic polynomial is
//! fitted to them by least squares in f64 on the CPU. Where the cubic does not fit (residuals
//! far above f32 noise: a crease or a texel boundary inside the stencil) the radius shrinks
//! fourfold, up to three times; the smallest radius is noisier (~1e-3 degrees). Two things make this beat the f32
//! candidates: the offsets are taken as the f32 sample positions actually are (their
//! difference from the centre is exact in f64), so position rounding costs nothing; and a
//! thousand samples average the SDF's own rounding noise down some thirtyfold against a
//! 6-sample stencil. With a radius of 0.02 the result is good to ~3e-5 degrees at unit scale
//! (measured on a sphere and a torus), over ten times below the best f32 central difference,
//! but it is still limited by f32 and blurs features smaller than the radius: the report
//! says so.

use super::error::MeasureError;
use super::geometry::{angle_deg, length, normalize, V3};
use super::jobs::{self, vec4_bytes, FIRST_BINDING};
use super::probe_shader::{self, index_prelude};
use super::rays::fibonacci_sphere;
use super::reference::{RefNormal, SHARP_DEG, SHARP_STEP};
use super::target::Scene;
use crate::gpu::{GpuRunner, StorageBuffer};

/// Fit radii (the outer samples are at twice each), per unit of distance from the origin,
/// tried largest first: the largest radius is the most accurate where the SDF is smooth, the
/// smaller ones still fit inside features such as a channel texture's texels.
pub const FIT_RADII: [f64; 4] = [0.02, 0.005, 0.00125, 0.0003];
/// The first fit radius (for reports).
pub const FIT_STEP: f64 = FIT_RADII[0];
const DIRECTIONS: usize = 256;
/// Points whose fit is less certain than this (3 sigma, degrees) are not used.
pub const MAX_BOUND_DEG: f64 = 0.01;
const PER_RADIUS: usize = DIRECTIONS * 4;
/// Samples per point: the centre, six for the sharp-feature test, then each radius's pairs.
const PER_POINT: usize = 1 + 6 + PER_RADIUS * FIT_RADII.len();
const TERMS: usize = 20;

fn shader(scene: &Scene) -> String {
    let b = FIRST_BINDING;
    format!(
        "layout(std430, set = 0, binding = {b}) buffer SnAt {{ vec4 sn_at[]; }};
layout(std430, set = 0, binding = {}) buffer SnValue {{ float sn_value[]; }};
float sn_sdf(vec3 sn_q) {{ return {}; }}
void main() {{
    {}
    sn_value[sn_i] = sn_sdf(sn_at[sn_i].xyz);
}}
",
        b + 1,
        scene.sdf.call("sn_q"),
        index_prelude("sn_value.length()")
    )
}

/// Sample positions around `p`, in f32 as the GPU reads them.
fn stencil(p: [f32; 3]) -> Vec<[f32; 3]> {
    let pd = p.map(|c| c as f64);
    let scale = length(pd).max(1.0);
    let at = |d: V3, r: f64| -> [f32; 3] { [0, 1, 2].map(|i| (pd[i] + d[i] * r) as f32) };
    let mut out = Vec::with_capacity(PER_POINT);
    out.push(p);
    for axis in 0..3 {
        let mut e = [0.0; 3];
        e[axis] = 1.0;
        out.push(at(e, SHARP_STEP));
        out.push(at(e, -SHARP_STEP));
    }
    for radius in FIT_RADII {
        let h = radius * scale;
        for k in 0..DIRECTIONS {
            let d = fibonacci_sphere(k, DIRECTIONS);
            for r in [h, -h, 2.0 * h, -2.0 * h] {
                out.push(at(d, r));
            }
        }
    }
    out
}

/// The monomials of a full cubic in `u`.
fn terms(u: V3) -> [f64; TERMS] {
    let [x, y, z] = u;
    [
        1.0,
        x,
        y,
        z,
        x * x,
        y * y,
        z * z,
        x * y,
        x * z,
        y * z,
        x * x * x,
        y * y * y,
        z * z * z,
        x * x * y,
        x * x * z,
        y * y * x,
        y * y * z,
        z * z * x,
        z * z * y,
        x * y * z,
    ]
}

/// Solves `m x = b` by Gaussian elimination with partial pivoting.
fn solve(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col].abs() < 1e-300 {
            return None;
        }
        m.swap(col, pivot);
        b.swap(col, pivot);
        let (top, rest) = m.split_at_mut(col + 1);
        let pivot_row = &top[col];
        for (k, row) in rest.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + k] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| m[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / m[r][r];
    }
    Some(x)
}

/// The reference from one point's samples: the fit at the largest radius that describes the
/// SDF (see [`fit`]).
fn reference(p: [f32; 3], at: &[[f32; 3]], values: &[f32]) -> RefNormal {
    let pd = p.map(|c| c as f64);
    let scale = length(pd).max(1.0);
    let mut chosen = None;
    for (k, radius) in FIT_RADII.iter().enumerate() {
        let block = 7 + k * PER_RADIUS..7 + (k + 1) * PER_RADIUS;
        let r = fit(
            pd,
            radius * scale,
            (at[0], values[0]),
            &at[block.clone()],
            &values[block],
        );
        let done = r.converged;
        if chosen.is_none() || done {
            chosen = Some(r);
        }
        if done {
            break;
        }
    }
    let mut r = chosen.unwrap_or(RefNormal {
        n: [f64::NAN; 3],
        gradient: 0.0,
        h: FIT_STEP * scale,
        error_bound_deg: f64::INFINITY,
        converged: false,
        sharp: false,
    });
    let coarse: V3 = [0, 1, 2]
        .map(|a| (values[1 + 2 * a] as f64 - values[2 + 2 * a] as f64) / (2.0 * SHARP_STEP));
    // NaN (a coarse difference of zero) counts as sharp.
    r.sharp = angle_deg(coarse, r.n).partial_cmp(&SHARP_DEG) != Some(std::cmp::Ordering::Less);
    r
}

/// Fits the cubic at radius `h` to the centre and one radius's samples.
fn fit(pd: V3, h: f64, centre: ([f32; 3], f32), at: &[[f32; 3]], values: &[f32]) -> RefNormal {
    let n_fit = 1 + at.len();
    let mut ata = vec![vec![0.0; TERMS]; TERMS];
    let mut atb = vec![0.0; TERMS];
    let rows: Vec<([f64; TERMS], f64)> = std::iter::once(centre)
        .chain(at.iter().copied().zip(values.iter().copied()))
        .map(|(q, v)| {
            // Exact in f64: both are f32 values.
            let u = [0, 1, 2].map(|c| (q[c] as f64 - pd[c]) / h);
            (terms(u), v as f64)
        })
        .collect();
    for (t, v) in &rows {
        for i in 0..TERMS {
            atb[i] += t[i] * v;
            for j in 0..TERMS {
                ata[i][j] += t[i] * t[j];
            }
        }
    }
    let failed = RefNormal {
        n: [f64::NAN; 3],
        gradient: 0.0,
        h,
        error_bound_deg: f64::INFINITY,
        converged: false,
        sharp: false,
    };
    let finite = rows.iter().all(|(_, v)| v.is_finite());
    let Some(c) = finite.then(|| solve(ata.clone(), atb)).flatten() else {
        return failed;
    };
    let g = [c[1] / h, c[2] / h, c[3] / h];
    let gradient = length(g);
    let ss: f64 = rows
        .iter()
        .map(|(t, v)| {
            let model: f64 = t.iter().zip(&c).map(|(a, b)| a * b).sum();
            (v - model).powi(2)
        })
        .sum();
    let sigma = (ss / (n_fit - TERMS) as f64).sqrt();
    // The gradient's standard deviation from the fit's covariance sigma^2 (A^T A)^-1.
    let mut var = 0.0;
    for i in 1..4 {
        let mut e = vec![0.0; TERMS];
        e[i] = 1.0;
        if let Some(col) = solve(ata.clone(), e) {
            var += col[i];
        }
    }
    let std_rad = sigma * var.sqrt() / (h * gradient.max(1e-300));
    let n = normalize(g);
    // Residuals far above f32 noise mean the cubic does not describe the SDF here: a crease
    // or a feature smaller than the fit radius is inside it.
    let smooth = sigma <= 1e-5 * length(pd).max(1.0);
    RefNormal {
        n,
        gradient,
        h,
        error_bound_deg: (3.0 * std_rad).to_degrees(),
        // A reference noisier than this cannot judge the estimators it is meant to rank.
        converged: smooth && gradient > 1e-6 && (3.0 * std_rad).to_degrees() <= MAX_BOUND_DEG,
        sharp: false,
    }
}

/// Fitted references at every point.
pub fn gpu_references(
    scene: &Scene,
    runner: &dyn GpuRunner,
    points: &[[f32; 3]],
    time: f32,
) -> Result<Vec<RefNormal>, MeasureError> {
    let probe = probe_shader::build(scene, &shader(scene), true)?;
    let stencils: Vec<Vec<[f32; 3]>> = points.iter().map(|&p| stencil(p)).collect();
    let at: Vec<[f32; 4]> = stencils
        .iter()
        .flatten()
        .map(|q| [q[0], q[1], q[2], 0.0])
        .collect();
    let storage = vec![
        StorageBuffer {
            binding: FIRST_BINDING,
            data: vec4_bytes(&at),
        },
        StorageBuffer::zeroed(FIRST_BINDING + 1, at.len().max(1) * 4),
    ];
    let out = jobs::run(runner, &probe, storage, at.len() as u64, 1, time)?;
    let values: Vec<f32> = out.storage[1]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok(points
        .iter()
        .zip(&stencils)
        .enumerate()
        .map(|(i, (&p, s))| reference(p, s, &values[i * PER_POINT..(i + 1) * PER_POINT]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_cubic_gradient_exactly() {
        let p = [0.3f32, -0.2, 0.9];
        let at = stencil(p);
        let f = |q: [f32; 3]| {
            let (x, y, z) = (q[0] as f64, q[1] as f64, q[2] as f64);
            (0.5 * x - 0.25 * y + z + x * y * z + y * y * y) as f32
        };
        let values: Vec<f32> = at.iter().map(|&q| f(q)).collect();
        let r = reference(p, &at, &values);
        let (x, y, z) = (0.3f32 as f64, -0.2f32 as f64, 0.9f32 as f64);
        let g = [0.5 + y * z, -0.25 + x * z + 3.0 * y * y, 1.0 + x * y];
        // Limited only by the f32 rounding of the values.
        assert!(angle_deg(r.n, g) < 1e-3, "{}", angle_deg(r.n, g));
        assert!(r.converged);
    }
}
