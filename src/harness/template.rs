//! The harness text: the templates in `glsl/` around the composed pass, with the input
//! declarations the pass needs.

use std::collections::BTreeSet;
use std::ops::Range;

use crate::glsl::shadertoy::{
    channel_sampler_binding, channel_texture_binding, InputLayout, Uniform, BIND_GROUP,
    UNIFORM_BINDING,
};
use crate::source::compose::{MappedText, TextBuilder};

const FRAGMENT_HEADER: &str = include_str!("../../glsl/fragment_header.glsl");
const FRAGMENT_FOOTER: &str = include_str!("../../glsl/fragment_footer.glsl");
const COMPUTE_HEADER: &str = include_str!("../../glsl/compute_header.glsl");
const COMPUTE_FOOTER: &str = include_str!("../../glsl/compute_footer.glsl");

/// Name of the uniform block holding the Shadertoy uniforms.
pub const BLOCK_NAME: &str = "sdfn_ShadertoyInputs";

/// Harness-private block member holding the render size when the pass itself does not read
/// `iResolution`: the y flip in `main()` needs the height. It sits where `iResolution` would
/// (the layout lists [`Uniform::Resolution`]), so the GPU side fills it like any other frame.
pub const PRIVATE_RESOLUTION: &str = "sdfn_resolution";

/// The fragment entry's output, declared by the header and written by `main()`.
pub const FRAGMENT_OUTPUT: &str = "sdfn_fragColor";

/// Binding numbers in set 0 from here on are never used by the harness: callers of the compute
/// entry may declare their own buffers there.
pub const FIRST_FREE_BINDING: u32 = 16;

/// The GLSL names of channel `i`'s texture and sampler.
pub fn channel_names(i: u8) -> (String, String) {
    (format!("iChannel{i}_tex"), format!("iChannel{i}_smp"))
}

/// Declarations of the uniform block and channels, in layout order.
pub fn input_declarations(
    layout: &InputLayout,
    private_resolution: bool,
    predefined: &[(&str, i64)],
    aliases: &BTreeSet<&'static str>,
) -> String {
    let mut s = String::new();
    if !layout.uniforms.is_empty() {
        s.push_str(&format!(
            "layout(set = {BIND_GROUP}, binding = {UNIFORM_BINDING}, std140) uniform {BLOCK_NAME} {{\n"
        ));
        for &(u, _) in &layout.uniforms {
            if u == Uniform::Resolution && private_resolution {
                s.push_str(&format!(
                    "    vec3 {PRIVATE_RESOLUTION}; // harness-private: render size for the y flip\n"
                ));
            } else {
                s.push_str(&format!("    {}\n", u.glsl_member()));
            }
        }
        s.push_str("};\n");
    }
    for &(alias, u) in crate::glsl::shadertoy::ALIASES {
        if aliases.contains(alias) && layout.uniforms.iter().any(|&(v, _)| v == u) {
            s.push_str(&format!("#define {alias} {}\n", u.name()));
        }
    }
    for &(i, kind) in &layout.channels {
        let (tex, smp) = channel_names(i);
        s.push_str(&format!(
            "layout(set = {BIND_GROUP}, binding = {}) uniform {} {tex};\n",
            channel_texture_binding(i),
            kind.glsl_texture_type()
        ));
        s.push_str(&format!(
            "layout(set = {BIND_GROUP}, binding = {}) uniform sampler {smp};\n",
            channel_sampler_binding(i)
        ));
        s.push_str(&format!(
            "#define iChannel{i} {}({tex}, {smp})\n",
            kind.glsl_sampler_type()
        ));
    }
    for (name, value) in predefined {
        s.push_str(&format!("#define {name} {value}\n"));
    }
    s
}

/// What goes around the pass.
pub enum Wrap<'a> {
    Fragment {
        /// GLSL expression for the render height.
        height: &'a str,
    },
    Compute {
        declarations: &'a str,
        main_body: &'a str,
        local_size: u32,
    },
}

