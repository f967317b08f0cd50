//! Shared helpers for the GPU integration tests. They run on a real Vulkan device (lavapipe in
//! CI) and fail, never skip, when there is none.

#![allow(dead_code)]

use sdf_normals::gpu::{Gpu, GpuOptions, Worker};
use sdf_normals::shadertoy::InputLayout;
use std::sync::OnceLock;

/// One device per test binary: tests share it from several threads (wgpu error scopes are per
/// thread), and the process environment is set up only once.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Result<Gpu, String>> = OnceLock::new();
    match GPU.get_or_init(|| Gpu::new(&GpuOptions::default()).map_err(|e| e.to_string())) {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    }
}

pub fn worker() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

fn compile(src: &str, stage: naga::ShaderStage) -> naga::Module {
    let module = naga::front::glsl::Frontend::default()
        .parse(&naga::front::glsl::Options::from(stage), src)
        .unwrap_or_else(|e| panic!("GLSL rejected:\n{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("invalid module:\n{}", e.emit_to_string(src)));
    module
}

pub fn fragment(src: &str) -> naga::Module {
    compile(src, naga::ShaderStage::Fragment)
}

pub fn compute(src: &str) -> naga::Module {
    compile(src, naga::ShaderStage::Compute)
}

/// The uniform block as the harness declares it: members in the layout's (std140) order.
pub fn uniform_block(layout: &InputLayout) -> String {
    if layout.block_size == 0 {
        return String::new();
    }
    let members: String = layout
        .uniforms
        .iter()
        .map(|(u, _)| format!("    {}\n", u.glsl_member()))
        .collect();
    format!("layout(set = 0, binding = 0, std140) uniform ShadertoyInputs {{\n{members}}};\n")
}

/// Channel declarations as the harness writes them (separate texture and sampler).
pub fn channel_decls(layout: &InputLayout) -> String {
    layout
        .channels
        .iter()
        .map(|&(i, kind)| {
            format!(
                "layout(set = 0, binding = {}) uniform {} iChannel{i};\n\
                 layout(set = 0, binding = {}) uniform sampler iChannel{i}Sampler;\n",
                sdf_normals::shadertoy::channel_texture_binding(i),
                kind.glsl_texture_type(),
                sdf_normals::shadertoy::channel_sampler_binding(i),
            )
        })
        .collect()
}
