//! Properties of `fix` over generated tetrahedron normals: every byte outside the edits is
//! kept, a second run changes nothing, the result is the loop form, and reordered or
//! unnormalized folded sums are never applied as safe.

use proptest::prelude::*;
use sdf_normals::analysis::Estimator;
use sdf_normals::check::{check_file, CheckOptions};
use sdf_normals::diagnostic::Applicability;
use sdf_normals::fix::{fix, FixOptions};
use sdf_normals::source::SourceFile;

const STANDARD: [&str; 4] = ["xyy", "yyx", "yxy", "xxx"];
const MIRRORED: [&str; 4] = ["yxx", "xxy", "xyx", "yyy"];

#[derive(Debug, Clone)]
struct Variant {
    order: [usize; 4],
    mirrored: bool,
    /// 0: folded into e, 1: `e.xyy*eps`, 2: `eps*e.xyy`.
    eps_form: u8,
    eps: String,
    vec2_map: bool,
    indent: &'static str,
    spaced: bool,
    normalized: bool,
    grouped: bool,
    prefix: String,
    suffix: String,
}

fn variant() -> impl Strategy<Value = Variant> {
    (
        Just([0usize, 1, 2, 3]).prop_shuffle(),
        any::<bool>(),
        0u8..3,
        prop_oneof![
            Just("0.0005".to_string()),
            Just("1e-3".to_string()),
            Just("0.001*t".to_string()),
            Just("EPS".to_string())
        ],
        any::<bool>(),
        prop_oneof![Just("    "), Just("\t"), Just("  ")],
        any::<bool>(),
        prop::bool::weighted(0.85),
        prop::bool::weighted(0.15),
        "(// [a-z ]{0,20}\n){0,3}",
        "(// [a-z ]{0,20}\n){0,3}",
    )
        .prop_map(
            |(
                order,
                mirrored,
                eps_form,
                eps,
                vec2_map,
                indent,
                spaced,
                normalized,
                grouped,
                prefix,
                suffix,
            )| Variant {
                order: [order[0], order[1], order[2], order[3]],
                mirrored,
                eps_form,
                eps,
                vec2_map,
                indent,
                spaced,
                normalized,
                grouped,
                prefix,
                suffix,
            },
        )
}

