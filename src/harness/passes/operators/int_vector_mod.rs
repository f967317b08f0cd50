//! `int_vector_mod`: `ivecN % int` (and `int % ivecN`, `%=`) gets its scalar side widened,
//! `q % 4` becoming `q % ivec2(4)`.
//!
//! GLSL applies `%` component-wise when one operand is a vector and the other a scalar of the
//! same kind, as if the scalar were repeated; naga's validator wants both sides the same shape
//! ("Operation Modulo can't work with ..."). `ivecN(s)` is that repetition: the scalar is still
//! evaluated once.

use glsl_lang::ast::{self, ExprData};

use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{Env, Scalar, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "int_vector_mod",
    family: Family::Operators,
    gap: "`%` between an integer vector and a scalar",
    start: Start::Hooks(start),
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

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    // No `%` in the text, nothing to type.
    if !ctx.text.contains('%') {
        return None;
    }
    struct Find<'a> {
        ctx: &'a Ctx<'a>,
        edits: Edits,
        seen: Vec<std::ops::Range<usize>>,
    }
    impl Find<'_> {
        fn wrap(&mut self, ctor: String, operand: &ast::Expr) {
            let Some(r) = span(operand) else { return };
            if !self.ctx.ast.editable(&r) || r.is_empty() || self.seen.contains(&r) {
                return;
            }
            self.seen.push(r.clone());
            self.edits.insert(r.start, format!("{ctor}("));
            self.edits.insert(r.end, ")");
        }
    }
    impl Visit for Find<'_> {
        fn expr(&mut self, e: &ast::Expr, env: &Env) {
            match &e.content {
                ExprData::Binary(op, a, b) if op.content == ast::BinaryOpData::Mod => {
                    let (ta, tb) = (env.type_of(a), env.type_of(b));
                    if let Some(c) = widen(ta.clone(), tb.clone()) {
                        self.wrap(c, b);
                    } else if let Some(c) = widen(tb, ta) {
                        self.wrap(c, a);
                    }
                }
                ExprData::Assignment(a, op, b) if op.content == ast::AssignmentOpData::Mod => {
                    if let Some(c) = widen(env.type_of(a), env.type_of(b)) {
                        self.wrap(c, b);
                    }
                }
                _ => {}
            }
        }
    }
    let v = Find {
        ctx,
        edits: Edits::new(),
        seen: Vec::new(),
    };
    walked(v, |v| v.edits)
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
