//! Scene SDF + generated code -> a validated naga compute module.
//!
//! This is the one place that turns the user's pass into a compute shader. It will become
//! `harness::build` + `emit::compile` once those land; until then it writes the harness
//! itself: `#version 450`, the Shadertoy uniforms the code names (plus `iFrame`, which the
//! `ZERO` macro reads) in one std140 block, channels as separate texture + sampler behind
//! `#define iChannelN sampler2D(..)`, the user's code without `mainImage`, then the generated
//! functions and compute `main`.

use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::error::MeasureError;
use super::target::Scene;
use crate::shadertoy::{
    channel_sampler_binding, channel_texture_binding, ChannelKind, InputLayout, Uniform,
};
use crate::source::compose::MappedText;
use crate::source::compose::TextBuilder;
use crate::source::Origin;

/// Workgroup width of every probe (`Dispatch::Invocations` needs `(X, 1, 1)`).
pub const LOCAL_SIZE: u32 = 64;

/// The invocation index a probe `main` starts with (the GPU layer may split large dispatches
/// into a 2D grid), and the early return past `n`.
pub fn index_prelude(n: &str) -> String {
    format!(
        "uint sn_i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * {LOCAL_SIZE}u;\n    if (sn_i >= uint({n})) {{ return; }}\n"
    )
}

#[derive(Debug, Clone)]
pub struct Probe {
    pub module: naga::Module,
    pub info: naga::valid::ModuleInfo,
    pub layout: InputLayout,
}

impl Probe {
    /// SPIR-V size in 32-bit words, as naga's SPIR-V back end writes the compute entry point.
    pub fn spirv_words(&self) -> Result<usize, MeasureError> {
        let pipeline = naga::back::spv::PipelineOptions {
            shader_stage: naga::ShaderStage::Compute,
            entry_point: "main".to_string(),
        };
        let options = naga::back::spv::Options::default();
        catch_unwind(AssertUnwindSafe(|| {
            naga::back::spv::write_vec(&self.module, &self.info, &options, Some(&pipeline))
        }))
        .map_err(|_| MeasureError::Internal("naga's SPIR-V writer panicked".into()))?
        .map(|w| w.len())
        .map_err(|e| MeasureError::Shader(format!("naga cannot write SPIR-V: {e}")))
    }
}

/// The input layout a probe of this scene declares.
pub fn layout(scene: &Scene) -> InputLayout {
    let mut uniforms: BTreeSet<Uniform> = scene.uniforms.clone();
    uniforms.insert(Uniform::Frame);
    // The fragment harness flips y with it.
    uniforms.insert(Uniform::Resolution);
    InputLayout::new(
        &uniforms,
        scene
            .channels
            .iter()
            .map(|&i| (i, ChannelKind::Texture2D))
            .collect(),
    )
}

/// Builds and validates a compute module: the scene's code, then `generated` (functions, storage
/// buffers at bindings >= 16 and a `void main()`). `compact` drops what `main` does not reach,
/// so SPIR-V sizes count only the code that runs.
pub fn build(scene: &Scene, generated: &str, compact: bool) -> Result<Probe, MeasureError> {
    let layout = layout(scene);
    let header = format!("#version 450\nlayout(local_size_x = {LOCAL_SIZE}) in;\n");
    let text = compose_text(scene, &layout, &header, &scene.omit, generated);
    let mut module = compile(scene, &text, naga::ShaderStage::Compute)?;
    if compact {
        naga::compact::compact(&mut module, naga::compact::KeepUnused::No);
    }
    let info = validate(scene, &text, &module)?;
    Ok(Probe {
        module,
        info,
        layout,
    })
}

/// The whole pass as a fragment shader, `mainImage` included, as Shadertoy runs it (for
/// timing full renders): `main` calls `mainImage` with Shadertoy's y-up `fragCoord`.
pub fn build_fragment(scene: &Scene) -> Result<Probe, MeasureError> {
    let layout = layout(scene);
    let omit: Vec<_> = version_line_only(scene);
    let main = "layout(location = 0) out vec4 sn_fragColor;
void main() {
    vec4 sn_color = vec4(0.0);
    mainImage(sn_color, vec2(gl_FragCoord.x, iResolution.y - gl_FragCoord.y));
    sn_fragColor = sn_color;
}
";
    let text = compose_text(scene, &layout, "#version 450\n", &omit, main);
    let module = compile(scene, &text, naga::ShaderStage::Fragment)?;
    let info = validate(scene, &text, &module)?;
    Ok(Probe {
        module,
        info,
        layout,
    })
}

