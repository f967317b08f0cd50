//! The files of `fixtures/gaps/tint/`: what shows in `emit`'s WGSL that it repaired each one,
//! and whether Tint rejects naga's own WGSL of it. Read by `tests/emit_tint.rs` (the repairs,
//! no Tint needed) and `tests/tools/tint.rs` (Tint's verdict on naga alone).

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use crate::support::FIXTURES;

/// What shows that a construct was repaired: the IR pass that ran, or text the WGSL holds or
/// lacks.
pub enum Repair {
    Pass(&'static str),
    Holds(&'static str),
    Lacks(&'static str),
}

/// Each file, what shows its repair, and whether Tint rejects naga's own WGSL of it (the one
/// file that it does not is the control: samples in uniform control flow, no opt-out needed).
pub const TINT_GAPS: &[(&str, &[Repair], bool)] = &[
    (
        "prototype_without_definition.frag",
        &[
            Repair::Pass("prototype_returns"),
            Repair::Holds("return vec2<f32>();"),
        ],
        true,
    ),
    (
        "smoothstep_equal_edges.frag",
        &[
            Repair::Pass("const_smoothstep_edges"),
            Repair::Lacks("smoothstep(0f, 0f,"),
        ],
        true,
    ),
    (
        "f32_max_literal.frag",
        &[
            Repair::Holds("0x1.fffffep+127f"),
            Repair::Lacks("340282350000000000000000000000000000000f"),
        ],
        true,
    ),
    (
        "sample_in_branch.glsl",
        &[
            Repair::Holds("diagnostic(off, derivative_uniformity);"),
            Repair::Holds("// sdf-normals: `shade` samples a texture with implicit derivatives in control flow that is not uniform"),
        ],
        true,
    ),
    ("sample_uniform.glsl", &[Repair::Lacks("diagnostic(")], false),
];

pub fn tint_gaps() -> PathBuf {
    Path::new(FIXTURES).join("gaps/tint")
}
