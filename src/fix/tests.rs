//! Rewrites of every tetrahedron form, checked byte for byte.

use super::*;
use crate::rewrite::user_spelling;
use crate::source::SourceFile;

const MAP: &str = "float map(vec3 p){ return length(p)-1.0; }\n";

fn fixed(src: &str, unsafe_fixes: bool) -> FixOutcome {
    fix(
        src,
        &FixOptions {
            unsafe_fixes,
            ..FixOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("fix failed: {e}\n{src}"))
}

#[test]
fn classic_tetrahedron_becomes_the_loop() {
    let src = format!(
        "{MAP}vec3 calcNormal( in vec3 pos )
{{
    float eps = 0.0005;
    vec2 e = vec2(1.0,-1.0)*0.5773;
    return normalize( e.xyy*map( pos + e.xyy*eps ) +
                      e.yyx*map( pos + e.yyx*eps ) +
                      e.yxy*map( pos + e.yxy*eps ) +
                      e.xxx*map( pos + e.xxx*eps ) );
}}
"
    );
    let out = fixed(&src, false);
    let expected = format!(
        "{MAP}#define ZERO (min(iFrame,0))
vec3 calcNormal( in vec3 pos )
{{
    float eps = 0.0005;
    vec3 n = vec3(0.0);
    for( int i=ZERO; i<4; i++ )
    {{
        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);
        n += e*map(pos+e*eps);
    }}
    return normalize( n );
}}
"
    );
    // Only the sum is replaced: the user's `normalize( ... )` spacing stays.
    assert_eq!(out.text, expected);
    assert!(out
        .edits
        .iter()
        .all(|e| e.applicability == Applicability::Safe));
    let again = fixed(&out.text, false);
    assert!(!again.changed(), "fix is idempotent");
}

#[test]
fn a_file_with_one_rewrite_is_parsed_once_and_its_rewrite_proved_once() {
    // Before, the rewrite was proved on its own and then the same text proved again.
    let marker = "parse-count-marker-fix-once";
    crate::parse::counted::watch(marker);
    let src = format!(
        "// {marker}\n{MAP}vec3 calcNormal(vec3 p) {{\n    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;\n    return normalize(e.xyy*map(p+e.xyy) + e.yyx*map(p+e.yyx) + e.yxy*map(p+e.yxy) + e.xxx*map(p+e.xxx));\n}}\n"
    );
    let out = fixed(&src, false);
    assert!(out.changed());
    assert_eq!(crate::parse::counted::parses(marker), 2);
}

#[test]
fn folded_adaptive_epsilon_keeps_the_expression() {
    let src = format!(
        "{MAP}vec3 calcNormal( in vec3 pos, float t )
{{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.001*t;
    return normalize( e.xyy*map( pos + e.xyy ) + e.yyx*map( pos + e.yyx ) + e.yxy*map( pos + e.yxy ) + e.xxx*map( pos + e.xxx ) );
}}
"
    );
    let out = fixed(&src, false);
    assert!(
        out.text.contains("n += e*map(pos+0.001*t*e);"),
        "{}",
        out.text
    );
    assert!(!out.text.contains("vec2 e"), "{}", out.text);
}

#[test]
fn sign_flipped_order_gets_its_own_bits() {
    let src = format!(
        "{MAP}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
    return normalize(e.yxx*map(p + e.yxx) + e.xxy*map(p + e.xxy) + e.xyx*map(p + e.xyx) + e.yyy*map(p + e.yyy));
}}
"
    );
    let out = fixed(&src, false);
    // yxx=(-,+,+) xxy=(+,+,-) xyx=(+,-,+) yyy=(-,-,-): x bits 0110=6, y 0011=3, z 0101=5.
    assert!(
        out.text.contains("vec3(((6>>i)&1),((3>>i)&1),((5>>i)&1))"),
        "{}",
        out.text
    );
}

