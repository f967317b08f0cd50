//! The front end and naga's half stay below the harness, and the harness below `emit`: data
//! flows source -> parse -> ... -> harness (over naga_front) -> emit, and no module on that path
//! names one above it in code (doc comments may point up). A `use crate::emit` in the harness,
//! the cycle issue #12 removed, fails here.

use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Each layer, with the modules above it that it must not name.
const BELOW: &[(&str, &[&str])] = &[
    ("src/source", &["parse", "harness", "naga_front", "emit"]),
    ("src/parse", &["harness", "naga_front", "emit"]),
    ("src/naga_front", &["harness", "emit"]),
    ("src/harness", &["emit"]),
];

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
    for (dir, above) in BELOW {
        let mut files = Vec::new();
        rust_files(&Path::new(ROOT).join(dir), &mut files);
        assert!(!files.is_empty(), "{dir} has no Rust files");
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for module in *above {
                for line in naming(&text, module) {
                    found.push(format!("{}: names {module}: {line}", f.display()));
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_scan_sees_a_name_in_code_and_not_in_comments() {
    let code = "use crate::emit::compile;\n/// see [`crate::emit`]\nlet x = crate::emitter; // crate::emit\n";
    assert_eq!(naming(code, "emit"), vec!["use crate::emit::compile;"]);
    assert!(naming("use crate::harness::{self, Harness};", "harness").len() == 1);
}
