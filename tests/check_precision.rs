//! A linter that blocks commits must not be wrong: every real-style scene under
//! `fixtures/scenes` is checked, and none may get an error-severity finding unless the
//! scenes' README says, in its row for that scene, that it has a bug. The helper shapes
//! that used to draw false errors (two epsilons, heightfields, vector helpers, SDFs that
//! return vectors, the skip-the-centre shortcut) each have a fixture under
//! `fixtures/check` whose findings are asserted in `check_fixtures.rs`; this test holds the
//! same line over whole scenes.

use sdf_normals::check::{check_file, CheckOptions};
use sdf_normals::diagnostic::Severity;
use sdf_normals::source::SourceFile;

/// Scenes whose README row says they carry a deliberate bug.
fn scenes_with_bugs(readme: &str) -> Vec<String> {
    readme
        .lines()
        .filter(|l| l.starts_with("| `") && l.to_ascii_lowercase().contains("bug"))
        .filter_map(|l| l.split('`').nth(1).map(str::to_string))
        .collect()
}

#[test]
fn no_scene_gets_a_false_error() {
    let readme = std::fs::read_to_string("fixtures/scenes/README.md").expect("scenes README");
    let buggy = scenes_with_bugs(&readme);
    let mut names: Vec<String> = std::fs::read_dir("fixtures/scenes")
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".glsl") && !n.ends_with(".common.glsl"))
        .collect();
    names.sort();
    assert!(names.len() >= 20, "the scenes went missing: {names:?}");
    let mut false_errors = Vec::new();
    let mut normals = 0;
    let mut unchecked = Vec::new();
    for name in &names {
        let stem = name.trim_end_matches(".glsl");
        let path = format!("fixtures/scenes/{name}");
        let file = SourceFile::load(std::path::Path::new(&path)).expect("scene loads");
        let common_path = format!("fixtures/scenes/{stem}.common.glsl");
        let common = std::path::Path::new(&common_path)
            .exists()
            .then(|| SourceFile::load(std::path::Path::new(&common_path)).expect("common loads"));
        let r = check_file(&file, common.as_ref(), &CheckOptions::default());
        if let Some(e) = &r.error {
            // Not a finding: the file could not be checked at all (exit 2), which the
            // parser's own tests cover. Said loudly so that it is not mistaken for a pass.
            eprintln!("NOT CHECKED {name}: {}", e.message);
            unchecked.push(name.clone());
            continue;
        }
        assert!(!r.normals.is_empty(), "{name}: no normal function found");
        normals += r.normals.len();
        if buggy.iter().any(|b| b == stem) {
            continue;
        }
        for d in r
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
        {
            false_errors.push(format!("{name}: {} {}", d.code, d.message));
        }
    }
    // Every scene is read: the front end repairs what glsl-lang cannot (`struct_shadow_light`,
    // a parameter named like its struct type, included). One skipped would mean this test
    // checks less than it claims.
    assert!(unchecked.is_empty(), "scenes not checked: {unchecked:?}");
    assert!(normals >= names.len());
    assert!(
        false_errors.is_empty(),
        "false errors:\n{}",
        false_errors.join("\n")
    );
}

#[test]
fn the_bug_convention_is_read_from_the_readme() {
    let readme = "| `a` | central | float |\n| `b` | forward, **bug:** flipped | float |\n";
    assert_eq!(scenes_with_bugs(readme), vec!["b".to_string()]);
}

