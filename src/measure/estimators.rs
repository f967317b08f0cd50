//! The estimator forms `measure` runs, and their probe functions. The GLSL of each form comes
//! from the one generator in [`crate::fix::estimator`], which also writes the recommended code
//! in the user's terms (and `fix --estimator` puts it in place).

use crate::analysis::Estimator;
use crate::fix::estimator::{self, Body};
pub use crate::fix::estimator::{glsl_float, user_function, EpsilonChoice, PasteTarget};

/// Every form measured, in report order.
pub const FORMS: [Estimator; 6] = [
    Estimator::Forward,
    Estimator::ReverseForward,
    Estimator::Central,
    Estimator::Tetrahedron,
    Estimator::TetrahedronLoop,
    Estimator::CentralEdge,
];

/// `map()` calls per normal.
pub fn samples(e: Estimator) -> usize {
    match e {
        Estimator::Central => 6,
        Estimator::CentralEdge => 7,
        _ => 4,
    }
}

/// Order of the truncation error in h (the direction error of the normal).
pub fn order(e: Estimator) -> u32 {
    match e {
        Estimator::Central | Estimator::CentralEdge => 2,
        _ => 1,
    }
}

fn body(e: Estimator, sdf: &dyn Fn(&str) -> String, h: &str, zero: &str, v: &str) -> Body {
    estimator::body(e, sdf, "p", h, zero, v)
}

/// The estimator as a probe function `vec4 name(vec3 p, float h)`: the normal in xyz and,
/// for `central_edge`, the edge value in w (so the compiler cannot drop the seventh sample).
pub fn probe_function(
    e: Estimator,
    name: &str,
    sdf: &dyn Fn(&str) -> String,
    zero: &str,
) -> String {
    let b = body(e, sdf, "h", zero, "sn_");
    let mut out = format!("vec4 {name}(vec3 p, float h) {{\n");
    for s in &b.statements {
        out.push_str("    ");
        out.push_str(s);
        out.push('\n');
    }
    out.push_str(&format!(
        "    return vec4({}, {});\n}}\n",
        b.normal,
        b.edge.as_deref().unwrap_or("0.0")
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probe_functions_call_the_sdf_once_per_sample() {
        let sdf = |p: &str| format!("map({p})");
        for e in FORMS {
            let code = probe_function(e, "est", &sdf, "SN_ZERO");
            let calls = code.matches("map(").count();
            let expected = if e == Estimator::TetrahedronLoop {
                1
            } else {
                samples(e)
            };
            assert_eq!(calls, expected, "{e:?}:\n{code}");
        }
    }
}
