//! `.pre-commit-hooks.yaml` run the way pre-commit runs it: the hook's `files` pattern picks
//! the staged files, the `entry` is split like a shell word list, the file names are appended
//! as arguments, and the exit code decides.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[derive(serde::Deserialize)]
struct Hook {
    id: String,
    entry: String,
    language: String,
    files: String,
    #[serde(default)]
    args: Vec<String>,
}

fn hooks() -> Vec<Hook> {
    let text = std::fs::read_to_string(".pre-commit-hooks.yaml").unwrap();
    serde_yaml::from_str(&text).unwrap()
}

fn hook(id: &str) -> Hook {
    hooks()
        .into_iter()
        .find(|h| h.id == id)
        .unwrap_or_else(|| panic!("no hook {id}"))
}

/// Runs `hook` in `repo` over the `staged` files its pattern selects, as pre-commit would.
fn run_hook(hook: &Hook, repo: &Path, staged: &[&str]) -> Output {
    let pattern = regex::Regex::new(&hook.files).unwrap();
    let files: Vec<&str> = staged
        .iter()
        .copied()
        .filter(|f| pattern.is_match(f))
        .collect();
    let mut words = hook.entry.split_whitespace();
    assert_eq!(
        words.next(),
        Some("sdf-normals"),
        "the entry runs the binary"
    );
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .current_dir(repo)
        .args(words)
        .args(&hook.args)
        .args(files)
        .output()
        .unwrap()
}

fn repo(files: &[(&str, &str)]) -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let root = d.path().to_path_buf();
    for (name, fixture) in files {
        let to = root.join(name);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(fixture, to).unwrap();
    }
    (d, root)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn both_hooks_are_declared_for_rust_and_shader_files() {
    let hooks = hooks();
    let ids: Vec<&str> = hooks.iter().map(|h| h.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "sdf-normals-check",
            "sdf-normals-fix",
            "sdf-normals-check-system",
            "sdf-normals-fix-system"
        ]
    );
    // Each `-system` variant is its hook with the installed binary: the same entry, arguments
    // and files, so the tests below, which run the rust hooks' entries, cover both.
    for h in &hooks {
        match h.id.strip_suffix("-system") {
            Some(base) => {
                assert_eq!(h.language, "system", "{}", h.id);
                let base = hook(base);
                assert_eq!(
                    (&h.entry, &h.files, &h.args),
                    (&base.entry, &base.files, &base.args)
                );
            }
            None => assert_eq!(h.language, "rust", "{}", h.id),
        }
        let pattern = regex::Regex::new(&h.files).unwrap();
        for f in ["a.glsl", "dir/b.frag", "c.fs", "d.fsh", "e.shader"] {
            assert!(pattern.is_match(f), "{} takes {f}", h.id);
        }
        for f in ["README.md", "a.glsl.bak", "shader.rs"] {
            assert!(!pattern.is_match(f), "{} skips {f}", h.id);
        }
    }
}

#[test]
fn check_hook_passes_clean_and_2d_shaders_and_fails_on_findings() {
    let (_d, root) = repo(&[
        ("shaders/clean.glsl", "fixtures/check/tetrahedron_loop.glsl"),
        ("shaders/gradient.frag", "fixtures/repo/gradient_2d.frag"),
        (
            "shaders/flipped.glsl",
            "fixtures/check/sn001_flipped_vertex.glsl",
        ),
        ("notes.txt", "fixtures/repo/gradient_2d.frag"),
    ]);
    let check = hook("sdf-normals-check");
    let o = run_hook(
        &check,
        &root,
        &["shaders/clean.glsl", "shaders/gradient.frag", "notes.txt"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(text(&o), "", "quiet when nothing is found");

    let o = run_hook(
        &check,
        &root,
        &["shaders/clean.glsl", "shaders/flipped.glsl"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("error[SN001]"), "{out}");
    assert!(out.contains("shaders/flipped.glsl:"), "{out}");
    assert!(!out.contains("shaders/clean.glsl:"), "{out}");
}

#[test]
fn check_hook_fails_on_a_file_it_cannot_read() {
    let (_d, root) = repo(&[("bad.glsl", "fixtures/check/tetrahedron_loop.glsl")]);
    std::fs::write(root.join("bad.glsl"), "void main( {").unwrap();
    let o = run_hook(&hook("sdf-normals-check"), &root, &["bad.glsl"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("bad.glsl:1:"), "{}", text(&o));
}

#[test]
fn fix_hook_rewrites_staged_files_and_check_then_passes() {
    let (_d, root) = repo(&[
        ("a.glsl", "fixtures/check/tetrahedron.glsl"),
        ("b.frag", "fixtures/repo/gradient_2d.frag"),
    ]);
    let before_2d = std::fs::read(root.join("b.frag")).unwrap();
    let o = run_hook(&hook("sdf-normals-fix"), &root, &["a.glsl", "b.frag"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let fixed = std::fs::read_to_string(root.join("a.glsl")).unwrap();
    assert!(fixed.contains("for( int i=ZERO; i<4; i++ )"), "{fixed}");
    assert_eq!(std::fs::read(root.join("b.frag")).unwrap(), before_2d);
    // pre-commit fails a hook that modified files; the next run finds nothing left to do.
    let o = run_hook(&hook("sdf-normals-fix"), &root, &["a.glsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(root.join("a.glsl")).unwrap(), fixed);
    let o = run_hook(&hook("sdf-normals-check"), &root, &["a.glsl"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn hooks_honour_the_repository_configuration() {
    let (_d, root) = repo(&[
        (
            "vendor/flipped.glsl",
            "fixtures/check/sn001_flipped_vertex.glsl",
        ),
        ("src/unrolled.glsl", "fixtures/check/tetrahedron.glsl"),
    ]);
    std::fs::write(
        root.join("sdf-normals.toml"),
        "exclude = [\"vendor/\"]\nignore = [\"SN201\"]\n",
    )
    .unwrap();
    let o = run_hook(&hook("sdf-normals-check"), &root, &["vendor/flipped.glsl"]);
    assert_eq!(o.status.code(), Some(0), "excluded: {}", text(&o));
    let before = std::fs::read(root.join("src/unrolled.glsl")).unwrap();
    let o = run_hook(&hook("sdf-normals-fix"), &root, &["src/unrolled.glsl"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        std::fs::read(root.join("src/unrolled.glsl")).unwrap(),
        before,
        "SN201 is ignored, so its fix does not apply"
    );
}