/// The SN5xx rules (how the normal is used: shadow rays, AO, bump, ...) hold a stricter line
/// than "no false error": on the real-style scenes they are warnings, which the pre-commit hook
/// also shows, so none may fire on a scene unless its README row says it has that bug.
#[test]
fn no_scene_gets_a_usage_finding_it_does_not_have() {
    let readme = std::fs::read_to_string("fixtures/scenes/README.md").expect("scenes README");
    let mut names: Vec<String> = std::fs::read_dir("fixtures/scenes")
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".glsl") && !n.ends_with(".common.glsl"))
        .collect();
    names.sort();
    let mut checked = 0;
    let mut unexpected = Vec::new();
    for name in &names {
        let stem = name.trim_end_matches(".glsl");
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| `{stem}` ")))
            .unwrap_or_default();
        let path = format!("fixtures/scenes/{name}");
        let file = SourceFile::load(std::path::Path::new(&path)).expect("scene loads");
        let common_path = format!("fixtures/scenes/{stem}.common.glsl");
        let common = std::path::Path::new(&common_path)
            .exists()
            .then(|| SourceFile::load(std::path::Path::new(&common_path)).expect("common loads"));
        let r = check_file(&file, common.as_ref(), &CheckOptions::default());
        if r.error.is_some() {
            continue;
        }
        checked += 1;
        for d in r.diagnostics.iter().filter(|d| d.code.starts_with("SN5")) {
            // A row that names the code as a bug (`**bug:** SN501 ...`) expects it.
            let expected = row.to_ascii_lowercase().contains("bug") && row.contains(d.code);
            if !expected {
                unexpected.push(format!("{name}: {} {}", d.code, d.message));
            }
        }
    }
    assert!(checked >= 20, "only {checked} scenes checked");
    assert!(
        unexpected.is_empty(),
        "usage findings on scenes that do not have the bug:\n{}",
        unexpected.join("\n")
    );
}

/// A finding of a row's fixture that blocks a commit (an error or a warning), as `code: message`.
fn blocking(path: &str) -> Option<Vec<(String, String)>> {
    let file = SourceFile::load(std::path::Path::new(path)).expect("fixture loads");
    let common_path = path.replace(".glsl", ".common.glsl");
    let common = std::path::Path::new(&common_path)
        .exists()
        .then(|| SourceFile::load(std::path::Path::new(&common_path)).expect("common loads"));
    let r = check_file(&file, common.as_ref(), &CheckOptions::default());
    if r.error.is_some() {
        return None;
    }
    Some(
        r.diagnostics
            .iter()
            .filter(|d| d.severity >= Severity::Warning)
            .map(|d| (d.code.to_string(), d.message.clone()))
            .collect(),
    )
}

/// The row of `readme` for `name` (the file name, or its stem as the scenes' README writes it).
fn row<'r>(readme: &'r str, name: &str) -> Option<&'r str> {
    let stem = name.trim_end_matches(".glsl");
    readme
        .lines()
        .find(|l| l.starts_with(&format!("| `{name}` ")) || l.starts_with(&format!("| `{stem}` ")))
}

/// The pre-commit hook blocks on errors and warnings, so none may appear on a fixture unless
/// its README row names the code: a rule that starts firing on a fixture written to be clean
/// (or written for another rule) fails here, whatever its severity.
#[test]
fn every_blocking_finding_on_a_fixture_is_listed_in_its_readme_row() {
    let mut checked = 0;
    let mut unlisted = Vec::new();
    for dir in ["fixtures/check", "fixtures/scenes", "fixtures/parse"] {
        let readme = std::fs::read_to_string(format!("{dir}/README.md")).expect("README");
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".glsl") && !n.ends_with(".common.glsl"))
            .collect();
        names.sort();
        for name in names {
            let Some(row) = row(&readme, &name) else {
                unlisted.push(format!("{dir}/{name}: no row in {dir}/README.md"));
                continue;
            };
            let Some(found) = blocking(&format!("{dir}/{name}")) else {
                continue;
            };
            checked += 1;
            for (code, message) in found {
                if !row.contains(&code) {
                    unlisted.push(format!("{dir}/{name}: {code} {message}"));
                }
            }
        }
    }
    assert!(checked >= 90, "only {checked} fixtures checked");
    assert!(
        unlisted.is_empty(),
        "errors and warnings the README rows do not list:\n{}",
        unlisted.join("\n")
    );
}

#[test]
fn a_readme_row_is_found_by_file_name_or_stem() {
    let readme = "| `a.glsl` | x | SN004 |\n| `b` | y |\n";
    assert_eq!(row(readme, "a.glsl"), Some("| `a.glsl` | x | SN004 |"));
    assert_eq!(row(readme, "b.glsl"), Some("| `b` | y |"));
    assert_eq!(row(readme, "c.glsl"), None);
}
