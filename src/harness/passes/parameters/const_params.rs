//! `const_params`: drops `const` from parameter qualifiers (`const in vec3 p`, `in const vec3 p`).
//!
//! naga's GLSL parser accepts a parameter qualifier list only in its own order and without
//! `const` ("Expected Void, Struct or a type, found In/Const"). A `const` parameter only forbids
//! the function body from assigning to it; a body that compiles with `const` never does, so
//! removing the word changes nothing the function computes.

use glsl_lang::ast;

use crate::harness::passes::{Ctx, Family, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "const_params",
    family: Family::Parameters,
    gap: "`const in` / `in const` parameter qualifiers",
    start: Start::Top(run),
};

pub(super) fn prototypes(
    unit: &ast::TranslationUnit,
) -> impl Iterator<Item = &ast::FunctionPrototype> {
    unit.0.iter().filter_map(|d| match &d.content {
        ast::ExternalDeclarationData::FunctionDefinition(f) => Some(&f.prototype),
        ast::ExternalDeclarationData::Declaration(decl) => match &decl.content {
            ast::DeclarationData::FunctionPrototype(p) => Some(p),
            _ => None,
        },
        ast::ExternalDeclarationData::Preprocessor(_) => None,
    })
}

/// Each qualifier of each parameter of every function the text defines or declares.
pub(super) fn parameter_qualifiers(
    unit: &ast::TranslationUnit,
) -> impl Iterator<Item = &ast::TypeQualifierSpec> {
    prototypes(unit)
        .flat_map(|proto| &proto.parameters)
        .filter_map(|p| match &p.content {
            ast::FunctionParameterDeclarationData::Named(q, _)
            | ast::FunctionParameterDeclarationData::Unnamed(q, _) => q.as_ref(),
        })
        .flat_map(|qual| &qual.qualifiers)
}

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    for q in parameter_qualifiers(&ctx.ast.unit) {
        let is_const = matches!(&q.content, ast::TypeQualifierSpecData::Storage(s)
            if s.content == ast::StorageQualifierData::Const);
        let Some(r) = span(q).filter(|_| is_const) else {
            continue;
        };
        if !ctx.ast.editable(&r) || ctx.slice(&r) != "const" {
            continue;
        }
        // Take the space after the keyword with it, so `const in` becomes `in`.
        let end = if ctx.text[r.end..].starts_with(' ') {
            r.end + 1
        } else {
            r.end
        };
        edits.delete(r.start..end);
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_const_in() {
        let out = assert_closes(&PASS, &repro("constin"));
        assert!(out.contains("float lenSq(in vec2 v)"), "{out}");
    }

    #[test]
    fn closes_in_const() {
        let out = assert_closes(&PASS, &repro("inconst"));
        assert!(out.contains("float sumOf(in vec4 v)"), "{out}");
    }

    #[test]
    fn leaves_other_qualifiers() {
        assert_untouched(
            &PASS,
            "#version 450\nfloat f(in vec3 p, out float d, inout vec2 q){ d = 1.0; return p.x; }\nconst float k = 1.0;\n",
        );
    }
}
