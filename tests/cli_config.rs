//! `sdf-normals.toml`, rule selection on the command line, suppression comments as `check` and
//! `fix` honour them, and the repo-integration flags (`--quiet`, `--allow-no-normals`, `-j`,
//! completions and the man page).

use std::path::Path;
use std::process::Command;

mod cli_support;

use cli_support::*;

#[test]
fn severity_overrides_and_fail_on_come_from_the_nearest_configuration() {
    // forward.glsl has one hint (SN103): it passes by default.
    let d = project(
        Some("[severity]\nSN103 = \"error\"\n"),
        &[("forward.glsl", "forward.glsl")],
    );
    let o = run_in(d.path(), &["check", "forward.glsl"]);
    assert_eq!(o.status.code(), Some(1), "{}", out(&o));
    assert!(out(&o).contains("error[SN103]"), "{}", out(&o));

    let d = project(
        Some("fail-on = \"hint\"\n"),
        &[("sub/forward.glsl", "forward.glsl")],
    );
    let o = run_in(&d.path().join("sub"), &["check", "forward.glsl"]);
    assert_eq!(o.status.code(), Some(1), "found by walking up: {}", out(&o));
    let o = run_in(
        &d.path().join("sub"),
        &["check", "--fail-on", "warning", "forward.glsl"],
    );
    assert_eq!(o.status.code(), Some(0), "the flag wins: {}", out(&o));
    let o = run_in(
        &d.path().join("sub"),
        &["check", "--no-config", "forward.glsl"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
}

#[test]
fn an_explicit_config_applies_to_every_file() {
    let d = project(None, &[("a.glsl", "sn001_flipped_vertex.glsl")]);
    let cfg = d.path().join("elsewhere.toml");
    std::fs::write(&cfg, "ignore = [\"SN0\", \"SN1\"]\n").unwrap();
    let o = run_in(
        d.path(),
        &["check", "--config", cfg.to_str().unwrap(), "a.glsl"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
    let o = run_in(d.path(), &["check", "--config", "missing.toml", "a.glsl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("missing.toml"), "{}", err(&o));
}

#[test]
fn a_bad_configuration_is_one_positioned_error() {
    let d = project(
        Some("ignore = [\"SN103\"]\n[severity]\nSN101 = \"loud\"\n"),
        &[("a.glsl", "forward.glsl")],
    );
    let o = run_in(d.path(), &["check", "a.glsl"]);
    assert_eq!(o.status.code(), Some(2));
    let e = err(&o);
    assert!(
        e.contains("sdf-normals.toml:3:9: `loud` is not a severity"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    let o = run_in(d.path(), &["fix", "a.glsl"]);
    assert_eq!(o.status.code(), Some(2), "fix reads the same file");
}

#[test]
fn epsilon_bounds_are_configurable() {
    let d = project(
        Some("[epsilon]\nmax = 0.5\n"),
        &[("large.glsl", "sn102_large_epsilon.glsl")],
    );
    let o = run_in(d.path(), &["check", "large.glsl"]);
    assert!(!out(&o).contains("SN102"), "{}", out(&o));
    let d = project(
        Some("[epsilon]\nmin = 0.001\n"),
        &[("t.glsl", "tetrahedron.glsl")],
    );
    let o = run_in(d.path(), &["check", "t.glsl"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        out(&o).contains("epsilon 0.0005 is below 0.001"),
        "{}",
        out(&o)
    );
}

#[test]
fn select_and_ignore_on_the_command_line() {
    let d = project(None, &[("a.glsl", "sn001_flipped_vertex.glsl")]);
    let o = run_in(d.path(), &["check", "--select", "SN1", "a.glsl"]);
    assert!(!out(&o).contains("SN001"), "{}", out(&o));
    assert!(out(&o).contains("SN103"), "{}", out(&o));
    let o = run_in(
        d.path(),
        &[
            "check",
            "--select",
            "SN",
            "--ignore",
            "tetrahedron-vertices",
            "a.glsl",
        ],
    );
    assert!(!out(&o).contains("SN001"), "{}", out(&o));
    let o = run_in(d.path(), &["check", "--ignore", "SN77", "a.glsl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("`SN77` matches no rule"), "{}", err(&o));
}

fn with_allow(comment: &str) -> tempfile::TempDir {
    let d = project(None, &[]);
    let src = std::fs::read_to_string(fixture("tetrahedron.glsl")).unwrap();
    let at = src.find("vec3 calcNormal").unwrap();
    let text = format!("{}{comment}\n{}", &src[..at], &src[at..]);
    std::fs::write(d.path().join("t.glsl"), text).unwrap();
    d
}

#[test]
fn fix_leaves_what_a_comment_allows() {
    let d = with_allow("// sdf-normals: allow(SN201)");
    let before = std::fs::read(d.path().join("t.glsl")).unwrap();
    let o = run_in(d.path(), &["check", "--fail-on", "hint", "t.glsl"]);
    assert!(!out(&o).contains("[SN201]"), "{}", out(&o));
    assert!(
        !out(&o).contains("SN901"),
        "the comment is used: {}",
        out(&o)
    );
    let o = run_in(d.path(), &["fix", "t.glsl"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert_eq!(std::fs::read(d.path().join("t.glsl")).unwrap(), before);
    assert!(err(&o).contains("Nothing to fix (1 file)."), "{}", err(&o));
}

#[test]
fn unused_suppressions_are_hinted_but_not_when_the_rule_is_switched_off() {
    let d = with_allow("// sdf-normals: allow(SN001, SN201)");
    let o = run_in(d.path(), &["check", "t.glsl"]);
    let text = out(&o);
    assert!(
        text.contains("hint[SN901]: `allow(SN001)` suppresses nothing"),
        "{text}"
    );
    assert_eq!(text.matches("SN901").count(), 1, "SN201 was used: {text}");
    assert_eq!(o.status.code(), Some(0), "hints do not fail: {text}");
    // Switching SN201 off does not make its comment stale.
    let o = run_in(d.path(), &["check", "--ignore", "SN201,SN001", "t.glsl"]);
    assert!(!out(&o).contains("[SN201]"), "{}", out(&o));
    assert!(out(&o).contains("allow(SN001)"), "{}", out(&o));
}

#[test]
fn quiet_prints_findings_only() {
    let d = project(
        None,
        &[
            ("clean.glsl", "tetrahedron_loop.glsl"),
            ("bad.glsl", "sn001_flipped_vertex.glsl"),
        ],
    );
    let o = run_in(d.path(), &["check", "-q", "clean.glsl"]);
    assert_eq!((o.status.code(), out(&o)), (Some(0), String::new()));
    let o = run_in(d.path(), &["check", "-q", "bad.glsl"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(out(&o).contains("error[SN001]"));
    assert!(!out(&o).contains("Found "), "{}", out(&o));
}

#[test]
fn allow_no_normals_lets_named_2d_shaders_pass() {
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/repo/gradient_2d.frag"),
        d.path().join("g.frag"),
    )
    .unwrap();
    let o = run_in(d.path(), &["check", "g.frag"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run_in(d.path(), &["check", "--allow-no-normals", "g.frag"]);
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
}

#[test]
fn many_files_in_parallel_print_in_a_fixed_order_without_a_progress_bar_when_piped() {
    let names = [
        "sn001_flipped_vertex.glsl",
        "forward.glsl",
        "tetrahedron.glsl",
        "sn102_large_epsilon.glsl",
        "central.glsl",
    ];
    let d = tempfile::tempdir().unwrap();
    for i in 0..120 {
        let from = fixture(names[i % names.len()]);
        std::fs::copy(from, d.path().join(format!("s{i:03}.glsl"))).unwrap();
    }
    let one = run_in(d.path(), &["check", "-j", "1", "."]);
    let four = run_in(d.path(), &["check", "-j", "4", "."]);
    assert_eq!(out(&one), out(&four));
    assert!(out(&one).contains("in 120 files."), "{}", out(&one));
    let positions: Vec<usize> = (0..120)
        .map(|i| {
            out(&one)
                .find(&format!("s{i:03}.glsl:"))
                .unwrap_or(usize::MAX)
        })
        .filter(|&p| p != usize::MAX)
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "sorted by path");
    assert_eq!(err(&four), "", "no progress bar on a pipe");
    let json = run_in(d.path(), &["check", "--format", "json", "."]);
    assert_eq!(err(&json), "");
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["summary"]["files"], 120);
}

#[test]
fn fix_refuses_a_read_only_file() {
    use std::os::unix::fs::PermissionsExt;
    let d = project(None, &[("t.glsl", "tetrahedron.glsl")]);
    let p = d.path().join("t.glsl");
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o444)).unwrap();
    let before = std::fs::read(&p).unwrap();
    let o = run_in(d.path(), &["fix", "t.glsl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("t.glsl: could not write: the file is read-only (file not changed)"),
        "{}",
        err(&o)
    );
    assert_eq!(std::fs::read(&p).unwrap(), before);
    assert_eq!(
        std::fs::read_dir(d.path()).unwrap().count(),
        1,
        "no temp file left"
    );
}

#[test]
fn completions_and_man_pages_are_generated_from_the_flags() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    for shell in ["bash", "zsh", "fish"] {
        let o = run_in(here, &["completions", shell]);
        assert_eq!(o.status.code(), Some(0));
        assert!(out(&o).contains("allow-no-normals"), "{shell}");
    }
    let o = run_in(here, &["man"]);
    assert!(out(&o).starts_with(".ie"), "{}", out(&o));
    assert!(out(&o).contains(".TH sdf-normals 1"), "{}", out(&o));
    let d = tempfile::tempdir().unwrap();
    let o = run_in(here, &["man", "--out-dir", d.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let page = std::fs::read_to_string(d.path().join("sdf-normals-check.1")).unwrap();
    assert!(page.contains("fail\\-on"), "{page}");
    let o = run_in(here, &["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn completions_and_man_pages_go_into_folders_that_do_not_exist_yet() {
    let d = tempfile::tempdir().unwrap();
    for (shell, file, head) in [
        ("zsh", "_sdf-normals", "#compdef sdf-normals"),
        ("bash", "sdf-normals.bash", "_sdf_normals()"),
        ("fish", "sdf-normals.fish", "complete -c sdf-normals"),
    ] {
        let o = run_in(
            d.path(),
            &["completions", shell, "--out-dir", "new/completions"],
        );
        assert_eq!(o.status.code(), Some(0), "{shell}: {}", err(&o));
        let path = d.path().join("new/completions").join(file);
        let script = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{shell}: {e}"));
        assert!(script.contains(head), "{shell}: {script}");
        // The same script as printed.
        assert_eq!(script, out(&run_in(d.path(), &["completions", shell])));
        assert_eq!(err(&o), format!("wrote new/completions/{file}\n"));
    }
    let o = run_in(d.path(), &["man", "--out-dir", "share/man/man1"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(d.path().join("share/man/man1/sdf-normals-fix.1").is_file());
    assert!(err(&o).contains("share/man/man1"), "{}", err(&o));
    // A folder that cannot be made is one error line, exit 2.
    std::fs::write(d.path().join("plain"), "a file").unwrap();
    let o = run_in(d.path(), &["man", "--out-dir", "plain/man1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).starts_with("error: plain/man1"), "{}", err(&o));
}

/// Runs the binary under a pseudo-terminal (util-linux `script`, essential on Debian), so
/// standard error is a terminal; returns everything the terminal showed.
fn on_a_terminal(dir: &Path, args: &str) -> String {
    let cmd = format!("{} {args}", env!("CARGO_BIN_EXE_sdf-normals"));
    let o = Command::new("script")
        .current_dir(dir)
        .args(["-qfec", &cmd, "/dev/null"])
        .output()
        .expect("util-linux `script` runs (apt-get install bsdutils)");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_progress_bar_shows_on_a_terminal_for_long_human_runs_only() {
    let d = tempfile::tempdir().unwrap();
    for i in 0..120 {
        std::fs::copy(
            fixture("tetrahedron.glsl"),
            d.path().join(format!("s{i:03}.glsl")),
        )
        .unwrap();
    }
    let shown = on_a_terminal(d.path(), "check .");
    assert!(shown.contains("/120 files checked"), "{shown}");
    assert!(shown.contains("in 120 files."), "{shown}");
    for quiet_kind in [
        "check -q .",
        "check --format json .",
        "check --format sarif .",
    ] {
        let shown = on_a_terminal(d.path(), quiet_kind);
        assert!(!shown.contains("files checked"), "{quiet_kind}: {shown}");
    }
    for i in 20..120 {
        std::fs::remove_file(d.path().join(format!("s{i:03}.glsl"))).unwrap();
    }
    let shown = on_a_terminal(d.path(), "check .");
    assert!(
        !shown.contains("files checked"),
        "20 files is not a long run: {shown}"
    );
    assert!(shown.contains("in 20 files."), "{shown}");
}
