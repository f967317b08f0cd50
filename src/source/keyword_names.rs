//! The `keyword_name` repair: `buffer`, `shared` and `precise`, which GLSL ES 3.00 (WebGL2,
//! where Shadertoy compiles) does not reserve, used as names (`sampler2D buffer`), are renamed
//! everywhere; and the words GLSL ES 3.00 does reserve, for the error that says so.
//!
//! glsl-lang reads all six of `buffer`, `shared`, `precise`, `sample`, `patch` and `filter` as
//! keywords, the way desktop GLSL 4.x does. Headless Chromium's WebGL2 (ANGLE) accepts the
//! first three as names and rejects the others, which the GLSL ES 3.00 specification lists
//! among the words reserved for future use. So a pass that names a variable `buffer` is valid
//! Shadertoy code the front end must read, and one that names it `sample` is an error on
//! Shadertoy too, which [`reserved_message`] says.
//!
//! As a qualifier the word is followed by another word (`precise vec3 n;`); as a name never (a
//! `(`, `;`, `,`, `=`, `.`, `[` or an operator follows). Only the second kind is renamed, all of
//! them to one fresh name per word, macro bodies included, so every reference still points
//! where it did.

use std::collections::HashSet;

use super::lex::{self, Tok, TokKind};
use super::token_edit::TokenEdit;

/// Names GLSL ES 3.00 allows and glsl-lang reads as keywords.
pub const WEBGL2_NAMES: [&str; 3] = ["buffer", "shared", "precise"];

/// Words reserved in GLSL ES 3.00 (so rejected by WebGL2 as names) that desktop GLSL made
/// keywords and shader authors reach for as names.
pub const WEBGL2_RESERVED: [&str; 16] = [
    "sample",
    "attribute",
    "varying",
    "noperspective",
    "subroutine",
    "patch",
    "filter",
    "coherent",
    "volatile",
    "restrict",
    "readonly",
    "writeonly",
    "resource",
    "partition",
    "active",
    "common",
];

/// Whether the token at `i` is used as a name: the next token is not a word or a number.
fn used_as_name(toks: &[Tok], i: usize) -> bool {
    toks.get(i + 1)
        .is_none_or(|n| !matches!(n.kind, TokKind::Ident | TokKind::Number))
}

/// The uses of `words` as names in one token list, with offsets shifted by `base`.
fn uses(
    src: &str,
    toks: &[Tok],
    base: usize,
    words: &[&'static str],
    out: &mut Vec<(usize, usize, &'static str)>,
) {
    for (i, t) in toks.iter().enumerate() {
        if t.kind != TokKind::Ident {
            continue;
        }
        let Some(word) = words.iter().find(|w| t.is(src, w)) else {
            continue;
        };
        if used_as_name(toks, i) {
            out.push((base + t.start, base + t.end, word));
        }
    }
}

/// The repair's edits (see the module documentation).
pub fn edits(src: &str) -> Vec<TokenEdit> {
    rename_uses_as_names(src, &WEBGL2_NAMES, |word| format!("{word}_n"))
}

/// Every use of one of `words` as a name (not followed by a word or a number, so not as a
/// qualifier), macro bodies included, renamed to one fresh name per word: `fresh(word)`, or
/// with a number after it (2, 3, ...) where that is taken. The front end's repair and the
/// harness's `keyword_idents` pass (for the words Vulkan GLSL makes qualifiers) both rename
/// this way.
pub fn rename_uses_as_names(
    src: &str,
    words: &[&'static str],
    fresh: impl Fn(&str) -> String,
) -> Vec<TokenEdit> {
    if !words.iter().any(|w| src.contains(w)) {
        return Vec::new();
    }
    let toks = lex::tokenize(src);
    let mut found = Vec::new();
    uses(src, &toks, 0, words, &mut found);
    let mut idents: HashSet<&str> = HashSet::new();
    for t in &toks {
        match t.kind {
            TokKind::Ident => {
                idents.insert(t.text(src));
            }
            TokKind::Directive => {
                let d = lex::directive(src, t);
                let inner = lex::tokenize(d.rest);
                for it in inner.iter().filter(|it| it.kind == TokKind::Ident) {
                    idents.insert(it.text(d.rest));
                }
                if d.keyword == "define" {
                    uses(d.rest, &inner, d.rest_start, words, &mut found);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for &word in words {
        if !found.iter().any(|f| f.2 == word) {
            continue;
        }
        let base = fresh(word);
        let mut name = base.clone();
        let mut n = 1;
        while idents.contains(name.as_str()) {
            n += 1;
            name = format!("{base}{n}");
        }
        for &(start, end, _) in found.iter().filter(|f| f.2 == word) {
            out.push(TokenEdit {
                range: start..end,
                text: name.clone(),
                fresh_name: true,
            });
        }
    }
    out.sort_by_key(|e| e.range.start);
    out
}

/// Keywords of GLSL ES 3.00 that desktop shaders use as names (`float smooth(vec2 p)`).
pub const WEBGL2_KEYWORDS: [&str; 4] = ["smooth", "flat", "centroid", "invariant"];

/// The error for a parse that stopped at `word`, when GLSL ES 3.00 reserves it or has it as a
/// keyword: WebGL2 (and so Shadertoy) rejects the pass too, so the fix is the user's.
pub fn reserved_message(word: &str) -> Option<String> {
    let what = if WEBGL2_RESERVED.contains(&word) {
        "a reserved word"
    } else if WEBGL2_KEYWORDS.contains(&word) {
        "a keyword"
    } else {
        return None;
    };
    Some(format!(
        "`{word}` is {what} in GLSL ES 3.00: WebGL2 (and so Shadertoy) rejects it as a name too; rename it (`{word}_`)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(src: &str) -> String {
        crate::source::token_edit::applied(src, &edits(src))
    }

    #[test]
    fn names_are_renamed_and_qualifiers_stay() {
        assert_eq!(
            applied("vec4 f(sampler2D buffer) { return texture(buffer, vec2(0)); }"),
            "vec4 f(sampler2D buffer_n) { return texture(buffer_n, vec2(0)); }"
        );
        assert_eq!(
            applied("precise vec3 n; float shared = 1.0; float g() { return shared; }"),
            "precise vec3 n; float shared_n = 1.0; float g() { return shared_n; }"
        );
        // In a macro body too, and never onto a name the text already has.
        assert_eq!(
            applied("#define B buffer.x\nvec2 buffer, buffer_n;"),
            "#define B buffer_n2.x\nvec2 buffer_n2, buffer_n;"
        );
        assert!(edits("vec3 sample(vec2 u);").is_empty());
    }

    #[test]
    fn reserved_words_say_webgl2_rejects_them() {
        let m = reserved_message("sample").unwrap();
        assert!(m.contains("WebGL2"), "{m}");
        assert!(reserved_message("buffer").is_none());
        assert!(reserved_message("map").is_none());
    }
}
