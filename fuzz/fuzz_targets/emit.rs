//! Bytes -> (Common tab, Image pass) -> harness -> naga -> SPIR-V and WGSL. The property is that
//! nothing panics past the tool's own guard (`src/emit/guard.rs` turns panics inside naga and
//! the harness into internal-error results). With `SDF_FUZZ_INTERNAL_IS_CRASH=1` in the
//! environment a caught panic (an internal error) aborts too, to hunt for them.

#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use sdf_normals::emit;
use sdf_normals::harness::{self, HarnessError, HarnessOptions};

#[path = "../../tests/pipeline/mod.rs"]
mod pipeline;

fn internal_is_crash() -> bool {
    static FLAG: OnceLock<bool> = OnceLock::new();
    *FLAG.get_or_init(|| std::env::var_os("SDF_FUZZ_INTERNAL_IS_CRASH").is_some())
}

fn internal(what: &str, message: &str) {
    if internal_is_crash() {
        eprintln!("internal error in {what}: {message}");
        std::process::abort();
    }
}

fn run(data: &[u8]) {
    let (common, user) = pipeline::split(data);
    let Some(user) = pipeline::load("fuzz.glsl", user.to_vec()) else {
        return;
    };
    let common = match common.map(|c| pipeline::load("common.glsl", c.to_vec())) {
        Some(None) => return,
        Some(Some(c)) => Some(c),
        None => None,
    };
    let mut h = match harness::build(&user, common.as_ref(), &HarnessOptions::default()) {
        Ok(h) => h,
        Err(HarnessError::Internal { message, .. }) => return internal("harness", &message),
        Err(_) => return,
    };
    let compiled = match emit::compile(&mut h) {
        Ok(c) => c,
        Err(e) => {
            if e.is_internal() {
                internal("naga front end", &e.to_string());
            }
            return;
        }
    };
    for out in [
        emit::to_spirv(&compiled).map(|_| ()),
        emit::to_wgsl(&compiled).map(|_| ()),
    ] {
        if let Err(e) = out {
            if e.is_internal() {
                internal("naga back end", &e.to_string());
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let data = data.to_vec();
    sdf_normals::parse::with_large_stack(move || run(&data));
});
