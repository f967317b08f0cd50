//! `keyword_idents` (token pass): a name that is a keyword in GLSL 4.x but an ordinary
//! identifier in WebGL2's GLSL ES 3.00 (`vec3 sample(vec2 uv)`) is renamed everywhere.
//!
//! Shadertoy compiles with WebGL2, where `sample`, `buffer` and `shared` are free names; Vulkan
//! GLSL makes them qualifiers, and naga (like glslang, and glsl-lang, so this runs on tokens
//! before any parse) stops at them ("Expected identifier or Semicolon, found Sampling(Sample)").
//! As a qualifier the word is always followed by another word (`sample in vec2 v;`,
//! `shared float s[64];`, `buffer B { ... }`); as a name never (a `(`, `;`, `,`, `=`, `.`,
//! `[` or an operator follows). Only the second kind is renamed, all of them to one fresh
//! name, macro lines included, so every reference still points where it did.

use std::collections::HashSet;

use crate::harness::lex::{self, Tok, TokKind};
use crate::source::edit::Edits;

pub const NAME: &str = "keyword_idents";

const WORDS: [&str; 3] = ["sample", "buffer", "shared"];

/// Offsets (into `src`, shifted by `base`) of the uses as a name in one token list.
fn uses(src: &str, toks: &[Tok], base: usize, out: &mut Vec<(usize, usize, &'static str)>) {
    for (i, t) in toks.iter().enumerate() {
        if t.kind != TokKind::Ident {
            continue;
        }
        let Some(word) = WORDS.iter().find(|w| t.is(src, w)) else {
            continue;
        };
        let as_name = toks
            .get(i + 1)
            .is_none_or(|n| !matches!(n.kind, TokKind::Ident | TokKind::Number));
        if as_name {
            out.push((base + t.start, base + t.end, word));
        }
    }
}

pub fn run(src: &str) -> Edits {
    let mut edits = Edits::new();
    // Cheap exit for the common case.
    if !WORDS.iter().any(|w| src.contains(w)) {
        return edits;
    }
    let toks = lex::tokenize(src);
    let mut found = Vec::new();
    uses(src, &toks, 0, &mut found);
    let mut idents: HashSet<&str> = HashSet::new();
    for t in &toks {
        match t.kind {
            TokKind::Ident => {
                idents.insert(t.text(src));
            }
            TokKind::Directive => {
                let d = lex::directive(src, t);
                let rest = d.rest;
                let inner = lex::tokenize(rest);
                for it in &inner {
                    if it.kind == TokKind::Ident {
                        idents.insert(it.text(rest));
                    }
                }
                if d.keyword == "define" {
                    uses(rest, &inner, d.rest_start, &mut found);
                }
            }
            _ => {}
        }
    }
    for word in WORDS {
        let at: Vec<_> = found.iter().filter(|f| f.2 == word).collect();
        if at.is_empty() {
            continue;
        }
        let base = format!("sdfn_{word}");
        let mut name = base.clone();
        let mut n = 1;
        while idents.contains(name.as_str()) {
            n += 1;
            name = format!("{base}{n}");
        }
        for (s, e, _) in at {
            edits.replace(*s..*e, name.clone());
        }
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{naga, repro};
    use crate::source::{compose::compose, SourceFile};

    /// The pass over the front end's composition, as the harness runs it: the front end has
    /// already renamed the names WebGL2 allows (`buffer`), the pass renames `sample`.
    fn apply(src: &str) -> String {
        let text = compose(&SourceFile::new("t.frag", src), None);
        run(text.text()).apply(&text).text().to_string()
    }

    #[test]
    fn closes_webgl_names_that_are_glsl4_keywords() {
        let src = repro("keyword_idents");
        assert!(naga(&src).is_err());
        let out = apply(&src);
        naga(&out).unwrap_or_else(|e| panic!("{e}\n{out}"));
        assert!(out.contains("vec3 sdfn_sample(vec2 uv)"), "{out}");
        assert!(out.contains("#define TAP(p) sdfn_sample(p)"), "{out}");
        assert!(out.contains("float buffer_n = 0.5;"), "{out}");
        assert!(!out.contains(" sample("), "{out}");
    }

    #[test]
    fn qualifiers_and_other_names_stay() {
        let src = "#version 450\nlayout(location=0) sample in vec2 v;\nshared float s[4];\nfloat samples = 1.0;\n";
        assert!(run(src).is_empty());
    }
}
