//! A Shadertoy pass as Shadertoy itself compiles it in the browser: GLSL ES 3.00, every uniform
//! declared loose (`uniform vec3 iResolution;`), `iChannelN` as combined samplers, and a
//! `main()` calling `mainImage` with `gl_FragCoord.xy` (WebGL's origin is Shadertoy's, bottom
//! left). The pass and its Common tab go in byte for byte: no gap pass, no naga. `#line`
//! directives number the Common tab as source string 2 and the pass as 1, so the browser's
//! compile log names the user's lines (`ERROR: 1:12: ...` is line 12 of the pass).

use super::shadertoy::{ChannelKind, Uniform, UniformType, ALIASES, CHANNEL_COUNT};

const HEADER: &str = include_str!("../../glsl/webgl2_header.glsl");
const FOOTER: &str = include_str!("../../glsl/webgl2_footer.glsl");

/// The source-string number `#line` gives the pass in the compile log.
pub const PASS_SOURCE: u32 = 1;
/// The source-string number `#line` gives the Common tab.
pub const COMMON_SOURCE: u32 = 2;

/// The vertex shader: one triangle covering the viewport, so each pixel is shaded once.
pub const VERTEX: &str = "#version 300 es
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
";

/// What the declarations need to know about the pass.
#[derive(Debug, Clone, Default)]
pub struct PassInputs {
    /// The kind of every channel the pass reads (the others are declared 2D, Shadertoy's
    /// default).
    pub channels: Vec<(u8, ChannelKind)>,
    /// Shadertoy's predefined macros the pass reads and does not define.
    pub predefined: Vec<(&'static str, i64)>,
    /// Old uniform names the pass reads (`iGlobalTime`).
    pub aliases: Vec<&'static str>,
}

/// The WebGL setter of a uniform type (`gl.uniform{SETTER}v`).
pub fn setter(t: UniformType) -> &'static str {
    match t {
        UniformType::Float | UniformType::FloatArray4 => "1f",
        UniformType::Int => "1i",
        UniformType::Vec3 | UniformType::Vec3Array4 => "3f",
        UniformType::Vec4 => "4f",
    }
}

/// The complete fragment shader.
pub fn fragment(pass: &str, common: Option<&str>, inputs: &PassInputs) -> String {
    let mut decls = String::new();
    for u in Uniform::ALL {
        decls.push_str(&format!("uniform {}\n", u.glsl_member()));
    }
    for i in 0..CHANNEL_COUNT {
        let kind = inputs
            .channels
            .iter()
            .find(|(c, _)| *c == i)
            .map_or(ChannelKind::Texture2D, |(_, k)| *k);
        decls.push_str(&format!(
            "uniform {} iChannel{i};\n",
            kind.glsl_sampler_type()
        ));
    }
    for &(alias, u) in ALIASES {
        if inputs.aliases.contains(&alias) {
            decls.push_str(&format!("#define {alias} {}\n", u.name()));
        }
    }
    // GLSL ES compilers define `GL_ES` themselves, and a `GL_` name cannot be redefined.
    for (name, value) in inputs
        .predefined
        .iter()
        .filter(|(n, _)| !n.starts_with("GL_"))
    {
        decls.push_str(&format!("#define {name} {value}\n"));
    }
    let mut s = HEADER.replace("{{inputs}}", &decls);
    if let Some(c) = common {
        s.push_str(&format!("#line 1 {COMMON_SOURCE}\n"));
        s.push_str(c);
        if !c.ends_with('\n') {
            s.push('\n');
        }
    }
    s.push_str(&format!("#line 1 {PASS_SOURCE}\n"));
    s.push_str(pass);
    if !pass.ends_with('\n') {
        s.push('\n');
    }
    s.push_str(&format!("#line 1 0\n{FOOTER}"));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pass_goes_in_unchanged_after_every_input() {
        let pass =
            "void mainImage(out vec4 c, in vec2 f) { c = texture(iChannel1, f.xyx) * iTime; }";
        let inputs = PassInputs {
            channels: vec![(1, ChannelKind::Cube)],
            predefined: vec![("HW_PERFORMANCE", 1), ("GL_ES", 1)],
            aliases: vec![],
        };
        let s = fragment(pass, None, &inputs);
        assert!(s.starts_with("#version 300 es\n"));
        assert!(s.contains(&format!("#line 1 {PASS_SOURCE}\n{pass}\n")));
        assert!(s.contains("uniform samplerCube iChannel1;"));
        assert!(s.contains("uniform sampler2D iChannel0;"));
        assert!(s.contains("uniform vec3 iChannelResolution[4];"));
        assert!(s.contains("#define HW_PERFORMANCE 1"));
        assert!(!s.contains("#define GL_ES"), "GL_ES is the compiler's own");
        assert!(s.contains("mainImage(color, gl_FragCoord.xy)"));
    }
}
