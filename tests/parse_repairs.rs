//! The repairs the front end makes so glsl-lang reads what GLSL compilers accept
//! (`fixtures/parse/`, see its README): each file is checked, fixed and emitted, and positions
//! point at the user's bytes; the struct_shadow fixture is also measured and verified.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .output()
        .expect("runs")
}

const STARS: &str = "fixtures/parse/comment_star_run.glsl";
const SHADOW: &str = "fixtures/parse/struct_shadow.glsl";
const SHADOW_DISTANCE: &str = "fixtures/parse/struct_shadow_distance.glsl";
const EXPONENT: &str = "fixtures/parse/exponent_sign.glsl";
const HW_PERFORMANCE: &str = "fixtures/parse/hw_performance.glsl";
const INT_LITERALS: &str = "fixtures/parse/int_literals.glsl";
const KEYWORD_NAMES: &str = "fixtures/parse/keyword_names.glsl";
const MEMBER_SHADOW: &str = "fixtures/parse/struct_member_shadow.glsl";
const MACROS: &str = "fixtures/parse/macro_expansion.glsl";
const GL_ES: &str = "fixtures/parse/gl_es.glsl";

/// Line and column (1-based) of the first occurrence of `needle` in `text`.
fn position(text: &str, needle: &str) -> (u64, u64) {
    position_at(text, text.find(needle).expect("needle in fixture"))
}

/// Line and column (1-based) of byte `at` in `text`.
fn position_at(text: &str, at: usize) -> (u64, u64) {
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |n| n + 1) + 1;
    (line as u64, col as u64)
}

/// Checks `path` as JSON: it parses, has exactly one normal function (`estimator`), and its
/// SN201 finding sits at the user's `calcNormal(in`, whatever the repair changed before it.
fn assert_one_normal_at_users_position(path: &str, estimator: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    assert_one_normal_at(path, estimator, position(&text, "calcNormal(in"))
}

