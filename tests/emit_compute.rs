//! The compute entry: the same inputs, the caller's declarations and `main()` body, the pass's
//! code in between; `mainImage` not called.

mod support;

use std::path::Path;

use sdf_normals::emit;
use sdf_normals::harness::{self, Entry, FlipHeight, HarnessOptions, FIRST_FREE_BINDING};
use sdf_normals::shadertoy::ChannelKind;
use support::*;

fn compute_opts() -> HarnessOptions {
    HarnessOptions {
        channels: Vec::new(),
        entry: Entry::Compute {
            declarations: format!(
                "layout(std430, set = 0, binding = {}) buffer Points {{ vec4 p[]; }};",
                FIRST_FREE_BINDING + 4
            ),
            main_body: "    uint i = gl_GlobalInvocationID.x;\n    p[i].w = map(p[i].xyz).x;"
                .into(),
            local_size: 64,
        },
    }
}

#[test]
fn compute_harness_evaluates_map_over_a_buffer() {
    let path = Path::new(SCENES).join("temple_columns.glsl");
    let user = load(&path);
    let mut h = harness::build(&user, None, &compute_opts()).unwrap();
    assert_eq!(h.stage, naga::ShaderStage::Compute);
    assert_eq!(h.flip, FlipHeight::None);
    let text = h.text.text().to_string();
    assert!(text.contains("layout(local_size_x = 64) in;"), "{text}");
    assert!(!text.contains("sdfn_fragColor"), "{text}");
    let c = emit::compile(&mut h).unwrap_or_else(|e| panic!("{e}\n{text}"));
    check_outputs(&c, "compute harness");
}

#[test]
fn compute_harness_keeps_channels_and_gap_passes() {
    let path = Path::new(SCENES).join("triplanar_textures.glsl");
    let user = load(&path);
    let mut opts = compute_opts();
    if let Entry::Compute { main_body, .. } = &mut opts.entry {
        // Not triplanar(): implicit-derivative sampling is a fragment-stage operation.
        *main_body = "    uint i = gl_GlobalInvocationID.x;\n    p[i].xyz = getNormal(p[i].xyz) + textureLod(iChannel1, p[i].xy, 0.0).rgb;".into();
    }
    opts.channels = vec![(2, ChannelKind::Texture2D)];
    let mut h = harness::build(&user, None, &opts).unwrap();
    assert!(h.passes.contains(&"sampler_params"), "{:?}", h.passes);
    assert_eq!(h.layout.channels.len(), 4);
    let c = emit::compile(&mut h).unwrap_or_else(|e| panic!("{e}\n{}", h.text.text()));
    check_outputs(&c, "compute harness with channels");
}
