//! `fix` on the spellings of an unrolled tetrahedron found in real shaders (fixtures/fix/, one
//! row each in its README): named vertices (local and global), inline literals, a const array,
//! a vec3 swizzle with the epsilon in `.z`, an SDF that writes globals, a `ZERO` defined after
//! the function, a result transformed after `normalize`, an SDF that samples a texture,
//! samples written through a function-like macro, the samples kept in a `vec4` and combined
//! linearly (three spellings), an SDF overload with an `out` parameter the normal does not
//! call, a gradient whose weights carry the epsilon, and the position passed inside a `vec4`
//! or a struct built around it. Each is rewritten by default,
//! re-checked as `tetrahedron_loop`, idempotent, and verified on lavapipe.

use std::time::Duration;

use sdf_normals::analysis::Estimator;
use sdf_normals::check::{check_file, CheckOptions};
use sdf_normals::diagnostic::Applicability;
use sdf_normals::fix::fix_file;
use sdf_normals::gpu::Worker;
use sdf_normals::image::compare::Verdict;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::{verify_fix, VerifyOptions};

/// Every spelling in fixtures/fix (its README has a row for each).
const SPELLINGS: [&str; 17] = [
    "named_vertices_local",
    "named_vertices_global",
    "inline_literals",
    "const_array",
    "vec3_swizzle",
    "writes_globals",
    "zero_after_function",
    "renormalized",
    "texture_sdf",
    "macro_samples",
    "vec4_sample_sum",
    "vec4_sample_dot",
    "vec4_sign_vec3",
    "overload_out_param",
    "unnormalized_param_eps",
    "vec4_wrapped_time",
    "struct_wrapped_probe",
];

fn load(name: &str) -> SourceFile {
    SourceFile::load(std::path::Path::new(&format!("fixtures/fix/{name}.glsl"))).unwrap()
}

#[test]
fn every_spelling_is_rewritten_safely_rechecked_and_idempotent() {
    for name in SPELLINGS {
        let file = load(name);
        let before = check_file(&file, None, &CheckOptions::default());
        let n = before
            .normals
            .iter()
            .find(|n| n.function == "getNormal")
            .unwrap_or_else(|| panic!("{name}: no normal found"));
        assert_eq!(n.estimator, Estimator::Tetrahedron, "{name}");
        assert!(
            before.diagnostics.iter().any(|d| d.code == "SN201"),
            "{name}"
        );

        let out = fix_file(&file, None, false).unwrap_or_else(|e| panic!("{name}: {e}"));
        let edit = out
            .edits
            .iter()
            .find(|e| e.code == "SN201" && e.function == "getNormal")
            .unwrap_or_else(|| panic!("{name}: not rewritten: {:?}", out.skipped));
        assert_eq!(edit.applicability, Applicability::Safe, "{name}");

        let again = SourceFile::new(file.name(), out.text.clone());
        let after = check_file(&again, None, &CheckOptions::default());
        let n = after
            .normals
            .iter()
            .find(|n| n.function == "getNormal")
            .unwrap();
        assert_eq!(
            n.estimator,
            Estimator::TetrahedronLoop,
            "{name}\n{}",
            out.text
        );
        assert!(
            !after.diagnostics.iter().any(|d| d.code == "SN201"),
            "{name}"
        );
        let second = fix_file(&again, None, false).unwrap();
        assert!(!second.changed(), "{name}: {:?}", second.edits);
    }
}

