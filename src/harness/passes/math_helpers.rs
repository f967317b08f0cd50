//! Shared by the passes that replace a builtin naga lacks with a helper function: find the
//! calls, rename them, and define only the overloads the calls need.

use std::collections::BTreeSet;
use std::ops::Range;

use glsl_lang::ast::{self, ExprData};

use super::Ctx;
use crate::harness::syntax::{self, span};
use crate::harness::types::{self, Env, Ty, Visit};
use crate::source::edit::Edits;

/// One call of a builtin.
#[derive(Clone)]
pub struct Call {
    /// The function name token.
    pub name: Range<usize>,
    /// Argument types, where known.
    pub args: Vec<Option<Ty>>,
    /// The call is spelled inside a `#define` (its types may differ per expansion).
    pub in_macro: bool,
}

/// Calls of the builtin `name` (none if the text defines a function of that name).
pub fn find_calls(ctx: &Ctx, name: &str) -> Vec<Call> {
    struct Find<'a> {
        name: &'a str,
        calls: Vec<Call>,
        ctx: &'a Ctx<'a>,
    }
    impl Visit for Find<'_> {
        fn expr(&mut self, e: &ast::Expr, env: &Env) {
            let ExprData::FunCall(f, args) = &e.content else {
                return;
            };
            if syntax::call_name(f) != Some(self.name) {
                return;
            }
            let Some(mut r) = span(f) else { return };
            if self.ctx.text.get(r.clone()) != Some(self.name) {
                // A call spelled in a macro body: rename it there.
                match self.ctx.ast.macro_token(self.ctx.text, &r, self.name) {
                    Some(body) => r = body,
                    None => return,
                }
            }
            self.calls.push(Call {
                in_macro: self.ctx.ast.in_macro(&r),
                name: r,
                args: args.iter().map(|a| env.type_of(a)).collect(),
            });
        }
    }
    if !ctx.is_builtin(name) {
        return Vec::new();
    }
    let mut v = Find {
        name,
        calls: Vec::new(),
        ctx,
    };
    types::walk(ctx.ast, &mut v);
    v.calls
}

/// Renames every call to `helper` (a macro body once, however often it expands).
pub fn rename(calls: &[Call], helper: &str, edits: &mut Edits) {
    let names: BTreeSet<(usize, usize)> =
        calls.iter().map(|c| (c.name.start, c.name.end)).collect();
    for (start, end) in names {
        edits.replace(start..end, helper);
    }
}

/// The overload keys the calls need; `all` when some call's types are unknown (or it sits in a
/// macro, where each expansion may differ).
pub fn needed<K: Ord + Clone>(
    calls: &[Call],
    key: impl Fn(&[Option<Ty>]) -> Option<K>,
    all: &[K],
) -> Vec<K> {
    let mut keys = BTreeSet::new();
    for c in calls {
        match key(&c.args) {
            Some(k) if !c.in_macro => {
                keys.insert(k);
            }
            _ => return all.to_vec(),
        }
    }
    keys.into_iter().collect()
}

/// `vecN` of floats, the argument shape of GLSL's float builtins.
pub fn float_size(t: &Option<Ty>) -> Option<u8> {
    match t {
        Some(Ty::Scalar(types::Scalar::Float)) => Some(1),
        Some(Ty::Vector(types::Scalar::Float, n)) => Some(*n),
        _ => None,
    }
}

pub fn float_type(n: u8) -> String {
    if n == 1 {
        "float".into()
    } else {
        format!("vec{n}")
    }
}

pub fn mat_type(cols: u8, rows: u8) -> String {
    if cols == rows {
        format!("mat{cols}")
    } else {
        format!("mat{cols}x{rows}")
    }
}
