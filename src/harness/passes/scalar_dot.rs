//! `scalar_dot`: `dot(float, float)` becomes a helper that returns the product.
//!
//! GLSL defines `dot` for `genType`, scalars included, and the dot product of two scalars is
//! their product. naga knows only the vector forms ("BuiltinArgumentsInvalid(\"Dot\")"). Only
//! calls whose arguments are scalars, or whose types are not certain (a macro body, an
//! expression the checker cannot type) are renamed; the vector overloads of the helper call the
//! builtin, so a renamed call computes what it did.

use super::math_helpers::{self, float_type, Call};
use super::{Ctx, Pass};
use crate::harness::types::{Scalar, Ty};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "scalar_dot",
    gap: "`dot` of two scalars",
    run,
};

fn is_vector_call(c: &Call) -> bool {
    !c.in_macro
        && c.args.len() == 2
        && c.args
            .iter()
            .all(|a| matches!(a, Some(Ty::Vector(Scalar::Float, _))))
}

fn is_scalar_call(c: &Call) -> bool {
    !c.in_macro
        && c.args.len() == 2
        && c.args
            .iter()
            .all(|a| matches!(a, Some(Ty::Scalar(Scalar::Float | Scalar::Int))))
}

fn run(ctx: &Ctx) -> Edits {
    // The search is a typed walk of the whole tree: skip it where no `dot` is written.
    if !ctx.text.contains("dot") {
        return Edits::new();
    }
    let calls: Vec<Call> = math_helpers::find_calls(ctx, "dot")
        .into_iter()
        .filter(|c| !is_vector_call(c))
        .collect();
    let mut edits = Edits::new();
    // Nothing certain to fix: a call of unknown type alone is not a reason to touch the text.
    if !calls.iter().any(|c| is_scalar_call(c) || c.in_macro) {
        return edits;
    }
    let helper = ctx.fresh("sdfn_dot");
    let mut defs = format!(
        "// sdf-normals: naga has no dot(float, float)\nfloat {helper}(float a, float b) {{ return a * b; }}\n"
    );
    if calls.iter().any(|c| !is_scalar_call(c)) {
        for n in 2..=4 {
            let t = float_type(n);
            defs.push_str(&format!(
                "float {helper}({t} a, {t} b) {{ return dot(a, b); }}\n"
            ));
        }
    }
    edits.insert(ctx.helpers_at, defs);
    math_helpers::rename(&calls, &helper, &mut edits);
    edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, assert_untouched, naga, repro, run_alone};
    use super::*;

    #[test]
    fn closes_scalar_dot() {
        let src = repro("scalar_dot");
        assert!(naga(&src).unwrap_err().contains("Dot"));
        let out = assert_closes(&PASS, &src);
        assert!(out.contains("float w = sdfn_dot(a, a);"), "{out}");
        // The vector call is left to the builtin.
        assert!(
            out.contains("dot(gl_FragCoord.xy, gl_FragCoord.xy)"),
            "{out}"
        );
        assert!(!out.contains("sdfn_dot(vec2"), "{out}");
    }

    #[test]
    fn macro_bodies_get_every_overload() {
        let out = run_alone(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\n#define SQ(x) dot(x, x)\nvoid main() { o = vec4(SQ(gl_FragCoord.x), SQ(gl_FragCoord.xy), 0.0, 1.0); }\n",
        );
        assert!(out.contains("#define SQ(x) sdfn_dot(x, x)"), "{out}");
        assert!(
            out.contains("float sdfn_dot(vec2 a, vec2 b) { return dot(a, b); }"),
            "{out}"
        );
        naga(&out).unwrap();
    }

    #[test]
    fn vector_dots_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { o = vec4(dot(gl_FragCoord.xy, vec2(1.0))); }\n",
        );
    }
}
