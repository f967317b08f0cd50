//! Huge and hostile input through the real binary: each case ends with a clear error (a
//! message that names the file, with a line and column where there is one, exit 2) or the
//! right answer, never a panic or a hang, and `fix` leaves the user's file as it was unless it
//! wrote a proved rewrite over the very text it read.
//!
//! The time and memory each case takes are in its doc comment: the release binary as
//! `cargo bench --bench hostile` measured it (wall time and peak resident memory), on a 2-core
//! machine shared with other builds (load average about 8). "At most 27 MB" is the floor of
//! that measurement: `ru_maxrss` counts the bench's own 27 MB at the time it starts the
//! process. The tests assert the answers, not the times; the debug binary they run is several
//! times slower. A run past [`HANG`] is killed and fails as a hang.

mod cli_support;
mod hostile_cases;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

use cli_support::bin;
use hostile_cases as cases;

/// Far beyond the slowest case in a debug build on a loaded machine: past it, a run is a hang.
const HANG: Duration = Duration::from_secs(300);

fn fixture(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/check")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Waits for `child`, killing it past [`HANG`]. Its output is read as it comes (a report that
/// quotes a 200 KB line fills a pipe long before the process ends).
fn finish(mut child: Child, what: &str) -> Output {
    fn drain(mut from: impl Read + Send + 'static) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            from.read_to_end(&mut v).expect("read the child's output");
            v
        })
    }
    let stdout = drain(child.stdout.take().expect("piped stdout"));
    let stderr = drain(child.stderr.take().expect("piped stderr"));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > HANG {
            child.kill().ok();
            panic!("{what}: still running after {HANG:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

fn run(args: &[&str], what: &str) -> Output {
    // No sdf-normals.toml above the temporary directory is read (emit reads none).
    let no_config = ["--no-config"];
    let no_config = no_config.iter().filter(|_| args[0] != "emit");
    let child = bin()
        .arg(args[0])
        .args(no_config)
        .args(&args[1..])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sdf-normals");
    finish(child, what)
}

/// Stdout and stderr together: `check` reports on stdout, `fix` and `emit` on stderr.
fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// `check`, `fix` and `emit` each refuse `bytes` with exit 2 and a message naming the file, and
/// `fix` leaves the file as it was. `check` and `fix` say `expect`, at `name:LINE:COLUMN` when
/// `at` is given.
fn refused_everywhere(name: &str, bytes: &[u8], at: Option<(usize, usize)>, expect: &str) {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), name, bytes);
    let path = p.to_str().unwrap();
    for args in [
        vec!["check", path],
        vec!["fix", path],
        vec!["emit", path, "-o", "-"],
    ] {
        let o = run(&args, &format!("{name}: {}", args[0]));
        let out = text(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {args:?}: {out}");
        assert!(out.contains(name), "{name}: {args:?} names the file: {out}");
        // emit words its refusals its own way; check and fix share the front end's message.
        if args[0] != "emit" {
            assert!(
                out.contains(expect),
                "{name}: {args:?}: `{expect}` in {out}"
            );
            if let Some((line, column)) = at {
                let at = format!("{name}:{line}:{column}");
                assert!(out.contains(&at), "{name}: {args:?}: at {at}: {out}");
            }
        }
        assert!(!out.contains("panicked"), "{name}: {args:?}: {out}");
    }
    assert_eq!(
        std::fs::read(&p).unwrap(),
        bytes,
        "{name}: fix wrote the file"
    );
}

/// A 20 MB shader (its normal function repeated) is refused by its size before a byte of it is
/// read, from a file and from standard input (which reads at most one byte past the 4 MB
/// limit). Measured: under 0.01 s, at most 27 MB peak.
#[test]
fn a_twenty_megabyte_shader_is_refused_unread() {
    let big = cases::twenty_megabytes();
    refused_everywhere(
        "twenty.glsl",
        big.as_bytes(),
        None,
        "larger than the 4 MB limit for one shader",
    );
    let mut child = bin()
        .args(["check", "--no-config", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || {
        // The tool stops reading past the limit and exits; the rest of the write then fails.
        let _ = stdin.write_all(big.as_bytes());
    });
    let o = finish(child, "check - (20 MB on stdin)");
    feeder.join().unwrap();
    let out = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(out.contains("larger than the 4 MB limit"), "{out}");
}

/// 100,000 functions (3.4 MB, under the size limit) and one normal among them: found and
/// reported as in a small file. Measured: `check` 2.4 s and 270 MB peak, `fix` (nothing to
/// rewrite) 2.3 s and 290 MB: glsl-lang's tree of 100,000 functions.
#[test]
fn a_hundred_thousand_functions_are_checked() {
    let src = cases::hundred_thousand_functions();
    let line = src.lines().count();
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "many.glsl", src.as_bytes());
    let o = run(
        &["check", "--format", "json", p.to_str().unwrap()],
        "check of 100,000 functions",
    );
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    let report: serde_json::Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {out}"));
    let codes: Vec<(&str, u64)> = report["files"][0]["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| (d["code"].as_str().unwrap(), d["line"].as_u64().unwrap()))
        .collect();
    assert_eq!(codes, [("SN401", line as u64)], "{out}");
}

/// An expression nested 100,000 deep, in brackets written out and in brackets a macro opens:
/// refused before glsl-lang recurses, at the bracket (or the macro use) past 2,048. Measured:
/// 0.02 s for the brackets, 0.12 s for the macros (the expansion bound over 200,000 uses), at
/// most 27 MB peak.
#[test]
fn an_expression_nested_a_hundred_thousand_deep_is_refused() {
    let deep = cases::nested();
    refused_everywhere(
        "deep.glsl",
        deep.as_bytes(),
        Some((3, 2067)),
        "brackets nested more than 2048 deep",
    );
    let by_macro = cases::nested_by_macro();
    refused_everywhere(
        "deep_macro.glsl",
        by_macro.as_bytes(),
        Some((5, 20)),
        "macros nest brackets more than 2048 deep",
    );
}

/// Thirty macros that each use the next twice expand to 2^30 tokens; glsl-lang-pp and naga's
/// preprocessor would build that whole before a parser saw it (before it was refused, a debug
/// `check` of it was still expanding when `timeout 20` stopped it). The tool bounds the
/// expansion first and refuses it at the use. Measured:
/// 0.01 s, at most 27 MB peak.
#[test]
fn a_macro_that_expands_exponentially_is_refused() {
    let src = cases::exponential_macro();
    refused_everywhere(
        "expo.glsl",
        src.as_bytes(),
        Some((32, 26)),
        "macros expand this text to more than 4194304 tokens (`M1` here alone to 1073741824 tokens)",
    );
}

/// A file that includes itself: the tool gives the preprocessor no file system, so the first
/// `#include` is the error, with and without the extension that enables it. Measured:
/// 0.01 s, at most 27 MB peak.
#[test]
fn a_file_that_includes_itself_is_refused() {
    let src = cases::includes_itself(false);
    refused_everywhere(
        "self.glsl",
        src.as_bytes(),
        Some((1, 1)),
        "'#include' : required extension not requested",
    );
    let src = cases::includes_itself(true);
    refused_everywhere(
        "self.glsl",
        src.as_bytes(),
        Some((2, 1)),
        "an include was requested without a filesystem context",
    );
}

/// Bytes that are not UTF-8 inside a comment: refused at the first bad byte (line and column),
/// not read past or lossily replaced, so that `fix` never writes a file it could not keep byte
/// for byte. Measured:
/// 0.01 s, at most 27 MB peak.
#[test]
fn invalid_utf8_inside_a_comment_is_refused_at_the_byte() {
    let src = cases::latin1_comment();
    refused_everywhere(
        "latin1.glsl",
        &src,
        Some((3, 7)),
        "not UTF-8 text (invalid byte sequence here)",
    );
}

/// Bytes the process has read from files and pipes so far (`/proc/PID/io`).
fn bytes_read(pid: u32) -> Option<u64> {
    let io = std::fs::read_to_string(format!("/proc/{pid}/io")).ok()?;
    io.lines()
        .find_map(|l| l.strip_prefix("rchar: "))
        .and_then(|n| n.trim().parse().ok())
}

/// A file the editor saves while `fix` is working on it: `fix` compares the file with what it
/// read just before its atomic rename, keeps the newer text and says so (exit 2). The rewrite
/// of the text it read must never land over the newer one. Measured: `fix` of this file, left
/// alone, 1.3 s and 129 MB peak.
#[test]
#[cfg(target_os = "linux")]
fn a_file_saved_while_fix_works_on_it_is_kept() {
    let src = cases::busy_fix(&fixture("tetrahedron.glsl"));
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "busy.glsl", src.as_bytes());
    let newer = src.replace("// The classic", "// Saved meanwhile: the classic");
    let mut child = bin()
        .args(["fix", "--no-config"])
        .arg(&p)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let start = Instant::now();
    while bytes_read(pid).unwrap_or(0) < src.len() as u64 {
        assert!(start.elapsed() < HANG, "fix never read the file");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("fix ended ({status}) before the file could be saved meanwhile");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    // The editor's save is itself atomic, as editors do it: a new file renamed over the old.
    std::fs::write(d.path().join("busy.glsl.tmp"), &newer).unwrap();
    std::fs::rename(d.path().join("busy.glsl.tmp"), &p).unwrap();
    let o = finish(child, "fix of a file saved meanwhile");
    let out = text(&o);
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        newer,
        "the newer text stays: {out}"
    );
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        out.contains("the file changed on disk after it was read; run `fix` again"),
        "{out}"
    );
    // And run again, fix rewrites the newer text.
    let o = run(&["fix", p.to_str().unwrap()], "fix again");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let fixed = std::fs::read_to_string(&p).unwrap();
    assert!(fixed.starts_with("// Saved meanwhile"), "{fixed}");
    assert!(fixed.contains("for( int i=ZERO; i<4; i++ )"), "{fixed}");
}
