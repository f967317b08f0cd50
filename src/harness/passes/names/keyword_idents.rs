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

use crate::source::edit::Edits;
use crate::source::keyword_names::rename_uses_as_names;

pub const NAME: &str = "keyword_idents";

const WORDS: [&str; 3] = ["sample", "buffer", "shared"];

pub fn run(src: &str) -> Edits {
    let mut edits = Edits::new();
    for e in rename_uses_as_names(src, &WORDS, |word| format!("sdfn_{word}")) {
        edits.replace(e.range, e.text);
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
