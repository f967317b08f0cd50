//! `modf_helper`: replaces the builtin `modf(x, out i)` with a helper.
//!
//! naga's GLSL front end has no `modf` ("Unknown function 'modf'"). The helper sets
//! `i = trunc(x)` and returns `x - i`: for every finite `x` that is exactly GLSL's `modf` (the
//! integral part truncates toward zero, keeps the sign of `x`, and the subtraction is exact
//! because both operands share `x`'s leading bits). Only for `x = ±inf`, where GLSL leaves the
//! fractional part unspecified in practice, the helper returns NaN.

use super::math_helpers::{self, float_size, float_type};
use super::{Ctx, Pass};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "modf_helper",
    gap: "`modf` is unknown to naga",
    run,
};

fn run(ctx: &Ctx) -> Edits {
    let calls = math_helpers::find_calls(ctx, "modf");
    let mut edits = Edits::new();
    if calls.is_empty() {
        return edits;
    }
    let helper = ctx.fresh("sdfn_modf");
    let sizes = math_helpers::needed(&calls, |a| float_size(a.first()?), &[1, 2, 3, 4]);
    let mut defs = String::from("// sdf-normals: naga has no modf\n");
    for n in sizes {
        let t = float_type(n);
        defs.push_str(&format!(
            "{t} {helper}({t} x, out {t} i) {{ i = trunc(x); return x - i; }}\n"
        ));
    }
    edits.insert(ctx.helpers_at, defs);
    math_helpers::rename(&calls, &helper, &mut edits);
    edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, assert_untouched, repro};
    use super::*;

    #[test]
    fn closes_modf() {
        let out = assert_closes(&PASS, &repro("modf"));
        assert!(
            out.contains("float part = sdfn_modf(gl_FragCoord.x * 0.1, whole)"),
            "{out}"
        );
        assert_eq!(out.matches("sdfn_modf(float x").count(), 1, "{out}");
        assert!(
            !out.contains("vec2 sdfn_modf"),
            "only the overload in use: {out}"
        );
    }

    #[test]
    fn vector_overloads_and_user_modf() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main(){ vec3 ip; vec3 f = modf(gl_FragCoord.xyz * 0.1, ip); o = vec4(f + ip, 1.0); }\n",
        );
        assert!(out.contains("vec3 sdfn_modf(vec3 x, out vec3 i)"), "{out}");
        assert_untouched(
            &PASS,
            "#version 450\nfloat modf(float a, out float b) { b = a; return a; }\nvoid main(){ float i; float f = modf(1.0, i); }\n",
        );
    }
}
