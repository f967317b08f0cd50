//! `local_const_array_size`: an array sized by a function-local `const int` gets the constant's
//! value written as its size, `const int n = 3; float w[n];` becoming `float w[3];`.
//!
//! GLSL allows any constant integral expression as an array size; naga looks array sizes up
//! among global constants only ("Unknown variable: n"). Only constants whose initializer is made
//! of literals (possibly through macros) are substituted, so the size means the same wherever it
//! is written. The `const` declaration itself stays for the code that reads it.

use std::collections::HashMap;
use std::ops::Range;

use glsl_lang::ast::{self, ArraySpecifierDimensionData as Dim, ExprData};

use super::{tree, Ctx, Pass};
use crate::harness::syntax::{self, span};
use crate::parse::visit::{walk_expr, walk_function, walk_unit, DeclKind, Visitor};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "local_const_array_size",
    gap: "arrays sized by a function-local `const int`",
    run,
};

/// The substitutable value of a `const int` initializer: its text, parenthesised unless a
/// single literal.
fn value(ctx: &Ctx, init: &ast::Initializer) -> Option<String> {
    let ast::InitializerData::Simple(e) = &init.content else {
        return None;
    };
    let literal_only = !tree::expr_any(e, &mut |x| {
        !matches!(
            x.content,
            ExprData::IntConst(_)
                | ExprData::UIntConst(_)
                | ExprData::Binary(..)
                | ExprData::Unary(..)
        )
    });
    if !literal_only {
        return None;
    }
    let r = span(e.as_ref())?;
    let text = ctx.text.get(r)?.trim();
    if text.is_empty() {
        return None;
    }
    Some(
        if matches!(e.content, ExprData::IntConst(_) | ExprData::UIntConst(_)) {
            text.to_string()
        } else {
            format!("({text})")
        },
    )
}

fn is_const_int(ty: &ast::FullySpecifiedType) -> bool {
    let is_const = ty.qualifier.as_ref().is_some_and(|q| {
        q.qualifiers.iter().any(|s| {
            matches!(&s.content, ast::TypeQualifierSpecData::Storage(st)
                if st.content == ast::StorageQualifierData::Const)
        })
    });
    is_const
        && ty.ty.array_specifier.is_none()
        && matches!(
            ty.ty.ty.content,
            ast::TypeSpecifierNonArrayData::Int | ast::TypeSpecifierNonArrayData::UInt
        )
}

/// Calls its argument on every expression of a statement or declaration (`tree::*_any`).
type ExprVisitor<'v> = dyn FnMut(&mut dyn FnMut(&ast::Expr) -> bool) -> bool + 'v;

struct Walk<'a> {
    ctx: &'a Ctx<'a>,
    /// Local constants seen so far in the function: name, value.
    consts: HashMap<String, String>,
    edits: Edits,
    seen: Vec<Range<usize>>,
}

