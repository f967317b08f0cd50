//! `function_order`: when prototypes let a function call one defined later, the prototypes are
//! dropped and definitions are ordered callee first.
//!
//! naga adds functions to its module in order of first appearance, prototype or definition,
//! and the validator requires every callee to come before its caller ("... depends on \[1\] ...,
//! which has not been processed yet"). Moving a definition later in the text never hides
//! anything it refers to (everything it used is still declared before it), and once each
//! function follows its callees the prototypes have no work left.
//!
//! Moving text past directives is safe when the preprocessor treats it the same at its new
//! place (`why_not_movable`): the conditionals it crosses open and close between the two
//! places (an `#if` inside a function body, or a whole top-level `#if ... #endif` block), and no
//! `#define` or `#undef` it crosses names a word of the moved text. Otherwise the pass leaves
//! the order alone and says why (see [`crate::harness::passes::Ctx::decline`]); naga's ordering error stands.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use glsl_lang::ast::{self, ExprData};

use crate::harness::lex::{self, TokKind};
use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Visit};
use crate::source::edit::{Edit, Edits, Piece};

pub const PASS: Pass = Pass {
    name: "function_order",
    family: Family::Functions,
    gap: "prototypes with forward calls (functions out of dependency order)",
    start: Start::Hooks(start),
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

/// The user functions each definition calls, collected in the round's walk (definitions in
/// the order of the text). GLSL has no recursion, so a call to the function's own name is a
/// call to another overload of it: that one is a callee like any other.
struct Callees<'a> {
    ctx: &'a Ctx<'a>,
    of: Vec<HashSet<String>>,
}

impl Visit for Callees<'_> {
    fn function(&mut self, _f: &ast::FunctionDefinition, _env: &Env) {
        self.of.push(HashSet::new());
    }

    fn expr(&mut self, e: &ast::Expr, env: &Env) {
        if env.function.is_none() {
            return;
        }
        if let ExprData::FunCall(fi, _) = &e.content {
            if let Some(n) = syntax::call_name(fi).filter(|n| self.ctx.user_functions.contains(*n))
            {
                if let Some(current) = self.of.last_mut() {
                    current.insert(n.to_string());
                }
            }
        }
    }
}

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    walked(
        Callees {
            ctx,
            of: Vec::new(),
        },
        |c| order(c.ctx, c.of),
    )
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

/// Why moving the definition `moved` to offset `at` (after it) could change what the
/// preprocessor makes of it, in the user's terms, with the offset of the directive in the way;
/// `None` when it cannot.
///
/// The text crossed, `moved.end..at`, must hold its conditionals whole: an `#endif`, `#else` or
/// `#elif` of a block opened before `moved` would leave the definition inside a different
/// branch, and an `#if` left open would put it inside a new one. A `#define` or `#undef` crossed
/// changes the moved text only where it names a word of it. The moved text itself must hold
/// its own conditionals whole, or only part of a branch would move.
pub(crate) fn why_not_movable(
    text: &str,
    moved: Range<usize>,
    at: usize,
) -> Option<(String, usize)> {
    if let Some(why) = unbalanced(text, moved.clone()) {
        return Some(why);
    }
    let words = words(&text[moved.clone()]);
    let crossed = moved.end..at;
    let slice = &text[crossed.clone()];
    let mut open: Vec<usize> = Vec::new();
    for t in lex::tokenize(slice) {
        if t.kind != TokKind::Directive {
            continue;
        }
        // The keyword is read from the slice the tokens index (it was once read from the
        // whole text at the slice's offsets, which made the guard depend on byte offsets).
        let d = lex::directive(slice, &t);
        let here = crossed.start + t.start;
        match d.keyword {
            "if" | "ifdef" | "ifndef" => open.push(here),
            "elif" | "else" if open.is_empty() => {
                return Some((
                    format!(
                        "it would cross this `#{}`, which ends the branch the definition is in",
                        d.keyword
                    ),
                    here,
                ))
            }
            "endif" if open.pop().is_none() => {
                return Some((
                    "it would cross this `#endif`, which closes the block the definition is in"
                        .to_string(),
                    here,
                ))
            }
            "define" | "undef" => {
                let name = d
                    .rest
                    .split(|c: char| !is_word_char(c))
                    .find(|w| !w.is_empty());
                if let Some(name) = name.filter(|n| words.contains(*n)) {
                    return Some((
                        format!(
                            "it would cross this `#{} {name}`, and the definition uses `{name}`",
                            d.keyword
                        ),
                        here,
                    ));
                }
            }
            _ => {}
        }
    }
    open.first().map(|&here| {
        (
            "its new place would be inside the block of this `#if`, and its old place is not"
                .to_string(),
            here,
        )
    })
}

