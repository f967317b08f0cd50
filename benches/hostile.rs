//! Time and peak memory of the release binary on the huge and hostile inputs of
//! `tests/hostile.rs` (built by the same code, `tests/hostile_cases/mod.rs`): the bounds those
//! tests state. Each run is one process, timed from spawn to exit; its peak resident memory is
//! the kernel's count for it (`ru_maxrss` from `wait4`). Run with `cargo bench --bench hostile`.

#[path = "../tests/hostile_cases/mod.rs"]
mod cases;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// Runs the binary with `args` and returns (exit code, seconds, peak resident MB).
// The child is reaped by `wait4` (which also gives its rusage), not by `Child::wait`.
#[allow(clippy::zombie_processes)]
fn measure(args: &[&str]) -> (i32, f64, f64) {
    let start = Instant::now();
    let child = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start sdf-normals");
    let mut status = 0;
    // SAFETY: `rusage` is plain data the kernel fills in; `child` is our own, unwaited child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(got, pid, "wait4");
    let secs = start.elapsed().as_secs_f64();
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -1
    };
    // Linux reports ru_maxrss in KiB.
    (code, secs, usage.ru_maxrss as f64 / 1024.0)
}

fn main() {
    let tetrahedron = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/check/tetrahedron.glsl"
    ))
    .unwrap();
    let inputs: Vec<(&str, &str, Vec<u8>)> = vec![
        (
            "20 MB shader",
            "twenty.glsl",
            cases::twenty_megabytes().into_bytes(),
        ),
        (
            "100,000 functions",
            "many.glsl",
            cases::hundred_thousand_functions().into_bytes(),
        ),
        (
            "nested 100,000 deep",
            "deep.glsl",
            cases::nested().into_bytes(),
        ),
        (
            "nested 100,000 deep by macros",
            "deep_macro.glsl",
            cases::nested_by_macro().into_bytes(),
        ),
        (
            "exponential macro",
            "expo.glsl",
            cases::exponential_macro().into_bytes(),
        ),
        (
            "includes itself",
            "self.glsl",
            cases::includes_itself(false).into_bytes(),
        ),
        (
            "includes itself (extension on)",
            "self.glsl",
            cases::includes_itself(true).into_bytes(),
        ),
        (
            "bad UTF-8 in a comment",
            "latin1.glsl",
            cases::latin1_comment(),
        ),
        (
            "fix kept busy (20,000 functions)",
            "busy.glsl",
            cases::busy_fix(&tetrahedron).into_bytes(),
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    println!("| input | command | exit | time (s) | peak RSS (MB) |");
    println!("|---|---|---|---|---|");
    for (what, name, bytes) in &inputs {
        let path = dir.path().join(name);
        for cmd in ["check", "fix"] {
            // fix may rewrite the file: each command starts from the input.
            std::fs::write(&path, bytes).unwrap();
            let p = path.to_str().unwrap();
            let (code, secs, mb) = measure(&[cmd, "--no-config", p]);
            println!("| {what} | {cmd} | {code} | {secs:.2} | {mb:.0} |");
        }
        let _ = std::fs::remove_file(Path::new(&path));
    }
}
