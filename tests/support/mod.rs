//! Shared by the `emit_*` tests: fixture paths, `spirv-val`, and WGSL read back with naga.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use sdf_normals::emit::{self, Compiled};
use sdf_normals::harness::{self, Harness, HarnessOptions};
use sdf_normals::source::SourceFile;

pub const GAPS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/gaps");
pub const SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/scenes");
pub const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");

/// Files in `dir` ending in `ext`, sorted, skipping Common tabs.
pub fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {dir}: {e}"));
    let mut out: Vec<PathBuf> = entries
        .map(|e| e.expect("directory entry").path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.ends_with(ext) && !name.ends_with(".common.glsl")
        })
        .collect();
    out.sort();
    assert!(!out.is_empty(), "no {ext} files in {dir}");
    out
}

pub fn load(path: &Path) -> SourceFile {
    SourceFile::load(path).unwrap_or_else(|e| panic!("{e}"))
}

/// The Common tab beside a scene (`NAME.common.glsl`), if there is one.
pub fn common_for(path: &Path) -> Option<SourceFile> {
    let c = path.with_extension("common.glsl");
    c.exists().then(|| load(&c))
}

pub fn build(path: &Path) -> Harness {
    let user = load(path);
    let common = common_for(path);
    harness::build(&user, common.as_ref(), &HarnessOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn compile(path: &Path) -> (Harness, Compiled) {
    let mut h = build(path);
    let c = emit::compile(&mut h).unwrap_or_else(|e| {
        panic!(
            "{} does not compile: {e}\n--- harness:\n{}",
            path.display(),
            h.text.text()
        )
    });
    (h, c)
}

/// Runs `spirv-val` on the words; panics with its output when it rejects them.
pub fn spirv_val(words: &[u32], what: &str) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("module.spv");
    std::fs::write(&path, emit::spirv_bytes(words)).expect("write SPIR-V");
    let out = match Command::new("spirv-val").arg(&path).output() {
        Ok(o) => o,
        Err(e) => panic!(
            "cannot run spirv-val ({e}): install it (Debian/Ubuntu: apt-get install -y spirv-tools)"
        ),
    };
    assert!(
        out.status.success(),
        "spirv-val rejects the SPIR-V of {what}:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Parses WGSL back with naga's WGSL front end and validates it.
pub fn wgsl_roundtrip(wgsl: &str, what: &str) {
    let module = naga::front::wgsl::parse_str(wgsl).unwrap_or_else(|e| {
        panic!(
            "naga cannot parse the WGSL of {what}: {}\n{wgsl}",
            e.emit_to_string(wgsl)
        )
    });
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| {
        panic!(
            "the WGSL of {what} does not validate: {}\n{wgsl}",
            e.emit_to_string(wgsl)
        )
    });
}

/// Both outputs, each checked.
pub fn check_outputs(c: &Compiled, what: &str) {
    let words = emit::to_spirv(c).unwrap_or_else(|e| panic!("{what}: SPIR-V: {e}"));
    spirv_val(&words, what);
    let wgsl = emit::to_wgsl(c).unwrap_or_else(|e| panic!("{what}: WGSL: {e}"));
    wgsl_roundtrip(&wgsl, what);
}

/// The WGSL of `path`, or why there is none.
pub fn wgsl_of(path: &Path) -> Result<String, String> {
    let user = load(path);
    let common = common_for(path);
    let mut h = harness::build(&user, common.as_ref(), &HarnessOptions::default())
        .map_err(|e| e.to_string())?;
    let c = emit::compile(&mut h).map_err(|e| e.to_string())?;
    emit::to_wgsl(&c).map_err(|e| e.to_string())
}

/// `fixed`, the loop form `fix` writes, with its vertex (+,+,+) turned into (+,-,+): a wrong
/// rewrite that verify must call different on every backend.
pub fn flipped_vertex(fixed: &str) -> String {
    let wrong = fixed.replace(
        "(((i+3)>>1)&1),((i>>1)&1),(i&1)",
        "((9>>i)&1),((12>>i)&1),((11>>i)&1)",
    );
    assert_ne!(wrong, fixed, "no loop vertex to flip in\n{fixed}");
    wrong
}
