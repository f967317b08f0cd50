//! Real pre-commit, through the flow docs/pre-commit.md shows, in a fresh repository: the
//! configuration on that page, `autoupdate --freeze`, `install`, and `git commit`s that the
//! hooks pass, fail and fix. The `-system` hooks run the binary this build made; the `language:
//! rust` ones would build the tool inside pre-commit (minutes per run), so for them pre-commit
//! only validates the configuration.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_sdf-normals");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The placeholder URL the page's configurations name.
const URL: &str = "https://example.org/your-mirror/sdf-normals";

/// The ```yaml blocks of docs/pre-commit.md, in order.
fn documented_configurations() -> Vec<String> {
    let page = std::fs::read_to_string(Path::new(ROOT).join("docs/pre-commit.md")).unwrap();
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in page.lines() {
        match (&mut current, line.trim_end()) {
            (None, "```yaml") => current = Some(String::new()),
            (Some(block), "```") => {
                blocks.push(std::mem::take(block));
                current = None;
            }
            (Some(block), l) => {
                block.push_str(l);
                block.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

struct Sandbox {
    _dir: tempfile::TempDir,
    root: PathBuf,
    pre_commit: PathBuf,
}

impl Sandbox {
    fn new(pre_commit: &Path) -> Sandbox {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        std::fs::create_dir(root.join("home")).unwrap();
        Sandbox {
            _dir: dir,
            root,
            pre_commit: pre_commit.to_path_buf(),
        }
    }

    /// `program args` in `dir`, with a private home and pre-commit cache, a git identity, and
    /// this build's `sdf-normals` first on PATH (what the `-system` hooks run).
    fn run(&self, dir: &Path, program: &Path, args: &[&str]) -> Output {
        let bin_dir = Path::new(BIN).parent().unwrap();
        let path = std::env::join_paths(std::iter::once(bin_dir.to_path_buf()).chain(
            std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
        ))
        .unwrap();
        Command::new(program)
            .args(args)
            .current_dir(dir)
            .env("PATH", path)
            .env("HOME", self.root.join("home"))
            .env("XDG_CACHE_HOME", self.root.join("home/.cache"))
            .env("PRE_COMMIT_HOME", self.root.join("pre-commit-cache"))
            .env("GIT_CONFIG_NOSYSTEM", "1")
            .env("GIT_AUTHOR_NAME", "t")
            .env("GIT_AUTHOR_EMAIL", "t@example.org")
            .env("GIT_COMMITTER_NAME", "t")
            .env("GIT_COMMITTER_EMAIL", "t@example.org")
            .env_remove("GIT_DIR")
            .env_remove("GIT_WORK_TREE")
            .env_remove("GIT_INDEX_FILE")
            .output()
            .unwrap_or_else(|e| panic!("cannot run {}: {e}", program.display()))
    }

    fn git(&self, dir: &Path, args: &[&str]) -> Output {
        let o = self.run(dir, Path::new("git"), args);
        assert!(o.status.success(), "git {args:?}: {}", text(&o));
        o
    }

    fn pre_commit(&self, dir: &Path, args: &[&str]) -> Output {
        self.run(dir, &self.pre_commit, args)
    }

    /// `git commit`, which runs the installed hook; the output and whether it committed.
    fn commit(&self, dir: &Path, message: &str) -> (bool, String) {
        let o = self.run(dir, Path::new("git"), &["commit", "-q", "-m", message]);
        (o.status.success(), text(&o))
    }
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn fixture(name: &str) -> PathBuf {
    Path::new(ROOT).join("fixtures/check").join(name)
}

pub fn the_documented_configuration_commits_through_real_pre_commit(pre_commit: &Path) {
    let sb = Sandbox::new(pre_commit);
    let configs = documented_configurations();
    assert_eq!(
        configs.len(),
        2,
        "docs/pre-commit.md shows two configurations"
    );
    let (rust, system) = (&configs[0], &configs[1]);
    assert!(rust.contains("id: sdf-normals-check\n"), "{rust}");
    assert!(
        system.contains("id: sdf-normals-check-system\n"),
        "{system}"
    );

    // The published repository at one commit: this checkout's hooks file.
    let hooks = sb.root.join("sdf-normals");
    std::fs::create_dir(&hooks).unwrap();
    std::fs::copy(
        Path::new(ROOT).join(".pre-commit-hooks.yaml"),
        hooks.join(".pre-commit-hooks.yaml"),
    )
    .unwrap();
    sb.git(&hooks, &["init", "-q"]);
    sb.git(&hooks, &["add", "."]);
    sb.git(&hooks, &["commit", "-q", "-m", "hooks"]);
    let head = String::from_utf8(sb.git(&hooks, &["rev-parse", "HEAD"]).stdout).unwrap();
    let o = sb.pre_commit(&hooks, &["validate-manifest", ".pre-commit-hooks.yaml"]);
    assert!(o.status.success(), "validate-manifest: {}", text(&o));

    // A shader repository, configured as the page says, with the URL of the hooks repository.
    let repo = sb.root.join("shaders");
    std::fs::create_dir(&repo).unwrap();
    sb.git(&repo, &["init", "-q"]);
    let hooks_url = hooks.display().to_string();
    for config in [rust, system] {
        assert!(config.contains(URL), "{config}");
        std::fs::write(
            repo.join(".pre-commit-config.yaml"),
            config.replace(URL, &hooks_url),
        )
        .unwrap();
        let o = sb.pre_commit(&repo, &["validate-config", ".pre-commit-config.yaml"]);
        assert!(
            o.status.success(),
            "validate-config:\n{config}\n{}",
            text(&o)
        );
    }
    // The -system configuration stays: autoupdate --freeze pins the commit...
    let o = sb.pre_commit(&repo, &["autoupdate", "--freeze"]);
    assert!(o.status.success(), "autoupdate --freeze: {}", text(&o));
    let pinned = std::fs::read_to_string(repo.join(".pre-commit-config.yaml")).unwrap();
    assert!(
        pinned.contains(&format!("rev: {}", head.trim())),
        "the rev is not the commit {head}: {pinned}"
    );
    // ... and install makes `git commit` run the hooks.
    let o = sb.pre_commit(&repo, &["install"]);
    assert!(o.status.success(), "install: {}", text(&o));
    sb.git(&repo, &["add", ".pre-commit-config.yaml"]);

    // A clean shader commits, and the hooks print nothing but their names.
    std::fs::copy(fixture("tetrahedron_loop.glsl"), repo.join("clean.glsl")).unwrap();
    sb.git(&repo, &["add", "clean.glsl"]);
    let (ok, out) = sb.commit(&repo, "clean");
    assert!(ok, "a clean shader does not commit: {out}");
    assert!(
        out.contains("sdf-normals check") && out.contains("Passed"),
        "{out}"
    );

    // A flipped tetrahedron vertex fails the commit with SN001, at its line.
    std::fs::copy(
        fixture("sn001_flipped_vertex.glsl"),
        repo.join("flipped.glsl"),
    )
    .unwrap();
    sb.git(&repo, &["add", "flipped.glsl"]);
    let (ok, out) = sb.commit(&repo, "flipped");
    assert!(!ok, "a flipped vertex commits: {out}");
    assert!(out.contains("error[SN001]"), "{out}");
    assert!(out.contains("flipped.glsl:"), "{out}");
    sb.git(&repo, &["rm", "-q", "--cached", "flipped.glsl"]);
    std::fs::remove_file(repo.join("flipped.glsl")).unwrap();

    // An unrolled tetrahedron: the fix hook rewrites it and pre-commit stops the commit so the
    // change can be looked at; staged again, it commits.
    std::fs::copy(fixture("tetrahedron.glsl"), repo.join("unrolled.glsl")).unwrap();
    sb.git(&repo, &["add", "unrolled.glsl"]);
    let (ok, out) = sb.commit(&repo, "unrolled");
    assert!(!ok, "the fix hook did not stop the commit: {out}");
    assert!(out.contains("files were modified by this hook"), "{out}");
    let fixed = std::fs::read_to_string(repo.join("unrolled.glsl")).unwrap();
    assert!(fixed.contains("for( int i=ZERO; i<4; i++ )"), "{fixed}");
    sb.git(&repo, &["add", "unrolled.glsl"]);
    let (ok, out) = sb.commit(&repo, "unrolled, as a loop");
    assert!(ok, "the rewritten shader does not commit: {out}");
    let log = String::from_utf8(sb.git(&repo, &["log", "--format=%s"]).stdout).unwrap();
    assert_eq!(log, "unrolled, as a loop\nclean\n");
}
