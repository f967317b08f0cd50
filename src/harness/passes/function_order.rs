//! `function_order`: when prototypes let a function call one defined later, the prototypes are
//! dropped and definitions are ordered callee first.
//!
//! naga adds functions to its module in order of first appearance, prototype or definition,
//! and the validator requires every callee to come before its caller ("... depends on \[1\] ...,
//! which has not been processed yet"). Moving a definition later in the text never hides
//! anything it refers to (everything it used is still declared before it), and once each
//! function follows its callees the prototypes have no work left. Not done across `#if` /
//! `#undef` lines, where moving code could change what the preprocessor keeps.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use glsl_lang::ast::{self, ExprData};

use super::{tree, Ctx, Pass};
use crate::harness::lex::{self, TokKind};
use crate::harness::syntax::{self, span};
use crate::source::edit::{Edit, Edits, Piece};

pub const PASS: Pass = Pass {
    name: "function_order",
    gap: "prototypes with forward calls (functions out of dependency order)",
    run,
};

struct Def {
    name: String,
    range: Range<usize>,
    callees: HashSet<String>,
}

enum Item {
    Def(usize),
    Proto(String, Range<usize>),
}

fn callees(f: &ast::FunctionDefinition, user: &HashSet<String>) -> HashSet<String> {
    let mut out = HashSet::new();
    for s in &f.statement.statement_list {
        tree::statement_any(s, &mut |e| {
            if let ExprData::FunCall(fi, _) = &e.content {
                if let Some(n) = syntax::call_name(fi).filter(|n| user.contains(*n)) {
                    out.insert(n.to_string());
                }
            }
            false
        });
    }
    // GLSL has no recursion, so a call to the function's own name is a call to another
    // overload of it: that one is a callee like any other.
    out
}

/// Extends a prototype's range over its `;` (and the line end after it).
fn with_semicolon(text: &str, r: Range<usize>) -> Range<usize> {
    let mut end = r.end;
    let rest = &text[end..];
    let trimmed = rest.trim_start_matches([' ', '\t']);
    if let Some(after) = trimmed.strip_prefix(';') {
        end += rest.len() - after.len();
    }
    if text[end..].starts_with('\n') {
        end += 1;
    }
    r.start..end
}

fn crosses_conditionals(text: &str, r: Range<usize>) -> bool {
    lex::tokenize(&text[r]).iter().any(|t| {
        t.kind == TokKind::Directive
            && matches!(
                lex::directive(text, t).keyword,
                "if" | "ifdef" | "ifndef" | "elif" | "else" | "endif" | "undef"
            )
    })
}

