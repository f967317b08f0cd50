//! `switch_empty_tail`: a last `case`/`default` label followed by nothing but empty statements,
//! `default: ;`, gets a `break;`.
//!
//! naga requires statements after the last label ("last case/default label must be followed
//! by statements") and does not count `;`. A `break` at the very end of a switch leaves it
//! exactly where falling off the end would.

use glsl_lang::ast;

use crate::harness::passes::{Ctx, Each, Family, Found, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "switch_empty_tail",
    family: Family::Switch,
    gap: "empty last `case`/`default` in a switch",
    start: Start::Each(Each::on(&["switch"]).statement(statement)),
};

fn is_empty(s: &ast::Statement) -> bool {
    matches!(&s.content, ast::StatementData::Expression(e) if e.0.is_none())
}

fn switch(ctx: &Ctx, sw: &ast::SwitchStatement, edits: &mut Edits) {
    let Some(last_label) = sw
        .body
        .iter()
        .rposition(|s| matches!(s.content, ast::StatementData::CaseLabel(_)))
    else {
        return;
    };
    let rest = &sw.body[last_label + 1..];
    if !rest.iter().all(is_empty) {
        return;
    }
    match rest.first() {
        Some(empty) => {
            if let Some(r) = span(empty).filter(|r| ctx.ast.editable(r) && ctx.slice(r) == ";") {
                edits.replace(r, "break;");
            }
        }
        None => {
            let Some(label) = span(&sw.body[last_label]) else {
                return;
            };
            // The label's span may stop before its colon.
            let Some(colon) = ctx.text[label.start..].find(':') else {
                return;
            };
            let at = label.start + colon + 1;
            if ctx.ast.editable(&(label.start..at)) {
                edits.insert(at, " break;");
            }
        }
    }
}

/// Each `switch` of the walk.
fn statement(f: &mut Found, s: &ast::Statement) {
    if let ast::StatementData::Switch(sw) = &s.content {
        switch(f.ctx, sw, &mut f.edits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_switch_empty_default() {
        let out = assert_closes(&PASS, &repro("switch_empty_default"));
        assert!(out.contains("default: break; }"), "{out}");
    }

    #[test]
    fn leaves_switches_with_statements() {
        assert_untouched(
            &PASS,
            "#version 450\nvoid main(){ int i = 1; float c; switch (i) { case 0: c = 1.0; break; default: c = 2.0; } }\n",
        );
    }
}
