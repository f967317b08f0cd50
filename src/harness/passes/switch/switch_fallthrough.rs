//! `switch_fallthrough`: a `case` whose statements fall through into the next case gets a copy
//! of the statements it falls into, up to the `break` (or other jump) that ends them:
//! `case 0: a(); case 1: b(); break;` becomes `case 0: a(); { b(); break; } case 1: b(); break;`.
//!
//! naga compiles fall-through to SPIR-V, but its WGSL back end can write it only for an empty
//! case ("fall-through switch case block"), and both outputs come from one module. Running
//! into the next case's statements is what fall-through does; the copy in braces runs the same
//! statements in the same order (a `break` inside the braces still leaves the switch), and its
//! own scope keeps a declaration in the copied code from clashing with the original. When the
//! run of statements reaches the end of the switch with no jump (`case 0: a(); case 1: b(); }`),
//! the copy ends in a `break;`: falling off the last case leaves the switch, as `break` does,
//! and without it the case would still fall through.

use glsl_lang::ast::{self, StatementData as S};

use crate::harness::passes::{tree, Ctx, Each, Family, Found, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "switch_fallthrough",
    family: Family::Switch,
    gap: "a non-empty `case` falling through, in WGSL output",
    start: Start::Each(Each::on(&["switch"]).statement(statement)),
};

/// The statements after each run of labels.
fn groups(body: &[ast::Statement]) -> Vec<&[ast::Statement]> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < body.len() {
        while i < body.len() && matches!(body[i].content, S::CaseLabel(_)) {
            i += 1;
        }
        let start = i;
        while i < body.len() && !matches!(body[i].content, S::CaseLabel(_)) {
            i += 1;
        }
        out.push(&body[start..i]);
    }
    out
}

fn ends_in_jump(stmts: &[ast::Statement]) -> bool {
    stmts.last().is_some_and(tree::naga_terminates)
}

fn switch(ctx: &Ctx, sw: &ast::SwitchStatement, edits: &mut Edits) {
    let groups = groups(&sw.body);
    for (g, stmts) in groups.iter().enumerate() {
        if stmts.is_empty() || ends_in_jump(stmts) || g + 1 == groups.len() {
            continue;
        }
        let Some(at) = stmts.last().and_then(span).map(|r| r.end) else {
            return;
        };
        let mut copy = Vec::new();
        let mut ended = false;
        for later in &groups[g + 1..] {
            let (Some(first), Some(last)) =
                (later.first().and_then(span), later.last().and_then(span))
            else {
                // An empty group falls on to the next.
                continue;
            };
            let r = first.start..last.end;
            if !ctx.ast.editable(&r) {
                return;
            }
            copy.push(ctx.slice(&r).to_string());
            if ends_in_jump(later) {
                ended = true;
                break;
            }
        }
        if copy.is_empty() || !ctx.ast.editable(&(at..at)) {
            continue;
        }
        if !ended {
            copy.push("break;".to_string());
        }
        edits.insert(at, format!(" {{ {} }}", copy.join(" ")));
    }
}

/// Each `switch` of the walk.
fn statement(f: &mut Found, s: &ast::Statement) {
    if let S::Switch(sw) = &s.content {
        switch(f.ctx, sw, &mut f.edits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_fall_through_for_wgsl() {
        let out = assert_closes(&PASS, &repro("switch_fallthrough"));
        assert!(
            out.contains("case 0: o.r = 1.0; { o.g = 1.0; o.a = 0.5; break; }"),
            "{out}"
        );
        assert!(
            out.contains("case 1: o.g = 1.0; { o.a = 0.5; break; }"),
            "{out}"
        );
        // Empty labels fall through as they are.
        assert!(out.contains("case 3: case 4: o.b = 1.0; break;"), "{out}");
    }

    /// The case fallen into is the last one and has no `break`: the copy gets one, or naga
    /// still marks the first case as falling through.
    #[test]
    fn a_run_into_an_unterminated_last_case_ends_in_a_break() {
        let out = assert_closes(&PASS, &repro("switch_fallthrough_last_case"));
        assert!(
            out.contains("case 0: o.r = 1.0; { o.g = 1.0; break; }"),
            "{out}"
        );
        assert!(out.contains("case 1: o.g = 1.0;\n"), "{out}");
    }

    #[test]
    fn terminated_cases_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { o = vec4(0.0); switch (int(gl_FragCoord.x) % 3) { case 0: case 1: o.r = 1.0; break; default: o.g = 1.0; } }\n",
        );
    }
}
