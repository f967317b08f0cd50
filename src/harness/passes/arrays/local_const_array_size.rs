//! `local_const_array_size`: an array sized by a function-local `const int` gets the constant's
//! value written as its size, `const int n = 3; float w[n];` becoming `float w[3];`.
//!
//! GLSL allows any constant integral expression as an array size; naga looks array sizes up
//! among global constants only ("Unknown variable: n"). A constant whose initializer is made of
//! literals (possibly through macros) is substituted as written; one that reads other integer
//! constants, local or global (`const int m = N * 2 + 1;`), is substituted by its value, worked
//! out as GLSL's 32-bit integer arithmetic does. Either way the size means the same wherever
//! it is written. The `const` declaration itself stays for the code that reads it.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use glsl_lang::ast::{self, ArraySpecifierDimensionData as Dim, ExprData};

use crate::harness::passes::{tree, walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Visit};
use crate::parse::visit::{DeclKind, Declared};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "local_const_array_size",
    family: Family::Arrays,
    gap: "arrays sized by a function-local `const int`",
    start: Start::Hooks(start),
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
    /// The integer values of those local constants, and of the global ones.
    values: HashMap<String, i64>,
    globals: HashMap<String, i64>,
    /// Parameters and locals of the function so far: they hide globals of the same name.
    hidden: HashSet<String>,
    edits: Edits,
    seen: Vec<Range<usize>>,
}

impl Walk<'_> {
    /// The value of an integer constant expression over literals and known constants, in
    /// GLSL's 32-bit wrapping arithmetic; `None` for anything else (or a division by zero).
    fn eval(&self, e: &ast::Expr) -> Option<i64> {
        use ast::BinaryOpData as B;
        let v = match &e.content {
            ExprData::IntConst(i) => *i,
            ExprData::UIntConst(u) => *u as i32,
            ExprData::Variable(v) => {
                let name = v.0.as_str();
                let value = match self.values.get(name) {
                    Some(x) => *x,
                    None if !self.hidden.contains(name) => *self.globals.get(name)?,
                    None => return None,
                };
                i32::try_from(value).ok()?
            }
            ExprData::Unary(op, x) => {
                let x = i32::try_from(self.eval(x)?).ok()?;
                match op.content {
                    ast::UnaryOpData::Minus => x.wrapping_neg(),
                    ast::UnaryOpData::Add => x,
                    ast::UnaryOpData::Complement => !x,
                    _ => return None,
                }
            }
            ExprData::Binary(op, a, b) => {
                let a = i32::try_from(self.eval(a)?).ok()?;
                let b = i32::try_from(self.eval(b)?).ok()?;
                match op.content {
                    B::Add => a.wrapping_add(b),
                    B::Sub => a.wrapping_sub(b),
                    B::Mult => a.wrapping_mul(b),
                    B::Div => a.checked_div(b)?,
                    B::Mod => a.checked_rem(b)?,
                    B::LShift => a.checked_shl(u32::try_from(b).ok()?)?,
                    B::RShift => a.checked_shr(u32::try_from(b).ok()?)?,
                    B::And => a & b,
                    B::Or => a | b,
                    B::Xor => a ^ b,
                    _ => return None,
                }
            }
            _ => return None,
        };
        Some(i64::from(v))
    }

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
            let init = init.filter(|_| scalar && is_const_int(&head.ty));
            let number = init.and_then(|i| match &i.content {
                ast::InitializerData::Simple(e) => self.eval(e),
                ast::InitializerData::List(_) => None,
            });
            let text = init
                .and_then(|i| value(self.ctx, i))
                .or_else(|| number.map(|n| n.to_string()));
            let name = name.0.to_string();
            match (text, number) {
                (Some(t), n) => {
                    self.consts.insert(name.clone(), t);
                    match n {
                        Some(n) => self.values.insert(name.clone(), n),
                        None => self.values.remove(&name),
                    };
                }
                // Any other local of that name hides an earlier constant.
                (None, _) => {
                    self.consts.remove(&name);
                    self.values.remove(&name);
                }
            }
            self.hidden.insert(name);
        }
    }
}

/// Local declarations in order (each function starts with no constants), and array
/// constructors in every other expression of a function, conditions included.
impl Visit for Walk<'_> {
    fn external(&mut self, d: &ast::ExternalDeclaration, _env: &Env) {
        if let ast::ExternalDeclarationData::FunctionDefinition(_) = &d.content {
            self.consts.clear();
            self.values.clear();
            self.hidden.clear();
        }
    }

    fn declaration(&mut self, d: &ast::Declaration, kind: DeclKind, _env: &Env) {
        // naga reads global constants as array sizes itself; their values are kept for the
        // local constants set from them.
        if kind != DeclKind::Global {
            self.declaration(d);
            return;
        }
        let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
            return;
        };
        let head = &list.head;
        if !is_const_int(&head.ty) || head.array_specifier.is_some() || !list.tail.is_empty() {
            return;
        }
        let (Some(name), Some(init)) = (&head.name, &head.initializer) else {
            return;
        };
        if let ast::InitializerData::Simple(e) = &init.content {
            if let Some(v) = self.eval(e) {
                self.globals.insert(name.0.to_string(), v);
            }
        }
    }

    /// Parameters hide globals of the same name.
    fn declare(&mut self, d: &Declared<'_>, _env: &Env) {
        self.hidden.insert(d.name.0.to_string());
    }

    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        if env.function.is_none() {
            return;
        }
        if let ExprData::FunCall(f, _) = &e.content {
            if let Some(t) = syntax::constructor_type(f) {
                self.size(t.array_specifier.as_ref());
            }
        }
    }
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    if !ctx.text.contains("const") {
        return None;
    }
    walked(
        Walk {
            ctx,
            consts: HashMap::new(),
            values: HashMap::new(),
            globals: HashMap::new(),
            hidden: HashSet::new(),
            edits: Edits::new(),
            seen: Vec::new(),
        },
        |w| w.edits,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_local_const_sizes() {
        let out = assert_closes(&PASS, &repro("local_const_array_size"));
        assert!(out.contains("float w[3];"), "{out}");
        assert!(out.contains("vec2 pts[(N * 2)];"), "{out}");
        assert!(out.contains("float[3](1.0, 2.0, 3.0)"), "{out}");
        // The loop bound still reads the constant.
        assert!(out.contains("i < n;"), "{out}");
    }

    /// A local constant set from a global one is a constant expression too: its value is
    /// written as the size.
    #[test]
    fn sizes_from_constants_that_read_other_constants() {
        let out = assert_closes(&PASS, &repro("local_const_array_size_from_global"));
        assert!(out.contains("float w[7];"), "{out}");
        assert!(out.contains("vec2 q[8];"), "{out}");
        assert!(out.contains("i < m;"), "{out}");
        // A parameter or local hiding the global's name is not the global.
        assert_untouched(
            &PASS,
            "#version 450\nconst int N = 3;\nvoid f(int N) { const int m = N + 1; float a[m]; a[0] = 1.0; }\nvoid main() { int K = 2; const int k = K; f(k); }\n",
        );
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