/// The generated text before the pass (`#version`, the inputs, a compute entry's
/// declarations) and after it (`main()`).
pub fn header_and_footer(inputs: &str, wrap: &Wrap) -> (String, String) {
    match wrap {
        Wrap::Fragment { height } => (
            FRAGMENT_HEADER.replace("{{inputs}}", inputs),
            FRAGMENT_FOOTER.replace("{{height}}", height),
        ),
        Wrap::Compute {
            declarations,
            main_body,
            local_size,
        } => {
            let mut decls = declarations.to_string();
            if !decls.is_empty() && !decls.ends_with('\n') {
                decls.push('\n');
            }
            (
                COMPUTE_HEADER
                    .replace("{{inputs}}", inputs)
                    .replace("{{declarations}}\n", &decls),
                COMPUTE_FOOTER
                    .replace("{{local_size}}", &local_size.to_string())
                    .replace("{{main_body}}", main_body),
            )
        }
    }
}

/// The code of a harness: `composed` with each range in `blank` (a `#version` line,
/// re-declared uniforms) commented out, then `footer`.
pub fn code(composed: &MappedText, blank: &[Range<usize>], footer: &str) -> MappedText {
    let mut b = TextBuilder::new();
    push_blanked(&mut b, composed, blank);
    b.push_generated(footer);
    b.finish()
}

/// The harness text: `header` then `code`.
pub fn around(header: &str, code: &MappedText) -> MappedText {
    let mut b = TextBuilder::new();
    b.push_generated(header);
    b.push_mapped(code, 0..code.text().len());
    b.finish()
}

/// Copies `src`, commenting out the `blank` ranges (a `#version` line, re-declared uniforms)
/// so that `--harness` shows what was taken out.
pub fn push_blanked(b: &mut TextBuilder, src: &MappedText, blank: &[Range<usize>]) {
    let mut ranges: Vec<Range<usize>> = blank.to_vec();
    ranges.sort_by_key(|r| r.start);
    let mut at = 0;
    for r in ranges {
        if r.start < at {
            continue;
        }
        b.push_mapped(src, at..r.start);
        b.push_generated(&commented_out(&src.text()[r.clone()]));
        at = r.end;
    }
    b.push_mapped(src, at..src.text().len());
}

/// `/* text */`, or whitespace of the same shape when the text itself contains `*/`.
fn commented_out(text: &str) -> String {
    if text.contains("*/") {
        blank_like(text)
    } else {
        format!("/* {text} */")
    }
}

/// Whitespace with the same line breaks as `s` (a single space when it has none).
pub fn blank_like(s: &str) -> String {
    let breaks: String = s.chars().filter(|c| *c == '\n' || *c == '\r').collect();
    if breaks.is_empty() {
        " ".to_string()
    } else {
        breaks
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::glsl::shadertoy::ChannelKind;
    use crate::source::compose::compose;
    use crate::source::{Origin, SourceFile};
    use std::collections::BTreeSet;

    #[test]
    fn declares_block_channels_and_private_height() {
        let used: BTreeSet<Uniform> = [Uniform::Time, Uniform::Resolution].into_iter().collect();
        let layout = InputLayout::new(&used, vec![(1, ChannelKind::Cube)]);
        let d = input_declarations(&layout, true, &[("HW_PERFORMANCE", 1)], &BTreeSet::new());
        assert!(d.ends_with("#define HW_PERFORMANCE 1\n"), "{d}");
        assert!(d.contains("vec3 sdfn_resolution;"), "{d}");
        assert!(d.contains("float iTime;"), "{d}");
        assert!(
            d.contains("binding = 3) uniform textureCube iChannel1_tex;"),
            "{d}"
        );
        assert!(d.contains("#define iChannel1 samplerCube(iChannel1_tex, iChannel1_smp)"));
        assert!(
            input_declarations(&InputLayout::default(), false, &[], &BTreeSet::new()).is_empty()
        );
    }

    #[test]
    fn wraps_and_maps_user_code() {
        let user = SourceFile::new(
            "u.glsl",
            "#version 300 es\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(1); }\n",
        );
        let composed = compose(&user, None);
        let (header, footer) = header_and_footer(
            "",
            &Wrap::Fragment {
                height: "sdfn_resolution.y",
            },
        );
        let wrapped = around(
            &header,
            &code(&composed, std::slice::from_ref(&(0..15)), &footer),
        );
        let text = wrapped.text();
        assert!(text.starts_with("#version 450\n"));
        assert!(text.contains("/* #version 300 es */\n"), "{text}");
        let at = text.find("mainImage(out").unwrap();
        assert_eq!(wrapped.location(at).origin, Origin::User);
        assert_eq!(wrapped.location(at).offset, 21);
        assert!(text.contains("sdfn_resolution.y - gl_FragCoord.y"));
    }
}
