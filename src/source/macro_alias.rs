//! The `macro_alias` repair: an object-like macro whose whole body names a function-like one
//! (`#define SQ(x) ((x)*(x))` then `#define SQR SQ`), used only as a call (`SQR(u.x)`), becomes
//! function-like itself: `#define SQR(x) SQ(x)`.
//!
//! The C preprocessor, and GLSL's, replaces `SQR` by `SQ` and then reads the `(u.x)` that
//! follows as `SQ`'s arguments. glsl-lang's preprocessor stops at the end of `SQR`'s
//! replacement instead ("end of input in macro SQ"). The function-like alias expands to the
//! same text. Only generated text is inserted (the parameter lists), so every byte of the
//! user's file keeps its place.

use std::collections::{HashMap, HashSet};

use super::lex::{self, TokKind};
use super::token_edit::TokenEdit;

/// The repair's edits.
pub fn edits(src: &str) -> Vec<TokenEdit> {
    if !src.contains("define") {
        return Vec::new();
    }
    let toks = lex::tokenize(src);
    // Function-like macros by name, with their parameters; object-like ones whose body is one
    // name: (name end, body name end, body name).
    let mut functions: HashMap<&str, Vec<&str>> = HashMap::new();
    let mut aliases: Vec<(usize, usize, &str, &str)> = Vec::new();
    let mut count: HashMap<&str, usize> = HashMap::new();
    for t in toks.iter().filter(|t| t.kind == TokKind::Directive) {
        let Some(d) = lex::parse_define(src, t) else {
            continue;
        };
        *count.entry(d.name).or_default() += 1;
        match d.params {
            Some(p) => {
                functions.insert(d.name, p);
            }
            None => {
                let body = &src[d.body.clone()];
                let inner = lex::tokenize(body);
                if let [one] = inner.as_slice() {
                    if one.kind == TokKind::Ident {
                        let end = d.body.start + one.end;
                        aliases.push((d.name_range.end, end, d.name, one.text(body)));
                    }
                }
            }
        }
    }
    let target = |alias: &str| -> Option<&Vec<&str>> {
        // Follow a chain of aliases (`#define A B`, `#define B SQ`) to the function-like one.
        let mut name = alias;
        let mut seen = HashSet::new();
        loop {
            if !seen.insert(name) || count.get(name) != Some(&1) {
                return None;
            }
            if let Some(p) = functions.get(name) {
                return Some(p);
            }
            name = aliases.iter().find(|a| a.2 == name)?.3;
        }
    };
    let mut out = Vec::new();
    for &(name_end, body_end, name, body) in &aliases {
        let Some(params) = target(body) else { continue };
        // Used as anything but a call, the alias must stay object-like.
        let only_calls = every_use_is_a_call(src, &toks, name);
        if !only_calls || count.get(name) != Some(&1) {
            continue;
        }
        let list = format!("({})", params.join(", "));
        out.push(TokenEdit {
            range: name_end..name_end,
            text: list.clone(),
            fresh_name: false,
        });
        out.push(TokenEdit {
            range: body_end..body_end,
            text: list,
            fresh_name: false,
        });
    }
    out.sort_by_key(|e| e.range.start);
    out
}

/// Whether every use of `name`, in the code and in other macros' bodies, is followed by `(`.
fn every_use_is_a_call(src: &str, toks: &[lex::Tok], name: &str) -> bool {
    let calls = |src: &str, toks: &[lex::Tok]| {
        toks.iter().enumerate().all(|(i, t)| {
            t.kind != TokKind::Ident
                || !t.is(src, name)
                || toks.get(i + 1).is_some_and(|n| n.is(src, "("))
        })
    };
    calls(src, toks)
        && toks
            .iter()
            .filter(|t| t.kind == TokKind::Directive)
            .all(|t| {
                let d = lex::directive(src, t);
                match d.keyword {
                    // The alias's own definition names it once, not followed by `(`.
                    "define" if lex::parse_define(src, t).is_some_and(|def| def.name == name) => {
                        true
                    }
                    // Another alias of it (`#define A B` for `B`) is made function-like too.
                    "define" => {
                        let alias = lex::parse_define(src, t).is_some_and(|def| {
                            def.params.is_none() && src[def.body].trim() == name
                        });
                        alias || calls(d.rest, &lex::tokenize(d.rest))
                    }
                    _ => true,
                }
            })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(src: &str) -> String {
        crate::source::token_edit::applied(src, &edits(src))
    }

    #[test]
    fn an_alias_used_as_a_call_becomes_function_like() {
        assert_eq!(
            applied("#define SQ(x) ((x)*(x))\n#define SQR SQ // alias\nfloat a = SQR(2.0);"),
            "#define SQ(x) ((x)*(x))\n#define SQR(x) SQ(x) // alias\nfloat a = SQR(2.0);"
        );
        // Through a chain of aliases.
        assert_eq!(
            applied("#define M(a, b) max(a, b)\n#define B M\n#define A B\nfloat a = A(1.0, 2.0);"),
            "#define M(a, b) max(a, b)\n#define B(a, b) M(a, b)\n#define A(a, b) B(a, b)\nfloat a = A(1.0, 2.0);"
        );
    }

    #[test]
    fn other_aliases_are_left() {
        // Used as a plain name, or naming a function or an object macro.
        assert!(
            edits("#define SQ(x) x\n#define SQR SQ\n#ifdef SQR\n#endif\nfloat a = SQR;").is_empty()
        );
        assert!(edits("#define F sin\nfloat a = F(1.0);").is_empty());
        assert!(edits("#define E 1.0\n#define F E\nfloat a = F;").is_empty());
    }
}