#[test]
fn not_normalized_folded_keeps_the_exact_weights() {
    // The result is not normalized, so the loop must keep each term exactly: its direction
    // carries the weight factor (`0.5773*0.0005`, as the one f32 literal the GPU computes) and
    // samples at `p+e`. Before, the loop's terms were the bare vertex, a multiple of the
    // source's, and the fix was unsafe.
    let src = format!(
        "{MAP}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
    return e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) + e.yxy*map(p + e.yxy) + e.xxx*map(p + e.xxx);
}}
vec3 shade(vec3 p) {{ return normalize(calcNormal(p)); }}
"
    );
    let out = fixed(&src, false);
    let rewrite = out
        .edits
        .iter()
        .find(|e| e.function == "calcNormal")
        .unwrap_or_else(|| panic!("{:?}", out.skipped));
    assert_eq!(rewrite.applicability, Applicability::Safe);
    assert!(
        rewrite
            .replacement
            .contains("vec3 e = 2.8865002e-4*(2.0*vec3("),
        "{}",
        rewrite.replacement
    );
    assert!(
        rewrite.replacement.contains("n += e*map(p+e);"),
        "{}",
        rewrite.replacement
    );
    assert!(
        rewrite.replacement.ends_with("return n"),
        "{}",
        rewrite.replacement
    );
}

#[test]
fn literal_loop_start_uses_zero() {
    let src = format!("{MAP}{}", loop_normal("calcNormal", "0"));
    let out = fixed(&src, false);
    assert!(
        out.text.contains("for (int i = ZERO; i < 4; i++)"),
        "{}",
        out.text
    );
    assert!(
        out.text
            .contains("#define ZERO (min(iFrame,0))\nvec3 calcNormal"),
        "{}",
        out.text
    );
}

#[test]
fn constant_zero_macro_is_redefined() {
    let src = format!(
        "#define ZERO 0\n{MAP}vec3 calcNormal(vec3 p)
{{
    vec3 n = vec3(0.0);
    for (int i = ZERO; i < 4; i++) {{
        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);
        n += e*map(p+0.0005*e);
    }}
    return normalize(n);
}}
"
    );
    let out = fixed(&src, false);
    assert!(
        out.text.starts_with("#define ZERO (min(iFrame,0))\n"),
        "{}",
        out.text
    );
    assert_eq!(out.text.len(), src.len() + "(min(iFrame,0))".len() - 1);
}

#[test]
fn rewrite_at_a_constant_zero_macro_redefines_it() {
    // Found by fuzzing: with `#define ZERO 0` and no loop already starting at it, the rewrite
    // started its loop at the constant and nothing redefined it (a second run then did).
    let src = format!(
        "#define ZERO 0\n{MAP}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
    return normalize(e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) + e.yxy*map(p + e.yxy) + e.xxx*map(p + e.xxx));
}}
"
    );
    let out = fixed(&src, false);
    assert!(
        out.text.starts_with("#define ZERO (min(iFrame,0))\n"),
        "{}",
        out.text
    );
    assert!(
        out.text.contains("for( int i=ZERO; i<4; i++ )"),
        "{}",
        out.text
    );
    assert_eq!(
        out.edits.iter().map(|e| e.code).collect::<Vec<_>>(),
        ["SN203", "SN201"]
    );
    assert!(!fixed(&out.text, false).changed());

    // Where the constant must stay one (an array size), redefining it is unsafe, and so is the
    // rewrite that relies on it.
    let sized = format!("{src}float k[ZERO+1];\n");
    let out = fixed(&sized, false);
    assert!(!out.changed(), "{}", out.text);
    assert!(
        out.skipped
            .iter()
            .any(|s| s.code == "SN201" && s.reason.contains("constant until SN203")),
        "{:?}",
        out.skipped
    );
    let out = fixed(&sized, true);
    assert_eq!(out.edits.len(), 2, "{:?}", out.edits);
    assert!(!fixed(&out.text, true).changed());

    // With SN203 switched off the macro cannot be redefined, so the rewrite waits too.
    let no_sn203 = crate::rules::RuleSettings {
        ignore: vec!["SN203".into()],
        ..Default::default()
    };
    let opts = FixOptions {
        rules: no_sn203,
        ..FixOptions::default()
    };
    let out = fix(&src, &opts).unwrap();
    assert!(!out.changed(), "{}", out.text);
    assert!(
        out.skipped
            .iter()
            .any(|s| s.code == "SN201" && s.reason.contains("constant until SN203")),
        "{:?}",
        out.skipped
    );
}

/// The findings `check` reports on `src`, with every rule.
fn reported(src: &str) -> Vec<crate::diagnostic::Diagnostic> {
    let file = SourceFile::new("<input>", src);
    let composed = crate::source::compose::compose(&file, None);
    let unit = parse::parse(composed).unwrap();
    let analysis = analysis::analyze(&unit);
    crate::rules::run(&analysis, &file, &RuleSettings::default())
}

