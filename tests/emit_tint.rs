//! What `emit` writes for WebGPU that needs no outside compiler: each construct of
//! `fixtures/gaps/tint/` repaired, and the uniformity directive only where a derivative is not
//! uniform. Tint (Chrome's WGSL compiler) over the emitted module of every fixture, and its
//! verdict on naga's own WGSL of each gap, are in tests/tools/tint.rs, which reports itself as
//! ignored when `tint` is missing.

mod support;
#[path = "support/tint_gaps.rs"]
mod tint_gaps;

use std::path::Path;

use sdf_normals::emit;
use sdf_normals::harness::{self, HarnessOptions};
use support::*;
use tint_gaps::{tint_gaps, Repair, TINT_GAPS};

/// Each construct of `fixtures/gaps/tint/` is repaired in `emit`'s WGSL, and every file there
/// is listed.
#[test]
fn each_tint_gap_is_repaired() {
    let dir = tint_gaps();
    let mut listed = 0;
    for (name, repairs, _) in TINT_GAPS {
        let p = dir.join(name);
        let user = load(&p);
        let mut h = harness::build(&user, None, &HarnessOptions::default()).unwrap();
        let c = emit::compile(&mut h).unwrap_or_else(|e| panic!("{name}: {e}"));
        let wgsl = emit::to_wgsl(&c).unwrap_or_else(|e| panic!("{name}: {e}"));
        for r in *repairs {
            match r {
                Repair::Pass(pass) => assert!(c.passes.contains(pass), "{name}: {:?}", c.passes),
                Repair::Holds(t) => assert!(wgsl.contains(t), "{name}: no `{t}` in\n{wgsl}"),
                Repair::Lacks(t) => assert!(!wgsl.contains(t), "{name}: `{t}` in\n{wgsl}"),
            }
        }
        listed += 1;
    }
    let files = files(dir.to_str().unwrap(), "");
    assert_eq!(
        listed,
        files.len(),
        "every file of gaps/tint/ is listed: {files:?}"
    );
}

#[test]
fn the_uniformity_opt_out_is_written_only_where_a_derivative_is_not_uniform() {
    let branch = wgsl_of(&tint_gaps().join("sample_in_branch.glsl")).unwrap();
    assert!(
        branch.starts_with("// sdf-normals: `shade` samples"),
        "{branch}"
    );
    wgsl_roundtrip(&branch, "sample_in_branch");
    let uniform = wgsl_of(&tint_gaps().join("sample_uniform.glsl")).unwrap();
    assert!(uniform.contains("textureSample("), "{uniform}");
    assert!(!uniform.contains("diagnostic("), "{uniform}");
    let plain = wgsl_of(&Path::new(FIXTURES).join("gaps/scalar_dot.frag")).unwrap();
    assert!(!plain.contains("diagnostic("), "{plain}");
}
