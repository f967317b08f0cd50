//! `channel_params` (token pass): a parameter named like a Shadertoy channel,
//! `vec3 tap(sampler2D iChannel0, vec2 uv)`, is renamed within its function.
//!
//! The harness declares each channel as a texture and a sampler and joins them with
//! `#define iChannel0 sampler2D(iChannel0_tex, iChannel0_smp)`, so such a parameter would
//! expand to `sampler2D sampler2D(...)` and naga stops at the parameter list. Inside the
//! function every use of the name means the parameter, so renaming the parameter and those
//! uses to a fresh name keeps each reference where it was; the caller still passes the
//! harness's `iChannel0`. The rename is lexical (a name within a function's braces), so it
//! runs on tokens, before the parse.

use std::collections::{HashMap, HashSet};

use crate::glsl::shadertoy::CHANNELS;
use crate::harness::lex::{self, TokKind};
use crate::source::edit::Edits;
use crate::source::struct_shadow::scope_end;

pub const NAME: &str = "channel_params";

const SAMPLERS: [&str; 6] = [
    "sampler2D",
    "samplerCube",
    "sampler3D",
    "texture2D",
    "textureCube",
    "texture3D",
];

pub fn run(src: &str) -> Edits {
    let mut edits = Edits::new();
    // Only a channel name right after a sampler or texture type can be a parameter: look for
    // that in the text before tokenizing it.
    let declared = src.match_indices("iChannel").any(|(at, _)| {
        let before = src[..at].trim_end();
        // `iChannel0` itself, not the harness's `iChannel0_tex`.
        let whole = src
            .as_bytes()
            .get(at + 9)
            .is_none_or(|&b| !lex::is_ident_byte(b));
        whole && SAMPLERS.iter().any(|s| before.ends_with(s))
    });
    if !declared {
        return edits;
    }
    let toks = lex::tokenize(src);
    let idents: HashSet<&str> = toks
        .iter()
        .filter(|t| t.kind == TokKind::Ident)
        .map(|t| t.text(src))
        .collect();
    let mut fresh_names: HashMap<&str, String> = HashMap::new();
    for i in 1..toks.len() {
        let name = toks[i].text(src);
        if toks[i].kind != TokKind::Ident || !CHANNELS.contains(&name) {
            continue;
        }
        let typed = SAMPLERS.contains(&toks[i - 1].text(src));
        let ends = toks
            .get(i + 1)
            .is_some_and(|n| n.is(src, ",") || n.is(src, ")"));
        if !typed || !ends {
            continue;
        }
        // One name per channel: each function's parameter is its own scope.
        let fresh = fresh_names
            .entry(name)
            .or_insert_with(|| {
                let mut fresh = format!("{name}_param");
                let mut n = 1;
                while idents.contains(fresh.as_str()) {
                    n += 1;
                    fresh = format!("{name}_param{n}");
                }
                fresh
            })
            .clone();
        // A prototype has no body: only the parameter itself.
        let end = scope_end(src, &toks, i, true).unwrap_or(i + 1);
        for k in i..end {
            let t = &toks[k];
            let member = toks[k - 1].is(src, ".");
            if t.kind == TokKind::Ident && t.text(src) == name && !member {
                edits.replace(t.range(), fresh.clone());
            }
        }
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::HarnessOptions;
    use crate::source::SourceFile;

    #[test]
    fn renames_channel_named_parameters_in_their_function() {
        let src = "vec3 tap(sampler2D iChannel0, vec2 uv);\nvec3 tap(sampler2D iChannel0, vec2 uv) { return texture(iChannel0, uv).rgb; }\nvoid mainImage(out vec4 c, in vec2 u) { c = vec4(tap(iChannel0, u / iResolution.xy), 1.0); }\n";
        let edits = run(src);
        let text = crate::source::compose::compose(&SourceFile::new("t", src), None);
        let out = edits.apply(&text).text().to_string();
        assert!(
            out.contains("vec3 tap(sampler2D iChannel0_param, vec2 uv);"),
            "{out}"
        );
        assert!(
            out.contains("{ return texture(iChannel0_param, uv).rgb; }"),
            "{out}"
        );
        // The caller's argument is the harness's channel.
        assert!(out.contains("c = vec4(tap(iChannel0, u"), "{out}");
        // The whole pass through the harness compiles.
        let h = crate::harness::build(
            &SourceFile::new("p.glsl", src),
            None,
            &HarnessOptions::default(),
        )
        .unwrap();
        assert!(h.passes.contains(&NAME), "{:?}", h.passes);
        assert!(h.validated.is_some(), "naga rejects:\n{}", h.text.text());
    }

    #[test]
    fn channels_used_as_channels_are_untouched() {
        assert!(
            run("void mainImage(out vec4 c, in vec2 u) { c = texture(iChannel0, u); }").is_empty()
        );
    }
}
