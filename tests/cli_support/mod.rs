//! Shared by the `cli_*` tests: running the binary in a directory, its output as text, and
//! temporary projects built from the check fixtures.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().expect("runs")
}

pub fn out(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/check")
        .join(name)
}

/// The fixture `adaptive_vec2.glsl` with its tetrahedron's sum grouped in pairs: the unsafe
/// case `fix` documents, as the loop adds the four terms in another order (the rounding may
/// differ).
pub fn grouped_sum() -> String {
    std::fs::read_to_string(fixture("adaptive_vec2.glsl"))
        .unwrap()
        .replace(
            "return normalize(e.xyy*map(pos + e.xyy).x +",
            "return normalize((e.xyy*map(pos + e.xyy).x +",
        )
        .replace("e.yyx*map(pos + e.yyx).x +", "e.yyx*map(pos + e.yyx).x) +")
        .replace("e.yxy*map(pos + e.yxy).x +", "(e.yxy*map(pos + e.yxy).x +")
        .replace("e.xxx*map(pos + e.xxx).x);", "e.xxx*map(pos + e.xxx).x));")
}

/// A temporary project with `files` (name, fixture) and an optional `sdf-normals.toml`.
pub fn project(config: Option<&str>, files: &[(&str, &str)]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    if let Some(c) = config {
        std::fs::write(d.path().join("sdf-normals.toml"), c).unwrap();
    }
    for (name, from) in files {
        let to = d.path().join(name);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(fixture(from), to).unwrap();
    }
    d
}
