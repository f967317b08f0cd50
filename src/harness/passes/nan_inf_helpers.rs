//! `nan_inf_helpers`: replaces the builtins `isnan` and `isinf` with helpers that test the
//! float's bits.
//!
//! naga compiles `isnan` / `isinf` to SPIR-V but its WGSL back end cannot write them
//! ("UnsupportedRelationalFunction"), and both outputs come from one module. Comparing the
//! value with itself (`x != x`) is no replacement: WGSL lets an implementation assume there
//! are no NaNs and fold that to `false`. The bits say it exactly: with the sign cleared, a NaN
//! is above the pattern of infinity (`0x7f800000`), an infinity equal to it.

use super::math_helpers::{self, float_size, float_type};
use super::{Ctx, Pass};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "nan_inf_helpers",
    gap: "`isnan` / `isinf` cannot be written as WGSL",
    run,
};

const SIZES: [u8; 4] = [1, 2, 3, 4];

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    // Each search below is a typed walk of the whole tree: skip it where the name is absent.
    if !ctx.text.contains("isnan") && !ctx.text.contains("isinf") {
        return edits;
    }
    for (builtin, scalar_op, vector_op) in [("isnan", ">", "greaterThan"), ("isinf", "==", "equal")]
    {
        let calls = math_helpers::find_calls(ctx, builtin);
        if calls.is_empty() {
            continue;
        }
        let helper = ctx.fresh(&format!("sdfn_{builtin}"));
        let sizes = math_helpers::needed(&calls, |a| float_size(a.first()?), &SIZES);
        let mut defs = format!("// sdf-normals: naga cannot write {builtin} as WGSL\n");
        for n in sizes {
            let t = float_type(n);
            defs.push_str(&if n == 1 {
                format!(
                    "bool {helper}(float x) {{ return (floatBitsToUint(x) & 0x7fffffffu) {scalar_op} 0x7f800000u; }}\n"
                )
            } else {
                format!(
                    "bvec{n} {helper}({t} x) {{ return {vector_op}(floatBitsToUint(x) & uvec{n}(0x7fffffffu), uvec{n}(0x7f800000u)); }}\n"
                )
            });
        }
        edits.insert(ctx.helpers_at, defs);
        math_helpers::rename(&calls, &helper, &mut edits);
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, repro};
    use super::*;

    #[test]
    fn closes_isnan_and_isinf_for_wgsl() {
        let out = assert_closes(&PASS, &repro("nan_inf_helpers"));
        assert!(
            out.contains("bool sdfn_isnan(float x) { return (floatBitsToUint(x) & 0x7fffffffu) > 0x7f800000u; }"),
            "{out}"
        );
        assert!(
            out.contains("bvec3 sdfn_isinf(vec3 x) { return equal(floatBitsToUint(x) & uvec3(0x7fffffffu), uvec3(0x7f800000u)); }"),
            "{out}"
        );
        assert!(!out.contains("sdfn_isnan(vec2"), "{out}");
    }
}
