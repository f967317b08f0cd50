//! `loose_uniforms`: a uniform declared outside a block (`uniform float u_time;`) becomes a
//! private global holding zero.
//!
//! WebGL (what Shadertoy compiles with) allows loose uniforms; Vulkan GLSL does not, and naga
//! (like glslang) rejects them ("uniform/buffer blocks require layout(binding=X)"). Shadertoy
//! never sets such a uniform, so in the shaders as they run there it keeps WebGL's initial value,
//! zero: `float u_time = float(0);` is what the code reads there. Only scalars, vectors and
//! matrices without a `layout` are rewritten; a sampler stays, and naga's error names it.

use glsl_lang::ast;

use crate::harness::passes::{Ctx, Family, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{self, Ty};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "loose_uniforms",
    family: Family::Names,
    gap: "uniforms outside a block (legal in WebGL)",
    start: Start::Top(run),
};

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    for d in &ctx.ast.unit.0 {
        let ast::ExternalDeclarationData::Declaration(decl) = &d.content else {
            continue;
        };
        let ast::DeclarationData::InitDeclaratorList(list) = &decl.content else {
            continue;
        };
        let head = &list.head;
        let Some(qual) = &head.ty.qualifier else {
            continue;
        };
        let mut uniform = None;
        let mut other = false;
        for q in &qual.qualifiers {
            match &q.content {
                ast::TypeQualifierSpecData::Storage(s)
                    if s.content == ast::StorageQualifierData::Uniform =>
                {
                    uniform = span(q);
                }
                ast::TypeQualifierSpecData::Precision(_) => {}
                _ => other = true,
            }
        }
        let Some(keyword) = uniform.filter(|_| !other) else {
            continue;
        };
        let ty = types::from_non_array(&head.ty.ty.ty);
        let Some(glsl) = ty
            .as_ref()
            .filter(|t| matches!(t, Ty::Scalar(_) | Ty::Vector(..) | Ty::Matrix(..)))
            .and_then(Ty::glsl)
        else {
            continue;
        };
        if head.ty.ty.array_specifier.is_some() || !ctx.ast.editable(&keyword) {
            continue;
        }
        if ctx.slice(&keyword) != "uniform" {
            continue;
        }
        // Every declarator must be a plain name, or the declaration is left to naga's error.
        let mut ends = Vec::new();
        let plain_head = head.array_specifier.is_none() && head.initializer.is_none();
        let Some(name) = head.name.as_ref().and_then(span).filter(|_| plain_head) else {
            continue;
        };
        ends.push(name.end);
        let mut ok = true;
        for t in &list.tail {
            match span(&t.ident).filter(|_| t.ident.array_spec.is_none() && t.initializer.is_none())
            {
                Some(r) => ends.push(r.end),
                None => ok = false,
            }
        }
        if !ok || ends.iter().any(|&e| !ctx.ast.editable(&(e..e))) {
            continue;
        }
        let spaces = ctx.text[keyword.end..].len() - ctx.text[keyword.end..].trim_start().len();
        edits.delete(keyword.start..keyword.end + spaces);
        for e in ends {
            edits.insert(e, format!(" = {glsl}(0)"));
        }
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_loose_uniforms() {
        let out = assert_closes(&PASS, &repro("loose_uniforms"));
        assert!(out.contains("\nfloat u_time = float(0);"), "{out}");
        assert!(
            out.contains("highp vec3 tint = vec3(0), glow = vec3(0);"),
            "{out}"
        );
        assert!(out.contains("mat2 spin = mat2(0);"), "{out}");
    }

    #[test]
    fn blocks_and_samplers_are_left() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(set=0, binding=0) uniform B { float t; };\nlayout(set=0, binding=1) uniform sampler2D s;\nvoid main() {}\n",
        );
    }
}
