//! Which surface a heightfield function describes, read from how the pass uses it outside the
//! normal: `p.y - h(p.xz)` (in the SDF, or a march's `dist = pos.y - height`) says the ground
//! is at `y = h`, `p.y + h(p.xz)` says it is at `y = -h`.
//!
//! A heightfield normal's samples alone cannot tell the two apart: the normal of `y = h` has
//! horizontal components `-∂h`, that of `y = -h` has `+∂h`, and both are written by authors.
//! Where the pass states which one its function is, the sign of the differences can be judged.

use std::ops::Range;

use glsl_lang::ast::{self, BinaryOpData as B, ExprData as E};

use super::program::{range_of, Program};
use crate::glsl::swizzle;
use crate::parse::visit::{each_expr_in_statement, each_statement};

/// What a heightfield function returns, by the surface the pass builds from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The ground is at `up = h(...)`: `p.y - h(p.xz)` or `h(p.xz) - p.y`.
    Height,
    /// The ground is at `up = -h(...)`: `p.y + h(p.xz)`.
    Depth,
}

/// The surface every use of `callee` beside the coordinate `up` of the point it is sampled at
/// agrees on: `X.y - callee(..X..)`, `callee(..X..) - X.y` and `X.y + callee(..X..)`, directly, times a
/// positive constant, or through a float local assigned only from such a call
/// (`float height = terrain(pos.x, pos.z); dist = pos.y - height;`). `None` when no such use
/// is written or the uses disagree: then nothing is said about the sign. With the surface,
/// the range of the first use that says so.
pub fn surface_of(prog: &Program<'_>, callee: &str, up: usize) -> Option<(Surface, Range<usize>)> {
    // A function of the vertical too (`sea(p) = p.y - waves(p.xz)`) is a distance, whose
    // differences go the other way from a height's: what the pass does with it says nothing.
    if reads_vertical(prog, callee, up) {
        return None;
    }
    let mut found: Option<(Surface, Range<usize>)> = None;
    let mut conflict = false;
    for f in &prog.functions {
        let Some(def) = f.def else { continue };
        let locals = height_locals(def, callee);
        for st in &def.statement.statement_list {
            each_expr_in_statement(st, |e| {
                let E::Binary(op, a, b) = &e.content else {
                    return;
                };
                let add = match op.content {
                    B::Add => true,
                    B::Sub => false,
                    _ => return,
                };
                let sides = [(a, b), (b, a)];
                for (coord, other) in sides {
                    let Some(x) = coordinate_of(coord, up) else {
                        continue;
                    };
                    if !height_of(other, x, callee, &locals) {
                        continue;
                    }
                    let s = if add { Surface::Depth } else { Surface::Height };
                    match &found {
                        Some((f, _)) if *f != s => conflict = true,
                        Some(_) => {}
                        None => found = Some((s, range_of(e))),
                    }
                }
            });
        }
    }
    found.filter(|_| !conflict)
}

/// Whether some definition of `callee` reads the component `up` of a `vec3` parameter, or
/// uses such a parameter otherwise than by components without it (`p.xz`, `p.x`).
fn reads_vertical(prog: &Program<'_>, callee: &str, up: usize) -> bool {
    prog.functions.iter().filter(|f| f.name == callee).any(|f| {
        let Some(def) = f.def else { return false };
        f.params.iter().filter(|p| p.ty.is_vec3()).any(|p| {
            // Every read of the parameter, against its reads by horizontal components
            // only: a read that is not one of those may see the vertical.
            let (mut reads, mut horizontal) = (0, 0);
            let is_param =
                |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0 == p.name.as_str());
            for st in &def.statement.statement_list {
                each_expr_in_statement(st, |e| match &e.content {
                    E::Variable(_) if is_param(e) => reads += 1,
                    E::Dot(x, field)
                        if is_param(x)
                            && swizzle::indices(field.0.as_str(), 4)
                                .is_some_and(|ix| !ix.contains(&up)) =>
                    {
                        horizontal += 1;
                    }
                    _ => {}
                });
            }
            reads != horizontal
        })
    })
}

/// `X` of `X.y` (the component `up` in any of its spellings: `X.g`, `X.t`).
fn coordinate_of(e: &ast::Expr, up: usize) -> Option<&str> {
    let E::Dot(base, field) = &e.content else {
        return None;
    };
    let E::Variable(v) = &base.content else {
        return None;
    };
    (swizzle::component(field.0.as_str()) == Some(up)).then_some(v.0.as_str())
}

