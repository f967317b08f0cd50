//! The harness text of a few fixtures, as snapshots: what `emit --harness` prints.

mod support;

use std::path::Path;

use sdf_normals::harness;
use support::*;

fn harness_of(name: &str) -> String {
    build(&Path::new(SCENES).join(name)).text.text().to_string()
}

#[test]
fn plain_scene_private_flip_height_and_no_channels() {
    // Reads iTime only: the block gets the harness-private resolution for the flip.
    let user = sdf_normals::source::SourceFile::new(
        "tiny.glsl",
        "void mainImage(out vec4 c, in vec2 f) { c = vec4(f.x / 320.0, sin(iTime), 0.0, 1.0); }\n",
    );
    let h = harness::build(&user, None, &Default::default()).unwrap();
    insta::assert_snapshot!("tiny_private_flip", h.text.text());
}

#[test]
fn common_tab_scene() {
    insta::assert_snapshot!("common_library", harness_of("common_library.glsl"));
}

#[test]
fn cubemap_scene() {
    insta::assert_snapshot!("cubemap_reflect", harness_of("cubemap_reflect.glsl"));
}

#[test]
fn sampler_parameter_scene() {
    insta::assert_snapshot!("triplanar_textures", harness_of("triplanar_textures.glsl"));
}

#[test]
fn webgl_port_with_version_precision_and_own_uniforms() {
    insta::assert_snapshot!("webgl_port", harness_of("webgl_port.glsl"));
}

#[test]
fn switch_and_dead_code_scene() {
    insta::assert_snapshot!("material_switch", harness_of("material_switch.glsl"));
}

#[test]
fn report_of_a_textured_scene() {
    // Named without its directory, so the snapshot does not depend on the checkout's path.
    let text = std::fs::read_to_string(Path::new(SCENES).join("triplanar_textures.glsl")).unwrap();
    let user = sdf_normals::source::SourceFile::new("triplanar_textures.glsl", text);
    let h = harness::build(&user, None, &Default::default()).unwrap();
    insta::assert_snapshot!("triplanar_report", harness::report_text(&h));
}
