//! `matrix_comp_mult`: replaces the builtin `matrixCompMult(a, b)` with a helper.
//!
//! naga's GLSL front end has no `matrixCompMult` ("Unknown function 'matrixCompMult'"). The
//! helper multiplies column by column (`mat2(a[0] * b[0], a[1] * b[1])`): the same products,
//! element for element, as the builtin.

use super::math_helpers::{self, mat_type};
use super::{Ctx, Pass};
use crate::harness::types::Ty;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "matrix_comp_mult",
    gap: "`matrixCompMult` is unknown to naga",
    run,
};

const SQUARE: [(u8, u8); 3] = [(2, 2), (3, 3), (4, 4)];

fn run(ctx: &Ctx) -> Edits {
    let calls = math_helpers::find_calls(ctx, "matrixCompMult");
    let mut edits = Edits::new();
    if calls.is_empty() {
        return edits;
    }
    let helper = ctx.fresh("sdfn_matrixCompMult");
    let shapes = math_helpers::needed(
        &calls,
        |a| match a.first()? {
            Some(Ty::Matrix(c, r)) => Some((*c, *r)),
            _ => None,
        },
        &SQUARE,
    );
    let mut defs = String::from("// sdf-normals: naga has no matrixCompMult\n");
    for (c, r) in shapes {
        let t = mat_type(c, r);
        let cols: Vec<String> = (0..c).map(|i| format!("a[{i}] * b[{i}]")).collect();
        defs.push_str(&format!(
            "{t} {helper}({t} a, {t} b) {{ return {t}({}); }}\n",
            cols.join(", ")
        ));
    }
    edits.insert(ctx.helpers_at, defs);
    math_helpers::rename(&calls, &helper, &mut edits);
    edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, repro};
    use super::*;

    #[test]
    fn closes_matrix_comp_mult() {
        let out = assert_closes(&PASS, &repro("matrixcompmult"));
        assert!(
            out.contains("mat2 sdfn_matrixCompMult(mat2 a, mat2 b) { return mat2(a[0] * b[0], a[1] * b[1]); }"),
            "{out}"
        );
        assert!(!out.contains("mat3 sdfn"), "{out}");
    }
}
