//! The stability cases: the scene moved far from the origin (f32 spacing grows with distance,
//! and an offset below half of it rounds away), large offsets at sharp edges, and two SDFs
//! whose gradient degenerates: a clamped distance (zero gradient) and the seam inside a union.

use super::geometry::{angle_deg, f64s, length, normalize, sub, V3};
use super::rays::fibonacci_sphere;
use super::report::ExtremeRow;
use super::stats::Summary;
use crate::analysis::Estimator;

/// Nominal distances from the origin; 1 is the scene where it is.
pub const DISTANCES: [f64; 3] = [1.0, 100.0, 1e4];

/// The direction the scene is moved along: no component zero, so every axis loses precision.
pub fn direction() -> V3 {
    normalize([1.0, 2.0, 3.0])
}

/// The translation for a nominal distance, in f32 as the probe receives it.
pub fn offset(distance: f64) -> [f32; 3] {
    if distance <= 1.0 {
        return [0.0; 3];
    }
    direction().map(|c| (c * distance) as f32)
}

/// Spacing of f32 values at magnitude `x` (one unit in the last place).
pub fn float_spacing(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return f32::MIN_POSITIVE as f64;
    }
    2f64.powi(x.abs().log2().floor() as i32 - 23)
}

pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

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

/// One row from per-point errors (`None`: non-finite estimate).
pub fn row(
    case: &str,
    distance: f64,
    world: &[[f32; 3]],
    estimator: Estimator,
    epsilon: f64,
    errors: &[Option<f64>],
    judged: bool,
) -> ExtremeRow {
    let s = Summary::of(errors);
    let median_distance = median(world.iter().map(|&p| length(f64s(p))).collect());
    ExtremeRow {
        case: case.to_string(),
        distance,
        median_distance,
        float_spacing: float_spacing(median_distance),
        estimator,
        epsilon,
        error_deg: if judged { s.error } else { Default::default() },
        nan: s.non_finite,
        points: s.points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_of_f32() {
        assert_eq!(float_spacing(1.0), f32::EPSILON as f64);
        assert_eq!(float_spacing(1e4), 2f64.powi(13 - 23));
        assert_eq!(float_spacing(100.0), 2f64.powi(6 - 23));
    }

    #[test]
    fn offsets_reach_their_distance() {
        for d in [100.0, 1e4] {
            let o = offset(d);
            assert!((length(f64s(o)) - d).abs() < 1e-3 * d);
        }
        assert_eq!(offset(1.0), [0.0; 3]);
    }
}