fn version_line_only(scene: &Scene) -> Vec<std::ops::Range<usize>> {
    crate::source::compose::version_line(scene.composed.text())
        .into_iter()
        .collect()
}

fn compose_text(
    scene: &Scene,
    layout: &InputLayout,
    first: &str,
    omit: &[std::ops::Range<usize>],
    generated: &str,
) -> MappedText {
    let mut b = TextBuilder::new();
    let mut header = first.to_string();
    if layout.block_size > 0 {
        header.push_str("layout(set = 0, binding = 0, std140) uniform ShadertoyInputs {\n");
        for (u, _) in &layout.uniforms {
            header.push_str(&format!("    {}\n", u.glsl_member()));
        }
        header.push_str("};\n");
    }
    for &(i, kind) in &layout.channels {
        header.push_str(&format!(
            "layout(set = 0, binding = {}) uniform {} sn_iChannel{i};\n\
             layout(set = 0, binding = {}) uniform sampler sn_iChannel{i}Sampler;\n\
             #define iChannel{i} {}(sn_iChannel{i}, sn_iChannel{i}Sampler)\n",
            channel_texture_binding(i),
            kind.glsl_texture_type(),
            channel_sampler_binding(i),
            kind.glsl_sampler_type(),
        ));
    }
    b.push_generated(&header);
    let mut at = 0;
    let total = scene.composed.text().len();
    for r in omit {
        if r.start > at {
            b.push_mapped(&scene.composed, at..r.start);
        }
        // Keep the line count, so naga's own line numbers stay close to the user's.
        let lines = scene.composed.text()[r.clone()].matches('\n').count();
        b.push_generated(&"\n".repeat(lines));
        at = at.max(r.end);
    }
    if at < total {
        b.push_mapped(&scene.composed, at..total);
    }
    b.push_generated("\n// sdf-normals measure probe\n");
    b.push_generated(generated);
    b.finish()
}

fn compile(
    scene: &Scene,
    text: &MappedText,
    stage: naga::ShaderStage,
) -> Result<naga::Module, MeasureError> {
    let src = text.text();
    let parsed = catch_unwind(AssertUnwindSafe(|| {
        naga::front::glsl::Frontend::default().parse(&naga::front::glsl::Options::from(stage), src)
    }))
    .map_err(|_| MeasureError::Internal("naga's GLSL front end panicked on this shader".into()))?;
    parsed.map_err(|e| {
        let first = e.errors.first();
        let at = first.and_then(|err| err.meta.to_range()).map(|r| r.start);
        let message = first.map_or_else(|| "unknown error".to_string(), |err| err.kind.to_string());
        MeasureError::Shader(format!(
            "{}: naga cannot compile the probe shader: {message}",
            where_(scene, text, at)
        ))
    })
}

fn validate(
    scene: &Scene,
    text: &MappedText,
    module: &naga::Module,
) -> Result<naga::valid::ModuleInfo, MeasureError> {
    // Boxed: naga's validation error is large.
    let result = catch_unwind(AssertUnwindSafe(|| {
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(module)
        .map_err(Box::new)
    }))
    .map_err(|_| MeasureError::Internal("naga's validator panicked on this shader".into()))?;
    result.map_err(|e| {
        let at = e
            .spans()
            .find_map(|(span, _)| span.to_range())
            .map(|r| r.start);
        let mut message = e.as_inner().to_string();
        let mut source = std::error::Error::source(e.as_inner());
        while let Some(s) = source {
            message.push_str(": ");
            message.push_str(&s.to_string());
            source = s.source();
        }
        MeasureError::Shader(format!(
            "{}: naga rejects the probe shader: {}",
            where_(scene, text, at),
            message.split_whitespace().collect::<Vec<_>>().join(" ")
        ))
    })
}

/// `file:line:col` of an offset in the probe text.
fn where_(scene: &Scene, text: &MappedText, at: Option<usize>) -> String {
    let Some(at) = at else {
        return scene.file.name().to_string();
    };
    // The probe text keeps each byte's origin: offsets of copied bytes are the user's own.
    let loc = text.location(at);
    match (loc.origin, &scene.common) {
        (Origin::Generated, _) => format!("{} (generated probe code)", scene.file.name()),
        (Origin::Common, Some(c)) => {
            let (l, col) = c.line_col(loc.offset);
            format!("{}:{l}:{col}", c.name())
        }
        _ => {
            let (l, col) = scene.file.line_col(loc.offset);
            format!("{}:{l}:{col}", scene.file.name())
        }
    }
}
