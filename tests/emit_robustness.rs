//! Bad input never takes the tool down: every case ends in a harness, a module or diagnostics.

use proptest::prelude::*;

use sdf_normals::emit;
use sdf_normals::harness::{self, HarnessOptions};
use sdf_normals::source::SourceFile;

/// Builds, compiles and writes both outputs; only the absence of a panic is checked.
fn run(text: &str) {
    let user = SourceFile::new("fuzz.glsl", text);
    let Ok(mut h) = harness::build(&user, None, &HarnessOptions::default()) else {
        return;
    };
    if let Ok(c) = emit::compile(&mut h) {
        let _ = emit::to_spirv(&c);
        let _ = emit::to_wgsl(&c);
    }
}

#[test]
fn hand_picked_nasty_inputs() {
    let deep = format!(
        "void mainImage(out vec4 c, in vec2 f) {{ c = vec4({}1.0{}); }}",
        "(".repeat(1500),
        ")".repeat(1500)
    );
    let long = format!(
        "void mainImage(out vec4 c, in vec2 f) {{ c = vec4({}); }}",
        vec!["f.x"; 5000].join("+")
    );
    let cases = [
        "",
        "void mainImage(",
        "}}}} void mainImage(out vec4 c, in vec2 f) { c = vec4(1); }",
        "#if 1\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(1); }",
        "#define A A\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(A); }",
        "void mainImage(out vec4 c, in vec2 f) { c = texture(iChannel0, f); c = texture(iChannel0, vec3(f, 1.0)); }",
        "struct mainImage { float x; }; void mainImage(out vec4 c, in vec2 f) { }",
        "void main() { } void mainImage(out vec4 c, in vec2 f) { }",
        "#version 450\nvoid main() { gl_FragColor = vec4(1); }",
        "float f(sampler2D s) { return 1.0; } void mainImage(out vec4 c, in vec2 f) { c = vec4(f(iChannel9)); }",
        "void mainImage(out vec4 c, in vec2 f) { switch (1) { default: } c = vec4(1); }",
        "float k[] = float[](); void mainImage(out vec4 c, in vec2 f) { c = vec4(k[0]); }",
        "\u{feff}void mainImage(out vec4 c, in vec2 f) { float µ = 1.0; c = vec4(µ); }",
        &deep,
        &long,
    ];
    for c in cases {
        run(c);
    }
}

#[test]
fn absurd_nesting_is_refused_with_an_error() {
    let text = format!(
        "void mainImage(out vec4 c, in vec2 f) {{ c = vec4({}1.0{}); }}",
        "(".repeat(3000),
        ")".repeat(3000)
    );
    let user = SourceFile::new("deep.glsl", text);
    let err = harness::build(&user, None, &HarnessOptions::default()).unwrap_err();
    assert!(
        matches!(err, harness::HarnessError::TooDeep { .. }),
        "{err}"
    );
}

fn token() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "void",
        "mainImage",
        "main",
        "(",
        ")",
        "{",
        "}",
        ";",
        ",",
        "out",
        "in",
        "const",
        "vec4",
        "vec3",
        "vec2",
        "float",
        "int",
        "uint",
        "bool",
        "mat2",
        "sampler2D",
        "c",
        "f",
        "p",
        "=",
        "+",
        "-",
        "*",
        "<",
        "&&",
        "?",
        ":",
        "1.0",
        "2",
        "3u",
        "true",
        "return",
        "if",
        "else",
        "for",
        "switch",
        "case",
        "default",
        "break",
        "struct",
        "[",
        "]",
        ".",
        "xy",
        "modf",
        "texture",
        "iChannel0",
        "iTime",
        "iResolution",
        "\n#define X ",
        "\n#if 0\n",
        "\n#endif\n",
    ])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn token_soup_never_panics(body in prop::collection::vec(token(), 0..40)) {
        let text = format!("void mainImage(out vec4 c, in vec2 f) {{ {} }}\n{}", body.join(" "), body.join(" "));
        run(&text);
    }
}