#[test]
fn the_rest_of_the_function_and_the_users_names_are_kept() {
    let fixed = |name: &str| fix_file(&load(name), None, false).unwrap().text;
    // The second normalize and the `return nor;` stay as written.
    let t = fixed("renormalized");
    assert!(t.contains("vec3 nor = normalize(n);"), "{t}");
    assert!(
        t.contains("nor = normalize(vec3(nor));\n    return nor;"),
        "{t}"
    );
    // The user's epsilon text, not a rounded copy of its value.
    assert!(fixed("named_vertices_local").contains("e*h)"));
    assert!(fixed("named_vertices_global").contains("e*NEPS)"));
    assert!(fixed("vec3_swizzle").contains("e*k.z)"));
    assert!(fixed("inline_literals").contains("e*eps)"));
    // A `ZERO` defined below the function cannot start its loop: a fresh macro goes above.
    let t = fixed("zero_after_function");
    let define = t.find("#define ZEROI (min(iFrame,0))").expect(&t);
    assert!(define < t.find("vec3 getNormal").unwrap(), "{t}");
    assert!(t.contains("int i=ZEROI;"), "{t}");
    // Fresh names do not shadow the file's: `n` is free here, `e` is the user's own vec2
    // that the loop replaces.
    assert!(fixed("writes_globals").contains("vec3 n = vec3(0.0);"));
    // The samples kept in a vec4: the loop takes the place of the vec4 and the statements
    // that only fed it, and the sum in the `return` becomes the loop's accumulator.
    let t = fixed("vec4_sample_sum");
    assert!(!t.contains("vec4 s"), "{t}");
    assert!(t.contains("return normalize(n);"), "{t}");
    let t = fixed("vec4_sample_dot");
    assert!(!t.contains("dot(s"), "{t}");
    assert!(t.contains("return normalize(n);"), "{t}");
    // The value around the position is rebuilt in the loop with the user's other arguments.
    let t = fixed("vec4_wrapped_time");
    assert!(
        t.contains("n += e*scene(vec4(q+0.0008*e, iTime)).x;"),
        "{t}"
    );
    let t = fixed("struct_wrapped_probe");
    assert!(t.contains("n += e*field(Probe(0.25, q+0.0006*e));"), "{t}");
    // A gradient keeps its weights exactly: the loop's direction carries `0.5773*eps`.
    let t = fixed("unnormalized_param_eps");
    assert!(t.contains("0.5773*eps"), "{t}");
}

#[test]
fn a_declined_rewrite_names_what_blocked_it() {
    // A normal function a macro writes at file scope: nothing of it is the user's own text
    // to rewrite, and the reason names the macro (the rewrite once produced a text that did
    // not parse).
    let src = "float map(vec3 p){ return length(p)-1.0; }\n\
#define NORMAL(NAME, MAP) vec3 NAME(vec3 p) { vec2 e = vec2(1.0,-1.0)*0.001; \\\n\
    return normalize(e.xyy*MAP(p+e.xyy) + e.yyx*MAP(p+e.yyx) + e.yxy*MAP(p+e.yxy) + e.xxx*MAP(p+e.xxx)); }\n\
NORMAL(nrm, map)\n\
void mainImage(out vec4 o, in vec2 u){ o = vec4(nrm(vec3(u,1.0)),1.0); }\n";
    let out = sdf_normals::fix::fix(src, &Default::default()).unwrap();
    assert!(!out.changed(), "{}", out.text);
    let s = out
        .skipped
        .iter()
        .find(|s| s.code == "SN201")
        .expect("SN201 skipped");
    assert!(
        s.reason
            .contains("`nrm` is written by the macro `NORMAL(nrm, map)`"),
        "{}",
        s.reason
    );
    // The samples kept in a vec4 that the function also hands out: the vec4 stays needed,
    // and the reason names it.
    let src = "float map(vec3 p){ return length(p)-1.0; }\n\
vec3 nrm(vec3 p, out vec4 taps){\n    vec2 e = vec2(0.001, -0.001);\n    vec4 s = vec4(map(p + e.xxx), map(p + e.xyy), map(p + e.yxy), map(p + e.yyx));\n    taps = s;\n    return normalize(vec3(s.x - s.y - s.z - s.w) + 2.0 * s.yzw);\n}\n\
void mainImage(out vec4 o, in vec2 u){ vec4 t; o = vec4(nrm(vec3(u,1.0), t),1.0) + t; }\n";
    let out = sdf_normals::fix::fix(src, &Default::default()).unwrap();
    assert!(!out.changed(), "{}", out.text);
    let s = out
        .skipped
        .iter()
        .find(|s| s.code == "SN201")
        .expect("SN201 skipped");
    assert!(s.reason.contains("`s`"), "{}", s.reason);
}

