//! Data flows one way: every module of the library names, in code, only modules below it in
//! [`LAYERS`] (doc comments may point up). The front end and naga's half stay below the
//! harness and the harness below `emit`; the analysis below the rewrites, the rewrites below
//! the rules that report them, the rules below `fix` that applies them. A `use crate::emit` in
//! the harness or a `crate::fix` in a rule, the cycles issue #12 removed, fails here.
//!
//! The binary's subcommand modules (`src/cli/`) have no fixed order, but they must not name
//! each other in a cycle either (`check` and `noqa` once did).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The library's modules, bottom first. Siblings that do not name each other (the harness and
/// the analysis) are in either order.
const LAYERS: &[&str] = &[
    "glsl",
    "multipass",
    "image",
    "source",
    "diagnostic",
    "parse",
    "naga_front",
    "harness",
    "emit",
    "gpu",
    "browser",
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
    "wasm",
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

/// The front end is the one door to glsl-lang: no module outside `src/parse` parses on its
/// own (the harness asks `parse::parse_text` too), tests included.
#[test]
fn only_the_front_end_calls_glsl_langs_parser() {
    let mut files = Vec::new();
    rust_files(&Path::new(ROOT).join("src"), &mut files);
    let front_end = Path::new(ROOT).join("src").join("parse");
    let outside: Vec<String> = files
        .iter()
        .filter(|f| !f.starts_with(&front_end))
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            ["glsl_lang::parse", "ParseBuilder", "parse_with_context"]
                .iter()
                .any(|needle| text.contains(needle))
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        outside.is_empty(),
        "glsl-lang's parser called outside src/parse: {outside:?}"
    );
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

/// The names a file's code reaches through `super::`: `super::noqa::run` gives `noqa`,
/// `use super::{paths::{self, Input}, EXIT_OK}` gives `paths` and `EXIT_OK`.
fn super_names(text: &str) -> BTreeSet<String> {
    names_after(text, "super::")
}

/// The first names of the paths that follow `prefix` in the code of `text` (comments
/// dropped), reading a `{...}` group as its items.
fn names_after(text: &str, prefix: &str) -> BTreeSet<String> {
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut names = BTreeSet::new();
    for (at, _) in code.match_indices(prefix) {
        // `super::` inside `super::super::`, or `crate::a::` inside `crate::ab::`, is not this
        // prefix.
        if at > 0 && code[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[at + prefix.len()..];
        let Some(group) = rest.strip_prefix('{') else {
            names.insert(ident(rest));
            continue;
        };
        // The items of the group, split at its own commas (not those of nested groups).
        let (mut depth, mut start) = (0usize, 0);
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    names.insert(ident(&group[start..i]));
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    names.insert(ident(&group[start..i]));
                    start = i + 1;
                }
                _ => {}
            }
        }
    }
    names.remove("");
    names.remove("super");
    names.remove("self");
    names
}

/// Which sibling modules of `dir` (a directory of the library with a `mod.rs`) each one
/// names: a file `X.rs` is the module `X`, a folder `D/` the module `D` with all its files.
/// A file names a sibling through as many `super::` as it lies below `dir`'s module, or
/// through `crate::` and `dir`'s path. `mod.rs`, the parent that names its children, aside;
/// a child naming an item of the parent is not an edge either.
fn sibling_graph(dir: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(ROOT).join("src");
    let module_path: Vec<String> = dir
        .strip_prefix(&src)
        .unwrap()
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let absolute = format!("crate::{}::", module_path.join("::"));
    // Each sibling module: its name and its files, each with its depth below `dir`'s module.
    let mut nodes: BTreeMap<String, Vec<(PathBuf, usize)>> = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = e.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if path.is_dir() && path.join("mod.rs").is_file() {
            let mut files = Vec::new();
            rust_files(&path, &mut files);
            let files = files
                .into_iter()
                .map(|f| {
                    let below = f.strip_prefix(&path).unwrap().components().count();
                    let depth = if f.file_name().is_some_and(|n| n == "mod.rs") {
                        below
                    } else {
                        below + 1
                    };
                    (f, depth)
                })
                .collect();
            nodes.insert(name, files);
        } else if path.extension().is_some_and(|x| x == "rs") && name != "mod" {
            nodes.insert(name, vec![(path, 1)]);
        }
    }
    let names: BTreeSet<String> = nodes.keys().cloned().collect();
    nodes
        .iter()
        .map(|(name, files)| {
            let mut named = BTreeSet::new();
            for (f, depth) in files {
                let text =
                    std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                named.extend(names_after(&text, &"super::".repeat(*depth)));
                named.extend(names_after(&text, &absolute));
            }
            named.retain(|n| names.contains(n) && n != name);
            (name.clone(), named)
        })
        .collect()
}

