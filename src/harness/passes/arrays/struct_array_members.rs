//! `struct_array_members`: a whole array moved into or out of a struct's array member goes
//! element by element. `p.v = corners(r);` becomes
//! `{ vec2 sdfn_arr[3] = corners(r); for (int sdfn_i = 0; sdfn_i < 3; sdfn_i++) p.v[sdfn_i] = sdfn_arr[sdfn_i]; }`,
//! and `vec2 w[3] = p.v;` becomes `vec2 w[3] = vec2[3](p.v[0], p.v[1], p.v[2]);`.
//!
//! naga lays every struct out as std140, where an array's stride is 16 bytes, so a struct's
//! `vec2 v[3]` and a function's `vec2 w[3]` are two different array types, and a store of one
//! into the other fails validation ("The type of [..] doesn't match the type stored in [..]").
//! The elements are the same type either way. The copy evaluates the value once (into a local
//! of the plain type) and the member's place once per element, so the member's place must be a
//! path without side effects (names, fields, constant or variable indices). A member read as a
//! whole is rebuilt from its elements the same way. Both rewrites take only whole statements
//! and initializers, where the value's use is certain.

use std::ops::Range;

use glsl_lang::ast::{self, ExprData, StatementData as S};

use crate::harness::passes::{tree, walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{Env, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "struct_array_members",
    family: Family::Arrays,
    gap: "a whole array stored into or read from a struct's array member",
    start: Start::Hooks(start),
};

/// Arrays longer than this are not rebuilt element by element in one expression.
const MAX_SPELLED: usize = 16;

/// Whether `e` names a place without side effects: evaluating it again reads the same place.
fn plain_path(e: &ast::Expr) -> bool {
    match &e.content {
        ExprData::Variable(_) => true,
        ExprData::Dot(base, _) => plain_path(base),
        ExprData::Bracket(base, idx) => {
            plain_path(base)
                && matches!(
                    idx.content,
                    ExprData::IntConst(_) | ExprData::UIntConst(_) | ExprData::Variable(_)
                )
        }
        _ => false,
    }
}

/// The element type and length of `e` when it is an array member of a struct.
fn member_array(e: &ast::Expr, env: &Env) -> Option<(Ty, usize)> {
    let ExprData::Dot(base, _) = &e.content else {
        return None;
    };
    if !matches!(env.type_of(base), Some(Ty::Struct(_))) {
        return None;
    }
    match env.type_of(e)? {
        Ty::Array(elem, Some(n)) if !matches!(*elem, Ty::Array(..)) => Some((*elem, n)),
        _ => None,
    }
}

fn spelled(t: &Ty) -> Option<String> {
    match t {
        Ty::Struct(s) if s != "?" => Some(s.clone()),
        t => t.glsl(),
    }
}

struct Find<'a> {
    ctx: &'a Ctx<'a>,
    edits: Edits,
    /// Expression statements (the expression's span, and the statement's through its `;`).
    statements: Vec<(Range<usize>, Range<usize>)>,
    /// Simple initializers of declarations.
    initializers: Vec<Range<usize>>,
    seen: Vec<Range<usize>>,
}

impl Find<'_> {
    /// `X` read as a whole, rebuilt from its elements.
    fn rebuild(&mut self, x: &ast::Expr, env: &Env) {
        let Some((elem, n)) = member_array(x, env) else {
            return;
        };
        let (Some(r), Some(elem)) = (span(x), spelled(&elem)) else {
            return;
        };
        if n > MAX_SPELLED || !plain_path(x) || !self.ctx.ast.editable(&r) || self.seen.contains(&r)
        {
            return;
        }
        self.seen.push(r.clone());
        let place = self.ctx.slice(&r);
        let items: Vec<String> = (0..n).map(|i| format!("{place}[{i}]")).collect();
        self.edits
            .replace(r, format!("{elem}[{n}]({})", items.join(", ")));
    }
}

