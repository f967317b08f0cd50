//! The estimator forms `measure` runs, and their probe functions. The GLSL of each form comes
//! from the one generator in [`crate::fix::estimator`], which also writes the recommended code
//! in the user's terms (and `fix --estimator` puts it in place).

use crate::analysis::Estimator;
use crate::fix::estimator::{self, Body};
pub use crate::fix::estimator::{glsl_float, user_function, EpsilonChoice, PasteTarget};

/// Every form measured, in report order: the rows of the one table of forms.
pub const FORMS: [Estimator; crate::rewrite::forms::FORMS.len()] = {
    let rows = &crate::rewrite::forms::FORMS;
    let mut out = [Estimator::Unknown; crate::rewrite::forms::FORMS.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = rows[i].estimator;
        i += 1;
    }
    out
};

/// `map()` calls per normal (its row's).
pub fn samples(e: Estimator) -> usize {
    crate::rewrite::forms::form(e).map_or(4, |f| f.samples)
}

/// Order of the truncation error in h (the direction error of the normal), its row's.
pub fn order(e: Estimator) -> u32 {
    crate::rewrite::forms::form(e).map_or(1, |f| f.order)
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
    for line in b.lines("    ", "    ") {
        out.push_str(&line);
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