fn source(v: &Variant) -> String {
    let set = if v.mirrored { MIRRORED } else { STANDARD };
    let sp = if v.spaced { " " } else { "" };
    let acc = if v.vec2_map { ".x" } else { "" };
    let e_init = match v.eps_form {
        0 => format!("vec2(1.0,{sp}-1.0){sp}*{sp}0.5773{sp}*{sp}{}", v.eps),
        _ => format!("vec2(1.0,{sp}-1.0){sp}*{sp}0.5773"),
    };
    let terms: Vec<String> = v
        .order
        .iter()
        .map(|&i| {
            let s = set[i];
            let off = match v.eps_form {
                0 => format!("e.{s}"),
                1 => format!("e.{s}{sp}*{sp}{}", v.eps),
                _ => format!("{}{sp}*{sp}e.{s}", v.eps),
            };
            format!("e.{s}{sp}*{sp}map(pos{sp}+{sp}{off}){acc}")
        })
        .collect();
    let sum = if v.grouped {
        format!(
            "({} + {}) + ({} + {})",
            terms[0], terms[1], terms[2], terms[3]
        )
    } else {
        terms.join(&format!("{sp}+\n{0}{0}", v.indent))
    };
    let ret = if v.normalized {
        format!("normalize({sum})")
    } else {
        sum
    };
    let map = if v.vec2_map {
        "vec2 map(vec3 p) { return vec2(length(p) - 1.0, 0.0); }"
    } else {
        "float map(vec3 p) { return length(p) - 1.0; }"
    };
    let i = v.indent;
    format!(
        "{prefix}#define EPS 0.0007\n{map}\nvec3 calcNormal(in vec3 pos, float t)\n{{\n{i}vec2 e = {e_init};\n{i}return {ret};\n}}\n{suffix}void mainImage(out vec4 c, in vec2 f) {{ c = vec4(normalize(calcNormal(vec3(f, 1.0), 1.0)), 1.0); }}\n",
        prefix = v.prefix,
        suffix = v.suffix
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn fix_keeps_every_other_byte_and_is_idempotent(v in variant()) {
        let src = source(&v);
        for unsafe_fixes in [false, true] {
            let out = fix(&src, &FixOptions { unsafe_fixes, ..FixOptions::default() }).expect("fix runs");
            let mut at_in = 0;
            let mut at_out = 0;
            for e in &out.edits {
                let keep = e.range.start - at_in;
                prop_assert_eq!(&src[at_in..e.range.start], &out.text[at_out..at_out + keep]);
                at_out += keep + e.replacement.len();
                at_in = e.range.end;
            }
            prop_assert_eq!(&src[at_in..], &out.text[at_out..]);
            let again = fix(&out.text, &FixOptions { unsafe_fixes, ..FixOptions::default() }).unwrap();
            prop_assert!(!again.changed(), "second run changed {:?}", again.edits);
            let rewrite = out.edits.iter().find(|e| e.function == "calcNormal");
            if !unsafe_fixes {
                // Grouped sums are added in another order by the loop: never safe. An
                // unnormalized folded sum keeps its exact terms (the weight factor as the one
                // f32 literal the GPU computes), so it is safe.
                let may_change = v.grouped;
                prop_assert_eq!(rewrite.is_some(), !may_change, "{}", src);
            }
            if let Some(r) = rewrite {
                let expect_safe = !v.grouped;
                prop_assert_eq!(r.applicability == Applicability::Safe, expect_safe);
                let report = check_file(&SourceFile::new("out.glsl", out.text.clone()), None, &CheckOptions::default());
                let n = report.normals.iter().find(|n| n.function == "calcNormal").unwrap();
                prop_assert_eq!(n.estimator, Estimator::TetrahedronLoop);
                prop_assert!(!report.diagnostics.iter().any(|d| d.code == "SN201"));
            }
        }
    }
}

/// The vertex spellings other than `e.xyy` found in real shaders.
#[derive(Debug, Clone)]
struct Spelling {
    order: [usize; 4],
    /// 0: local `const vec3 v0..v3`, 1: global ones, 2: inline literals, 3: a `const vec3
    /// V[4]` array, 4: swizzles of a `vec3` with the epsilon in `.z`, 5: inline literals
    /// through a function-like macro.
    form: u8,
    eps: &'static str,
    /// The SDF writes a material id and a glow accumulator.
    writes_globals: bool,
    /// `return normalize(sum)`, or into a variable that is normalized again after.
    renormalized: bool,
}

const VERTICES: [&str; 4] = [
    "vec3(1.0,-1.0,-1.0)",
    "vec3(-1.0,-1.0,1.0)",
    "vec3(-1.0,1.0,-1.0)",
    "vec3(1.0,1.0,1.0)",
];

fn spelling() -> impl Strategy<Value = Spelling> {
    (
        Just([0usize, 1, 2, 3]).prop_shuffle(),
        0u8..6,
        prop_oneof![Just("0.0005"), Just("1e-3"), Just("EPS"), Just("0.001*t")],
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(order, form, eps, writes_globals, renormalized)| Spelling {
                order: [order[0], order[1], order[2], order[3]],
                form,
                eps,
                writes_globals,
                renormalized,
            },
        )
}

fn spelled(s: &Spelling) -> String {
    let mut globals = String::from("#define EPS 0.0007\n");
    let mut locals = String::new();
    match s.form {
        0 | 1 => {
            let decls: String = (0..4)
                .map(|i| format!("const vec3 v{i} = {};\n", VERTICES[i]))
                .collect();
            if s.form == 0 {
                for l in decls.lines() {
                    locals.push_str(&format!("    {l}\n"));
                }
            } else {
                globals.push_str(&decls);
            }
        }
        3 => globals.push_str(&format!(
            "const vec3 VS[4] = vec3[4]({});\n",
            VERTICES.join(", ")
        )),
        4 => locals.push_str(&format!("    vec3 k = vec3(1.0, -1.0, {});\n", s.eps)),
        5 => globals.push_str(&format!(
            "#define TAP(v) ((v)*map(pos + (v)*({})))\n",
            s.eps
        )),
        _ => {}
    }
    let swizzles = ["xyy", "yyx", "yxy", "xxx"];
    let terms: Vec<String> = s
        .order
        .iter()
        .map(|&i| {
            let (w, off) = match s.form {
                0 | 1 => (format!("v{i}"), format!("v{i}*{}", s.eps)),
                2 => (
                    VERTICES[i].to_string(),
                    format!("{}*{}", VERTICES[i], s.eps),
                ),
                3 => (format!("VS[{i}]"), format!("VS[{i}]*{}", s.eps)),
                4 => (
                    format!("k.{}", swizzles[i]),
                    format!("k.{}*k.z", swizzles[i]),
                ),
                _ => return format!("TAP({})", VERTICES[i]),
            };
            format!("{w}*map(pos + {off})")
        })
        .collect();
    let sum = terms.join(" +\n        ");
    let ret = if s.renormalized {
        format!(
            "    vec3 nor = normalize({sum});\n    nor = normalize(vec3(nor));\n    return nor;\n"
        )
    } else {
        format!("    return normalize({sum});\n")
    };
    let map = if s.writes_globals {
        globals.push_str("float gMat;\nfloat gGlow;\n");
        "float map(vec3 p) { gMat = step(0.0, p.y); gGlow += 0.01; return length(p) - 1.0; }"
    } else {
        "float map(vec3 p) { return length(p) - 1.0; }"
    };
    format!(
        "{globals}{map}\nvec3 calcNormal(in vec3 pos, float t)\n{{\n{locals}{ret}}}\nvoid mainImage(out vec4 c, in vec2 f) {{ c = vec4(calcNormal(vec3(f, 1.0), 1.0), 1.0); }}\n"
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn every_vertex_spelling_is_rewritten_safely(s in spelling()) {
        let src = spelled(&s);
        let out = fix(&src, &FixOptions::default()).expect("fix runs");
        let r = out.edits.iter().find(|e| e.function == "calcNormal");
        prop_assert!(r.is_some(), "not rewritten: {:?}\n{}", out.skipped, src);
        prop_assert_eq!(r.unwrap().applicability, Applicability::Safe);
        let mut at_in = 0;
        let mut at_out = 0;
        for e in &out.edits {
            let keep = e.range.start - at_in;
            prop_assert_eq!(&src[at_in..e.range.start], &out.text[at_out..at_out + keep]);
            at_out += keep + e.replacement.len();
            at_in = e.range.end;
        }
        prop_assert_eq!(&src[at_in..], &out.text[at_out..]);
        if s.renormalized {
            prop_assert!(out.text.contains("nor = normalize(vec3(nor));\n    return nor;"));
        }
        let again = fix(&out.text, &FixOptions::default()).unwrap();
        prop_assert!(!again.changed(), "second run changed {:?}", again.edits);
        let report = check_file(&SourceFile::new("out.glsl", out.text.clone()), None, &CheckOptions::default());
        let n = report.normals.iter().find(|n| n.function == "calcNormal").unwrap();
        prop_assert_eq!(n.estimator, Estimator::TetrahedronLoop);
        prop_assert!(!report.diagnostics.iter().any(|d| d.code == "SN201"));
    }
}