impl Visit for Find<'_> {
    fn function(&mut self, f: &ast::FunctionDefinition, _env: &Env) {
        let text = self.ctx.text;
        let note = |s: &ast::Statement, out: &mut Vec<(Range<usize>, Range<usize>)>| {
            let S::Expression(es) = &s.content else {
                return;
            };
            let Some(r) = es.0.as_ref().and_then(span) else {
                return;
            };
            let rest = &text[r.end..];
            let gap = rest.len() - rest.trim_start().len();
            if rest[gap..].starts_with(';') {
                out.push((r.clone(), r.start..r.end + gap + 1));
            }
        };
        for s in &f.statement.statement_list {
            note(s, &mut self.statements);
            tree::for_each_list(s, &mut |list, _| {
                list.iter().for_each(|s| note(s, &mut self.statements))
            });
            let inits = &mut self.initializers;
            tree::for_each_list(s, &mut |list, _| {
                for s in list {
                    if let S::Declaration(d) = &s.content {
                        initializers_of(d, inits);
                    }
                }
            });
            if let S::Declaration(d) = &s.content {
                initializers_of(d, &mut self.initializers);
            }
        }
    }

    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        let Some(r) = span(e) else { return };
        if self.initializers.contains(&r) {
            self.rebuild(e, env);
            return;
        }
        let ExprData::Assignment(lhs, op, value) = &e.content else {
            return;
        };
        if op.content != ast::AssignmentOpData::Equal {
            return;
        }
        let into = member_array(lhs, env);
        let from = member_array(value, env);
        match (into, from) {
            // Member to member: the same (laid out) array type, which naga stores.
            (Some(_), Some(_)) | (None, None) => {}
            (None, Some(_)) => self.rebuild(value, env),
            (Some((elem, n)), None) => {
                let Some(stmt) = self
                    .statements
                    .iter()
                    .find(|(x, _)| *x == r)
                    .map(|(_, s)| s.clone())
                else {
                    return;
                };
                let (Some(lr), Some(vr), Some(elem)) = (span(lhs), span(value), spelled(&elem))
                else {
                    return;
                };
                let ast = &self.ctx.ast;
                if !plain_path(lhs)
                    || !ast.editable(&stmt)
                    || !ast.editable(&vr)
                    || self.seen.contains(&stmt)
                {
                    return;
                }
                self.seen.push(stmt.clone());
                let (tmp, i) = (self.ctx.fresh("sdfn_arr"), self.ctx.fresh("sdfn_i"));
                let place = self.ctx.slice(&lr);
                let value = self.ctx.slice(&vr);
                self.edits.replace(
                    stmt,
                    format!(
                        "{{ {elem} {tmp}[{n}] = {value}; for (int {i} = 0; {i} < {n}; {i}++) {place}[{i}] = {tmp}[{i}]; }}"
                    ),
                );
            }
        }
    }
}

fn initializers_of(d: &ast::Declaration, out: &mut Vec<Range<usize>>) {
    let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
        return;
    };
    let inits = std::iter::once(list.head.initializer.as_ref())
        .chain(list.tail.iter().map(|t| t.initializer.as_ref()));
    for init in inits.flatten() {
        if let ast::InitializerData::Simple(e) = &init.content {
            out.extend(span(e.as_ref()));
        }
    }
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    if !ctx.text.contains("struct") {
        return None;
    }
    let v = Find {
        ctx,
        edits: Edits::new(),
        statements: Vec::new(),
        initializers: Vec::new(),
        seen: Vec::new(),
    };
    walked(v, |v| v.edits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_struct_array_member_stores_and_reads() {
        let out = assert_closes(&PASS, &repro("struct_array_members"));
        assert!(
            out.contains("{ vec2 sdfn_arr[3] = corners(p.r); for (int sdfn_i = 0; sdfn_i < 3; sdfn_i++) p.v[sdfn_i] = sdfn_arr[sdfn_i]; }\n"),
            "{out}"
        );
        assert!(
            out.contains("vec2 w[3] = vec2[3](p.v[0], p.v[1], p.v[2]);"),
            "{out}"
        );
        assert!(
            out.contains("u = vec2[3](p.v[0], p.v[1], p.v[2]);"),
            "{out}"
        );
        // Member to member is one type already.
        assert!(out.contains("q.v = p.v;"), "{out}");
    }

    #[test]
    fn element_stores_and_plain_arrays_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nstruct P { float w[2]; };\nvoid main() { P p; float a[2]; a[0] = 1.0; a[1] = 2.0; float b[2] = a; p.w[0] = b[1]; }\n",
        );
    }
}