/// Which CLI modules each one names.
fn cli_graph() -> BTreeMap<String, BTreeSet<String>> {
    let graph = sibling_graph(&Path::new(ROOT).join("src/cli"));
    assert!(graph.len() >= 5, "src/cli went missing: {graph:?}");
    graph
}

/// A cycle in `graph`, as the path that closes it (`a -> b -> a`).
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|p| p == node) {
            let mut c = path[at..].to_vec();
            c.push(node.to_string());
            return Some(c);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_cli_modules_name_each_other_in_a_cycle() {
    let graph = cli_graph();
    // The scan sees the edges that are there: `check` applies fixes through `fix`.
    assert!(graph["check"].contains("fix"), "{graph:?}");
    if let Some(c) = cycle(&graph) {
        panic!(
            "src/cli modules name each other in a cycle: {}",
            c.join(" -> ")
        );
    }
}

#[test]
fn the_cli_scan_reads_paths_and_groups_and_finds_cycles() {
    let text = "use super::{paths::{self, Input}, EXIT_OK};\nlet r = super::noqa::run(x);\n\
                // super::fix\nuse super::{\n    check,\n    output::print,\n};\n";
    let names: Vec<String> = super_names(text).into_iter().collect();
    assert_eq!(names, ["EXIT_OK", "check", "noqa", "output", "paths"]);
    let edges = |list: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in list {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    assert_eq!(cycle(&edges(&[("a", "b"), ("b", "c"), ("a", "c")])), None);
    assert_eq!(
        cycle(&edges(&[("a", "b"), ("b", "c"), ("c", "b")])),
        Some(vec!["b".into(), "c".into(), "b".into()])
    );
}

/// No two files (or folders) of one module name each other, directly or round a longer cycle:
/// `harness/syntax.rs` and `harness/types.rs` once did, as `verify/grade.rs` and
/// `verify/report.rs` did. The module graph above sees only the library's top modules.
#[test]
fn no_files_of_a_module_name_each_other_in_a_cycle() {
    let mut dirs = Vec::new();
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p.join("mod.rs").is_file() {
                    out.push(p.clone());
                }
                walk(&p, out);
            }
        }
    }
    walk(&Path::new(ROOT).join("src"), &mut dirs);
    assert!(dirs.len() >= 15, "{dirs:?}");
    let mut cycles = Vec::new();
    for d in &dirs {
        if let Some(c) = cycle(&sibling_graph(d)) {
            let at = d.strip_prefix(ROOT).unwrap().display();
            cycles.push(format!("{at}: {}", c.join(" -> ")));
        }
    }
    // The scan sees the edges that are there: the verify report holds the grade.
    assert!(
        sibling_graph(&Path::new(ROOT).join("src/verify"))["report"].contains("grade"),
        "the scan lost the verify report's import of the grade"
    );
    assert!(
        cycles.is_empty(),
        "files name each other in a cycle:\n{}",
        cycles.join("\n")
    );
}

#[test]
fn the_file_scan_reads_nested_super_and_crate_paths() {
    let text = "use super::super::lex::Tok;\nuse crate::harness::types::{self, Ty};\n\
                use crate::harnessx::y;\nuse super::z;\n";
    let two: Vec<String> = names_after(text, "super::super::").into_iter().collect();
    assert_eq!(two, ["lex"]);
    let one: Vec<String> = names_after(text, "super::").into_iter().collect();
    assert_eq!(one, ["z"]);
    let abs: Vec<String> = names_after(text, "crate::harness::").into_iter().collect();
    assert_eq!(abs, ["types"]);
}
