//! `prototype_param_names`: parameters declared without a name (`float bump(float, float);`)
//! get one.
//!
//! GLSL lets a prototype (or a definition that ignores a parameter) leave parameter names out;
//! naga does not register such a prototype, so a call before the definition is an "Unknown
//! function". A name nobody reads changes nothing the function computes.

use glsl_lang::ast::{self, TypeSpecifierNonArrayData as T};

use crate::harness::passes::const_params::prototypes;
use crate::harness::passes::{Ctx, Family, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "prototype_param_names",
    family: Family::Parameters,
    gap: "parameters without names in prototypes",
    start: Start::Top(run),
};

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    for proto in prototypes(&ctx.ast.unit) {
        for p in &proto.parameters {
            let ast::FunctionParameterDeclarationData::Unnamed(_, ty) = &p.content else {
                continue;
            };
            // `f(void)` has no parameter to name.
            if matches!(ty.ty.content, T::Void) {
                continue;
            }
            let Some(r) = span(ty) else { continue };
            if !ctx.ast.editable(&r) || ctx.slice(&r).trim().is_empty() {
                continue;
            }
            edits.insert(r.end, format!(" {}", ctx.fresh("sdfn_unnamed")));
        }
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_unnamed_prototype_parameters() {
        let out = assert_closes(&PASS, &repro("prototype_param_names"));
        assert!(
            out.contains("float bump(float sdfn_unnamed, vec2 sdfn_unnamed2);"),
            "{out}"
        );
        assert!(out.contains("float one(void);"), "{out}");
    }

    #[test]
    fn leaves_named_parameters() {
        assert_untouched(
            &PASS,
            "#version 450\nfloat f(float a);\nfloat g(void);\nvoid main() {}\nfloat f(float a) { return a; }\nfloat g(void) { return 1.0; }\n",
        );
    }
}
