//! Inputs the fuzzer crashed on once (`fuzz/regressions/`, minimized), replayed through the
//! fuzz target's own steps ([`pipeline::run_input`]): they must now pass every property.

mod pipeline;

use sdf_normals::parse::with_large_stack;

#[test]
fn fuzz_crash_repros_pass() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/regressions");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "glsl"))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no repros in {dir}");
    for p in paths {
        let bytes = std::fs::read(&p).unwrap();
        eprintln!("replaying {}", p.display());
        with_large_stack(move || pipeline::run_input(&bytes));
    }
}
