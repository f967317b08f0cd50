//! Common tabs in a repository: a pass is checked with the `common.glsl` (or
//! `NAME.common.glsl`) beside it, or with the file `[common]` in `sdf-normals.toml` maps it to,
//! without `--common`; `--common FILE` still wins. Covers check (a directory walk and the
//! pre-commit hook's command line) and fix.

mod cli_support;

use cli_support::{err, out, run_in};

/// The Common tab: `ZERO` and the scene. No normal function of its own.
const COMMON: &str = "\
// Common tab of the repository: the loop-bound macro and the scene.
#define ZERO (min(iFrame, 0))
float map(vec3 p) { return length(p) - 1.0; }
";

/// A pass whose normal function loops from the Common tab's `ZERO` over its `map`, with the
/// differences the wrong way round: the inward normal (SN004) the hook must catch. The caller
/// steps a point along it (an ambient-occlusion tap), where an inward normal certainly shows,
/// so SN004 is a warning.
const INWARD: &str = "\
// Image pass: a tetrahedron loop from ZERO, sampled with the wrong sign.
vec3 calcNormal(vec3 p) {
    vec3 n = vec3(0.0);
    for (int i = ZERO; i < 4; i++) {
        vec3 e = 0.5773 * (2.0 * vec3((((i + 3) >> 1) & 1), ((i >> 1) & 1), (i & 1)) - 1.0);
        n -= e * map(p + 0.0005 * e);
    }
    return normalize(n);
}
void mainImage(out vec4 o, in vec2 u) {
    vec3 p = vec3(u, 0.0);
    vec3 n = calcNormal(p);
    o = vec4(vec3(map(p + n * 0.05)), 1.0);
}
";

/// A pass with an unrolled tetrahedron, which `fix` rewrites as a loop (SN201).
const UNROLLED: &str = "\
// Image pass: four unrolled tetrahedron samples of the Common tab's map.
vec3 calcNormal(vec3 p) {
    const vec2 k = vec2(1.0, -1.0);
    const float h = 0.0005;
    return normalize(k.xyy * map(p + k.xyy * h) + k.yyx * map(p + k.yyx * h) +
                     k.yxy * map(p + k.yxy * h) + k.xxx * map(p + k.xxx * h));
}
void mainImage(out vec4 o, in vec2 u) {
    o = vec4(calcNormal(vec3(u, 0.0)), 1.0);
}
";

