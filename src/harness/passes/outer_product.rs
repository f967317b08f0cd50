//! `outer_product`: replaces the builtin `outerProduct(c, r)` with a helper.
//!
//! naga compiles `outerProduct` to SPIR-V but its WGSL back end cannot write it ("Unsupported
//! math function: Outer"), and both outputs come from one module. The helper builds the matrix
//! column by column, column `j` being `c * r[j]`: exactly the products `c[i] * r[j]` the
//! builtin defines.

use super::math_helpers::{self, mat_type};
use super::{Ctx, Pass};
use crate::harness::types::Ty;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "outer_product",
    gap: "`outerProduct` cannot be written as WGSL",
    run,
};

fn run(ctx: &Ctx) -> Edits {
    let calls = math_helpers::find_calls(ctx, "outerProduct");
    let mut edits = Edits::new();
    if calls.is_empty() {
        return edits;
    }
    let helper = ctx.fresh("sdfn_outerProduct");
    let all: Vec<(u8, u8)> = (2..=4).flat_map(|r| (2..=4).map(move |c| (r, c))).collect();
    let shapes = math_helpers::needed(
        &calls,
        |a| match (a.first()?, a.get(1)?) {
            (Some(Ty::Vector(_, r)), Some(Ty::Vector(_, c))) => Some((*r, *c)),
            _ => None,
        },
        &all,
    );
    let mut defs = String::from("// sdf-normals: naga cannot write outerProduct as WGSL\n");
    for (rows, cols) in shapes {
        let t = mat_type(cols, rows);
        let comps: Vec<String> = ["x", "y", "z", "w"][..cols as usize]
            .iter()
            .map(|s| format!("c * r.{s}"))
            .collect();
        defs.push_str(&format!(
            "{t} {helper}(vec{rows} c, vec{cols} r) {{ return {t}({}); }}\n",
            comps.join(", ")
        ));
    }
    edits.insert(ctx.helpers_at, defs);
    math_helpers::rename(&calls, &helper, &mut edits);
    edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, naga, run_alone};
    use super::*;

    /// Not among the shared repros: written for this pass.
    pub const REPRO: &str = "#version 450
layout(location=0) out vec4 o;
void main() { mat3 m = outerProduct(gl_FragCoord.xyz, vec3(1.0, 2.0, 3.0)); o = vec4(m[1], 1.0); }
";

    #[test]
    fn closes_outer_product_for_wgsl() {
        let err = naga(REPRO).unwrap_err();
        assert!(err.contains("Outer"), "{err}");
        let out = assert_closes(&PASS, REPRO);
        assert!(
            out.contains("mat3 sdfn_outerProduct(vec3 c, vec3 r) { return mat3(c * r.x, c * r.y, c * r.z); }"),
            "{out}"
        );
    }

    #[test]
    fn non_square_shapes() {
        let out = run_alone(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { mat2x3 m = outerProduct(vec3(1.0), gl_FragCoord.xy); o = vec4(m[1], 1.0); }\n",
        );
        assert!(
            out.contains(
                "mat2x3 sdfn_outerProduct(vec3 c, vec2 r) { return mat2x3(c * r.x, c * r.y); }"
            ),
            "{out}"
        );
        naga(&out).unwrap();
    }
}