/// A loop-form normal named `name` whose loop starts at `start`.
fn loop_normal(name: &str, start: &str) -> String {
    format!(
        "vec3 {name}(vec3 p)
{{
    vec3 n = vec3(0.0);
    for (int i = {start}; i < 4; i++) {{
        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);
        n += e*map(p+0.0005*e);
    }}
    return normalize(n);
}}
"
    )
}

#[test]
fn fix_applies_the_edit_the_finding_carries() {
    let src = format!("{MAP}{}", loop_normal("calcNormal", "0"));
    let found = reported(&src);
    let sn202 = found.iter().find(|d| d.code == "SN202").unwrap();
    let carried = sn202.fix.as_ref().expect("SN202 carries its fix").edit();
    assert_eq!(&src[carried.range.clone()], "0");
    assert_eq!(carried.replacement, "ZERO");
    let out = fixed(&src, false);
    assert!(out.edits.contains(carried), "{:?}", out.edits);
}

#[test]
fn a_constant_macro_reported_on_a_later_loop_is_fixed() {
    // Both loops start at one `#define ZERO 0`, and the first one's finding is suppressed:
    // check reports the second as fixable, so fix redefines the macro. (Fix once kept the
    // edit only where its rewrite had been planned: the first loop.)
    let src = format!(
        "#define ZERO 0\n{MAP}// sdf-normals: allow(SN203)\n{}{}",
        loop_normal("calcNormal", "ZERO"),
        loop_normal("calcNormal2", "ZERO")
    );
    let found: Vec<_> = reported(&src)
        .into_iter()
        .filter(|d| d.code == "SN203")
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].applicability(), Some(Applicability::Safe));
    let out = fixed(&src, false);
    assert_eq!(
        out.edits.iter().map(|e| e.code).collect::<Vec<_>>(),
        ["SN203"],
        "{}",
        out.text
    );
    assert!(out.text.starts_with("#define ZERO (min(iFrame,0))\n"));
}

#[test]
fn a_constant_macro_fix_cannot_build_says_so() {
    // Without an iFrame to build a runtime zero from, check does not offer the SN203 fix
    // that fix cannot make, and says why.
    let src = format!(
        "#version 300 es\nprecision highp float;\n#define ZERO 0\n{MAP}{}",
        loop_normal("calcNormal", "ZERO")
    );
    let found = reported(&src);
    let sn203 = found.iter().find(|d| d.code == "SN203").unwrap();
    assert_eq!(sn203.fix, None);
    assert!(
        sn203
            .note
            .as_deref()
            .is_some_and(|n| n.contains("no iFrame")),
        "{sn203:?}"
    );
    let out = fixed(&src, false);
    assert!(!out.changed());
    assert!(
        out.skipped.iter().any(|s| s.code == "SN203"),
        "{:?}",
        out.skipped
    );
}

/// Runs the proof on the tetrahedron of `MAP` with its body replaced by `replacement`, as if
/// the planner had produced it.
fn prove_replacement(replacement: &str) -> Result<(), FixError> {
    let src = format!(
        "{MAP}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
    return normalize(e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) + e.yxy*map(p + e.yxy) + e.xxx*map(p + e.xxx));
}}
"
    );
    prove_in(&src, replacement)
}

/// Runs the proof on `calcNormal` of `src`, whose body starts with `    vec2 e` and ends at the
/// file's last `}`, with that body replaced by `replacement`.
fn prove_in(src: &str, replacement: &str) -> Result<(), FixError> {
    let file = SourceFile::new("t.glsl", src);
    let replacement = replacement.to_string();
    crate::parse::with_large_stack(move || {
        let unit = crate::parse::parse(compose(&file, None)).unwrap();
        let analysis = analysis::analyze(&unit);
        let start = file.text().find("    vec2 e").unwrap();
        let end = file.text().rfind('}').unwrap();
        let edits = vec![Edit {
            code: "SN201",
            function: "calcNormal".into(),
            range: start..end,
            replacement,
            applicability: Applicability::Safe,
        }];
        let rewritten = apply(file.text(), &edits);
        verify::rewritten(&verify::Original::of(&analysis), &edits, &rewritten, None)
    })
}

