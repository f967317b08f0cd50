//! The command-line habits ruff users bring (issue #17), each run on the built binary: `check`
//! without a path, `--exit-zero`, `--statistics`, `--output-file`, `--stdin-filename`, the
//! fixable count, `check --fix`, `--show-fixes`, `--add-noqa`, `per-file-ignores`, `fix
//! --format json`, `fix --diff` that `git apply` takes, and shell completion that completes.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

mod cli_support;

use cli_support::*;

fn run_with_stdin(dir: &Path, args: &[&str], input: &[u8]) -> Output {
    let mut child = bin()
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    // A command that refuses its arguments exits without reading: the pipe may be closed.
    let _ = child.stdin.take().unwrap().write_all(input);
    child.wait_with_output().unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}{}", out(o), err(o)))
}

const TETRA: &str = "tetrahedron.glsl";
const FLIPPED: &str = "sn001_flipped_vertex.glsl";

#[test]
fn check_without_a_path_checks_the_current_directory() {
    let d = project(
        None,
        &[("scenes/a.glsl", TETRA), ("scenes/b.glsl", FLIPPED)],
    );
    let o = run_in(d.path(), &["check", "--format", "concise"]);
    assert_eq!(o.status.code(), Some(1), "{}{}", out(&o), err(&o));
    let text = out(&o);
    // Named as `check scenes` would name them, not `./scenes/...`.
    assert!(text.contains("scenes/b.glsl:"), "{text}");
    assert!(!text.contains("./"), "{text}");
    assert!(text.contains("in 2 files."), "{text}");
    // An empty directory says what it looked for.
    let empty = tempfile::tempdir().unwrap();
    let o = run_in(empty.path(), &["check"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        out(&o).contains("directory has no shader files"),
        "{}",
        out(&o)
    );
}

#[test]
fn check_without_a_path_works_in_this_repository() {
    // The repository's own sdf-normals.toml excludes the GLSL that is not a pass (harness
    // templates, naga-gap repros), so every file `check` finds here is checked: exit 1 (the
    // fixtures carry deliberate findings), never 2.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = run_in(root, &["check", "--format", "json"]);
    let report = json(&o);
    let not_checked: Vec<String> = report["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| !f["error"].is_null())
        .map(|f| format!("{}: {}", f["path"], f["error"]))
        .collect();
    assert!(
        not_checked.is_empty(),
        "check finds files here that it cannot check; exclude them in sdf-normals.toml if they \
         are not Shadertoy passes:\n{}",
        not_checked.join("\n")
    );
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", err(&o));
    let paths: Vec<&str> = report["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["path"].as_str().unwrap())
        .collect();
    assert!(paths.len() > 100, "only {} files checked", paths.len());
    assert!(paths.iter().any(|p| p.starts_with("fixtures/check/")));
    assert!(
        !paths
            .iter()
            .any(|p| p.starts_with("glsl/") || p.starts_with("fixtures/gaps/")),
        "{paths:?}"
    );
}

#[test]
fn statistics_name_the_files_not_checked() {
    let d = project(None, &[("a.glsl", TETRA)]);
    std::fs::write(d.path().join("broken.glsl"), "float f( {").unwrap();
    let o = run_in(d.path(), &["check", "--statistics"]);
    assert_eq!(o.status.code(), Some(2));
    let text = out(&o);
    assert!(text.contains("1  SN201"), "{text}");
    let line = text
        .lines()
        .find(|l| l.contains("broken.glsl"))
        .unwrap_or_else(|| panic!("the file not checked is not named: {text}"));
    assert!(line.starts_with("broken.glsl:1:"), "{line}");
    assert!(line.contains("error[parse]"), "{line}");
    assert!(
        text.trim_end().ends_with("1 file not checked in 2 files."),
        "{text}"
    );
    // Quiet drops the summary, not the files that were not checked.
    let o = run_in(d.path(), &["check", "--statistics", "-q"]);
    assert!(out(&o).contains("broken.glsl:1:"), "{}", out(&o));
    // JSON: the rules as before, then one entry for the files not checked.
    let o = run_in(d.path(), &["check", "--statistics", "--format", "json"]);
    assert_eq!(o.status.code(), Some(2));
    let stats = json(&o);
    let list = stats.as_array().unwrap();
    let (last, rules) = list.split_last().unwrap();
    assert!(rules.iter().any(|e| e["code"] == "SN201"), "{stats}");
    assert!(rules.iter().all(|e| e["code"].is_string()), "{stats}");
    assert!(last["code"].is_null(), "{stats}");
    assert_eq!(last["name"], "not-checked");
    assert_eq!(last["count"], 1);
    assert_eq!(last["fixable"], false);
    assert_eq!(last["files"][0]["path"], "broken.glsl");
    assert_eq!(last["files"][0]["error_position"]["line"], 1);
    assert!(
        last["files"][0]["error"]
            .as_str()
            .unwrap()
            .starts_with("1:"),
        "{stats}"
    );
    // Without such files the list is the rules alone.
    std::fs::remove_file(d.path().join("broken.glsl")).unwrap();
    let o = run_in(d.path(), &["check", "--statistics", "--format", "json"]);
    assert!(json(&o)
        .as_array()
        .unwrap()
        .iter()
        .all(|e| e["code"].is_string()));
}

#[test]
fn fix_without_a_path_fixes_the_current_directory() {
    let d = project(
        None,
        &[("scenes/a.glsl", TETRA), ("scenes/b.glsl", FLIPPED)],
    );
    let before = std::fs::read_to_string(d.path().join("scenes/a.glsl")).unwrap();
    // `--check` first: nothing written, exit 1 because a fix would apply.
    let o = run_in(d.path(), &["fix", "--check"]);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert_eq!(
        std::fs::read_to_string(d.path().join("scenes/a.glsl")).unwrap(),
        before
    );
    let o = run_in(d.path(), &["fix"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(err(&o).contains("scenes/a.glsl"), "{}", err(&o));
    let after = std::fs::read_to_string(d.path().join("scenes/a.glsl")).unwrap();
    assert!(after.contains("for( int i=ZERO; i<4; i++ )"), "{after}");
    // With --stdin-filename and no path it still reads standard input.
    let text = std::fs::read(fixture(TETRA)).unwrap();
    let o = run_with_stdin(d.path(), &["fix", "--stdin-filename", "x.glsl"], &text);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(out(&o).contains("for( int i=ZERO; i<4; i++ )"));
}

#[test]
fn exit_zero_passes_findings_but_not_unreadable_files() {
    let d = project(None, &[("b.glsl", FLIPPED)]);
    assert_eq!(
        run_in(d.path(), &["check", "b.glsl"]).status.code(),
        Some(1)
    );
    let o = run_in(d.path(), &["check", "--exit-zero", "b.glsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        out(&o).contains("error[SN001]"),
        "still reported: {}",
        out(&o)
    );
    std::fs::write(d.path().join("broken.glsl"), "float f( {").unwrap();
    let o = run_in(d.path(), &["check", "--exit-zero", "b.glsl", "broken.glsl"]);
    assert_eq!(o.status.code(), Some(2), "{}", out(&o));
}

#[test]
fn statistics_count_findings_per_rule() {
    let d = project(
        None,
        &[("a.glsl", TETRA), ("b.glsl", TETRA), ("c.glsl", FLIPPED)],
    );
    let o = run_in(d.path(), &["check", "--statistics", "--fail-on", "hint"]);
    assert_eq!(o.status.code(), Some(1));
    let text = out(&o);
    let sn201 = text
        .lines()
        .find(|l| l.contains("SN201"))
        .unwrap_or_else(|| panic!("{text}"));
    assert_eq!(
        sn201.split_whitespace().collect::<Vec<_>>(),
        ["2", "SN201", "[*]", "unrolled-tetrahedron"],
        "{text}"
    );
    let sn001 = text.lines().find(|l| l.contains("SN001")).unwrap();
    assert_eq!(
        sn001.split_whitespace().collect::<Vec<_>>(),
        ["1", "SN001", "tetrahedron-vertices"],
        "{text}"
    );
    // Most frequent first; no findings printed; the summary still closes the report.
    assert!(
        text.find("SN201").unwrap() < text.find("SN001").unwrap(),
        "{text}"
    );
    assert!(!text.contains("error[SN001]"), "{text}");
    assert!(text.trim_end().ends_with("in 3 files."), "{text}");
    // The JSON form, and the counts agree with the findings `check --format json` reports.
    let o = run_in(d.path(), &["check", "--statistics", "--format", "json"]);
    let stats = json(&o);
    let all = json(&run_in(d.path(), &["check", "--format", "json"]));
    for entry in stats.as_array().unwrap() {
        let code = entry["code"].as_str().unwrap();
        let counted = all["files"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|f| f["diagnostics"].as_array().unwrap())
            .filter(|d| d["code"] == code)
            .count();
        assert_eq!(entry["count"], counted, "{code}: {stats}");
        assert!(entry["name"].is_string() && entry["fixable"].is_boolean());
    }
    let o = run_in(d.path(), &["check", "--statistics", "--format", "sarif"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--statistics"), "{}", err(&o));
}

#[test]
fn output_file_gets_the_report_and_stdout_nothing() {
    let d = project(None, &[("b.glsl", FLIPPED)]);
    let o = run_in(
        d.path(),
        &["check", "--format", "json", "-o", "report.json", "b.glsl"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(o.stdout.is_empty(), "{}", out(&o));
    let direct = run_in(d.path(), &["check", "--format", "json", "b.glsl"]);
    assert_eq!(
        std::fs::read(d.path().join("report.json")).unwrap(),
        direct.stdout
    );
    // Human output in a file has no colour codes, even when colour is forced.
    let o = run_in(
        d.path(),
        &[
            "check",
            "--color",
            "always",
            "--output-file",
            "report.txt",
            "b.glsl",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    let text = std::fs::read_to_string(d.path().join("report.txt")).unwrap();
    assert!(
        text.contains("error[SN001]") && !text.contains('\x1b'),
        "{text}"
    );
    let o = run_in(d.path(), &["check", "-o", "no/such/dir/r.txt", "b.glsl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("no/such/dir/r.txt"), "{}", err(&o));
}

/// A project whose folder `dir` has its own configuration, `toml`, and the tetrahedron's text
/// to pipe in as a file of it.
fn piped_tetrahedron(dir: &str, toml: &str) -> (tempfile::TempDir, Vec<u8>) {
    let d = project(None, &[]);
    std::fs::create_dir(d.path().join(dir)).unwrap();
    std::fs::write(d.path().join(dir).join("sdf-normals.toml"), toml).unwrap();
    (d, std::fs::read(fixture(TETRA)).unwrap())
}

#[test]
fn stdin_filename_names_the_buffer_and_picks_its_configuration() {
    let (d, text) = piped_tetrahedron("strict", "[severity]\nSN201 = \"error\"\n");
    // Without a path, `--stdin-filename` reads standard input.
    let o = run_with_stdin(
        d.path(),
        &[
            "check",
            "--format",
            "concise",
            "--stdin-filename",
            "strict/./scene.glsl",
        ],
        &text,
    );
    assert_eq!(o.status.code(), Some(1), "{}{}", out(&o), err(&o));
    assert!(
        out(&o).contains("strict/scene.glsl:") && out(&o).contains("error[SN201]"),
        "{}",
        out(&o)
    );
    assert!(!out(&o).contains("<stdin>"), "{}", out(&o));
    // Elsewhere the default severity applies.
    let o = run_with_stdin(
        d.path(),
        &[
            "check",
            "--format",
            "concise",
            "--stdin-filename",
            "scene.glsl",
            "-",
        ],
        &text,
    );
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
    assert!(out(&o).contains("scene.glsl:") && out(&o).contains("hint[SN201]"));
}

#[test]
fn the_summary_counts_what_fix_can_fix() {
    let d = project(None, &[("a.glsl", TETRA), ("b.glsl", FLIPPED)]);
    let o = run_in(d.path(), &["check"]);
    let text = out(&o);
    assert!(
        text.trim_end()
            .ends_with("1 fixable with `sdf-normals fix`."),
        "{text}"
    );
    run_in(d.path(), &["fix", "a.glsl"]);
    let o = run_in(d.path(), &["check"]);
    assert!(!out(&o).contains("fixable"), "{}", out(&o));
    // Machine formats keep their last line.
    let o = run_in(d.path(), &["check", "--format", "concise"]);
    assert!(!out(&o).contains("fixable"), "{}", out(&o));
}

#[test]
fn check_fix_applies_the_fixes_then_reports_what_remains() {
    let d = project(None, &[("a.glsl", TETRA), ("b.glsl", FLIPPED)]);
    let o = run_in(
        d.path(),
        &["check", "--fix", "--show-fixes", "--fail-on", "hint"],
    );
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "SN001 remains: {text}{}", err(&o));
    assert!(!text.contains("[SN201]"), "fixed away: {text}");
    assert!(text.contains("error[SN001]"), "{text}");
    assert!(
        text.contains("Fixed:\n  a.glsl: `calcNormal` (SN201)\n"),
        "{text}"
    );
    assert!(text.contains("Fixed 1 finding in 1 file."), "{text}");
    let fixed = std::fs::read_to_string(d.path().join("a.glsl")).unwrap();
    assert!(fixed.contains("for( int i=ZERO; i<4; i++ )"), "{fixed}");
    // The same text `fix` writes.
    let e = project(None, &[("a.glsl", TETRA)]);
    run_in(e.path(), &["fix", "a.glsl"]);
    assert_eq!(
        std::fs::read_to_string(e.path().join("a.glsl")).unwrap(),
        fixed
    );
    // A second run has nothing left to fix.
    let o = run_in(d.path(), &["check", "--fix", "--show-fixes"]);
    assert!(out(&o).contains("No fixes applied."), "{}", out(&o));
    assert!(
        out(&o).contains("Fixed 0 findings in 0 files."),
        "{}",
        out(&o)
    );
    // Standard input cannot be written back.
    let o = run_with_stdin(d.path(), &["check", "--fix", "-"], b"float x;");
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("sdf-normals fix -"), "{}", err(&o));
}

#[test]
fn show_fixes_without_fix_lists_what_fix_would_do() {
    let d = project(None, &[("a.glsl", TETRA), ("b.glsl", FLIPPED)]);
    let before = std::fs::read(d.path().join("a.glsl")).unwrap();
    let o = run_in(d.path(), &["check", "--show-fixes", "--format", "concise"]);
    let text = out(&o);
    let listed: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("Fixable with"))
        .skip(1)
        .collect();
    assert_eq!(listed.len(), 2, "the list, then the summary: {text}");
    assert!(listed[1].starts_with("Found "), "{text}");
    assert!(
        listed[0].starts_with("  a.glsl:") && listed[0].contains("SN201"),
        "{text}"
    );
    assert_eq!(std::fs::read(d.path().join("a.glsl")).unwrap(), before);
}

#[test]
fn fix_summary_is_worded_as_a_sentence() {
    let d = project(
        None,
        &[("a.glsl", TETRA), ("b.glsl", TETRA), ("c.glsl", FLIPPED)],
    );
    let o = run_in(d.path(), &["fix", "--diff", "."]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err(&o).contains("Would fix 2 findings in 2 files."),
        "{}",
        err(&o)
    );
    let o = run_in(d.path(), &["fix", "a.glsl"]);
    assert!(
        err(&o).contains("Fixed 1 finding in 1 file."),
        "{}",
        err(&o)
    );
    let o = run_in(d.path(), &["fix", "a.glsl"]);
    assert!(err(&o).contains("Nothing to fix (1 file)."), "{}", err(&o));
}

fn git(dir: &Path, args: &[&str]) -> Output {
    Command::new("git")
        .current_dir(dir)
        .args(args)
        .output()
        .expect("git runs")
}

#[test]
fn fix_diff_applies_with_git_apply() {
    let d = project(None, &[("scenes/x.glsl", TETRA), ("scenes/y.glsl", TETRA)]);
    assert!(git(d.path(), &["init", "-q"]).status.success());
    let abs = d.path().join("scenes/y.glsl");
    for paths in [vec!["."], vec!["./scenes/x.glsl", abs.to_str().unwrap()]] {
        let mut args = vec!["fix", "--diff"];
        args.extend(&paths);
        let o = run_in(d.path(), &args);
        let diff = out(&o);
        assert!(
            diff.contains("--- a/scenes/x.glsl\n+++ b/scenes/x.glsl\n"),
            "{diff}"
        );
        assert!(diff.contains("--- a/scenes/y.glsl\n"), "{diff}");
        let patch = d.path().join("fix.patch");
        std::fs::write(&patch, &diff).unwrap();
        let o = git(d.path(), &["apply", "--check", "fix.patch"]);
        assert!(o.status.success(), "{paths:?}: {}\n{diff}", err(&o));
    }
    // Applied, the diff gives what `fix` writes.
    assert!(git(d.path(), &["apply", "fix.patch"]).status.success());
    let e = project(None, &[("x.glsl", TETRA)]);
    run_in(e.path(), &["fix", "x.glsl"]);
    assert_eq!(
        std::fs::read_to_string(d.path().join("scenes/x.glsl")).unwrap(),
        std::fs::read_to_string(e.path().join("x.glsl")).unwrap()
    );
}

#[test]
fn fix_format_json_reports_every_file() {
    let d = project(None, &[("a.glsl", TETRA), ("b.glsl", FLIPPED)]);
    std::fs::write(d.path().join("broken.glsl"), "float f( {").unwrap();
    let o = run_in(d.path(), &["fix", "--check", "--format", "json", "."]);
    assert_eq!(o.status.code(), Some(2), "broken.glsl: {}", err(&o));
    let v = json(&o);
    let files = v["files"].as_array().unwrap();
    let by = |p: &str| files.iter().find(|f| f["path"] == p).unwrap().clone();
    let a = by("a.glsl");
    assert_eq!(a["changed"], true);
    assert_eq!(a["fixes"][0]["code"], "SN201");
    assert_eq!(a["fixes"][0]["function"], "calcNormal");
    assert_eq!(a["fixes"][0]["applicability"], "safe");
    assert!(a["error"].is_null() && a["diff"].is_null());
    assert_eq!(by("b.glsl")["changed"], false);
    assert!(by("broken.glsl")["error"]
        .as_str()
        .unwrap()
        .contains("broken.glsl:1:"));
    assert_eq!(v["summary"]["changed_files"], 1);
    assert_eq!(v["summary"]["fixes"], 1);
    assert_eq!(v["summary"]["failed_files"], 1);
    assert_eq!(v["summary"]["written"], false);
    // --diff puts each diff in the document; writing nothing.
    let before = std::fs::read(d.path().join("a.glsl")).unwrap();
    let o = run_in(d.path(), &["fix", "--diff", "--format", "json", "a.glsl"]);
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert!(v["files"][0]["diff"]
        .as_str()
        .unwrap()
        .starts_with("--- a/a.glsl\n"));
    assert_eq!(std::fs::read(d.path().join("a.glsl")).unwrap(), before);
    // Writing: exit 0 and the file is fixed.
    let o = run_in(d.path(), &["fix", "--format", "json", "a.glsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(json(&o)["summary"]["written"], true);
    assert!(err(&o).is_empty(), "notes are in the document: {}", err(&o));
    assert_ne!(std::fs::read(d.path().join("a.glsl")).unwrap(), before);
}

#[test]
fn per_file_ignores_apply_to_check_and_fix() {
    let d = project(
        Some("[per-file-ignores]\n\"legacy/**\" = [\"SN001\", \"unrolled-tetrahedron\"]\n"),
        &[
            ("legacy/old/b.glsl", FLIPPED),
            ("legacy/a.glsl", TETRA),
            ("new/b.glsl", FLIPPED),
            ("new/a.glsl", TETRA),
        ],
    );
    let o = run_in(
        d.path(),
        &["check", "--format", "json", "--fail-on", "hint"],
    );
    let v = json(&o);
    for f in v["files"].as_array().unwrap() {
        let codes: Vec<&str> = f["diagnostics"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["code"].as_str().unwrap())
            .collect();
        let path = f["path"].as_str().unwrap();
        let legacy = path.starts_with("legacy/");
        assert_eq!(
            codes.contains(&"SN001"),
            !legacy && path.ends_with("b.glsl"),
            "{path}: {codes:?}"
        );
        assert_eq!(
            codes.contains(&"SN201"),
            !legacy && path.ends_with("a.glsl"),
            "{path}: {codes:?}"
        );
    }
    let legacy_before = std::fs::read(d.path().join("legacy/a.glsl")).unwrap();
    let o = run_in(d.path(), &["fix", "."]);
    assert!(
        err(&o).contains("Fixed 1 finding in 1 file."),
        "{}",
        err(&o)
    );
    assert_eq!(
        std::fs::read(d.path().join("legacy/a.glsl")).unwrap(),
        legacy_before
    );
    // A bad entry is an error with its place.
    std::fs::write(
        d.path().join("sdf-normals.toml"),
        "[per-file-ignores]\n\"legacy/**\" = [\"SN999\"]\n",
    )
    .unwrap();
    let o = run_in(d.path(), &["check"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("sdf-normals.toml:2:"), "{}", err(&o));
}

#[test]
fn add_noqa_silences_every_current_finding_and_nothing_else() {
    let d = project(
        None,
        &[
            ("a.glsl", TETRA),
            ("b.glsl", FLIPPED),
            ("c.glsl", "sn103_fixed_epsilon.glsl"),
            ("d.glsl", "sn203_zero_constant.glsl"),
            ("e.glsl", "tetrahedron_loop.glsl"),
        ],
    );
    let before = json(&run_in(d.path(), &["check", "--format", "json"]));
    let findings = before["summary"]["errors"].as_u64().unwrap()
        + before["summary"]["warnings"].as_u64().unwrap()
        + before["summary"]["hints"].as_u64().unwrap();
    assert!(findings >= 4, "{before}");
    let clean = std::fs::read(d.path().join("e.glsl")).unwrap();
    let o = run_in(d.path(), &["check", "--add-noqa"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(
        err(&o).contains("allow comments to 4 files."),
        "{}",
        err(&o)
    );
    let o = run_in(d.path(), &["check", "--fail-on", "hint"]);
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
    assert!(
        out(&o).contains("All checks passed (5 files)."),
        "{}",
        out(&o)
    );
    assert_eq!(std::fs::read(d.path().join("e.glsl")).unwrap(), clean);
    // Only comments were added: the code is byte for byte the same once they are removed.
    let a = std::fs::read_to_string(d.path().join("a.glsl")).unwrap();
    let original = std::fs::read_to_string(fixture(TETRA)).unwrap();
    assert!(
        a.contains("vec3 calcNormal(in vec3 pos)  // sdf-normals: allow(SN103, SN201)\n"),
        "{a}"
    );
    let stripped: String = a
        .split_inclusive('\n')
        .map(|l| match l.find("  // sdf-normals: allow(") {
            Some(at) => format!(
                "{}{}",
                &l[..at],
                &l[l.trim_end_matches(['\n', '\r']).len()..]
            ),
            None => l.to_string(),
        })
        .collect();
    assert_eq!(stripped, original);
    let o = run_with_stdin(d.path(), &["check", "--add-noqa", "-"], b"float x;");
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--add-noqa writes files"), "{}", err(&o));
    // Again: nothing to add, nothing changes.
    let o = run_in(d.path(), &["check", "--add-noqa"]);
    assert!(
        err(&o).contains("Added 0 allow comments to 0 files."),
        "{}",
        err(&o)
    );
    assert_eq!(std::fs::read_to_string(d.path().join("a.glsl")).unwrap(), a);
    // A new finding in an adopted repository is still reported.
    std::fs::copy(fixture(FLIPPED), d.path().join("f.glsl")).unwrap();
    let o = run_in(d.path(), &["check"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(out(&o).contains("f.glsl"), "{}", out(&o));
}

#[test]
fn sn201_numbers_are_the_ones_the_benchmark_table_measured() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let measured =
        std::fs::read_to_string(root.join("src/rules/unrolled_tetrahedron_measured.txt")).unwrap();
    let o = run_in(root, &["explain", "SN201"]);
    let explained = out(&o).split_whitespace().collect::<Vec<_>>().join(" ");
    let one_line = measured.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(explained.contains(&one_line), "{explained}");
    let readme = std::fs::read_to_string(root.join("docs/benchmark.md")).unwrap();
    let readme_flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        readme_flat.contains(&one_line),
        "docs/benchmark.md quotes the file"
    );
    // Every number quoted is in the benchmark table docs/benchmark.md measured.
    let table: String = readme
        .lines()
        .filter(|l| l.starts_with("| `fixtures/"))
        .collect();
    for number in measured
        .split(|c: char| !c.is_ascii_digit() && c != '.')
        .filter(|n| n.len() >= 3 && n.chars().all(|c| c.is_ascii_digit()))
    {
        assert!(
            table.contains(number),
            "{number} is not in the table: {table}"
        );
    }
}

#[test]
fn sn201_explains_the_threshold_it_and_measure_read() {
    // One threshold: the constant SN201 and `measure` both call through `loop_form_pays`, and
    // the number `explain SN201` and docs/benchmark.md state.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let t = sdf_normals::rules::LOOP_PAYS_FROM_CALLS;
    let o = run_in(root, &["explain", "SN201"]);
    let explained = out(&o).split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        explained.contains(&format!("From {t} calls SN201 is a **warning**")),
        "{explained}"
    );
    assert!(
        explained.contains(&format!("Below {t} it is a **hint**")),
        "{explained}"
    );
    let readme = std::fs::read_to_string(root.join("docs/benchmark.md")).unwrap();
    let readme_flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(readme_flat.contains(&format!("SN201 is a warning from {t} calls")));
    assert!(sdf_normals::rules::loop_form_pays(t) && !sdf_normals::rules::loop_form_pays(t - 1));
}

/// Runs `script` in bash with the completion script loaded; returns its stdout.
fn bash_with_completion(script: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let completion = out(&run_in(root, &["completions", "bash"]));
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("sdf-normals.bash");
    std::fs::write(&file, completion).unwrap();
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!("source '{}'\n{script}", file.display()))
        .output()
        .expect("bash runs");
    assert!(o.status.success(), "{}", err(&o));
    out(&o)
}

/// The completions bash offers with `words` typed, the last one being completed.
fn complete(words: &[&str]) -> Vec<String> {
    let cword = words.len() - 1;
    let quoted: Vec<String> = words.iter().map(|w| format!("'{w}'")).collect();
    let prev = if cword > 0 { words[cword - 1] } else { "" };
    let script = format!(
        "COMP_WORDS=({}); COMP_CWORD={cword}; COMP_LINE='{}'; COMP_POINT=${{#COMP_LINE}}\n\
         fn=$(complete -p sdf-normals | sed 's/.*-F \\([^ ]*\\).*/\\1/')\n\
         \"$fn\" sdf-normals '{}' '{prev}'\n\
         printf '%s\\n' \"${{COMPREPLY[@]}}\"",
        quoted.join(" "),
        words.join(" "),
        words[cword]
    );
    bash_with_completion(&script)
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn bash_completion_completes_subcommands_flags_and_values() {
    let registered = bash_with_completion("complete -p sdf-normals");
    assert!(
        registered.trim_end().ends_with(" sdf-normals"),
        "{registered}"
    );
    assert_eq!(complete(&["sdf-normals", "ch"]), ["check"]);
    assert_eq!(complete(&["sdf-normals", "check", "--fo"]), ["--format"]);
    assert!(complete(&["sdf-normals", "check", "--ex"]).contains(&"--exit-zero".to_string()));
    let formats = complete(&["sdf-normals", "check", "--format", ""]);
    assert_eq!(formats, ["human", "concise", "json", "sarif", "github"]);
    assert_eq!(complete(&["sdf-normals", "fix", "--di"]), ["--diff"]);
}

#[test]
fn zsh_and_fish_scripts_name_the_command_and_its_flags() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (shell, header, flag) in [
        ("zsh", "#compdef sdf-normals", "--exit-zero"),
        ("fish", "complete -c sdf-normals", "-l exit-zero"),
    ] {
        let o = run_in(root, &["completions", shell]);
        let script = out(&o);
        assert!(
            script.starts_with(header) || script.contains(header),
            "{shell}"
        );
        assert!(script.contains(flag), "{shell}: {flag}");
        // zsh and fish themselves load and run the scripts in tests/tools/shells.rs.
    }
}

#[test]
fn fix_stdin_filename_applies_that_files_configuration() {
    let (d, text) = piped_tetrahedron(
        "legacy",
        "[per-file-ignores]\n\"old_*.glsl\" = [\"SN201\"]\n",
    );
    // A file the configuration's per-file-ignores cover comes back as it went in.
    let o = run_with_stdin(
        d.path(),
        &["fix", "--stdin-filename", "legacy/old_a.glsl"],
        &text,
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert_eq!(o.stdout, text);
    // Any other name gets the fix.
    let o = run_with_stdin(
        d.path(),
        &["fix", "--stdin-filename", "legacy/new_a.glsl", "-"],
        &text,
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(
        out(&o).contains("for( int i=ZERO; i<4; i++ )"),
        "{}",
        out(&o)
    );
}

#[test]
fn check_fix_applies_unsafe_fixes_only_when_asked() {
    // The unsafe case `fix` documents: a sum grouped in pairs, which the loop adds in another
    // order (the rounding may differ).
    let src = grouped_sum();
    let d = project(None, &[]);
    let p = d.path().join("raw.glsl");
    std::fs::write(&p, &src).unwrap();
    let o = run_in(d.path(), &["check", "--fix"]);
    assert_eq!(std::fs::read_to_string(&p).unwrap(), src, "unsafe: left");
    assert!(
        out(&o).contains("Fixed 0 findings in 0 files."),
        "{}",
        out(&o)
    );
    assert!(
        out(&o).contains("1 fixable with `sdf-normals fix --unsafe-fixes`."),
        "{}",
        out(&o)
    );
    let o = run_in(d.path(), &["check", "--fix", "--unsafe-fixes"]);
    assert!(
        out(&o).contains("Fixed 1 finding in 1 file."),
        "{}",
        out(&o)
    );
    assert!(std::fs::read_to_string(&p).unwrap().contains("i<4; i++"));
    assert!(!out(&o).contains("fixable"), "{}", out(&o));
    // --unsafe-fixes means nothing without --fix.
    let o = run_in(d.path(), &["check", "--unsafe-fixes"]);
    assert_eq!(o.status.code(), Some(2));
}
