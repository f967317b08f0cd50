//! Data flows one way: every module of the library names, in code, only modules below it in
//! [`LAYERS`] (doc comments may point up). The front end and naga's half stay below the
//! harness and the harness below `emit`; the analysis below the rewrites, the rewrites below
//! the rules that report them, the rules below `fix` that applies them. A `use crate::emit` in
//! the harness or a `crate::fix` in a rule, the cycles issue #12 removed, fails here.

use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The library's modules, bottom first. Siblings that do not name each other (the harness and
/// the analysis) are in either order.
const LAYERS: &[&str] = &[
    "shadertoy",
    "image",
    "source",
    "diagnostic",
    "parse",
    "naga_front",
    "harness",
    "emit",
    "gpu",
    "analysis",
    "rewrite",
    "rules",
    "config",
    "check",
    "printer",
    "fix",
    "verify",
    "measure",
    "server",
];

/// The module's files: `src/NAME/**.rs` or `src/NAME.rs`.
fn module_files(name: &str) -> Vec<PathBuf> {
    let dir = Path::new(ROOT).join("src").join(name);
    let mut files = Vec::new();
    if dir.is_dir() {
        rust_files(&dir, &mut files);
    } else {
        files.push(Path::new(ROOT).join("src").join(format!("{name}.rs")));
    }
    files
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = e.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The code lines of `text` (comments dropped) that name `crate::<module>`.
fn naming(text: &str, module: &str) -> Vec<String> {
    let needle = format!("crate::{module}");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .filter(|code| {
            code.match_indices(&needle).any(|(at, _)| {
                !code[at + needle.len()..]
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_')
            })
        })
        .map(|code| code.trim().to_string())
        .collect()
}

#[test]
fn no_layer_names_one_above_it() {
    let mut found = Vec::new();
    for (i, layer) in LAYERS.iter().enumerate() {
        let files = module_files(layer);
        assert!(!files.is_empty(), "{layer} has no Rust files");
        for f in files {
            let text =
                std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            for above in &LAYERS[i + 1..] {
                for line in naming(&text, above) {
                    found.push(format!("{}: names {above}: {line}", f.display()));
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn every_module_has_a_layer() {
    let lib = std::fs::read_to_string(Path::new(ROOT).join("src/lib.rs")).unwrap();
    for line in lib.lines() {
        if let Some(name) = line
            .strip_prefix("pub mod ")
            .and_then(|l| l.strip_suffix(';'))
        {
            assert!(
                LAYERS.contains(&name),
                "`{name}` is in no layer of tests/layering.rs"
            );
        }
    }
}

#[test]
fn the_scan_sees_a_name_in_code_and_not_in_comments() {
    let code = "use crate::emit::compile;\n/// see [`crate::emit`]\nlet x = crate::emitter; // crate::emit\n";
    assert_eq!(naming(code, "emit"), vec!["use crate::emit::compile;"]);
    assert!(naming("use crate::harness::{self, Harness};", "harness").len() == 1);
}
