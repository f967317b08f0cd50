//! `implicit_return`: a non-void function whose end naga considers reachable gets a final
//! `return` of an unassigned local.
//!
//! naga ends every function whose last statement does not return with `return;`, which the
//! validator rejects for a function with a value ("The `return` expression None does not match
//! the declared return type"); `if (...) return a; else if (...) return b;` is enough to hit
//! it. In GLSL, flowing off the end of such a function yields an undefined value. Returning a
//! variable that was never assigned is that same undefined value, and every path that returned
//! before still does.

use glsl_lang::ast::{self, StatementData as S};

use crate::harness::passes::tree::naga_terminates;
use crate::harness::passes::{tree, Ctx, Family, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "implicit_return",
    family: Family::Functions,
    gap: "non-void function that may end without `return`",
    start: Start::Top(run),
};

/// Mirrors naga's `ensure_block_returns` on the statements naga keeps (those up to the first
/// jump): whether it would append a value-less `return`.
fn needs_return(list: &[ast::Statement]) -> bool {
    let kept = match list.iter().position(naga_terminates) {
        Some(k) => &list[..=k],
        None => list,
    };
    let Some(last) = kept.last() else {
        return true;
    };
    match &last.content {
        S::Jump(_) => false,
        S::Compound(c) => needs_return(&c.statement_list),
        S::Selection(sel) => match &sel.rest.content {
            ast::SelectionRestStatementData::Statement(_) => true,
            ast::SelectionRestStatementData::Else(a, b) => {
                needs_return(std::slice::from_ref(a)) || needs_return(std::slice::from_ref(b))
            }
        },
        S::Switch(sw) => {
            // naga adds an empty `default` when there is none, and that one falls off the end.
            let has_default = sw.body.iter().any(|s| {
                matches!(&s.content, S::CaseLabel(l) if matches!(l.content, ast::CaseLabelData::Def))
            });
            let cases: Vec<&[ast::Statement]> = sw
                .body
                .split(|s| matches!(s.content, S::CaseLabel(_)))
                .skip(1)
                .collect();
            !has_default
                || cases.iter().enumerate().any(|(i, case)| {
                    match case.iter().find(|s| naga_terminates(s)) {
                        // A `break` leaves the switch, and then the function's end is reached.
                        Some(t) => matches!(&t.content, S::Jump(j)
                            if j.content == ast::JumpStatementData::Break),
                        // Falling through to the next case is fine, off the last one is not.
                        None => i + 1 == cases.len(),
                    }
                })
        }
        _ => true,
    }
}

fn run(ctx: &Ctx) -> Edits {
    let mut edits = Edits::new();
    for f in tree::functions(&ctx.ast.unit) {
        let ret = &f.prototype.ty;
        if matches!(ret.ty.ty.content, ast::TypeSpecifierNonArrayData::Void) {
            continue;
        }
        if !needs_return(&f.statement.statement_list) {
            continue;
        }
        let (Some(body), Some(ty)) = (span(&f.statement), span(&ret.ty)) else {
            continue;
        };
        let close = body.end.saturating_sub(1);
        if !ctx.ast.editable(&body) || ctx.text.get(close..body.end) != Some("}") {
            continue;
        }
        let name = ctx.fresh("sdfn_undefined");
        edits.insert(
            close,
            format!(
                "{{ {} {name}; return {name}; }} /* sdf-normals: GLSL's undefined result */ ",
                ctx.slice(&ty)
            ),
        );
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_missing_return() {
        let out = assert_closes(&PASS, &repro("missing_return"));
        assert!(
            out.contains("{ float sdfn_undefined; return sdfn_undefined; }"),
            "{out}"
        );
    }

    #[test]
    fn loops_and_complete_functions() {
        assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nstruct H { float d; };\nH pick(int i){ for (int k = 0; k < 4; k++) { if (k == i) { H h; h.d = 1.0; return h; } } }\nvoid main(){ o = vec4(pick(int(gl_FragCoord.x)).d); }\n",
        );
        assert_untouched(
            &PASS,
            "#version 450\nfloat a(int i){ if (i == 0) return 1.0; else return 2.0; }\nfloat b(){ { return 1.0; } }\nvoid c(){ }\nvoid main(){ }\n",
        );
    }
}
