//! Scene SDF + generated code -> a validated naga compute module, through the same harness
//! `emit` and `verify` use (so the inputs declared, the channel kinds and every naga gap pass
//! are the same).
//!
//! The generated probe code calls the scene's `map()`, so it must follow the user's code: it is
//! appended to the pass, its `void main()` renamed, and the harness's compute entry calls it.

use std::panic::{catch_unwind, AssertUnwindSafe};

use super::error::MeasureError;
use super::target::Scene;
use crate::glsl::shadertoy::InputLayout;
use crate::harness::{self, Entry, HarnessOptions};
use crate::source::SourceFile;

/// Workgroup width of every probe (`Dispatch::Invocations` needs `(X, 1, 1)`).
pub const LOCAL_SIZE: u32 = 64;

/// The invocation index a probe `main` starts with (the GPU layer may split large dispatches
/// into a 2D grid), and the early return past `n`.
pub fn index_prelude(n: &str) -> String {
    format!(
        "uint sn_i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * {LOCAL_SIZE}u;\n    if (sn_i >= uint({n})) {{ return; }}\n"
    )
}

/// Name the generated `main` takes once appended to the user's code.
const PROBE_MAIN: &str = "sn_probe_main";

#[derive(Debug, Clone)]
pub struct Probe {
    pub module: naga::Module,
    pub info: naga::valid::ModuleInfo,
    pub layout: InputLayout,
}

impl Probe {
    /// SPIR-V size in 32-bit words, as naga's SPIR-V back end writes the compute entry point.
    pub fn spirv_words(&self) -> Result<usize, MeasureError> {
        self.spirv_words_of(naga::ShaderStage::Compute)
    }

    /// SPIR-V size in 32-bit words of the entry point `main` of `stage`.
    pub fn spirv_words_of(&self, stage: naga::ShaderStage) -> Result<usize, MeasureError> {
        self.spirv_of(stage).map(|w| w.len())
    }

    /// The SPIR-V naga writes for the entry point `main` of `stage`.
    pub fn spirv_of(&self, stage: naga::ShaderStage) -> Result<Vec<u32>, MeasureError> {
        let pipeline = naga::back::spv::PipelineOptions {
            shader_stage: stage,
            entry_point: "main".to_string(),
        };
        let options = crate::gpu::spirv_options();
        catch_unwind(AssertUnwindSafe(|| {
            naga::back::spv::write_vec(&self.module, &self.info, &options, Some(&pipeline))
        }))
        .map_err(|_| MeasureError::Internal("naga's SPIR-V writer panicked".into()))?
        .map_err(|e| MeasureError::Shader(format!("naga cannot write SPIR-V: {e}")))
    }
}

/// Builds and validates a compute module: the scene's code, then `generated` (functions, storage
/// buffers at bindings >= 16 and a `void main()`). `compact` drops what `main` does not reach,
/// so SPIR-V sizes count only the code that runs.
pub fn build(scene: &Scene, generated: &str, compact: bool) -> Result<Probe, MeasureError> {
    let renamed = generated.replacen("void main()", &format!("void {PROBE_MAIN}()"), 1);
    if renamed == generated {
        return Err(MeasureError::Internal(
            "generated probe code has no `void main()`".into(),
        ));
    }
    let text = format!(
        "{}\n// sdf-normals measure probe\n{}{renamed}",
        scene.file.text(),
        scene.sdf.declarations()
    );
    let file = SourceFile::new(scene.file.name(), text);
    let opts = HarnessOptions {
        channels: Vec::new(),
        entry: Entry::Compute {
            declarations: String::new(),
            main_body: format!("    {PROBE_MAIN}();\n"),
            local_size: LOCAL_SIZE,
        },
    };
    let (layout, mut module, info) = compile(scene, &file, &opts, scene.file.text().len())?;
    if !compact {
        return Ok(Probe {
            module,
            info,
            layout,
        });
    }
    naga::compact::compact(&mut module, naga::compact::KeepUnused::No);
    let info = catch_unwind(AssertUnwindSafe(|| {
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            crate::naga_front::capabilities(),
        )
        .validate(&module)
        .map_err(|e| e.into_inner().to_string())
    }))
    .map_err(|_| MeasureError::Internal("naga's validator panicked on the compacted probe".into()))?
    .map_err(|e| MeasureError::Internal(format!("the compacted probe does not validate: {e}")))?;
    Ok(Probe {
        module,
        info,
        layout,
    })
}

/// The whole pass as a fragment shader, `mainImage` included, as Shadertoy runs it (for
/// timing full renders).
pub fn build_fragment(scene: &Scene) -> Result<Probe, MeasureError> {
    build_fragment_of(scene, &scene.file)
}

/// [`build_fragment`] of another text of the pass (an instrumented copy), with the scene's
/// Common tab.
pub fn build_fragment_of(scene: &Scene, file: &SourceFile) -> Result<Probe, MeasureError> {
    let (layout, module, info) = compile(scene, file, &HarnessOptions::default(), usize::MAX)?;
    Ok(Probe {
        module,
        info,
        layout,
    })
}

/// `generated_from`: where the code measure appended starts in `file` (`usize::MAX` for none);
/// an error there is reported at the user's normal function (or SDF), whose call the generated
/// code copies, rather than at a line past the end of their file.
fn compile(
    scene: &Scene,
    file: &SourceFile,
    opts: &HarnessOptions,
    generated_from: usize,
) -> Result<(InputLayout, naga::Module, naga::valid::ModuleInfo), MeasureError> {
    let mut h = harness::build(file, scene.common.as_ref(), opts)
        .map_err(|e| MeasureError::Shader(format!("cannot build the probe shader: {e}")))?;
    let c = crate::emit::compile(&mut h).map_err(|e| {
        let first = e.diagnostics.first();
        let in_generated = first.is_some_and(|d| {
            d.span.origin != crate::source::Origin::Common && d.span.range.start >= generated_from
        });
        let where_ = first.map(|d| {
            let f = match (d.span.origin, &scene.common) {
                (crate::source::Origin::Common, Some(c)) => c,
                _ => file,
            };
            if in_generated {
                return match &scene.current {
                    Some(c) => format!(
                        "{}:{}: in measure's probe calling `{}` as `{}` does",
                        scene.file.name(),
                        c.line,
                        scene.sdf.call("p"),
                        c.function
                    ),
                    None => format!(
                        "{}: in measure's probe calling `{}`",
                        scene.file.name(),
                        scene.sdf.call("p")
                    ),
                };
            }
            let (l, col) = f.line_col(d.span.range.start);
            format!("{}:{l}:{col}", f.name())
        });
        MeasureError::Shader(format!(
            "{}: naga cannot compile the probe shader: {e}",
            where_.unwrap_or_else(|| scene.file.name().to_string())
        ))
    })?;
    Ok((h.layout.clone(), c.module, c.info))
}
