//! `split_array_declarators`: a declaration list with an array declarator followed by others,
//! `float ti[5], r, a;`, becomes separate declarations, `float ti[5]; float r, a;`.
//!
//! naga's parser keeps the array size of one declarator for the rest of the list, so `r` and `a`
//! silently become arrays ("Unknown function 'cos'" when one is passed to a builtin). The split
//! declares the same variables with the same qualifiers, types and initializers, in the same
//! order.

use glsl_lang::ast;

use crate::harness::passes::{Ctx, Each, Family, Found, Pass, Start};
use crate::harness::syntax::span;
use crate::parse::visit::DeclKind;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "split_array_declarators",
    family: Family::Arrays,
    gap: "array size leaking to later declarators in a list",
    // A list of declarators has a comma, and an array size a bracket.
    start: Start::Each(Each::on(&["["]).statement(statement).declaration(global)),
};

fn declaration(ctx: &Ctx, d: &ast::Declaration, edits: &mut Edits) {
    let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
        return;
    };
    let head = &list.head;
    if list.tail.is_empty()
        || head.ty.ty.array_specifier.is_some()
        || matches!(
            head.ty.ty.ty.content,
            ast::TypeSpecifierNonArrayData::Struct(_)
        )
    {
        return;
    }
    let Some(ty) = span(&head.ty) else { return };
    if !ctx.ast.editable(&ty) {
        return;
    }
    let ty_text = ctx.slice(&ty);
    // The end of each declarator, whether it is an array, and the start of the next one.
    let mut prev_end = span(head).map(|r| r.end);
    let mut prev_array = head.array_specifier.is_some();
    for t in &list.tail {
        let Some(r) = span(t) else { return };
        if let (true, Some(end)) = (prev_array, prev_end) {
            let between = end..r.start;
            if !ctx.ast.editable(&between) {
                return;
            }
            if let Some(comma) = ctx.text[between.clone()].find(',') {
                let at = between.start + comma;
                edits.replace(at..at + 1, format!("; {ty_text}"));
            }
        }
        prev_end = Some(r.end);
        prev_array = t.ident.array_spec.is_some();
    }
}

// Global declarations and declaration statements anywhere; not a `for` header, which holds a
// single declaration (splitting it is not GLSL).

fn statement(f: &mut Found, s: &ast::Statement) {
    if let ast::StatementData::Declaration(d) = &s.content {
        declaration(f.ctx, d, &mut f.edits);
    }
}

fn global(f: &mut Found, d: &ast::Declaration, kind: DeclKind) {
    if kind == DeclKind::Global {
        declaration(f.ctx, d, &mut f.edits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_decl_list_array() {
        let out = assert_closes(&PASS, &repro("decl_list_array"));
        assert!(out.contains("vec2 pts[3]; vec2 c, q;"), "{out}");
    }

    #[test]
    fn keeps_qualifiers_and_initializers() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nconst float k[2] = float[](1.0, 2.0), s = 3.0, t[1] = float[](4.0), u = 5.0;\nvoid main(){ o = vec4(k[1] + cos(s) + t[0] + sin(u)); }\n",
        );
        assert!(
            out.contains("const float k[2] = float[](1.0, 2.0); const float s = 3.0, t[1] = float[](4.0); const float u = 5.0;"),
            "{out}"
        );
    }

    #[test]
    fn leaves_lists_without_arrays_first() {
        assert_untouched(
            &PASS,
            "#version 450\nvoid main(){ float a, b[2]; vec3 c = vec3(1), d; float[2] e, f; }\n",
        );
    }
}
