//! `sdf-normals server` with a real client: Neovim's built-in LSP client, headless, driven by
//! tests/nvim/server.lua (open a copy of a fixture, wait for the SN201 diagnostic, pick the quick
//! fix from the code-action menu, write the buffer).

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_sdf-normals");

pub fn neovim_shows_the_findings_and_applies_the_sn201_quick_fix(nvim: &Path) {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("tetrahedron.glsl");
    std::fs::copy("fixtures/check/tetrahedron.glsl", &file).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/nvim/server.lua");
    let home = d.path().join("home");
    std::fs::create_dir(&home).unwrap();
    let mut child = Command::new(nvim)
        .args(["--headless", "--clean", "-c"])
        .arg(format!("luafile {}", script.display()))
        .env("SDF_NORMALS_BIN", BIN)
        .env("SDF_NORMALS_FILE", &file)
        // Neovim's LSP log, shada and the server's explain files stay in the temporary dir.
        .env("HOME", &home)
        .env("XDG_STATE_HOME", &home)
        .env("XDG_CACHE_HOME", &home)
        .env("XDG_DATA_HOME", &home)
        .env("TMPDIR", d.path())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start nvim");
    let deadline = Instant::now() + Duration::from_secs(240);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("nvim did not finish within 240 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut out = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(
        status.success() && out.contains("PASS"),
        "nvim: {status}\nstdout:\n{out}\nstderr:\n{err}"
    );
    // Fixes come before suppressions in the menu.
    assert!(out.contains("offered: Fix SN201 in `calcNormal`"), "{out}");

    // What the editor wrote is what `fix` writes for the same file.
    let expected = Command::new(BIN)
        .args(["fix", "--stdout", "fixtures/check/tetrahedron.glsl"])
        .output()
        .unwrap();
    let written = std::fs::read_to_string(&file).unwrap();
    assert_eq!(written, String::from_utf8(expected.stdout).unwrap());
}
