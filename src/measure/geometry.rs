//! Small f64 vector helpers and the angular error measure.

pub type V3 = [f64; 3];

pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn length(a: V3) -> f64 {
    dot(a, a).sqrt()
}

pub fn normalize(a: V3) -> V3 {
    let l = length(a);
    a.map(|c| c / l)
}

pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn scale(a: V3, s: f64) -> V3 {
    a.map(|c| c * s)
}

/// Angle between two directions in degrees. `atan2(|a x b|, a . b)` keeps full precision at
/// tiny angles, where `acos` of a dot product near 1 loses half the digits.
pub fn angle_deg(a: V3, b: V3) -> f64 {
    length(cross(a, b)).atan2(dot(a, b)).to_degrees()
}

pub fn f64s(v: [f32; 3]) -> V3 {
    v.map(|c| c as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_angles_keep_their_precision() {
        let a = [1.0, 0.0, 0.0];
        let b = [1.0, 1e-12, 0.0];
        let want = 1e-12f64.to_degrees();
        assert!((angle_deg(a, b) - want).abs() / want < 1e-9);
        assert!((angle_deg(a, [0.0, 3.0, 0.0]) - 90.0).abs() < 1e-12);
    }
}