#[test]
fn a_normal_in_the_common_tab_is_named_with_where_to_fix_it() {
    let d = tempfile::tempdir().unwrap();
    let common = "float map(vec3 p) { return length(p) - 1.0; }\n\
vec3 calcNormal(vec3 p)\n{\n    vec2 e = vec2(1.0, -1.0)*0.5773*0.0005;\n    return normalize(e.xyy*map(p + e.xyy) + e.yyx*map(p + e.yyx) + e.yxy*map(p + e.yxy) + e.xxx*map(p + e.xxx));\n}\n";
    let pass =
        "void mainImage(out vec4 c, in vec2 f) { c = vec4(calcNormal(vec3(f, 1.0)), 1.0); }\n";
    std::fs::write(d.path().join("common.glsl"), common).unwrap();
    std::fs::write(d.path().join("image.glsl"), pass).unwrap();
    let o = cli(
        &[
            "fix",
            "--no-config",
            "--common",
            "common.glsl",
            "image.glsl",
        ],
        d.path(),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("`calcNormal` (SN201)"), "{err}");
    assert!(err.contains("common.glsl:2"), "{err}");
    assert!(err.contains("sdf-normals fix common.glsl"), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.path().join("image.glsl")).unwrap(),
        pass
    );
    // Fixing the Common tab itself, as the note says, rewrites it.
    let o = cli(&["fix", "--no-config", "common.glsl"], d.path());
    assert_eq!(o.status.code(), Some(0));
    let fixed = std::fs::read_to_string(d.path().join("common.glsl")).unwrap();
    assert!(fixed.contains("i<4"), "{fixed}");
}

#[test]
fn sdf_state_is_unsafe_only_where_the_sum_reads_it() {
    // The sum reads the material id the SDF writes between the calls: named in the reason,
    // and applied only with --unsafe-fixes.
    let src = "float gMat;\nfloat map(vec3 p, float m){ gMat = p.y; return length(p)-m; }\n\
vec3 nrm(vec3 p){\n    vec2 e = vec2(1.0,-1.0)*0.001;\n    return normalize(e.xyy*map(p+e.xyy,gMat) + e.yyx*map(p+e.yyx,gMat) + e.yxy*map(p+e.yxy,gMat) + e.xxx*map(p+e.xxx,gMat));\n}\n\
void mainImage(out vec4 o, in vec2 u){ o = vec4(nrm(vec3(u,1.0)),1.0); }\n";
    let out = sdf_normals::fix::fix(src, &Default::default()).unwrap();
    assert!(!out.changed());
    let s = out.skipped.iter().find(|s| s.code == "SN201").unwrap();
    assert!(
        s.reason
            .contains("writes the global `gMat`, which the sum reads"),
        "{}",
        s.reason
    );
    let opts = sdf_normals::fix::FixOptions {
        unsafe_fixes: true,
        ..Default::default()
    };
    let out = sdf_normals::fix::fix(src, &opts).unwrap();
    assert!(out.edits.iter().any(|e| e.code == "SN201"));
    // An `out` argument the sum reads after each call.
    let src = "float map(vec3 p, out float m){ m = p.y; return length(p)-1.0; }\n\
vec3 nrm(vec3 p){\n    float m;\n    vec2 e = vec2(1.0,-1.0)*0.001;\n    vec3 n = e.xyy*map(p+e.xyy,m); n.x += m*0.0;\n    return normalize(n + e.yyx*map(p+e.yyx,m) + e.yxy*map(p+e.yxy,m) + e.xxx*map(p+e.xxx,m));\n}\n\
void mainImage(out vec4 o, in vec2 u){ o = vec4(nrm(vec3(u,1.0)),1.0); }\n";
    let out = sdf_normals::fix::fix(src, &Default::default()).unwrap();
    assert!(!out.changed(), "{}", out.text);
    let s = out.skipped.iter().find(|s| s.code == "SN201").unwrap();
    assert!(
        s.reason.contains("`out`/`inout` parameter `m`"),
        "{}",
        s.reason
    );
    // An `out` argument nobody reads in the sum: the four calls write it in the same order.
    let src = "float map(vec3 p, out float m){ m = p.y; return length(p)-1.0; }\n\
vec3 nrm(vec3 p){\n    float m;\n    vec2 e = vec2(1.0,-1.0)*0.001;\n    return normalize(e.xyy*map(p+e.xyy,m) + e.yyx*map(p+e.yyx,m) + e.yxy*map(p+e.yxy,m) + e.xxx*map(p+e.xxx,m));\n}\n\
void mainImage(out vec4 o, in vec2 u){ o = vec4(nrm(vec3(u,1.0)),1.0); }\n";
    let out = sdf_normals::fix::fix(src, &Default::default()).unwrap();
    let e = out
        .edits
        .iter()
        .find(|e| e.code == "SN201" && e.function == "nrm")
        .expect("rewritten");
    assert_eq!(e.applicability, Applicability::Safe);
    assert!(e.replacement.contains(",m)"), "{}", e.replacement);
}

