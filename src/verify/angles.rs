//! Angles between two sets of normals, and when they are close enough.

use serde::Serialize;

/// When two normal functions count as the same. A correct rewrite still moves normals a little
/// (the driver folds and fuses the two forms differently: p50 0.005°, p99 0.03°, max 2° were
/// measured on a complex scene), so the verdict reads percentiles, not the maximum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NormalLimits {
    pub p50_deg: f64,
    pub p99_deg: f64,
}

impl Default for NormalLimits {
    fn default() -> Self {
        NormalLimits {
            p50_deg: 0.05,
            p99_deg: 0.5,
        }
    }
}

/// Angle statistics over the points where both normals are finite and non-zero.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AngleStats {
    pub points: usize,
    /// Points where both normals are usable and compared.
    pub compared: usize,
    pub mean_deg: f64,
    pub p50_deg: f64,
    pub p99_deg: f64,
    pub max_deg: f64,
    pub nan_original: usize,
    pub nan_rewritten: usize,
    pub inf_original: usize,
    pub inf_rewritten: usize,
    /// Points where the rewritten normal is NaN or Inf and the original's is not.
    pub new_nonfinite: usize,
}

/// The angle between `a` and `b` in degrees, accurate for tiny angles.
pub fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let sin = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let cos = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    sin.atan2(cos).to_degrees()
}

fn widen(v: [f32; 3]) -> [f64; 3] {
    v.map(f64::from)
}

/// Percentile by nearest rank of sorted values.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

pub fn compare(a: &[[f32; 3]], b: &[[f32; 3]]) -> AngleStats {
    let mut s = AngleStats {
        points: a.len().min(b.len()),
        ..AngleStats::default()
    };
    let mut angles = Vec::with_capacity(s.points);
    for (x, y) in a.iter().zip(b) {
        let bad = |v: &[f32; 3], nan: &mut usize, inf: &mut usize| {
            if v.iter().any(|c| c.is_nan()) {
                *nan += 1;
                true
            } else if v.iter().any(|c| c.is_infinite()) {
                *inf += 1;
                true
            } else {
                v.iter().all(|c| *c == 0.0)
            }
        };
        let bx = bad(x, &mut s.nan_original, &mut s.inf_original);
        let by = bad(y, &mut s.nan_rewritten, &mut s.inf_rewritten);
        let finite = |v: &[f32; 3]| v.iter().all(|c| c.is_finite());
        if finite(x) && !finite(y) {
            s.new_nonfinite += 1;
        }
        if !bx && !by {
            angles.push(angle_deg(widen(*x), widen(*y)));
        }
    }
    angles.sort_by(f64::total_cmp);
    s.compared = angles.len();
    if !angles.is_empty() {
        s.mean_deg = angles.iter().sum::<f64>() / angles.len() as f64;
        s.p50_deg = percentile(&angles, 50.0);
        s.p99_deg = percentile(&angles, 99.0);
        s.max_deg = *angles.last().expect("non-empty");
    }
    s
}

impl AngleStats {
    /// `true` when the rewritten normals are as good as the original's under `limits`.
    pub fn within(&self, limits: &NormalLimits) -> bool {
        self.compared > 0
            && self.p50_deg <= limits.p50_deg
            && self.p99_deg <= limits.p99_deg
            && self.new_nonfinite == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_angles_are_accurate() {
        let a = [1.0, 0.0, 0.0];
        let b = [1.0, 1e-7, 0.0];
        assert!((angle_deg(a, b) - 1e-7f64.to_degrees()).abs() < 1e-12);
        assert!((angle_deg(a, [0.0, 2.0, 0.0]) - 90.0).abs() < 1e-9);
    }

    #[test]
    fn counts_nan_and_inf_separately_and_skips_them() {
        let a = vec![[1.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let b = vec![[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, f32::INFINITY, 0.0]];
        let s = compare(&a, &b);
        assert_eq!(
            (s.points, s.compared, s.nan_original, s.inf_rewritten),
            (3, 1, 1, 1)
        );
        assert!(!s.within(&NormalLimits::default()), "a new Inf fails");
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert_eq!(percentile(&v, 99.0), 99.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
    }
}