impl Walk<'_> {
    fn size(&mut self, spec: Option<&ast::ArraySpecifier>) {
        let Some(spec) = spec else { return };
        for d in &spec.dimensions {
            let Dim::ExplicitlySized(e) = &d.content else {
                continue;
            };
            let ExprData::Variable(v) = &e.content else {
                continue;
            };
            let Some(val) = self.consts.get(v.0.as_str()) else {
                continue;
            };
            let Some(r) = span(e.as_ref()) else { continue };
            if self.ctx.ast.editable(&r)
                && self.ctx.slice(&r) == v.0.as_str()
                && !self.seen.contains(&r)
            {
                self.seen.push(r.clone());
                self.edits.replace(r, val.clone());
            }
        }
    }

    /// Array constructors (`float[n](...)`) in the expressions `has` visits.
    fn exprs(&mut self, has: &mut ExprVisitor) {
        let mut specs: Vec<ast::ArraySpecifier> = Vec::new();
        has(&mut |e| {
            if let ExprData::FunCall(f, _) = &e.content {
                if let Some(t) = syntax::constructor_type(f) {
                    if let Some(s) = &t.array_specifier {
                        specs.push(s.clone());
                    }
                }
            }
            false
        });
        for s in &specs {
            self.size(Some(s));
        }
    }

    fn declaration(&mut self, d: &ast::Declaration) {
        self.exprs(&mut |p| tree::declaration_any(d, p));
        let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
            return;
        };
        let head = &list.head;
        self.size(head.ty.ty.array_specifier.as_ref());
        self.size(head.array_specifier.as_ref());
        for t in &list.tail {
            self.size(t.ident.array_spec.as_ref());
        }
        // Declared after their own use: a constant is substituted from the next statement on.
        let names = std::iter::once((
            head.name.as_ref(),
            head.initializer.as_ref(),
            head.array_specifier.is_none(),
        ))
        .chain(list.tail.iter().map(|t| {
            (
                Some(&t.ident.ident),
                t.initializer.as_ref(),
                t.ident.array_spec.is_none(),
            )
        }));
        for (name, init, scalar) in names {
            let Some(name) = name else { continue };
            match init
                .filter(|_| scalar && is_const_int(&head.ty))
                .and_then(|i| value(self.ctx, i))
            {
                Some(v) => {
                    self.consts.insert(name.0.to_string(), v);
                }
                // Any other local of that name hides an earlier constant.
                None => {
                    self.consts.remove(name.0.as_str());
                }
            }
        }
    }
}

/// Local declarations in order (each function starts with no constants), and array
/// constructors in every other expression, conditions included.
impl<'a> Visitor<'a> for Walk<'_> {
    fn visit_function(&mut self, f: &'a ast::FunctionDefinition) {
        self.consts.clear();
        walk_function(self, f);
    }

    fn visit_declaration(&mut self, d: &'a ast::Declaration, kind: DeclKind) {
        // naga reads global constants as array sizes itself.
        if kind != DeclKind::Global {
            self.declaration(d);
        }
    }

    fn visit_expr(&mut self, e: &'a ast::Expr) {
        if let ExprData::FunCall(f, _) = &e.content {
            if let Some(t) = syntax::constructor_type(f) {
                self.size(t.array_specifier.as_ref());
            }
        }
        walk_expr(self, e);
    }
}

fn run(ctx: &Ctx) -> Edits {
    let mut w = Walk {
        ctx,
        consts: HashMap::new(),
        edits: Edits::new(),
        seen: Vec::new(),
    };
    walk_unit(&mut w, &ctx.ast.unit);
    w.edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, assert_untouched, repro};
    use super::*;

    #[test]
    fn closes_local_const_sizes() {
        let out = assert_closes(&PASS, &repro("local_const_array_size"));
        assert!(out.contains("float w[3];"), "{out}");
        assert!(out.contains("vec2 pts[(N * 2)];"), "{out}");
        assert!(out.contains("float[3](1.0, 2.0, 3.0)"), "{out}");
        // The loop bound still reads the constant.
        assert!(out.contains("i < n;"), "{out}");
    }

    #[test]
    fn leaves_global_constants_and_non_constants() {
        assert_untouched(
            &PASS,
            "#version 450\nconst int K = 2;\nvoid main() { float a[K]; int m = 3; const int k = m; a[0] = float(k); }\n",
        );
    }

    #[test]
    fn sizes_constructors_in_conditions_and_switch_bodies() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() {\n    const int n = 2;\n    o = vec4(0.0);\n    if (float[n](1.0, 2.0)[1] > 1.5) { o.x = 1.0; }\n    switch (int(o.x)) { case 1: { float w[n]; w[0] = 1.0; o.y = w[0]; break; } default: break; }\n}\n",
        );
        assert!(out.contains("if (float[2](1.0, 2.0)[1] > 1.5)"), "{out}");
        assert!(out.contains("float w[2];"), "{out}");
    }
}
