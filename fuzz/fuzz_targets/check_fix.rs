//! Bytes -> (Common tab, Image pass) -> load -> `check` -> `fix` (-> `fix --unsafe-fixes`),
//! asserting the properties of `tests/pipeline/mod.rs`, the same module the stable tests replay
//! crashes through.
//!
//! With `SDF_FUZZ_STATS=1` each input prints how far it got (`reached: loaded=.. normals=..
//! fixed=..`), for measuring a corpus with `-runs=0`.

#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

#[path = "../../tests/pipeline/mod.rs"]
mod pipeline;

fn stats() -> bool {
    static FLAG: OnceLock<bool> = OnceLock::new();
    *FLAG.get_or_init(|| std::env::var_os("SDF_FUZZ_STATS").is_some())
}

fuzz_target!(|data: &[u8]| {
    // Deep expressions need the big stack the CLI parses on (`check_file` and `fix_file` make
    // the same thread).
    let data = data.to_vec();
    let reached = sdf_normals::parse::with_large_stack(move || pipeline::run_input(&data));
    if stats() {
        eprintln!(
            "reached: loaded={} normals={} fixed={}",
            reached.loaded, reached.normals, reached.fixed
        );
    }
});
