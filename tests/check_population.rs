//! Precision classes found by reading check's findings over the public Shadertoy passes (the
//! development half): each test is a shader written for it, in the shape of one class, and
//! asserts what check now says there (docs/rules.md).

use sdf_normals::check::{check_file, CheckOptions};
use sdf_normals::diagnostic::{Diagnostic, Severity};
use sdf_normals::source::SourceFile;

fn findings(src: &str) -> Vec<Diagnostic> {
    let report = check_file(
        &SourceFile::new("pass.glsl", src),
        None,
        // As a directory walk and the pre-commit hook check: a pass without a normal
        // function is no error.
        &CheckOptions {
            allow_no_normals: true,
            ..CheckOptions::default()
        },
    );
    assert!(report.error.is_none(), "{:?}", report.error);
    report.diagnostics
}

fn of<'a>(ds: &'a [Diagnostic], code: &str) -> Vec<&'a Diagnostic> {
    ds.iter().filter(|d| d.code == code).collect()
}

const SCENE: &str = "float map(vec3 p) { return length(p) - 1.0; }\n";

/// A central difference whose z side samples `+y`: certainly wrong code.
const ASYMMETRIC: &str = "
vec3 calcNormal(vec3 p) {
    vec2 e = vec2(0.001, 0.0);
    return normalize(vec3(map(p + e.xyy) - map(p - e.xyy),
                          map(p + e.yxy) - map(p - e.yxy),
                          map(p + e.yyx) - map(p + e.yxy)));
}
";

#[test]
fn a_wrong_normal_that_is_called_is_an_error() {
    let src = format!(
        "{SCENE}{ASYMMETRIC}void mainImage(out vec4 c, in vec2 f) {{\n    \
         vec3 n = calcNormal(vec3(f / 100.0, 2.0));\n    c = vec4(n * 0.5 + 0.5, 1.0);\n}}\n"
    );
    let ds = findings(&src);
    let sn002 = of(&ds, "SN002");
    assert_eq!(sn002.len(), 1, "{ds:#?}");
    assert_eq!(sn002[0].severity, Severity::Error);
}

#[test]
fn a_wrong_normal_that_nothing_calls_is_a_hint_that_says_so() {
    let src = format!(
        "{SCENE}{ASYMMETRIC}void mainImage(out vec4 c, in vec2 f) {{\n    \
         c = vec4(vec3(map(vec3(f / 100.0, 2.0))), 1.0);\n}}\n"
    );
    let ds = findings(&src);
    let sn002 = of(&ds, "SN002");
    assert_eq!(sn002.len(), 1, "{ds:#?}");
    assert_eq!(sn002[0].severity, Severity::Hint);
    let note = sn002[0].note.as_deref().unwrap_or("");
    assert!(note.contains("nothing calls `calcNormal`"), "{note}");
}

/// iq's loop at `h = 1e-5`: each vertex `0.5773*(±1, ±1, ±1)` lies 0.99993e-5 from the
/// point, which is the 1e-5 bound, not below it.
#[test]
fn a_tetrahedron_at_the_epsilon_bound_is_not_below_it() {
    let normal = |h: &str| {
        format!(
            "{SCENE}#define ZERO (min(iFrame,0))
vec3 calcNormal(vec3 pos) {{
    vec3 n = vec3(0.0);
    for (int i = ZERO; i < 4; i++) {{
        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);
        n += e*map(pos + {h}*e);
    }}
    return normalize(n);
}}
void mainImage(out vec4 c, in vec2 f) {{
    c = vec4(calcNormal(vec3(f / 100.0, 2.0)) * 0.5 + 0.5, 1.0);
}}
"
        )
    };
    let at = findings(&normal("0.00001"));
    assert!(of(&at, "SN101").is_empty(), "{at:#?}");
    // Half the bound is below it.
    let below = findings(&normal("0.000005"));
    let sn101 = of(&below, "SN101");
    assert_eq!(sn101.len(), 1, "{below:#?}");
    assert_eq!(sn101[0].severity, Severity::Warning);
}

/// The skip-centre shortcut with a threshold near the step: a hint, with the tilt.
#[test]
fn the_forward_shortcut_is_a_hint_with_its_tilt() {
    let src = format!(
        "{SCENE}vec3 calcNormal(vec3 p) {{
    vec2 e = vec2(0.001, 0.0);
    return normalize(vec3(map(p + e.xyy), map(p + e.yxy), map(p + e.yyx)));
}}
void mainImage(out vec4 c, in vec2 f) {{
    vec3 ro = vec3(0.0, 0.0, 3.0), rd = normalize(vec3(f / 400.0 - 0.5, -1.0));
    float t = 0.0;
    for (int i = 0; i < 64; i++) {{
        float h = map(ro + rd * t);
        if (h < 0.0005) break;
        t += h;
    }}
    vec3 n = calcNormal(ro + rd * t);
    c = vec4(vec3(max(dot(n, vec3(0.6, 0.7, 0.4)), 0.0)), 1.0);
}}
"
    );
    let ds = findings(&src);
    let sn005 = of(&ds, "SN005");
    assert_eq!(sn005.len(), 1, "{ds:#?}");
    assert_eq!(sn005[0].severity, Severity::Hint);
    assert!(sn005[0].message.contains("tilt"), "{}", sn005[0].message);
}

/// Shadertoy's own `st_assert` is defined for every pass: a pass that calls it lacks no
/// definition (no SN902), where any other function defined nowhere is one.
#[test]
fn st_assert_is_shadertoys_own() {
    let src = format!(
        "{SCENE}void mainImage(out vec4 c, in vec2 f) {{
    float d = map(vec3(f / 100.0, 2.0));
    st_assert(d > -1.0);
    c = vec4(vec3(d), 1.0);
}}
"
    );
    let ds = findings(&src);
    assert!(of(&ds, "SN902").is_empty(), "{ds:#?}");
    let undefined = findings(&src.replace("st_assert", "my_assert"));
    assert_eq!(of(&undefined, "SN902").len(), 1, "{undefined:#?}");
}

/// A name the pass defines but the tool cannot follow (macros nested in their own arguments,
/// 4 of 10 sampled SN902 warnings): a hint about the tool, never a warning that blocks a
/// commit. The severity the finding gives itself must survive the configuration step.
#[test]
fn a_name_defined_through_nested_macros_is_a_hint() {
    let src = "
#define SHARP(a, b) (-max(a, b))
#define FLIP(x) SHARP(x, x)
#define BOTH(a, b) FLIP(SHARP(a, b))
#define EITHER(a, b) SHARP(FLIP(a), FLIP(b))
#define ODD(a, b) BOTH(EITHER(a, b), SHARP(a, b))
void mainImage(out vec4 o, in vec2 u) {
    vec2 p = (u + u - iResolution.xy) / iResolution.y;
    float t = ODD(length(p) - 0.5, p.x);
    o = vec4(vec3(smoothstep(0.0, 0.01, t)), 1.0);
}
";
    let ds = findings(src);
    let found = of(&ds, "SN902");
    assert_eq!(found.len(), 1, "{ds:#?}");
    assert_eq!(found[0].severity, Severity::Hint, "{:?}", found[0]);
    assert!(
        found[0].message.contains("defined in this pass"),
        "{}",
        found[0].message
    );
    // A name defined nowhere stays a warning.
    let ds = findings("void mainImage(out vec4 o, in vec2 u) { o = vec4(hueOf(u.x), 1.0); }");
    let found = of(&ds, "SN902");
    assert_eq!(found.len(), 1, "{ds:#?}");
    assert_eq!(found[0].severity, Severity::Warning);
}