#[test]
fn a_rewrite_that_does_not_parse_is_refused() {
    // A planner bug that drops a brace: the proof must catch it.
    match prove_replacement("    for( int i=0; i<4; i++ ) { \n") {
        Err(FixError::Rewrite { message }) => {
            assert!(message.contains("does not parse"), "{message}")
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn a_rewrite_that_moves_a_sample_is_refused() {
    // The loop with the wrong epsilon (0.001 instead of 0.0005).
    let moved = "    vec3 n = vec3(0.0);\n    for( int i=min(iFrame,0); i<4; i++ ) {\n        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);\n        n += e*map(p+0.001*e);\n    }\n    return normalize(n);\n";
    match prove_replacement(moved) {
        Err(FixError::Rewrite { message }) => {
            assert!(message.contains("different offset"), "{message}")
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let exact = moved.replace("0.001*e", "0.0005*e");
    assert_eq!(
        prove_replacement(&exact),
        Ok(()),
        "the correct loop passes the same proof"
    );
}

#[test]
fn replacements_spell_renamed_locals_as_the_user_did_or_decline() {
    // `d` hides `struct d` in both files; the front end parses `d_v`.
    let common = SourceFile::new(
        "common.glsl",
        "struct d { float v; };\nfloat g() { float d = 1.0; return d; }",
    );
    let user = SourceFile::new("u.glsl", "float f() { float d = 2.0; return d * 0.5; }");
    let composed = compose(&user, Some(&common));
    assert!(composed.text().contains("return d_v * 0.5;"));
    assert_eq!(
        user_spelling(&composed, &user, "x = d_v * 0.5; d_vx;").unwrap(),
        "x = d * 0.5; d_vx;"
    );
    // A fresh name that only stands for a name of the Common tab cannot be written here.
    let common = SourceFile::new(
        "common.glsl",
        "struct d { float v; };\nfloat g() { float d = 1.0; return d; }",
    );
    let user = SourceFile::new("u.glsl", "float f() { return g(); }");
    let composed = compose(&user, Some(&common));
    let err = user_spelling(&composed, &user, "d_v + 1.0").unwrap_err();
    assert!(err.contains("Common tab"), "{err}");
    // Nothing renamed: the replacement is kept as it is.
    let plain = compose(&SourceFile::new("p.glsl", "float d_v;"), None);
    assert_eq!(user_spelling(&plain, &user, "d_v").unwrap(), "d_v");
}

#[test]
fn one_run_of_the_rules_says_which_normal_a_comment_keeps_from_the_fix() {
    // Two unrolled tetrahedra; a comment allows SN201 on the second only.
    let tetra = |name: &str| {
        format!(
            "vec3 {name}(vec3 p){{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
    return normalize(e.xyy*map(p+e.xyy) + e.yyx*map(p+e.yyx) + e.yxy*map(p+e.yxy) + e.xxx*map(p+e.xxx));
}}
"
        )
    };
    let src = format!(
        "{MAP}{}// sdf-normals: allow(SN201)\n{}",
        tetra("nA"),
        tetra("nB")
    );
    let file = SourceFile::new("t.glsl", src.as_str());
    let unit = parse::parse(compose(&file, None)).unwrap();
    let analysis = analysis::analyze(&unit);
    let settings = RuleSettings::default();
    let linter = Linter::new(&analysis, &file, &settings);
    let found = linter.findings_by_function();
    assert!(found.reported_on.contains(&("SN201", "nA".to_string())));
    assert!(!found.reported_on.contains(&("SN201", "nB".to_string())));
    assert_eq!(
        found.diagnostics,
        crate::rules::run(&analysis, &file, &settings)
    );
    // fix follows it: the first becomes the loop, the allowed one is left as written.
    let out = fixed(&src, false);
    // (The `#define ZERO` line the loop needs is an edit of no function.)
    let functions: Vec<&str> = out.edits.iter().map(|e| e.function.as_str()).collect();
    assert_eq!(functions, ["", "nA"], "{:?}", out.edits);
    assert!(out.text.contains(&tetra("nB")), "{}", out.text);
}

/// A scene that takes a time beside the point, `vec4(p, t)`.
const MAP4: &str = "float map4(vec4 q){ return length(q.xyz)-1.0+0.05*sin(q.w); }\n";

#[test]
fn a_position_inside_a_vec4_is_rebuilt_in_the_loop() {
    let src = format!(
        "{MAP4}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.0005;
    return normalize(e.xyy*map4(vec4(p + e.xyy, iTime)) + e.yyx*map4(vec4(p + e.yyx, iTime)) +
                     e.yxy*map4(vec4(p + e.yxy, iTime)) + e.xxx*map4(vec4(p + e.xxx, iTime)));
}}
"
    );
    let out = fixed(&src, false);
    let expected = format!(
        "{MAP4}#define ZERO (min(iFrame,0))
vec3 calcNormal(vec3 p)
{{
    vec3 n = vec3(0.0);
    for( int i=ZERO; i<4; i++ )
    {{
        vec3 e = 2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0;
        n += e*map4(vec4(p+0.0005*e, iTime));
    }}
    return normalize(n);
}}
"
    );
    // The wrapper's other argument (`iTime`) is the user's text, as all four samples wrote it.
    assert_eq!(out.text, expected);
    assert!(out.skipped.is_empty(), "{:?}", out.skipped);
    assert!(!fixed(&out.text, false).changed(), "fix is idempotent");
}

#[test]
fn a_position_inside_a_struct_is_rebuilt_in_the_loop() {
    let src = "struct Ray { vec3 o; vec3 d; };
float sceneR(Ray r){ return length(r.o)-1.0+0.01*dot(r.d, r.o); }
vec3 calcNormal(vec3 p, vec3 rd)
{
    vec2 e = vec2(1.0,-1.0)*0.001;
    return normalize(e.xyy*sceneR(Ray(p + e.xyy, rd)) + e.yyx*sceneR(Ray(p + e.yyx, rd)) +
                     e.yxy*sceneR(Ray(p + e.yxy, rd)) + e.xxx*sceneR(Ray(p + e.xxx, rd)));
}
";
    let out = fixed(src, false);
    assert!(
        out.text
            .contains("        n += e*sceneR(Ray(p+0.001*e, rd));\n"),
        "{}",
        out.text
    );
    assert!(out.skipped.is_empty(), "{:?}", out.skipped);
}

#[test]
fn wrappers_built_differently_are_declined_with_a_note_naming_both() {
    // One sample passes another time: no single loop body builds all four values.
    let src = format!(
        "{MAP4}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.0005;
    return normalize(e.xyy*map4(vec4(p + e.xyy, iTime)) + e.yyx*map4(vec4(p + e.yyx, iTime)) +
                     e.yxy*map4(vec4(p + e.yxy, iTime)) + e.xxx*map4(vec4(p + e.xxx, 0.0)));
}}
"
    );
    let out = fixed(&src, true);
    assert!(!out.changed(), "{}", out.text);
    let why = out
        .skipped
        .iter()
        .find(|s| s.code == "SN201")
        .map(|s| s.reason.as_str())
        .unwrap_or_else(|| panic!("no SN201 note: {:?}", out.skipped));
    assert!(
        why.contains("`vec4(p + e.xyy, iTime)` and `vec4(p + e.xxx, 0.0)`"),
        "{why}"
    );
}

