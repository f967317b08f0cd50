//! `param_precision`: drops precision qualifiers from parameters (`in highp float x`).
//!
//! naga's GLSL parser takes `highp` / `mediump` / `lowp` on variables but not in a parameter
//! list ("Expected Void, Struct or a type, found PrecisionQualifier"). WebGL code writes them
//! there. In Vulkan GLSL precision qualifiers have no effect on what is computed (every float
//! is 32 bits), so removing them changes nothing.

use glsl_lang::ast;

use crate::harness::passes::const_params::parameter_qualifiers;
use crate::harness::passes::{Ctx, Family, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "param_precision",
    family: Family::Parameters,
    gap: "precision qualifiers on parameters (`in highp float x`)",
    start: Start::Top(run),
};

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    for q in parameter_qualifiers(&ctx.ast.unit) {
        if !matches!(&q.content, ast::TypeQualifierSpecData::Precision(_)) {
            continue;
        }
        let Some(r) = span(q) else { continue };
        // A qualifier spelled through a macro (`#define HP highp`) is left alone: the
        // macro may be used where naga takes it.
        if !ctx.ast.editable(&r) || !matches!(ctx.slice(&r), "highp" | "mediump" | "lowp") {
            continue;
        }
        let spaces = ctx.text[r.end..].len() - ctx.text[r.end..].trim_start().len();
        edits.delete(r.start..r.end + spaces);
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_precision_on_parameters() {
        let out = assert_closes(&PASS, &repro("param_precision"));
        assert!(out.contains("float sq(in float x)"), "{out}");
        assert!(out.contains("vec2 half_of(vec2 v, float k)"), "{out}");
        // Precision elsewhere is naga's business and stays as written.
        assert!(out.contains("highp float g = 2.0;"), "{out}");
    }

    #[test]
    fn leaves_parameters_without_precision() {
        assert_untouched(
            &PASS,
            "#version 450\nhighp float k = 1.0;\nfloat f(in float x, out float y) { mediump float t = x; y = t; return x; }\n",
        );
    }
}