/// Checks `path` as JSON: it parses, has exactly one normal function (`estimator`), and its
/// SN201 finding sits at `(line, column)`.
fn assert_one_normal_at(path: &str, estimator: &str, at: (u64, u64)) -> serde_json::Value {
    let o = run(&["check", "--format", "json", path]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
    let file = &v["files"][0];
    assert!(file["error"].is_null(), "{}", file["error"]);
    let normals = file["normals"].as_array().unwrap();
    assert_eq!(normals.len(), 1, "{path}: {normals:?}");
    assert_eq!(normals[0]["estimator"], estimator);
    let (line, col) = at;
    let sn201 = file["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "SN201")
        .expect("SN201 on the unrolled tetrahedron");
    assert_eq!(
        (sn201["line"].as_u64(), sn201["column"].as_u64()),
        (Some(line), Some(col))
    );
    file.clone()
}

#[test]
fn comments_closed_by_star_runs_hide_nothing_from_check() {
    // The normal after `/***/` is found, and the comment repair moved no byte.
    let file = assert_one_normal_at_users_position(STARS, "tetrahedron");
    assert_eq!(file["normals"][0]["function"], "calcNormal");
}

#[test]
fn fix_rewrites_behind_star_run_comments_and_keeps_them() {
    let out = fix_stdout(STARS);
    assert!(out.contains("for( int i=ZERO; i<4; i++ )"), "{out}");
    for comment in [
        "of stars, as many shaders do.   **/",
        "/* distance field **/",
        "/***/",
        "/****/",
    ] {
        assert!(
            out.contains(comment),
            "comment `{comment}` kept as written:\n{out}"
        );
    }
}

/// What `fix --stdout` writes for `fixture` (it must succeed).
fn fix_stdout(fixture: &str) -> String {
    let o = run(&["fix", "--stdout", fixture]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// `emit` compiles `fixture` to a SPIR-V file.
fn assert_emits(fixture: &str) {
    let dir = tempfile::tempdir().unwrap();
    let spv = dir.path().join("out.spv");
    let o = run(&["emit", fixture, "-o", spv.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(std::fs::metadata(&spv).unwrap().len() > 100);
}

#[test]
fn emit_compiles_star_run_comments() {
    assert_emits(STARS);
}

#[test]
fn exponent_floats_against_a_sign_are_checked_at_the_users_positions() {
    // The inserted spaces (one per `e-4+`) come before `calcNormal`; its position is the user's.
    assert_one_normal_at_users_position(EXPONENT, "tetrahedron");
}

#[test]
fn fix_and_emit_keep_exponent_floats_as_written() {
    let out = fix_stdout(EXPONENT);
    assert!(out.contains("for( int i=ZERO; i<4; i++ )"), "{out}");
    assert!(out.contains("2.5e-2*sin(3.0e+1*p.x)"), "{out}");
    assert!(
        out.contains("float t = 1e-3+fragCoord.x*1e-4-0.5;"),
        "{out}"
    );
    assert_emits(EXPONENT);
    // The gap passes ran on glsl-lang's parse of the repaired text.
    let o = run(&["emit", "--harness", "--report", "json", EXPONENT]);
    assert_eq!(o.status.code(), Some(0));
    let report: serde_json::Value = serde_json::from_slice(
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .last()
            .unwrap()
            .as_bytes(),
    )
    .unwrap();
    assert_eq!(report["passes"], serde_json::json!(["const_params"]));
}

/// The branch `#if HW_PERFORMANCE == 0` rejects is the one check lints, fix rewrites and emit
/// compiles: Shadertoy's desktop value, which the harness defines for naga.
#[test]
fn hw_performance_selects_the_same_branch_for_check_fix_and_emit() {
    // The desktop branch's function is the second one.
    let text = std::fs::read_to_string(HW_PERFORMANCE).unwrap();
    let desktop = text.rfind("calcNormal(in").unwrap();
    assert_one_normal_at(HW_PERFORMANCE, "tetrahedron", position_at(&text, desktop));
    let out = fix_stdout(HW_PERFORMANCE);
    assert!(out.contains("for( int i=ZERO; i<4; i++ )"), "{out}");
    // The mobile branch is left as it is.
    assert!(out.contains("map(p + e.yyx)) - map(p));"), "{out}");
    assert_emits(HW_PERFORMANCE);
}

/// Valid WebGL2 GLSL that glsl-lang rejects as written: each is read through the one front end,
/// so check finds its normal at the user's position, fix rewrites it keeping the user's
/// spelling, and emit compiles it.
#[test]
fn webgl2_constructs_are_read_by_check_fix_and_emit() {
    for (fixture, kept) in [
        (INT_LITERALS, "* 2246822519;"),
        (
            KEYWORD_NAMES,
            "vec4 readBack(sampler2D buffer, vec2 uv) { return texture(buffer, uv); }",
        ),
        (MEMBER_SHADOW, "h.surface.tint = vec3(0.8, 0.6, 0.4);"),
        (MACROS, "vec3(CL(CL(n.y) * 2.0 - 0.5) * SAT(n.z + 0.5))"),
        (GL_ES, "float drop(ARG(vec3) p)"),
    ] {
        assert_one_normal_at_users_position(fixture, "tetrahedron");
        let out = fix_stdout(fixture);
        assert!(
            out.contains("for( int i=ZERO; i<4; i++ )"),
            "{fixture}: {out}"
        );
        // The repaired spellings stay out of the user's file.
        assert!(out.contains(kept), "{fixture}: {out}");
        for made_up in ["_n1", "buffer_n", "surface_v", "(-1640531527)", "(x) CL(x)"] {
            assert!(!out.contains(made_up), "{fixture}: {made_up} in {out}");
        }
        assert_emits(fixture);
    }
}

/// A word GLSL ES 3.00 reserves is an error WebGL2 gives too, at the word, saying so.
#[test]
fn a_reserved_word_as_a_name_is_an_error_that_says_webgl2_rejects_it() {
    let path = "fixtures/errors/reserved_name.glsl";
    // The repository's sdf-normals.toml excludes this file from a walk of the repository.
    let o = run(&["check", "--no-config", "--format", "json", path]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let error = v["files"][0]["error"].as_str().unwrap();
    assert!(
        error.contains("`sample` is a reserved word in GLSL ES 3.00"),
        "{error}"
    );
    assert!(error.contains("WebGL2"), "{error}");
    let text = std::fs::read_to_string(path).unwrap();
    let (line, col) = position(&text, "sample =");
    assert!(error.starts_with(&format!("{line}:{col}:")), "{error}");
}

#[test]
fn locals_named_like_structs_are_checked_at_the_users_positions() {
    let o = run(&["check", "--format", "json", SHADOW]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
    let file = &v["files"][0];
    assert!(file["error"].is_null(), "{}", file["error"]);
    let normals = file["normals"].as_array().unwrap();
    assert_eq!(normals.len(), 1, "{normals:?}");
    assert_eq!(normals[0]["function"], "calcNormal");
    assert_eq!(normals[0]["estimator"], "tetrahedron");
    // `calcNormal` comes after `light light`, whose uses the repair lengthened (`light_v`):
    // the position is still the user's.
    let text = std::fs::read_to_string(SHADOW).unwrap();
    assert!(text.find("light light").unwrap() < text.find("calcNormal(in").unwrap());
    let (line, col) = position(&text, "calcNormal(in");
    let sn201 = file["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "SN201")
        .expect("SN201 on the unrolled tetrahedron");
    assert_eq!(
        (sn201["line"].as_u64(), sn201["column"].as_u64()),
        (Some(line), Some(col))
    );
    let raw = String::from_utf8_lossy(&o.stdout);
    assert!(
        !raw.contains("light_v") && !raw.contains("hit_v"),
        "the repair's names stay out of the report: {raw}"
    );
}

#[test]
fn messages_quote_a_renamed_local_as_the_user_wrote_it() {
    // The ray distance `d` hides `struct d`: the parse sees it renamed, the finding (and its
    // name heuristics: `d` is a distance name) must not.
    let o = run(&["check", "--format", "json", SHADOW_DISTANCE]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
    let file = &v["files"][0];
    assert!(file["error"].is_null(), "{}", file["error"]);
    let sn103 = file["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "SN103")
        .unwrap_or_else(|| panic!("SN103: the caller has the ray distance: {file}"));
    assert!(
        sn103["message"]
            .as_str()
            .unwrap()
            .ends_with("its caller has the ray distance `d`"),
        "{sn103}"
    );
    assert_eq!(
        sn103["help"], "pass `d` and scale the epsilon with it: 0.001*d",
        "{sn103}"
    );
    // The human report's secondary label spans the call as written, the renamed `d` included.
    let o = run(&["check", SHADOW_DISTANCE]);
    let human = String::from_utf8_lossy(&o.stdout);
    let text = std::fs::read_to_string(SHADOW_DISTANCE).unwrap();
    let (line, col) = position(&text, "calcNormal(ro + rd * d)");
    let row = human
        .lines()
        .position(|l| l.contains("calcNormal(ro + rd * d);"))
        .unwrap_or_else(|| panic!("{human}"));
    let under = human.lines().nth(row + 1).unwrap();
    let gutter = under.find('│').unwrap() + '│'.len_utf8() + 1;
    let (first, last) = (under.find('-').unwrap(), under.rfind('-').unwrap());
    assert!(human.contains(&format!("{line} │")), "{human}");
    assert_eq!(first - gutter + 1, col as usize, "{human}");
    assert_eq!(last - first + 1, "calcNormal(ro + rd * d)".len(), "{human}");
    assert!(!human.contains("d_v"), "{human}");
}

#[test]
fn fix_writes_the_users_names_back_where_the_repair_renamed_them() {
    let out = fix_stdout(SHADOW);
    // The loop carries the parameter the repair renamed; it is written as the user wrote it.
    assert!(out.contains("for( int i=ZERO; i<4; i++ )"), "{out}");
    assert!(out.contains("n += e*map(hit+e*h);"), "{out}");
    assert!(out.contains("vec3 calcNormal(in vec3 hit) {"), "{out}");
    assert!(
        out.contains("vec3 shade(vec3 n, light light) { return light.col"),
        "{out}"
    );
    assert!(!out.contains("hit_v") && !out.contains("light_v"), "{out}");
}

#[test]
fn emit_compiles_locals_named_like_structs() {
    assert_emits(SHADOW);
}

/// The fixture directories of working shaders, each file with its Common tab when it has one
/// (`NAME.common.glsl` beside it). Issue #12: whatever `emit` compiles there, `check`, `fix`
/// and `measure` must parse (one front end's repairs serve all four). A file one of them cannot
/// parse is only allowed when `emit` rejects it too.
fn working_fixtures() -> Vec<(String, Option<String>)> {
    let mut files = Vec::new();
    for dir in [
        "fixtures/scenes",
        "fixtures/check",
        "fixtures/check/common",
        "fixtures/measure",
        "fixtures/fix",
        "fixtures/parse",
    ] {
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            let name = path.to_string_lossy().into_owned();
            if name.ends_with(".glsl") && !name.ends_with(".common.glsl") {
                let common = name.replace(".glsl", ".common.glsl");
                let common = std::path::Path::new(&common).exists().then_some(common);
                files.push((name, common));
            }
        }
    }
    files.sort();
    assert!(files.len() >= 90, "fixtures went missing: {}", files.len());
    files
}

/// Whether `emit` compiles `name` (with its Common tab).
fn emit_compiles(name: &str, common: Option<&str>) -> bool {
    let dir = tempfile::tempdir().unwrap();
    let spv = dir.path().join("out.spv");
    let mut args = vec!["emit", name, "-o", spv.to_str().unwrap()];
    if let Some(c) = common {
        args.extend(["--common", c]);
    }
    run(&args).status.success()
}

fn load(path: &str) -> sdf_normals::source::SourceFile {
    sdf_normals::source::SourceFile::load(std::path::Path::new(path)).unwrap()
}

#[test]
fn check_parses_every_fixture_that_emit_compiles() {
    use sdf_normals::check::{check_file, CheckOptions};
    let mut failures = Vec::new();
    for (name, common) in &working_fixtures() {
        let common_file = common.as_deref().map(load);
        let r = check_file(&load(name), common_file.as_ref(), &CheckOptions::default());
        let Some(err) = r.error else { continue };
        if emit_compiles(name, common.as_deref()) {
            failures.push(format!("{name}: {}", err.message));
        }
    }
    assert!(
        failures.is_empty(),
        "emit compiles these but check cannot parse them:\n{}",
        failures.join("\n")
    );
}

/// `fix --diff` (which writes nothing) over the same fixtures: one run for all the files
/// without a Common tab, one per file with one. Every file gets an entry, and one with an
/// error (exit 2) must be one `emit` rejects too.
#[test]
fn fix_reads_every_fixture_that_emit_compiles() {
    let fixtures = working_fixtures();
    let texts: Vec<String> = fixtures
        .iter()
        .map(|(name, _)| std::fs::read_to_string(name).unwrap())
        .collect();
    let mut runs: Vec<(Vec<&str>, Option<&str>)> = vec![(Vec::new(), None)];
    for (name, common) in &fixtures {
        match common {
            None => runs[0].0.push(name),
            Some(c) => runs.push((vec![name], Some(c))),
        }
    }
    assert!(runs.len() > 1, "no fixture with a Common tab left");
    let mut failures = Vec::new();
    let mut seen = 0;
    for (names, common) in &runs {
        let mut args = vec!["fix", "--diff", "--format", "json"];
        if let Some(c) = common {
            args.extend(["--common", c]);
        }
        args.extend(names.iter().copied());
        let o = run(&args);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
        let files = v["files"].as_array().unwrap();
        assert_eq!(files.len(), names.len(), "{v}");
        seen += files.len();
        let mut errors = 0;
        for f in files {
            let Some(err) = f["error"].as_str() else {
                continue;
            };
            errors += 1;
            let path = f["path"].as_str().unwrap();
            let name = names
                .iter()
                .find(|n| path.ends_with(*n))
                .unwrap_or_else(|| panic!("{path} is none of the files named"));
            if emit_compiles(name, *common) {
                failures.push(format!("{name}: {err}"));
            }
        }
        // Exit 2 exactly when a file could not be fixed; otherwise 0 or 1 (would fix).
        assert_eq!(o.status.code() == Some(2), errors > 0, "{v}");
    }
    assert_eq!(seen, fixtures.len());
    assert!(
        failures.is_empty(),
        "emit compiles these but fix cannot read them:\n{}",
        failures.join("\n")
    );
    for ((name, _), before) in fixtures.iter().zip(&texts) {
        assert_eq!(
            &std::fs::read_to_string(name).unwrap(),
            before,
            "fix --diff wrote {name}"
        );
    }
}

/// `measure`'s first step, [`load_scene`](sdf_normals::measure::load_scene) (the parse, the
/// normal function and its SDF call), over the same fixtures without rendering anything. A
/// file may have no SDF to measure, but one `emit` compiles must parse, and where `check`
/// finds a normal function in the user's file, measure must find one too.
#[test]
fn measure_reads_every_fixture_that_emit_compiles() {
    use sdf_normals::check::{check_file, CheckOptions};
    use sdf_normals::measure::{load_scene, MeasureError, SdfChoice};
    let mut failures = Vec::new();
    let mut measurable = 0;
    for (name, common) in &working_fixtures() {
        let file = load(name);
        let common_file = common.as_deref().map(load);
        let checked = check_file(&file, common_file.as_ref(), &CheckOptions::default());
        match load_scene(&file, common_file.as_ref(), &SdfChoice::default()) {
            Ok(scene) => {
                measurable += 1;
                // measure takes the user's first normal function, as check lists them.
                let found = checked
                    .normals
                    .iter()
                    .find(|n| !n.common)
                    .map(|n| n.function.as_str());
                let current = scene.current.as_ref().map(|c| c.function.as_str());
                if found.is_some() && current != found {
                    failures.push(format!(
                        "{name}: check finds {found:?}, measure {current:?}"
                    ));
                }
            }
            // No normal function and no `map(vec3)`: nothing to measure, which is not a
            // parse error (and check must agree that the file has no normal of its own).
            Err(MeasureError::NoSdf(_)) if checked.normals.iter().all(|n| n.common) => {}
            Err(e) => {
                if emit_compiles(name, common.as_deref()) {
                    failures.push(format!("{name}: {e}"));
                }
            }
        }
    }
    assert!(measurable >= 80, "only {measurable} fixtures measurable");
    assert!(
        failures.is_empty(),
        "emit compiles these but measure cannot read them:\n{}",
        failures.join("\n")
    );
}

#[test]
fn measure_reads_locals_named_like_structs_at_the_users_line() {
    let o = run(&[
        "measure",
        "--format",
        "json",
        "--no-cost",
        "--no-extremes",
        "--points",
        "64",
        SHADOW,
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let text = std::fs::read_to_string(SHADOW).unwrap();
    assert_eq!(v["current"]["function"], "calcNormal", "{v}");
    assert_eq!(v["current"]["estimator"], "tetrahedron", "{v}");
    assert_eq!(
        v["current"]["line"].as_u64(),
        Some(position(&text, "calcNormal(in").0),
        "{v}"
    );
}

#[test]
fn verify_renders_the_fix_of_locals_named_like_structs() {
    let o = run(&["verify", SHADOW]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("normals of `calcNormal`"), "{out}");
    assert!(out.contains("verdict: within tolerance"), "{out}");
}
