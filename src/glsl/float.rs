//! The one writer of numbers as GLSL reads them. Every number the tool prints, in a message
//! (`epsilon 1e-7 is below 1e-5`) or in the code it writes (`const float h = 0.0005;`), is
//! the shortest text that reads back as the same `f32`, so a step reads the same in SN201's
//! help, in `fix`'s loop and in `fix --estimator`'s or `measure`'s printed form.

/// `x` as the shortest decimal that reads back as the same `f32` (`0.0005`, `2`), in
/// exponent form where that reads better: tiny and huge values, and long digit strings
/// (`1e-7`, `2.8865002e-4`).
pub fn number(x: f64) -> String {
    let f = x as f32;
    let plain = format!("{f}");
    if f != 0.0 && (f.abs() < 1e-4 || f.abs() >= 1e7 || plain.len() > 12) {
        format!("{f:e}")
    } else {
        plain
    }
}

/// `x` as a GLSL float literal ([`number`], with `.0` where it would read as an int: `2.0`,
/// not `2`). An exponent alone already makes a float (`1e-7`).
pub fn literal(x: f64) -> String {
    let s = number(x);
    if s.contains(['.', 'e', 'E']) || !s.bytes().all(|b| b.is_ascii_digit() || b == b'-') {
        s
    } else {
        format!("{s}.0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_read_back_as_the_same_f32_and_are_floats() {
        for x in [
            1e-7,
            3.1622776e-4,
            0.5,
            1.0,
            2.5e-3,
            0.5773 * 0.0005,
            1e8,
            -2.0,
        ] {
            let s = literal(x);
            assert_eq!(s.parse::<f32>().unwrap(), x as f32, "{s}");
            assert!(s.contains(['.', 'e']), "{s}");
        }
        assert_eq!(literal(0.0005), "0.0005");
        assert_eq!(literal(2.0), "2.0");
        assert_eq!(literal(1e-7), "1e-7");
        assert_eq!(literal(f64::from(0.5773f32 * 0.0005f32)), "2.8865002e-4");
        assert_eq!(number(0.001), "0.001");
        assert_eq!(number(3.0), "3");
    }
}
