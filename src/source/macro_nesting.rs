//! The `macro_nesting` repair: a function-like macro called inside its own argument
//! (`#define S(x) sign(x)` and `S(1.0 - S(u.x))`) gets one copy per depth of nesting, and each
//! nested call is renamed to the copy of its depth (`S(1.0 - S_n1(u.x))`).
//!
//! The C preprocessor, and GLSL's, expands a macro's arguments before substituting them, so the
//! inner call expands like any other. glsl-lang's preprocessor substitutes the argument as
//! written and expands it on the rescan, where the macro being expanded is switched off: the
//! inner `S` stays a call of a function `S` that nothing defines (a false SN902 on 274 public
//! shaders). A copy under another name is not switched off, and expands to the same text.
//! Each renamed call maps onto the user's name, and quotes give it back in the user's spelling.

use std::collections::{HashMap, HashSet};

use super::compose::TokenEdit;
use super::lex::{self, Tok, TokKind};

/// A function-like macro defined once.
struct Macro<'a> {
    params: String,
    body: &'a str,
    /// End of its `#define` line (before the line end): where the copies go.
    end: usize,
}

/// The repair's edits.
pub fn edits(src: &str) -> Vec<TokenEdit> {
    if !src.contains("#") || !src.contains("define") {
        return Vec::new();
    }
    let toks = lex::tokenize(src);
    let mut macros: HashMap<&str, Macro<'_>> = HashMap::new();
    let mut defined_twice: HashSet<&str> = HashSet::new();
    for t in toks.iter().filter(|t| t.kind == TokKind::Directive) {
        let Some(d) = lex::parse_define(src, t) else {
            continue;
        };
        if let Some(params) = d.params {
            if macros
                .insert(
                    d.name,
                    Macro {
                        params: params.join(", "),
                        body: &src[d.body.clone()],
                        end: t.end,
                    },
                )
                .is_some()
            {
                defined_twice.insert(d.name);
            }
        } else {
            defined_twice.insert(d.name);
        }
    }
    // A macro defined twice (or also as an object) may mean different things at different
    // calls; its copies could not follow.
    macros.retain(|name, _| !defined_twice.contains(name));
    if macros.is_empty() {
        return Vec::new();
    }
    // Nested calls, in the code and in macro bodies: (range, macro, depth).
    let mut nested: Vec<(std::ops::Range<usize>, &str, usize)> = Vec::new();
    nested_calls(src, &toks, 0, &macros, &mut nested);
    for t in toks.iter().filter(|t| t.kind == TokKind::Directive) {
        if lex::parse_define(src, t).is_some() {
            let d = lex::directive(src, t);
            nested_calls(
                d.rest,
                &lex::tokenize(d.rest),
                d.rest_start,
                &macros,
                &mut nested,
            );
        }
    }
    if nested.is_empty() {
        return Vec::new();
    }
    let idents: HashSet<&str> = toks
        .iter()
        .filter(|t| t.kind == TokKind::Ident)
        .map(|t| t.text(src))
        .collect();
    let mut names: HashMap<(&str, usize), String> = HashMap::new();
    let mut out = Vec::new();
    let mut deepest: HashMap<&str, usize> = HashMap::new();
    for (range, m, depth) in &nested {
        if !names.contains_key(&(*m, *depth)) {
            let mut fresh = format!("{m}_n{depth}");
            let mut k = 1;
            while idents.contains(fresh.as_str()) || names.values().any(|v| *v == fresh) {
                k += 1;
                fresh = format!("{m}_n{depth}_{k}");
            }
            names.insert((*m, *depth), fresh);
        }
        let d = deepest.entry(*m).or_default();
        *d = (*d).max(*depth);
        out.push(TokenEdit {
            range: range.clone(),
            text: names[&(*m, *depth)].clone(),
            fresh_name: true,
        });
    }
    // The copies, right after each macro's own line. A body holding nested calls of another
    // macro gets the same renames as the original line, so copy it from the edited text.
    for (m, depth) in deepest {
        let mac = &macros[m];
        let body_start = mac.end - mac.body.len();
        let mut body = mac.body.to_string();
        for e in out.iter().rev() {
            if e.range.start >= body_start && e.range.end <= mac.end {
                body.replace_range(
                    e.range.start - body_start..e.range.end - body_start,
                    &e.text,
                );
            }
        }
        let mut copies = String::new();
        for d in 1..=depth {
            copies.push_str(&format!(
                "\n#define {}({}) {}",
                names[&(m, d)],
                mac.params,
                body.trim()
            ));
        }
        out.push(TokenEdit {
            range: mac.end..mac.end,
            text: copies,
            fresh_name: false,
        });
    }
    out.sort_by_key(|e| (e.range.start, !e.range.is_empty()));
    out
}

/// The calls of `macros` inside an argument of a call of the same macro in `toks` (of `src`,
/// offsets shifted by `base`), each with its depth: 1 for a call in an argument of an outer
/// one, 2 inside that, and so on.
fn nested_calls<'m>(
    src: &str,
    toks: &[Tok],
    base: usize,
    macros: &HashMap<&'m str, Macro<'_>>,
    out: &mut Vec<(std::ops::Range<usize>, &'m str, usize)>,
) {
    // Open calls: (macro, index of the closing parenthesis).
    let mut open: Vec<(&str, usize)> = Vec::new();
    for (i, t) in toks.iter().enumerate() {
        open.retain(|(_, close)| *close > i);
        if t.kind != TokKind::Ident || !toks.get(i + 1).is_some_and(|n| n.is(src, "(")) {
            continue;
        }
        let Some((&name, _)) = macros.get_key_value(t.text(src)) else {
            continue;
        };
        let Some(close) = lex::matching_close(src, toks, i + 1) else {
            continue;
        };
        let depth = open.iter().filter(|(m, _)| *m == name).count();
        if depth > 0 {
            out.push((base + t.start..base + t.end, name, depth));
        }
        open.push((name, close));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(src: &str) -> String {
        let mut out = src.to_string();
        for e in edits(src).iter().rev() {
            out.replace_range(e.range.clone(), &e.text);
        }
        out
    }

    #[test]
    fn nested_calls_use_a_copy_per_depth() {
        assert_eq!(
            applied("#define S(x) sign(x)\nfloat f(float u) { return S(1.0 - S(u)); }"),
            "#define S(x) sign(x)\n#define S_n1(x) sign(x)\nfloat f(float u) { return S(1.0 - S_n1(u)); }"
        );
        assert_eq!(
            applied("#define S(x) (x)\nfloat a = S(S(S(1.0)) + S(2.0));"),
            "#define S(x) (x)\n#define S_n1(x) (x)\n#define S_n2(x) (x)\nfloat a = S(S_n1(S_n2(1.0)) + S_n1(2.0));"
        );
        // A nested call inside another macro's body is renamed there too.
        assert_eq!(
            applied("#define S(x) (x)\n#define T(y) S(S(y))\nfloat a = T(1.0);"),
            "#define S(x) (x)\n#define S_n1(x) (x)\n#define T(y) S(S_n1(y))\nfloat a = T(1.0);"
        );
    }

    #[test]
    fn calls_side_by_side_and_macros_defined_twice_are_left() {
        assert!(edits("#define S(x) (x)\nfloat a = S(1.0) + S(2.0);").is_empty());
        assert!(edits("#define S(x) (x)\n#define S(x) (x)\nfloat a = S(S(1.0));").is_empty());
    }
}
