//! Deterministic probe rays: viewpoints on a Fibonacci sphere around the origin, each aimed at
//! its own point of a ball at the centre, so the hits spread over every side of the scene.

/// One ray, in f32 as the shader receives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: [f32; 3],
    pub dir: [f32; 3],
    pub tmax: f32,
}

const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653; // pi * (3 - sqrt(5))

/// Point `i` of `n` on the unit sphere (Fibonacci lattice).
pub fn fibonacci_sphere(i: usize, n: usize) -> [f64; 3] {
    let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = GOLDEN_ANGLE * i as f64;
    [r * phi.cos(), z, r * phi.sin()]
}

/// `n` rays from distance `radius`, aimed into a ball of radius `target_radius`.
pub fn probe_rays(n: usize, radius: f64, target_radius: f64) -> Vec<Ray> {
    (0..n)
        .map(|i| {
            let o = fibonacci_sphere(i, n).map(|c| c * radius);
            // A second, decorrelated sequence for the aim point: another lattice index and a
            // radial coordinate from the golden ratio's additive recurrence.
            let j = (i * 7919 + 13) % n;
            let u = (i as f64 * 0.618_033_988_749_895).fract();
            let dir_t = fibonacci_sphere(j, n);
            let target = dir_t.map(|c| c * target_radius * u.cbrt());
            let d = [target[0] - o[0], target[1] - o[1], target[2] - o[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            Ray {
                origin: o.map(|c| c as f32),
                dir: d.map(|c| (c / len) as f32),
                tmax: (radius * 3.0) as f32,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_points_are_unit_and_spread() {
        let n = 200;
        let pts: Vec<[f64; 3]> = (0..n).map(|i| fibonacci_sphere(i, n)).collect();
        for p in &pts {
            let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((l - 1.0).abs() < 1e-12);
        }
        let mean: f64 = pts.iter().map(|p| p[1]).sum::<f64>() / n as f64;
        assert!(mean.abs() < 1e-9);
    }

    #[test]
    fn rays_point_at_the_centre_ball() {
        for r in probe_rays(64, 6.0, 1.5) {
            let o = r.origin.map(|c| c as f64);
            let d = r.dir.map(|c| c as f64);
            // Distance from the origin to the ray's line is at most the target radius.
            let t = -(o[0] * d[0] + o[1] * d[1] + o[2] * d[2]);
            let q = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
            assert!((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() <= 1.5 + 1e-4);
        }
    }
}
