//! The huge and hostile inputs of `tests/hostile.rs`, built in one place so that the bench
//! that measures their time and memory (`benches/hostile.rs`, which includes this file by path)
//! runs exactly what the tests check.

#![allow(dead_code)]

/// A map, a central-difference normal that uses it, and nothing else: `check` finds one normal
/// function (SN401, a hint), `fix` has nothing to do.
pub const SCENE: &str = "float map(vec3 p){ return length(p)-1.0; }
vec3 calcNormal(vec3 p){ vec2 e=vec2(1e-3,0.0); return normalize(vec3(map(p+e.xyy)-map(p-e.xyy),map(p+e.yxy)-map(p-e.yxy),map(p+e.yyx)-map(p-e.yyx))); }
";

/// [`SCENE`] repeated to 20 MB.
pub fn twenty_megabytes() -> String {
    SCENE.repeat(20 * 1024 * 1024 / SCENE.len() + 1)
}

/// 100,000 one-line functions, then [`SCENE`] (its normal on line 100,002): 3.4 MB.
pub fn hundred_thousand_functions() -> String {
    let mut src = String::with_capacity(3_500_000);
    for i in 0..100_000 {
        src.push_str(&format!("float f{i}(vec3 p){{return p.x;}}\n"));
    }
    src.push_str(SCENE);
    src
}

/// [`SCENE`], then an expression in 100,000 brackets (line 3; the 2,049th bracket, counting
/// the function's `{`, at column 2,067).
pub fn nested() -> String {
    format!(
        "{SCENE}float g() {{ return {}1.0{}; }}\n",
        "(".repeat(100_000),
        ")".repeat(100_000)
    )
}

/// The same depth from macros that open and close a bracket (the first use on line 5, column
/// 20).
pub fn nested_by_macro() -> String {
    format!(
        "#define O (\n#define C )\n{SCENE}float g() {{ return {}1.0{}; }}\n",
        "O ".repeat(100_000),
        " C".repeat(100_000)
    )
}

/// Thirty macros that each use the next twice: `M1` (line 32, column 26) expands to 2^30
/// tokens.
pub fn exponential_macro() -> String {
    let mut src = String::new();
    for i in 1..=30 {
        src.push_str(&format!("#define M{i} M{n} M{n}\n", n = i + 1));
    }
    src.push_str("#define M31 x\nfloat g(float x){ return M1; }\n");
    src.push_str(SCENE);
    src
}

/// A file named `self.glsl` that includes itself, without and with the extension that enables
/// `#include`.
pub fn includes_itself(with_extension: bool) -> String {
    let ext = if with_extension {
        "#extension GL_GOOGLE_include_directive : require\n"
    } else {
        ""
    };
    format!("{ext}#include \"self.glsl\"\n{SCENE}")
}

/// [`SCENE`], then comments with Latin-1 bytes (the first bad byte on line 3, column 7).
pub fn latin1_comment() -> Vec<u8> {
    let mut src = SCENE.as_bytes().to_vec();
    src.extend_from_slice(b"/* caf\xe9 \xff\xfe */\n");
    src.extend_from_slice(b"// and \xc3 here\n");
    src
}

/// `tetrahedron` (the text of `fixtures/check/tetrahedron.glsl`, which `fix` rewrites), then
/// 20,000 functions that keep `fix` busy for a while.
pub fn busy_fix(tetrahedron: &str) -> String {
    let mut src = tetrahedron.to_string();
    for i in 0..20_000 {
        src.push_str(&format!("float pad{i}(vec3 p){{return p.x;}}\n"));
    }
    src
}
