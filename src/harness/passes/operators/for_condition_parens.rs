//! `for_condition_parens`: a `for` condition that starts with a constructor call,
//! `for (int i = 0; float(i) < N; ++i)`, gets parentheses: `(float(i) < N)`.
//!
//! GLSL's grammar lets a `for` condition be a declaration (`for (;bool b = f();)`), and naga's
//! parser, seeing a type name first, commits to that reading ("Expected identifier, found
//! LeftParen"). A parenthesised expression cannot start a declaration, and parentheses around
//! a whole expression change nothing it computes.

use glsl_lang::ast;

use crate::harness::lex;
use crate::harness::passes::{Ctx, Each, Family, Found, Pass, Start};
use crate::harness::syntax::span;
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "for_condition_parens",
    family: Family::Operators,
    gap: "a `for` condition starting with a constructor (`float(i) < N`)",
    start: Start::Each(Each::on(&["for"]).statement(statement)),
};

/// Whether `word` names a built-in type (so `word(` is a constructor).
fn is_type_name(word: &str) -> bool {
    matches!(word, "float" | "int" | "uint" | "bool" | "double")
        || ["vec", "ivec", "uvec", "bvec", "dvec", "mat"]
            .iter()
            .any(|p| {
                word.strip_prefix(p).is_some_and(|rest| {
                    !rest.is_empty() && rest.bytes().all(|b| matches!(b, b'2'..=b'4' | b'x'))
                })
            })
}

/// Every `for` condition, in loops nested anywhere (switch bodies included).
fn statement(f: &mut Found, s: &ast::Statement) {
    if let ast::StatementData::Iteration(it) = &s.content {
        if let ast::IterationStatementData::For(_, rest, _) = &it.content {
            if let Some(ast::ConditionData::Expr(e)) = rest.condition.as_ref().map(|c| &c.content) {
                wrap(f.ctx, e, &mut f.edits);
            }
        }
    }
}

fn wrap(ctx: &Ctx, e: &ast::Expr, edits: &mut Edits) {
    let Some(r) = span(e) else { return };
    if !ctx.ast.editable(&r) {
        return;
    }
    // Already wrapped (the span of a parenthesised expression leaves the parentheses out).
    let before = ctx.text[..r.start].trim_end();
    if before
        .strip_suffix('(')
        .is_some_and(|b| b.trim_end().ends_with(';'))
    {
        return;
    }
    let text = ctx.slice(&r);
    let toks = lex::tokenize(text);
    let starts_with_constructor = matches!(toks.as_slice(), [t, open, ..]
        if t.start == 0 && is_type_name(t.text(text)) && open.is(text, "("));
    if starts_with_constructor {
        edits.insert(r.start, "(");
        edits.insert(r.end, ")");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_constructor_first_for_conditions() {
        let out = assert_closes(&PASS, &repro("for_condition_parens"));
        assert!(
            out.contains("for (int i = 0; (float(i) < N); ++i)"),
            "{out}"
        );
        assert!(
            out.contains("for (int j = 0; (vec2(j).x < 2.0 && j < 9); j++)"),
            "{out}"
        );
        assert!(is_type_name("mat3x2") && !is_type_name("vector") && !is_type_name("mat"));
    }

    #[test]
    fn other_conditions_are_untouched() {
        assert_untouched(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main() { o = vec4(0.0); for (int i = 0; i < int(4.0); ++i) o += vec4(0.1); }\n",
        );
    }
}