#[test]
fn every_spelling_verifies_on_lavapipe() {
    let worker =
        Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(120));
    let opts = VerifyOptions {
        width: 160,
        height: 90,
        ..VerifyOptions::default()
    };
    for name in SPELLINGS {
        let file = load(name);
        let report = verify_fix(&file, None, false, &opts, &worker)
            .unwrap_or_else(|e| panic!("{name}: verify failed to run: {e}"));
        assert_ne!(
            report.verdict,
            Verdict::Different,
            "{name}: {}",
            report.human()
        );
        for p in &report.normals {
            // Never "different" without a compared point.
            if p.verdict == "different" {
                assert!(p.stats.as_ref().is_some_and(|s| s.compared > 0), "{name}");
            }
        }
        match name {
            // The probe cannot reproduce the scale mainImage sets: it says so instead of
            // calling 0 compared points "different".
            "writes_globals" => {
                let p = &report.normals[0];
                assert_eq!(p.verdict, "skipped", "{}", report.human());
                assert!(
                    p.reason.as_deref().unwrap().contains("0 of"),
                    "{:?}",
                    p.reason
                );
            }
            // A compute shader has no implicit LOD: the probe samples the base level
            // (the harness's compute_implicit_lod pass), so the normals are compared too.
            "texture_sdf" => {
                let p = &report.normals[0];
                assert_eq!(p.verdict, "same", "{}", report.human());
                let compared = p.stats.as_ref().map_or(0, |s| s.compared);
                assert!(compared > 1000, "{}", report.human());
            }
            _ => assert!(
                report.normals.iter().any(|p| p.verdict == "same"),
                "{name}: {}",
                report.human()
            ),
        }
    }
}

#[test]
fn verify_after_an_in_place_fix_says_nothing_was_compared() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("scene.glsl");
    let fixed = fix_file(&load("named_vertices_local"), None, false)
        .unwrap()
        .text;
    std::fs::write(&p, fixed).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["verify", p.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    // Documented: exit 0, and the words say that this is not a pass.
    assert_eq!(o.status.code(), Some(0));
    assert!(out.contains("nothing was compared"), "{out}");
    assert!(out.contains("verify FILE --against"), "{out}");
}

