//! `unreachable_calls`: removes statements after a `return` (or `break`, `continue`,
//! `discard`) in the same block when they call a user function.
//!
//! naga drops the statements after such a jump but keeps the call's result expression, which
//! the validator then finds unused ("Expression not visited by the appropriate statement").
//! The removed statements can never run, so removing them changes nothing; dead code without
//! user calls compiles and is left as written.

use glsl_lang::ast::{self, ExprData, StatementData as S};

use crate::harness::passes::tree::{self, naga_terminates};
use crate::harness::passes::{Ctx, Each, Family, Found, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::template::blank_like;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "unreachable_calls",
    family: Family::Functions,
    gap: "user function calls after `return` (\"Expression not visited\")",
    // Dead code only follows a jump.
    start: Start::Each(
        Each::on(&["return", "break", "continue", "discard"])
            .statement(statement)
            .function(function),
    ),
};

fn calls_user(ctx: &Ctx, s: &ast::Statement) -> bool {
    tree::statement_any(s, &mut |e| match &e.content {
        ExprData::FunCall(f, _) => syntax::call_name(f).is_some_and(|n| !ctx.is_builtin(n)),
        _ => false,
    })
}

/// The dead statements of one run of a list (a whole block, or one case of a switch).
fn dead_after_jump(run: &[ast::Statement]) -> &[ast::Statement] {
    match run.iter().position(naga_terminates) {
        Some(k) => &run[k + 1..],
        None => &[],
    }
}

fn list(ctx: &Ctx, stmts: &[ast::Statement], is_switch: bool, edits: &mut Edits) {
    let runs: Vec<&[ast::Statement]> = if is_switch {
        stmts
            .split(|s| matches!(s.content, S::CaseLabel(_)))
            .collect()
    } else {
        vec![stmts]
    };
    for run in runs {
        let dead = dead_after_jump(run);
        if dead.is_empty() || !dead.iter().any(|s| calls_user(ctx, s)) {
            continue;
        }
        // In a switch, a declaration may be used by a later case: leave those alone.
        if is_switch && dead.iter().any(|s| matches!(s.content, S::Declaration(_))) {
            continue;
        }
        let (Some(first), Some(last)) = (span(&dead[0]), span(&dead[dead.len() - 1])) else {
            continue;
        };
        let r = first.start..last.end;
        if ctx.ast.editable(&r) && !ctx.ast.in_macro(&r) {
            // The same number of lines, so the rest of the function keeps its line numbers in
            // `--harness` output.
            edits.replace(
                r.clone(),
                format!(
                    "/* sdf-normals: unreachable code removed */{}",
                    blank_like(ctx.slice(&r)).trim_start_matches(' ')
                ),
            );
        }
    }
}

// Each statement list of the walk: function bodies, blocks, switch bodies.

fn function(f: &mut Found, d: &ast::FunctionDefinition) {
    list(f.ctx, &d.statement.statement_list, false, &mut f.edits);
}

fn statement(f: &mut Found, s: &ast::Statement) {
    match &s.content {
        S::Compound(c) => list(f.ctx, &c.statement_list, false, &mut f.edits),
        S::Switch(sw) => list(f.ctx, &sw.body, true, &mut f.edits),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_deadcall() {
        let out = assert_closes(&PASS, &repro("deadcall"));
        assert!(
            out.contains("return 0.5; /* sdf-normals: unreachable code removed */ }"),
            "{out}"
        );
        assert!(!out.contains("shade(x); return y;"), "{out}");
    }

    #[test]
    fn nested_blocks_and_untouched_dead_code() {
        assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvec3 rgb(vec3 d){ return d*0.5; }\nvec3 sky(vec3 d){ if (d.x > 0.0) { return vec3(0.7); d = rgb(d); } return d; }\nvoid main(){ o = vec4(sky(vec3(1.0)), 1.0); }\n",
        );
        assert_untouched(
            &PASS,
            "#version 450\nfloat f(float d){ return 0.7; float c = sin(d); return c; }\nvoid main(){ float x = f(1.0); }\n",
        );
    }
}