fn run(ctx: &Ctx) -> Edits {
    let mut defs: Vec<Def> = Vec::new();
    let mut items: Vec<Item> = Vec::new();
    let mut first_seen: HashMap<String, usize> = HashMap::new();
    for (i, d) in ctx.ast.unit.0.iter().enumerate() {
        let Some(r) = span(d) else { continue };
        match &d.content {
            ast::ExternalDeclarationData::FunctionDefinition(f) => {
                let name = f.prototype.name.0.to_string();
                first_seen.entry(name.clone()).or_insert(i);
                items.push(Item::Def(defs.len()));
                defs.push(Def {
                    name,
                    range: r,
                    callees: callees(f, &ctx.user_functions),
                });
            }
            ast::ExternalDeclarationData::Declaration(decl) => {
                if let ast::DeclarationData::FunctionPrototype(p) = &decl.content {
                    let name = p.name.0.to_string();
                    first_seen.entry(name.clone()).or_insert(i);
                    items.push(Item::Proto(name, r));
                }
            }
            ast::ExternalDeclarationData::Preprocessor(_) => {}
        }
    }
    let defined: HashSet<&str> = defs.iter().map(|d| d.name.as_str()).collect();
    let out_of_order = defs.iter().enumerate().any(|(k, d)| {
        d.callees.iter().any(|c| {
            if *c == d.name {
                // An overload calling one defined after it.
                defs[k + 1..].iter().any(|later| later.name == d.name)
            } else {
                defined.contains(c.as_str()) && first_seen[c] > first_seen[&d.name]
            }
        })
    });
    if !out_of_order {
        return Edits::new();
    }

    let mut edits = Edits::new();
    let mut emitted_defs: HashMap<&str, usize> = HashMap::new();
    let total: HashMap<&str, usize> = defs.iter().fold(HashMap::new(), |mut m, d| {
        *m.entry(d.name.as_str()).or_default() += 1;
        m
    });
    // Ready when every definition of each callee name is out, but for its own name (the other
    // overloads).
    let ready = |d: &Def, emitted: &HashMap<&str, usize>| {
        d.callees.iter().all(|c| {
            let own = usize::from(*c == d.name);
            !defined.contains(c.as_str())
                || emitted.get(c.as_str()).copied().unwrap_or(0) + own
                    == total.get(c.as_str()).copied().unwrap_or(0)
        })
    };
    let mut deferred: Vec<usize> = Vec::new();
    for item in &items {
        match item {
            Item::Proto(name, r) => {
                if defined.contains(name.as_str()) {
                    let r = with_semicolon(ctx.text, r.clone());
                    if !ctx.ast.editable(&r) {
                        return Edits::new();
                    }
                    edits.delete(r);
                }
            }
            Item::Def(k) => {
                let d = &defs[*k];
                if !ready(d, &emitted_defs) {
                    deferred.push(*k);
                    continue;
                }
                *emitted_defs.entry(d.name.as_str()).or_default() += 1;
                let at = d.range.end;
                // Everything deferred that this definition made ready goes right after it.
                while let Some(pos) = deferred
                    .iter()
                    .position(|&j| ready(&defs[j], &emitted_defs))
                {
                    let j = deferred.remove(pos);
                    let moved = &defs[j];
                    if crosses_conditionals(ctx.text, moved.range.end..at)
                        || !ctx.ast.editable(&moved.range)
                    {
                        return Edits::new();
                    }
                    edits.delete(moved.range.clone());
                    edits.push(Edit {
                        range: at..at,
                        pieces: vec![Piece::Text("\n".into()), Piece::Copy(moved.range.clone())],
                    });
                    *emitted_defs.entry(moved.name.as_str()).or_default() += 1;
                }
            }
        }
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_closes, assert_untouched, repro};
    use super::*;

    #[test]
    fn closes_proto_chain() {
        let out = assert_closes(&PASS, &repro("proto_chain"));
        let (a, b, c) = (
            out.find("float top(").unwrap(),
            out.find("float outer(float x) {").unwrap(),
            out.find("float inner(float x) {").unwrap(),
        );
        assert!(c < b && b < a, "{out}");
        assert!(!out.contains("float outer(float x);"), "{out}");
    }

    #[test]
    fn closes_proto_main() {
        let out = assert_closes(&PASS, &repro("proto_main"));
        assert!(out.find("float scene(vec2 q) {").unwrap() < out.find("void image(out").unwrap());
        assert!(out.find("void image(out").unwrap() < out.find("void main()").unwrap());
    }

    #[test]
    fn closes_overloaded_prototypes() {
        let out = assert_closes(&PASS, &repro("prototype_overloads"));
        let three = out.find("bool inside(vec2 p, float r, float s) {").unwrap();
        let two = out.find("bool inside(vec2 p, float r) {").unwrap();
        assert!(three < two, "{out}");
        assert!(!out.contains("float s);"), "{out}");
    }

    #[test]
    fn leaves_prototypes_naga_accepts() {
        assert_untouched(
            &PASS,
            "#version 450\nfloat B(float x);\nfloat A(float x){ return B(x); }\nfloat B(float x){ return x; }\nvoid main(){ float y = A(1.0); }\n",
        );
    }
}