fn cli(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn fix_verify_writes_what_verifies_and_holds_back_the_rest() {
    let d = tempfile::tempdir().unwrap();
    for name in ["named_vertices_local", "far_field"] {
        std::fs::copy(
            format!("fixtures/fix/{name}.glsl"),
            d.path().join(format!("{name}.glsl")),
        )
        .unwrap();
    }
    let o = cli(&["fix", "--verify", "."], d.path());
    let err = String::from_utf8_lossy(&o.stderr);
    let read = |n: &str| std::fs::read_to_string(d.path().join(n)).unwrap();
    assert!(read("named_vertices_local.glsl").contains("i<4"), "{err}");
    // Far from the surface the normal is rounding noise and a few rim pixels flip; the normals
    // agree, so verify excuses the flips and the rewrite is written too.
    assert!(read("far_field.glsl").contains("i<4"), "{err}");
    assert!(!err.contains("held back"), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
}

#[test]
fn verify_against_a_revision_compares_the_file_with_its_committed_version() {
    let d = tempfile::tempdir().unwrap();
    let git = |args: &[&str]| {
        let o = std::process::Command::new("git")
            .args(["-c", "user.name=t", "-c", "user.email=t@t"])
            .args(args)
            .current_dir(d.path())
            .output();
        match o {
            Ok(o) => o.status.success(),
            Err(_) => false,
        }
    };
    if !git(&["init", "-q"]) {
        eprintln!("SKIP verify_against_a_revision: git is not available");
        return;
    }
    std::fs::copy(
        "fixtures/fix/named_vertices_local.glsl",
        d.path().join("scene.glsl"),
    )
    .unwrap();
    assert!(git(&["add", "scene.glsl"]) && git(&["commit", "-qm", "scene"]));
    // Unchanged: nothing to compare, and it says so.
    let o = cli(&["verify", "--against", "scene.glsl"], d.path());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("nothing was compared: the file is the same as at HEAD"),
        "{out}"
    );
    assert_eq!(o.status.code(), Some(0));
    // After an in-place fix: the rewrite is compared with HEAD's version.
    let o = cli(&["fix", "scene.glsl"], d.path());
    assert_eq!(o.status.code(), Some(0));
    let o = cli(&["verify", "--against", "scene.glsl"], d.path());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("against scene.glsl at HEAD"), "{out}");
    assert!(out.contains("normals of `getNormal`"), "{out}");
    assert!(
        out.contains("verdict: identical") || out.contains("verdict: within tolerance"),
        "{out}"
    );
    assert_eq!(o.status.code(), Some(0), "{out}");
    // A revision that does not exist is an error with git's reason, exit 2.
    let o = cli(&["verify", "--against=nope", "scene.glsl"], d.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--against nope"));
}

#[test]
fn overloads_of_one_name_are_each_rewritten_once() {
    // Two `calcNormal`s: each edit is proved against its own function, so one run rewrites
    // both and a second run changes nothing.
    let src = "float map(vec3 p) { return length(p) - 1.0; }\n\
vec3 calcNormal(vec3 pos)\n{\n    vec2 e = vec2(1.0, -1.0)*0.5773*0.0005;\n    return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) + e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));\n}\n\
vec3 calcNormal(vec3 pos, float t)\n{\n    vec2 e = vec2(1.0, -1.0)*0.5773*0.001*t;\n    return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) + e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));\n}\n\
void mainImage(out vec4 c, in vec2 f) { c = vec4(calcNormal(vec3(f, 1.0)) + calcNormal(vec3(f, 2.0), 1.0), 1.0); }\n";
    let out = sdf_normals::fix::fix(src, &Default::default()).unwrap();
    let rewritten = out
        .edits
        .iter()
        .filter(|e| e.function == "calcNormal")
        .count();
    assert_eq!(rewritten, 2, "{:?}\n{}", out.skipped, out.text);
    let again = sdf_normals::fix::fix(&out.text, &Default::default()).unwrap();
    assert!(!again.changed(), "{:?}", again.edits);
}

#[test]
fn a_wrapped_position_is_probed_along_traced_rays_too() {
    // The sphere probe calls the SDF itself: it rebuilds the `vec4` and the struct around each
    // ray's point as the normal does, so the normals are compared there, not skipped.
    let worker =
        Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(120));
    let opts = VerifyOptions {
        width: 160,
        height: 90,
        probe: sdf_normals::verify::ProbeMode::Sphere(sdf_normals::verify::Sphere {
            radius: 4.0,
            rays: 4096,
        }),
        ..VerifyOptions::default()
    };
    for name in ["vec4_wrapped_time", "struct_wrapped_probe"] {
        let report = verify_fix(&load(name), None, false, &opts, &worker)
            .unwrap_or_else(|e| panic!("{name}: verify failed to run: {e}"));
        let p = &report.normals[0];
        assert_eq!(p.source, Some("sphere"), "{name}: {}", report.human());
        assert_eq!(p.verdict, "same", "{name}: {}", report.human());
        assert!(
            p.stats.as_ref().is_some_and(|s| s.compared > 100),
            "{name}: {}",
            report.human()
        );
    }
}
