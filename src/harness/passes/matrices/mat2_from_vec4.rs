//! `mat2_from_vec4`: `mat2(v)` with a `vec4` argument becomes a helper call.
//!
//! GLSL fills a matrix from a vector's components column by column, so `mat2(v)` is
//! `mat2(v.xy, v.zw)`; naga builds an invalid module from the one-vector form ("Composing 0's
//! component type is not expected"). Shadertoy's rotation idiom
//! `#define rot(a) mat2(cos(a + vec4(0, 11, 33, 0)))` hits it. The helper takes the vector once
//! (no argument is evaluated twice) and composes the same four values.

use glsl_lang::ast::{self, ExprData, TypeSpecifierNonArrayData as T};

use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Scalar, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "mat2_from_vec4",
    family: Family::Matrices,
    gap: "`mat2(vec4)` builds an invalid module",
    start: Start::Hooks(start),
};

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    struct Find<'a> {
        ctx: &'a Ctx<'a>,
        /// Type token ranges, whether some use is a `vec4`, and whether some use is not
        /// provably one (a macro body expanded with other argument types).
        hits: Vec<(std::ops::Range<usize>, bool, bool)>,
    }
    impl Visit for Find<'_> {
        fn expr(&mut self, e: &ast::Expr, env: &Env) {
            let ExprData::FunCall(f, args) = &e.content else {
                return;
            };
            let Some(t) = syntax::constructor_type(f) else {
                return;
            };
            if !matches!(t.ty.content, T::Mat2 | T::Mat22) || t.array_specifier.is_some() {
                return;
            }
            let [arg] = args.as_slice() else { return };
            let is_vec4 = env.type_of(arg) == Some(Ty::Vector(Scalar::Float, 4));
            let Some(mut r) = span(t) else { return };
            if !matches!(self.ctx.slice(&r), "mat2" | "mat2x2") {
                // Spelled in a macro body (Shadertoy's `#define rot(a) mat2(cos(...))`).
                match ["mat2", "mat2x2"]
                    .iter()
                    .find_map(|t| self.ctx.ast.macro_token(self.ctx.text, &r, t))
                {
                    Some(body) => r = body,
                    None => return,
                }
            }
            if let Some(h) = self.hits.iter_mut().find(|h| h.0 == r) {
                h.1 |= is_vec4;
                h.2 |= !is_vec4;
            } else if is_vec4 || self.ctx.ast.in_macro(&r) {
                self.hits.push((r, is_vec4, !is_vec4));
            }
        }
    }
    let v = Find {
        ctx,
        hits: Vec::new(),
    };
    walked(v, |v| {
        // A macro body is one text for all its expansions: only worth rewriting when at least one
        // expansion is the failing form; then every overload an expansion could need is defined.
        let mut edits = Edits::new();
        let hits: Vec<_> = v.hits.into_iter().filter(|h| h.1).collect();
        if hits.is_empty() {
            return edits;
        }
        let helper = v.ctx.fresh("sdfn_mat2");
        let mut defs = format!(
        "// sdf-normals: naga miscompiles mat2(vec4)\nmat2 {helper}(vec4 v) {{ return mat2(v.xy, v.zw); }}\n"
    );
        if hits.iter().any(|h| h.2) {
            for t in ["float", "int", "mat2", "mat3", "mat4"] {
                defs.push_str(&format!("mat2 {helper}({t} a) {{ return mat2(a); }}\n"));
            }
        }
        edits.insert(v.ctx.helpers_at, defs);
        for (r, _, _) in hits {
            edits.replace(r, helper.clone());
        }
        edits
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_mat2_from_vec4_in_a_macro() {
        let out = assert_closes(&PASS, &repro("mat2_from_vec4"));
        assert!(
            out.contains("#define R2(t) sdfn_mat2(cos((t) + vec4(0.0, 33.0, 11.0, 0.0)))"),
            "{out}"
        );
        assert!(
            out.contains("mat2 sdfn_mat2(vec4 v) { return mat2(v.xy, v.zw); }"),
            "{out}"
        );
    }

    #[test]
    fn closes_mat2_from_vec4_in_a_macro_inside_a_macro() {
        let out = assert_closes(&PASS, &repro("nested_macro_mat2"));
        assert!(
            out.contains("#define ROT(a) sdfn_mat2(cos(a + vec4(0, 11, 33, 0)))"),
            "{out}"
        );
        assert!(out.contains("#define SPIN(q, a) q *= ROT(a)"), "{out}");
    }

    #[test]
    fn plain_code_and_other_forms() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { vec4 v = gl_FragCoord; mat2 m = mat2(v) * mat2(1.0); o = vec4(m[0], m[1]); }\n",
        );
        assert!(out.contains("mat2 m = sdfn_mat2(v) * mat2(1.0);"), "{out}");
        assert!(!out.contains("sdfn_mat2(float"), "{out}");
        assert_untouched(
            &PASS,
            "#version 450\nvoid main() { mat2 m = mat2(1.0, 0.0, 0.0, 1.0) * mat2(vec2(1), vec2(2)); }\n",
        );
    }
}
