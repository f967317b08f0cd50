//! The `fix` command: in-place atomic writes, `--diff`, `--check`, `--stdout`, and files that
//! must never be written.

use std::os::unix::fs::PermissionsExt;
use std::process::{Command, Output};

mod cli_support;

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .output()
        .expect("runs")
}

fn copy(fixture: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let p = d
        .path()
        .join(std::path::Path::new(fixture).file_name().unwrap());
    std::fs::copy(fixture, &p).unwrap();
    (d, p)
}

#[test]
fn rewrites_in_place_keeping_permissions_and_is_idempotent() {
    let (_d, p) = copy("fixtures/check/tetrahedron.glsl");
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
    let o = run(&["fix", p.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("for( int i=ZERO; i<4; i++ )"));
    assert_eq!(
        std::fs::metadata(&p).unwrap().permissions().mode() & 0o777,
        0o600
    );
    let o = run(&["fix", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        text,
        "second run changes nothing"
    );
    let o = run(&["check", "--format", "json", p.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(!v["files"][0]["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .any(|d| d["code"] == "SN201"));
}

#[test]
fn diff_and_check_write_nothing() {
    let (_d, p) = copy("fixtures/check/tetrahedron.glsl");
    let before = std::fs::read(&p).unwrap();
    let o = run(&["fix", "--diff", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let diff = String::from_utf8_lossy(&o.stdout);
    assert!(diff.contains("+#define ZERO (min(iFrame,0))"), "{diff}");
    assert!(
        diff.contains("-    return normalize(e.xyy*map(pos + e.xyy*eps) +"),
        "{diff}"
    );
    let o = run(&["fix", "--check", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&p).unwrap(), before);
    // Nothing to fix: --check passes.
    let o = run(&["fix", "--check", "fixtures/check/tetrahedron_loop.glsl"]);
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn stdout_prints_a_single_file() {
    let o = run(&["fix", "--stdout", "fixtures/check/crlf_bom.glsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(o.stdout.starts_with(b"\xef\xbb\xbf"), "BOM kept");
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("for( int i=ZERO; i<4; i++ )\r\n"),
        "CRLF kept"
    );
    let o = run(&[
        "fix",
        "--stdout",
        "fixtures/check/tetrahedron.glsl",
        "fixtures/check/central.glsl",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn unparsable_file_is_never_written() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("broken.glsl");
    let src = std::fs::read_to_string("fixtures/check/tetrahedron.glsl")
        .unwrap()
        .replace("return min(d, p.y + 1.0);", "return min(d, p.y + 1.0)");
    std::fs::write(&p, &src).unwrap();
    let o = run(&["fix", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("file not changed"));
    assert_eq!(std::fs::read_to_string(&p).unwrap(), src);
}

#[test]
fn unsafe_fixes_need_the_flag() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("raw.glsl");
    let src = cli_support::grouped_sum();
    std::fs::write(&p, &src).unwrap();
    let o = run(&["fix", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(&p).unwrap(), src);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--unsafe-fixes"));
    let o = run(&["fix", "--unsafe-fixes", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    assert!(std::fs::read_to_string(&p)
        .unwrap()
        .contains("for( int i=ZERO"));
}

#[test]
fn bad_input_is_never_written() {
    let deep = format!(
        "float map(vec3 p){{ return {}1.0{}; }}\n",
        "(".repeat(10_000),
        ")".repeat(10_000)
    );
    let big = "// padding\n".repeat(1_000_000);
    let cases: [(&str, &[u8], &str); 4] = [
        ("bin.glsl", b"\x00\x01ELF", "binary file"),
        (
            "latin1.glsl",
            b"float x; // caf\xe9\n",
            "latin1.glsl:1:16: not UTF-8",
        ),
        ("deep.glsl", deep.as_bytes(), "nested more than 2048 deep"),
        ("big.glsl", big.as_bytes(), "larger than the 4 MB limit"),
    ];
    for (name, bytes, expect) in cases {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let o = run(&["fix", p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(expect), "{name}: {err}");
        assert_eq!(std::fs::read(&p).unwrap(), bytes, "{name} untouched");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1, "{name}");
    }
}
