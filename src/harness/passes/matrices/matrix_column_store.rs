//! `matrix_column_store`: an assignment to a swizzle of a matrix column, `m[2].yz = v;` (or
//! `+=` and the other compound forms), stores the whole column instead:
//! `m[2] = sdfn_set_yz(m[2], v);`.
//!
//! naga's front end cannot take a swizzle of a matrix column as an l-value ("Can't lookup
//! field on this type \"yz\""); it can read and store whole columns. The helper returns the
//! column with the swizzle assigned (`c.yz = v; return c;`), which is what the statement
//! leaves in the matrix. Only expression statements are rewritten (the value of the
//! assignment is not used), and only when the column index has no side effects (it is read
//! twice). The same swizzle passed to an `inout` parameter is `component_out_args`' work.

use std::collections::BTreeMap;

use glsl_lang::ast::{self, ExprData, StatementData as S};

use crate::harness::passes::{tree, walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::span;
use crate::harness::types::{self, Env, Ty, Visit};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "matrix_column_store",
    family: Family::Matrices,
    gap: "assignment to a swizzle of a matrix column (`m[2].yz = v`)",
    start: Start::Hooks(start),
};

fn op_text(op: &ast::AssignmentOpData) -> Option<&'static str> {
    use ast::AssignmentOpData as A;
    Some(match op {
        A::Equal => "=",
        A::Mult => "*=",
        A::Div => "/=",
        A::Add => "+=",
        A::Sub => "-=",
        _ => return None,
    })
}

/// Whether reading `e` twice is the same as reading it once.
fn pure(e: &ast::Expr) -> bool {
    !tree::expr_any(e, &mut |x| {
        matches!(
            &x.content,
            ExprData::FunCall(..)
                | ExprData::Assignment(..)
                | ExprData::PostInc(_)
                | ExprData::PostDec(_)
                | ExprData::Comma(..)
        ) || matches!(&x.content, ExprData::Unary(op, _)
            if matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec))
    })
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    // A column swizzle is spelled `m[i].sw`: without `].` (in code or a macro) there is none.
    if !ctx.text.contains("].") {
        return None;
    }
    struct Find<'a> {
        ctx: &'a Ctx<'a>,
        edits: Edits,
        /// Helper name by (rows, swizzle, operator, value type).
        helpers: BTreeMap<(u8, String, &'static str, String), String>,
        /// Expression-statement spans: only those assignments are rewritten.
        statements: Vec<std::ops::Range<usize>>,
    }
    impl Visit for Find<'_> {
        fn function(&mut self, f: &ast::FunctionDefinition, _env: &Env) {
            fn note(s: &ast::Statement, out: &mut Vec<std::ops::Range<usize>>) {
                if let S::Expression(es) = &s.content {
                    out.extend(es.0.as_ref().and_then(span));
                }
            }
            for s in &f.statement.statement_list {
                note(s, &mut self.statements);
                tree::for_each_list(s, &mut |list, _| {
                    list.iter().for_each(|s| note(s, &mut self.statements))
                });
            }
        }
        fn expr(&mut self, e: &ast::Expr, env: &Env) {
            let ExprData::Assignment(lhs, op, value) = &e.content else {
                return;
            };
            let Some(whole) = span(e).filter(|r| self.statements.contains(r)) else {
                return;
            };
            let ExprData::Dot(col, sw) = &lhs.content else {
                return;
            };
            let ExprData::Bracket(m, idx) = &col.content else {
                return;
            };
            let Some(Ty::Matrix(_, rows)) = env.type_of(m) else {
                return;
            };
            // A two-row matrix in a struct becomes vector members (`struct_matrix_columns`),
            // and its columns plain vectors.
            if rows == 2 {
                if let ExprData::Dot(base, _) = &m.content {
                    if matches!(env.type_of(base), Some(Ty::Struct(_))) {
                        return;
                    }
                }
            }
            let sw = sw.0.as_str();
            let Some(op) = op_text(&op.content) else {
                return;
            };
            let Some(vt) = env.type_of(value).and_then(|t| t.glsl()) else {
                return;
            };
            if !types::is_swizzle(sw) || !pure(m) || !pure(idx) {
                return;
            }
            let (Some(cr), Some(vr)) = (span(col.as_ref()), span(value.as_ref())) else {
                return;
            };
            if !self.ctx.ast.editable(&whole)
                || !self.ctx.ast.editable(&cr)
                || !self.ctx.ast.editable(&vr)
            {
                return;
            }
            let key = (rows, sw.to_string(), op, vt);
            let helper = match self.helpers.get(&key) {
                Some(h) => h.clone(),
                None => {
                    let h = self.ctx.fresh(&format!("sdfn_set_{sw}"));
                    self.helpers.insert(key, h.clone());
                    h
                }
            };
            let column = self.ctx.slice(&cr);
            let value = self.ctx.slice(&vr);
            self.edits
                .replace(whole, format!("{column} = {helper}({column}, {value})"));
        }
    }
    let v = Find {
        ctx,
        edits: Edits::new(),
        helpers: BTreeMap::new(),
        statements: Vec::new(),
    };
    walked(v, |mut v| {
        if v.helpers.is_empty() {
            return v.edits;
        }
        let mut defs =
            String::from("// sdf-normals: naga cannot assign to a swizzle of a matrix column\n");
        for ((rows, sw, op, vt), name) in &v.helpers {
            defs.push_str(&format!(
                "vec{rows} {name}(vec{rows} c, {vt} v) {{ c.{sw} {op} v; return c; }}\n"
            ));
        }
        v.edits.insert(v.ctx.helpers_at, defs);
        v.edits
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_column_swizzle_stores() {
        // The fixture also passes a column swizzle to `inout` (component_out_args); alone,
        // this pass closes the assignments.
        let src = repro("matrix_column_store").replace("spin(frame[2].yz, gl_FragCoord.y);", "");
        let out = assert_closes(&PASS, &src);
        assert!(
            out.contains("m[2] = sdfn_set_yz(m[2], vec2(gl_FragCoord.x));"),
            "{out}"
        );
        assert!(out.contains("m[1] = sdfn_set_x(m[1], 0.5);"), "{out}");
        assert!(
            out.contains("vec3 sdfn_set_yz(vec3 c, vec2 v) { c.yz = v; return c; }"),
            "{out}"
        );
        assert!(
            out.contains("vec3 sdfn_set_x(vec3 c, float v) { c.x += v; return c; }"),
            "{out}"
        );
    }

    #[test]
    fn whole_columns_and_vectors_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { mat3 m = mat3(1.0); vec3 v = vec3(0.0); m[2] = vec3(1.0); v.yz = vec2(2.0); o = vec4(m[2] + v, 1.0); }\n",
        );
    }
}