fn repo(files: &[(&str, &str)]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for (name, text) in files {
        let p = d.path().join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    d
}

#[test]
fn a_directory_walk_checks_each_pass_with_the_common_glsl_beside_it() {
    let d = repo(&[
        ("shader/common.glsl", COMMON),
        ("shader/image.glsl", INWARD),
    ]);
    let o = run_in(d.path(), &["check", "--format", "concise", "shader"]);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}{}", err(&o));
    assert!(
        text.contains("shader/image.glsl:2:6: warning[SN004]"),
        "{text}"
    );
    assert!(
        !text.contains("SN902"),
        "ZERO comes from common.glsl: {text}"
    );
    // The Common file is not a pass of its own: one file checked.
    assert!(text.contains("in 1 file."), "{text}");
    assert!(!text.contains("shader/common.glsl"), "{text}");

    // The JSON names the normal function it found in the pass.
    let o = run_in(d.path(), &["check", "--format", "json", "shader"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let files = json["files"].as_array().unwrap();
    assert_eq!(files.len(), 1, "{json}");
    assert_eq!(files[0]["normals"][0]["function"], "calcNormal");
    assert_eq!(files[0]["normals"][0]["loop_bound"], "zero_macro");

    // Without the convention's file name the pass has no Common tab: SN902 says so.
    std::fs::rename(
        d.path().join("shader/common.glsl"),
        d.path().join("shader/lib.glsl"),
    )
    .unwrap();
    let o = run_in(d.path(), &["check", "--format", "concise", "shader"]);
    assert!(out(&o).contains("SN902"), "{}", out(&o));
    assert!(!out(&o).contains("SN004"), "{}", out(&o));
}

#[test]
fn the_pre_commit_hook_checks_a_staged_pass_with_its_common_tab() {
    // The hook's entry: every staged file named, normal functions optional.
    let d = repo(&[("common.glsl", COMMON), ("image.glsl", INWARD)]);
    let hook = [
        "check",
        "--allow-no-normals",
        "--quiet",
        "image.glsl",
        "common.glsl",
    ];
    let o = run_in(d.path(), &hook);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}{}", err(&o));
    assert!(text.contains("warning[SN004]"), "{text}");
    assert!(text.contains("image.glsl:2:6"), "{text}");
    assert!(!text.contains("SN902"), "{text}");

    // `NAME.common.glsl` beside `NAME.glsl` is its Common tab too.
    let d = repo(&[("scene.common.glsl", COMMON), ("scene.glsl", INWARD)]);
    let o = run_in(
        d.path(),
        &["check", "--allow-no-normals", "--quiet", "scene.glsl"],
    );
    assert!(out(&o).contains("scene.glsl:2:6"), "{}", out(&o));
    assert!(out(&o).contains("SN004"), "{}", out(&o));
}

#[test]
fn the_command_line_common_wins_over_the_convention() {
    // A Common tab without ZERO, given on the command line, replaces common.glsl: the pass
    // is checked with it, so ZERO is undefined again.
    let d = repo(&[
        ("common.glsl", COMMON),
        ("image.glsl", INWARD),
        ("other.glsl", "float map(vec3 p) { return p.y; }\n"),
    ]);
    let o = run_in(
        d.path(),
        &[
            "check",
            "--format",
            "concise",
            "--common",
            "other.glsl",
            "image.glsl",
        ],
    );
    assert!(out(&o).contains("SN902"), "{}", out(&o));
    assert!(out(&o).contains("`ZERO`"), "{}", out(&o));
}

#[test]
fn a_mapped_common_tab_is_used_and_a_missing_one_is_a_config_error() {
    let d = repo(&[
        (
            "sdf-normals.toml",
            "[common]\n\"passes/*\" = \"lib/scene.glsl\"\n",
        ),
        ("lib/scene.glsl", COMMON),
        ("passes/a.glsl", INWARD),
    ]);
    let o = run_in(d.path(), &["check", "--format", "concise", "."]);
    let text = out(&o);
    assert!(text.contains("passes/a.glsl:2:6: warning[SN004]"), "{text}");
    assert!(
        text.contains("in 1 file."),
        "the mapped Common file is no pass: {text}"
    );

    std::fs::write(
        d.path().join("sdf-normals.toml"),
        "[common]\n\"passes/*\" = \"lib/gone.glsl\"\n",
    )
    .unwrap();
    let o = run_in(d.path(), &["check", "passes/a.glsl"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    let e = err(&o);
    assert!(e.contains("sdf-normals.toml:2:14: "), "{e}");
    assert!(
        e.contains("cannot be read") && e.contains("gone.glsl"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "one error: {e}");
    // `--common` wins over the broken mapping: the mapping is not read at all.
    let o = run_in(
        d.path(),
        &[
            "check",
            "--quiet",
            "--common",
            "lib/scene.glsl",
            "passes/a.glsl",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(out(&o).contains("SN004"));
}

#[test]
fn fix_rewrites_with_the_common_tabs_zero() {
    let d = repo(&[("common.glsl", COMMON), ("image.glsl", UNROLLED)]);
    let o = run_in(d.path(), &["fix", "."]);
    assert_eq!(o.status.code(), Some(0), "{}{}", out(&o), err(&o));
    let fixed = std::fs::read_to_string(d.path().join("image.glsl")).unwrap();
    // The loop is bounded by the Common tab's ZERO, not a macro of its own.
    assert!(fixed.contains("i=ZERO;"), "{fixed}");
    assert!(!fixed.contains("#define"), "{fixed}");
    assert_eq!(
        std::fs::read_to_string(d.path().join("common.glsl")).unwrap(),
        COMMON,
        "the Common tab is not edited"
    );
    // And the result checks clean with it.
    let o = run_in(d.path(), &["check", "--quiet", "image.glsl"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", out(&o), err(&o));

    // Without a Common tab there is no normal function to fix.
    let d = repo(&[("image.glsl", UNROLLED)]);
    let o = run_in(d.path(), &["fix", "image.glsl"]);
    assert_eq!(
        std::fs::read_to_string(d.path().join("image.glsl")).unwrap(),
        UNROLLED,
        "{}",
        err(&o)
    );
}

#[test]
fn measure_takes_the_scene_from_the_common_glsl_beside_the_pass() {
    let d = repo(&[("common.glsl", COMMON), ("image.glsl", INWARD)]);
    let o = run_in(d.path(), &["measure", "image.glsl"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(out(&o).contains("SDF map(p)"), "{}", out(&o));
    // Without it there is no `map` to measure.
    std::fs::remove_file(d.path().join("common.glsl")).unwrap();
    let o = run_in(d.path(), &["measure", "image.glsl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("no SDF `map(vec3)`"), "{}", err(&o));
}

#[test]
fn a_common_tab_named_alone_is_checked_and_need_not_have_a_normal_function() {
    let d = repo(&[("common.glsl", COMMON), ("image.glsl", INWARD)]);
    let o = run_in(d.path(), &["check", "common.glsl"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", out(&o), err(&o));
    // A pass named alone still must have one.
    let d = repo(&[("a.glsl", COMMON)]);
    let o = run_in(d.path(), &["check", "a.glsl"]);
    assert_eq!(o.status.code(), Some(2), "{}{}", out(&o), err(&o));
    assert!(out(&o).contains("no normal function found"), "{}", out(&o));
}
