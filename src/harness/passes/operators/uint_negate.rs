//! `uint_negate`: unary minus on unsigned integers, `-x`, becomes `(0u - x)`.
//!
//! GLSL defines `-x` on a `uint` as the two's-complement negation, which wraps; naga rejects the
//! operation ("Operation Negate can't work with ...", or "Cannot apply the unary op" on a
//! literal like `-1u`). `0u - x` is the same wrapping subtraction, bit for bit.

use glsl_lang::ast::{self, ExprData};

use crate::harness::passes::{Each, Family, Found, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{Env, Scalar, Ty};

pub const PASS: Pass = Pass {
    name: "uint_negate",
    family: Family::Operators,
    gap: "unary minus on `uint`",
    start: Start::Each(Each::on(&[]).expr(expr)),
};

fn expr(found: &mut Found, e: &ast::Expr, env: &Env) {
    let ExprData::Unary(op, x) = &e.content else {
        return;
    };
    if op.content != ast::UnaryOpData::Minus {
        return;
    }
    let zero = match env.type_of(x) {
        Some(Ty::Scalar(Scalar::Uint)) => "0u".to_string(),
        Some(Ty::Vector(Scalar::Uint, n)) => format!("uvec{n}(0u)"),
        _ => return,
    };
    let (Some(op_r), Some(whole)) = (span(op), span(e)) else {
        return;
    };
    if found.ctx.slice(&op_r) != "-" || !found.claim(&whole) {
        return;
    }
    found.edits.replace(op_r, format!("({zero} - "));
    found.edits.insert(whole.end, ")");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_uint_negate() {
        let out = assert_closes(&PASS, &repro("uint_negate"));
        assert!(out.contains("uint m = (0u - seed);"), "{out}");
    }

    #[test]
    fn vectors_and_literals() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main(){ uvec2 x = uvec2(gl_FragCoord.xy); uvec2 y = -x * -1u; o = vec4(vec2(y & 255u) / 255.0, 0.0, 1.0); }\n",
        );
        assert!(out.contains("(uvec2(0u) - x) * (0u - 1u)"), "{out}");
        assert_untouched(
            &PASS,
            "#version 450\nvoid main(){ int i = 1; float f = -1.0; int j = -i; }\n",
        );
    }
}
