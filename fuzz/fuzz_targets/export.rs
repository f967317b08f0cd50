//! Bytes -> a Shadertoy JSON export -> its shaders and passes (`sdf_normals::multipass`), and
//! the write-back `fix` makes into a pass's `code` string. The reader is the tool's own,
//! span-keeping JSON parser, on files users download from a website: it must refuse anything
//! it cannot read with a positioned error, never panic, and a write-back must change that
//! pass's code and nothing else.
//!
//! Properties, for any input:
//! - `from_json` returns shaders or an error whose offset lies in the text;
//! - every pass's `code_span` lies in the text, on character boundaries, and starts and ends
//!   with a quote;
//! - the frame order and the passes the Image needs are indices of the shader's passes;
//! - replacing a pass's code (with text that needs escapes: a quote, a backslash, a newline, a
//!   control character, a `/`, non-ASCII) leaves the bytes before the string as they were,
//!   reads back as the same shaders with that pass's code changed and every other pass's the
//!   same.

#![no_main]

use libfuzzer_sys::fuzz_target;
use sdf_normals::multipass::{from_json, json};

/// What a rewrite might put into a pass: every character class JSON escapes or a style may.
const INSERT: &str = "\"\\\n\t\u{1}/é€𝄞";

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let shaders = match from_json(text) {
        Ok(s) => s,
        Err(e) => {
            assert!(e.offset.is_none_or(|o| o <= text.len()), "{e:?}");
            assert!(!e.describe(text).is_empty());
            return;
        }
    };
    for (si, shader) in shaders.iter().enumerate() {
        let n = shader.passes.len();
        assert!(shader.frame_order().iter().all(|&i| i < n));
        assert!(shader.required().iter().all(|&i| i < n));
        for (pi, pass) in shader.passes.iter().enumerate() {
            let Some(span) = pass.code_span.clone() else {
                continue;
            };
            assert!(span.start < span.end && span.end <= text.len(), "{span:?}");
            assert!(text.is_char_boundary(span.start) && text.is_char_boundary(span.end));
            assert!(text[span.clone()].starts_with('"') && text[span.clone()].ends_with('"'));
            // The new code: the old with the escapes inserted in its middle.
            let mut at = pass.code.len() / 2;
            while !pass.code.is_char_boundary(at) {
                at -= 1;
            }
            let new = format!("{}{INSERT}{}", &pass.code[..at], &pass.code[at..]);
            let written = json::replace_string(text, span.clone(), &new);
            assert_eq!(&written[..span.start], &text[..span.start]);
            let again = from_json(&written)
                .unwrap_or_else(|e| panic!("the written export does not read: {e:?}\n{written}"));
            assert_eq!(again.len(), shaders.len());
            for (sj, (a, b)) in shaders.iter().zip(&again).enumerate() {
                assert_eq!(a.passes.len(), b.passes.len());
                for (pj, (p, q)) in a.passes.iter().zip(&b.passes).enumerate() {
                    if (sj, pj) == (si, pi) {
                        assert_eq!(q.code, new);
                    } else {
                        assert_eq!(p.code, q.code, "pass {pj} of shader {sj} changed");
                    }
                    assert_eq!(p.kind, q.kind);
                    assert_eq!(p.channels, q.channels);
                }
            }
        }
    }
});