#[test]
fn a_loop_that_rebuilds_the_wrapper_wrongly_is_refused() {
    let src = format!(
        "{MAP4}vec3 calcNormal(vec3 p)
{{
    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
    return normalize(e.xyy*map4(vec4(p + e.xyy, iTime)) + e.yyx*map4(vec4(p + e.yyx, iTime)) + e.yxy*map4(vec4(p + e.yxy, iTime)) + e.xxx*map4(vec4(p + e.xxx, iTime)));
}}
"
    );
    let body = |w: &str| {
        format!("    vec3 n = vec3(0.0);\n    for( int i=min(iFrame,0); i<4; i++ ) {{\n        vec3 e = 0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0);\n        n += e*map4({w});\n    }}\n    return normalize(n);\n")
    };
    // Another fourth component, a constant or shifted: each is another scene.
    for wrong in ["vec4(p+0.0005*e, 0.0)", "vec4(p+0.0005*e, iTime+1.0)"] {
        match prove_in(&src, &body(wrong)) {
            Err(FixError::Rewrite { message }) => {
                assert!(
                    message.contains("different value beside the position"),
                    "{message}"
                )
            }
            other => panic!("expected a refusal of {wrong}, got {other:?}"),
        }
    }
    assert_eq!(
        prove_in(&src, &body("vec4(p+0.0005*e, iTime)")),
        Ok(()),
        "the right rebuild passes the same proof"
    );
}
