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

/// What the shader's `main` does with the pass.
#[derive(Debug, Clone, PartialEq)]
pub enum Main {
    /// Shadertoy's: the colour `mainImage` writes is the pixel.
    Image,
    /// The normal probe's capture: `mainImage` runs for its calls of the normal function,
    /// whose wrapper stores its first call's position and other arguments in the globals
    /// named here; they are written to two RGBA32F targets (locations 0 and 1).
    Capture { position: String, arguments: String },
    /// The normal probe's evaluation: one fragment per point of a grid, the point's position
    /// and packed arguments fetched from the RGBA32F textures `sdfn_points` and `sdfn_args`
    /// at the fragment's own texel (`vec4 sdfn_p`, `vec4 sdfn_a`), the normal `call` returns
    /// written to an RGBA32F target; a texel whose position has `w == 0` is no point (zero).
    Evaluate { call: String },
}

/// The names the evaluation's `main` gives a point's position and packed arguments, for the
/// call built from them.
pub const EVALUATE_POSITION: &str = "sdfn_p.xyz";
pub const EVALUATE_ARGUMENTS: &str = "sdfn_a";

impl Main {
    fn text(&self) -> String {
        match self {
            Main::Image => FOOTER.to_string(),
            Main::Capture {
                position,
                arguments,
            } => format!(
                "// Only the probe's globals are written: the colour is not compared here.
                 layout(location = 0) out vec4 sdfn_position;
                 layout(location = 1) out vec4 sdfn_arguments;

                 void main() {{
    vec4 color;
    mainImage(color, gl_FragCoord.xy);
                     sdfn_position = {position};
    sdfn_arguments = {arguments};
}}
"
            ),
            Main::Evaluate { call } => format!(
                "uniform highp sampler2D sdfn_points;
uniform highp sampler2D sdfn_args;
                 out vec4 sdfn_normal;

                 void main() {{
    ivec2 sdfn_c = ivec2(gl_FragCoord.xy);
                     vec4 sdfn_p = texelFetch(sdfn_points, sdfn_c, 0);
                     vec4 sdfn_a = texelFetch(sdfn_args, sdfn_c, 0);
                     if (sdfn_p.w == 0.0) {{ sdfn_normal = vec4(0.0); return; }}
                     sdfn_normal = vec4({call}, 1.0);
}}
"
            ),
        }
    }
}

/// The complete fragment shader.
pub fn fragment(pass: &str, common: Option<&str>, inputs: &PassInputs) -> String {
    fragment_with(pass, common, inputs, &Main::Image)
}

/// The fragment shader with the pass (and Common tab) as [`fragment`] gives them, ending with
/// `main`.
pub fn fragment_with(pass: &str, common: Option<&str>, inputs: &PassInputs, main: &Main) -> String {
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
    s.push_str(&format!("#line 1 0\n{}", main.text()));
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

    #[test]
    fn the_probe_mains_replace_the_image_main_after_the_pass() {
        let pass = "vec3 n(vec3 p) { return p; }\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(n(vec3(f, 1.0)), 1.0); }";
        let inputs = PassInputs::default();
        let capture = fragment_with(
            pass,
            None,
            &inputs,
            &Main::Capture {
                position: "gp".into(),
                arguments: "ga".into(),
            },
        );
        assert!(capture.contains(&format!("#line 1 {PASS_SOURCE}\n{pass}\n")));
        assert!(
            !capture.contains("sdfn_fragColor"),
            "one main, no colour output"
        );
        let main = &capture[capture.find("#line 1 0").unwrap()..];
        assert!(main.contains("layout(location = 0) out vec4 sdfn_position;"));
        assert!(main.contains("layout(location = 1) out vec4 sdfn_arguments;"));
        assert!(main.contains("mainImage(color, gl_FragCoord.xy);"));
        assert!(main.contains("sdfn_position = gp;") && main.contains("sdfn_arguments = ga;"));
        let call = format!("n({EVALUATE_POSITION})");
        let eval = fragment_with(pass, None, &inputs, &Main::Evaluate { call });
        let main = &eval[eval.find("#line 1 0").unwrap()..];
        assert!(!main.contains("mainImage"), "the evaluation draws no image");
        assert!(main.contains("texelFetch(sdfn_points, sdfn_c, 0)"));
        assert!(
            main.contains("sdfn_normal = vec4(n(sdfn_p.xyz), 1.0);"),
            "{main}"
        );
        assert!(fragment(pass, None, &inputs).contains("out vec4 sdfn_fragColor;"));
    }
}