/// Why `r` (a definition) does not hold its conditionals whole, if it does not.
fn unbalanced(text: &str, r: Range<usize>) -> Option<(String, usize)> {
    let slice = &text[r.clone()];
    let mut open: Vec<usize> = Vec::new();
    for t in lex::tokenize(slice) {
        if t.kind != TokKind::Directive {
            continue;
        }
        let d = lex::directive(slice, &t);
        let here = r.start + t.start;
        match d.keyword {
            "if" | "ifdef" | "ifndef" => open.push(here),
            "elif" | "else" | "endif" if open.is_empty() => {
                return Some((
                    format!(
                        "the definition spans this `#{}` of a block around it",
                        d.keyword
                    ),
                    here,
                ))
            }
            "endif" => {
                open.pop();
            }
            _ => {}
        }
    }
    open.first().map(|&here| {
        (
            "the definition holds this `#if` and not its `#endif`".to_string(),
            here,
        )
    })
}

fn is_word_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every identifier-like word of `text`, directives and comments included (a superset is
/// what the guard needs).
fn words(text: &str) -> HashSet<&str> {
    text.split(|c: char| !is_word_char(c))
        .filter(|w| w.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_'))
        .collect()
}

fn order(ctx: &Ctx, callees: Vec<HashSet<String>>) -> Edits {
    let mut callees = callees.into_iter();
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
                    callees: callees.next().unwrap_or_default(),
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
                    if !ctx.ast.editable(&moved.range) {
                        return Edits::new();
                    }
                    if let Some((why, here)) = why_not_movable(ctx.text, moved.range.clone(), at) {
                        ctx.decline(
                            PASS.name,
                            here..here,
                            format!(
                                "`{}` calls a function defined after it, and is not moved below `{}`: {why}",
                                moved.name, d.name
                            ),
                        );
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
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};
    use crate::harness::passes::Frame;
    use crate::parse::Dialect;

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

    /// An `#if` wholly inside a function body is no reason to refuse, wherever it sits: the
    /// old guard's verdict on this file depended on the length of a comment.
    #[test]
    fn moves_definitions_past_an_if_inside_a_body_at_any_offset() {
        let base = repro("proto_across_body_if");
        for pad in 0..40 {
            let src = base.replace("// pixel in 64px tile", &format!("// {}", "y".repeat(pad)));
            let out = assert_closes(&PASS, &src);
            let (ridge, glow, main) = (
                out.find("float ridge(vec2 p) {").unwrap(),
                out.find("float glow(vec2 p) {").unwrap(),
                out.find("void main() {").unwrap(),
            );
            assert!(ridge < glow && glow < main, "pad {pad}:\n{out}");
            assert!(out.contains("#if 0\n    p *= 2.0;\n#endif"), "{out}");
        }
    }

    #[test]
    fn the_guard_reads_whole_blocks_and_the_macros_the_moved_text_uses() {
        let f = "float f() { return g(); }\n";
        let check = |between: &str| {
            let text = format!("{f}{between}float g() {{ return 1.0; }}\n");
            why_not_movable(&text, 0..f.len() - 1, text.len()).map(|(why, at)| {
                assert!(text[at..].starts_with('#'), "{why} at {at}");
                why
            })
        };
        // A top-level block wholly crossed, a body holding one, an unrelated macro.
        assert_eq!(
            check("#if A\nfloat h = 1.0;\n#else\nfloat h = 2.0;\n#endif\n"),
            None
        );
        assert_eq!(check("void k() {\n#ifdef B\n  return;\n#endif\n}\n"), None);
        assert_eq!(check("#define SCALE 2.0\n"), None);
        let why = |between: &str| check(between).unwrap_or_else(|| panic!("{between}"));
        assert!(why("#else\n").contains("`#else`"));
        assert!(why("#endif\n").contains("`#endif`"));
        assert!(why("#if A\n").contains("`#if`"));
        assert!(why("#define g h\n").contains("uses `g`"));
        assert!(why("#undef g\n").contains("`#undef g`"));
    }

    #[test]
    fn a_definition_that_cannot_move_says_why() {
        let src = "#version 450\nlayout(location=0) out vec4 o;\nfloat a(float x);\nvoid main() { o = vec4(a(1.0)); }\n#ifdef FAST\nfloat a(float x) { return b(x); }\n#else\nfloat a(float x) { return b(x) * 2.0; }\n#endif\nfloat b(float x) { return x; }\n";
        let ast = Frame::alone(Dialect::Vulkan).parse(src).unwrap();
        let ctx = Ctx::new(src, &ast);
        assert!(crate::harness::passes::run_round(&[&PASS], &ctx)[0]
            .as_ref()
            .unwrap()
            .is_empty());
        let declined = ctx.declined.take();
        let [(pass, at, message)] = declined.as_slice() else {
            panic!("{declined:?}")
        };
        assert_eq!(*pass, "function_order");
        assert!(src[at.clone().start..].starts_with("#endif"), "{at:?}");
        assert!(
            message.contains("`a` calls a function defined after it"),
            "{message}"
        );
        assert!(message.contains("`#endif`"), "{message}");
    }

    #[test]
    fn leaves_prototypes_naga_accepts() {
        assert_untouched(
            &PASS,
            "#version 450\nfloat B(float x);\nfloat A(float x){ return B(x); }\nfloat B(float x){ return x; }\nvoid main(){ float y = A(1.0); }\n",
        );
    }
}
