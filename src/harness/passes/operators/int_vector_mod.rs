//! `int_vector_mod`: `ivecN % int` (and `int % ivecN`, `%=`) gets its scalar side widened,
//! `q % 4` becoming `q % ivec2(4)`.
//!
//! GLSL applies `%` component-wise when one operand is a vector and the other a scalar of the
//! same kind, as if the scalar were repeated; naga's validator wants both sides the same shape
//! ("Operation Modulo can't work with ..."). `ivecN(s)` is that repetition: the scalar is still
//! evaluated once.

use glsl_lang::ast::{self, ExprData};

use crate::harness::passes::{Each, Family, Found, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{Env, Scalar, Ty};

pub const PASS: Pass = Pass {
    name: "int_vector_mod",
    family: Family::Operators,
    gap: "`%` between an integer vector and a scalar",
    // No `%` in the text, nothing to type.
    start: Start::Each(Each::on(&["%"]).expr(expr)),
};

/// The constructor that repeats `scalar` to the shape of `vector`, when the pair is one naga
/// rejects.
fn widen(vector: Option<Ty>, scalar: Option<Ty>) -> Option<String> {
    match (vector?, scalar?) {
        (Ty::Vector(Scalar::Int, n), Ty::Scalar(Scalar::Int)) => Some(format!("ivec{n}")),
        (Ty::Vector(Scalar::Uint, n), Ty::Scalar(Scalar::Uint)) => Some(format!("uvec{n}")),
        _ => None,
    }
}

fn wrap(found: &mut Found, ctor: String, operand: &ast::Expr) {
    let Some(r) = span(operand) else { return };
    if r.is_empty() || !found.claim(&r) {
        return;
    }
    found.edits.insert(r.start, format!("{ctor}("));
    found.edits.insert(r.end, ")");
}

fn expr(found: &mut Found, e: &ast::Expr, env: &Env) {
    match &e.content {
        ExprData::Binary(op, a, b) if op.content == ast::BinaryOpData::Mod => {
            let (ta, tb) = (env.type_of(a), env.type_of(b));
            if let Some(c) = widen(ta.clone(), tb.clone()) {
                wrap(found, c, b);
            } else if let Some(c) = widen(tb, ta) {
                wrap(found, c, a);
            }
        }
        ExprData::Assignment(a, op, b) if op.content == ast::AssignmentOpData::Mod => {
            if let Some(c) = widen(env.type_of(a), env.type_of(b)) {
                wrap(found, c, b);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_vector_mod_scalar() {
        let out = assert_closes(&PASS, &repro("int_vector_mod"));
        assert!(
            out.contains("ivec2 q = ivec2(gl_FragCoord.xy) % ivec2(4);"),
            "{out}"
        );
        assert!(out.contains("ivec2 r = ivec2(7) % (q + 1);"), "{out}");
        assert!(out.contains("q %= ivec2(3);"), "{out}");
        assert!(out.contains("uvec3 w = uvec3(q.xyx) % uvec3(5u);"), "{out}");
    }

    #[test]
    fn same_shapes_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { ivec2 q = ivec2(gl_FragCoord.xy) % ivec2(4); int k = q.x % 3; o = vec4(q, k, 1); }\n",
        );
    }
}
