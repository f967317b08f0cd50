//! `unsized_array_sizes`: an array declared without a size takes the size of its initializer,
//! `vec2[] a = vec2[](x, y, z)` becomes `vec2[3] a = ...`.
//!
//! GLSL sizes such an array from the initializer; naga keeps the declared type unsized, which
//! it cannot construct ("The type is not constructible") and which no sized parameter accepts
//! ("Unknown function 'f'"). Writing the size the initializer implies is the type GLSL gives the
//! variable anyway.

use glsl_lang::ast::{self, ArraySpecifierDimensionData as Dim};

use crate::harness::passes::{Ctx, Each, Family, Found, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::parse::visit::DeclKind;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "unsized_array_sizes",
    family: Family::Arrays,
    gap: "unsized array declarations (`vec2[] a = vec2[](...)`)",
    start: Start::Each(Each::on(&["[]"]).declaration(any_declaration)),
};

/// Number of elements an initializer provides.
fn initializer_len(init: &ast::Initializer) -> Option<usize> {
    match &init.content {
        ast::InitializerData::List(items) => Some(items.len()),
        ast::InitializerData::Simple(e) => match &e.content {
            ast::ExprData::FunCall(f, args) => {
                let t = syntax::constructor_type(f)?;
                let spec = t.array_specifier.as_ref()?;
                // `vec2[](a, b)` has as many elements as arguments, and `vec2[3](a, b, c)`
                // must (GLSL requires the count to match).
                match spec.dimensions.as_slice() {
                    [d] if matches!(d.content, Dim::Unsized | Dim::ExplicitlySized(_)) => {
                        Some(args.len())
                    }
                    _ => None,
                }
            }
            _ => None,
        },
    }
}

/// The `[]` of a one-dimensional unsized specifier.
fn unsized_brackets(spec: Option<&ast::ArraySpecifier>) -> Option<std::ops::Range<usize>> {
    let spec = spec?;
    match spec.dimensions.as_slice() {
        [d] if matches!(d.content, Dim::Unsized) => span(spec),
        _ => None,
    }
}

fn fix(
    ctx: &Ctx,
    brackets: Option<std::ops::Range<usize>>,
    init: Option<&ast::Initializer>,
    edits: &mut Edits,
) {
    let (Some(r), Some(n)) = (brackets, init.and_then(initializer_len)) else {
        return;
    };
    let text = ctx.slice(&r);
    if ctx.ast.editable(&r) && text.starts_with('[') && text.ends_with(']') {
        edits.replace(r, format!("[{n}]"));
    }
}

fn declaration(ctx: &Ctx, d: &ast::Declaration, edits: &mut Edits) {
    let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
        return;
    };
    let head = &list.head;
    let type_brackets = unsized_brackets(head.ty.ty.array_specifier.as_ref());
    if type_brackets.is_some() {
        // `vec3[] a = ..., b = ...`: one bracket for all declarators; only size it when the
        // list has a single one.
        if list.tail.is_empty() {
            fix(ctx, type_brackets, head.initializer.as_ref(), edits);
        }
        return;
    }
    fix(
        ctx,
        unsized_brackets(head.array_specifier.as_ref()),
        head.initializer.as_ref(),
        edits,
    );
    for t in &list.tail {
        fix(
            ctx,
            unsized_brackets(t.ident.array_spec.as_ref()),
            t.initializer.as_ref(),
            edits,
        );
    }
}

/// Every declaration, global or local (in `for` initialisers and switch bodies too).
fn any_declaration(f: &mut Found, d: &ast::Declaration, _kind: DeclKind) {
    declaration(f.ctx, d, &mut f.edits);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_unsized_argument() {
        let out = assert_closes(&PASS, &repro("arr_unsized"));
        assert!(out.contains("float[2] k = float[](0.25, 0.75);"), "{out}");
    }

    #[test]
    fn closes_unsized_global_and_local() {
        let out = assert_closes(&PASS, &repro("unsized_array_global"));
        assert!(out.contains("const float[3] weights"), "{out}");
        assert!(out.contains("vec2 offs[3] = vec2[]"), "{out}");
    }

    #[test]
    fn closes_unsized_global_with_a_sized_constructor() {
        let out = assert_closes(&PASS, &repro("unsized_array_sized_init"));
        assert!(
            out.contains("vec2[3] offs = vec2[3](vec2(0.0), vec2(0.5, 0.0), vec2(0.0, 0.5));"),
            "{out}"
        );
    }

    #[test]
    fn leaves_sized_arrays() {
        assert_untouched(
            &PASS,
            "#version 450\nconst float k[2] = float[](1.0, 2.0);\nvoid main(){ vec2 a[2] = vec2[2](vec2(1), vec2(2)); }\n",
        );
    }
}