/// Whether `e` is a call of `callee` whose arguments read `x`, possibly times a positive
/// constant, or a local in `locals` that holds one.
fn height_of(e: &ast::Expr, x: &str, callee: &str, locals: &[(String, String)]) -> bool {
    match &e.content {
        E::FunCall(..) => call_reading(e, callee, x),
        E::Variable(v) => locals
            .iter()
            .any(|(name, of)| name == v.0.as_str() && of == x),
        E::Binary(op, a, b) if matches!(op.content, B::Mult) => {
            let positive = |k: &ast::Expr| matches!(&k.content, E::FloatConst(c) if *c > 0.0);
            (positive(a) && height_of(b, x, callee, locals))
                || (positive(b) && height_of(a, x, callee, locals))
        }
        _ => false,
    }
}

/// Whether `e` is `callee(...)` with some argument reading the variable `x`.
fn call_reading(e: &ast::Expr, callee: &str, x: &str) -> bool {
    let E::FunCall(id, args) = &e.content else {
        return false;
    };
    let ast::FunIdentifierData::Expr(name) = &id.content else {
        return false;
    };
    if !matches!(&name.content, E::Variable(v) if v.0.as_str() == callee) {
        return false;
    }
    args.iter().any(|a| {
        let mut reads = false;
        crate::parse::visit::each_expr(a, |s| {
            reads |= matches!(&s.content, E::Variable(v) if v.0.as_str() == x);
        });
        reads
    })
}

/// The float locals of `def` set only from calls of `callee`, each with the variable those
/// calls read: `(height, pos)` for `float height = terrain(pos.x, pos.z);`.
fn height_locals(def: &ast::FunctionDefinition, callee: &str) -> Vec<(String, String)> {
    // Per name: the variable its every assignment's call reads, or `None` once any assignment
    // is something else.
    let mut sets: Vec<(String, Option<String>)> = Vec::new();
    let mut note = |name: &str, value: Option<&ast::Expr>| {
        let read = value.and_then(|v| point_of_call(v, callee));
        match sets.iter_mut().find(|(n, _)| n == name) {
            Some((_, of)) => {
                if of.is_some() && *of != read {
                    *of = None;
                }
            }
            None => sets.push((name.to_string(), read)),
        }
    };
    each_statement(&def.statement.statement_list, |s| {
        if let ast::StatementData::Declaration(d) = &s.content {
            if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                fn init(i: &Option<ast::Initializer>) -> Option<&ast::Expr> {
                    match i.as_ref().map(|i| &i.content) {
                        Some(ast::InitializerData::Simple(e)) => Some(&**e),
                        _ => None,
                    }
                }
                if let Some(n) = &list.head.name {
                    note(n.0.as_str(), init(&list.head.initializer));
                }
                for t in &list.tail {
                    note(t.ident.ident.0.as_str(), init(&t.initializer));
                }
            }
        }
    });
    for st in &def.statement.statement_list {
        each_expr_in_statement(st, |e| match &e.content {
            E::Assignment(lhs, op, rhs) => {
                if let Some(name) = super::program::base_variable(lhs) {
                    let plain = matches!(op.content, ast::AssignmentOpData::Equal)
                        && matches!(&lhs.content, E::Variable(_));
                    note(name, plain.then_some(&**rhs));
                }
            }
            E::PostInc(x) | E::PostDec(x) => {
                if let Some(name) = super::program::base_variable(x) {
                    note(name, None);
                }
            }
            E::Unary(op, x)
                if matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec) =>
            {
                if let Some(name) = super::program::base_variable(x) {
                    note(name, None);
                }
            }
            _ => {}
        });
    }
    sets.into_iter()
        .filter_map(|(n, of)| of.map(|of| (n, of)))
        .collect()
}

/// The variable whose coordinates `callee(...)` is called with: the first one its first
/// argument reads (`pos` in `terrain(pos.x, pos.z)`, `p` in `h(p.xz * 0.5, iTime)`).
fn point_of_call(e: &ast::Expr, callee: &str) -> Option<String> {
    let E::FunCall(_, args) = &e.content else {
        return None;
    };
    let mut first: Option<String> = None;
    crate::parse::visit::each_expr(args.first()?, |s| {
        if let (None, E::Variable(v)) = (&first, &s.content) {
            first = Some(v.0.to_string());
        }
    });
    first.filter(|x| call_reading(e, callee, x))
}
