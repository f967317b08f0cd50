//! What `emit` writes for WebGPU that needs no outside compiler: the uniformity directive. Tint
//! (Chrome's WGSL compiler) over the emitted module of every fixture is in tests/tools/tint.rs,
//! which reports itself as ignored when `tint` is missing.

mod support;

use std::path::Path;

use support::*;

#[test]
fn the_uniformity_directive_is_written_only_where_derivatives_are() {
    let sampled = wgsl_of(&Path::new(SCENES).join("triplanar_textures.glsl")).unwrap();
    assert!(
        sampled.contains("diagnostic(off, derivative_uniformity);"),
        "{sampled}"
    );
    wgsl_roundtrip(&sampled, "triplanar_textures");
    let plain = wgsl_of(&Path::new(FIXTURES).join("gaps/scalar_dot.frag")).unwrap();
    assert!(!plain.contains("diagnostic("), "{plain}");
}
