//! naga's GLSL front end and validator on a harness text, with the IR-level gap passes in
//! between and panics caught.

use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use naga::{Module, ShaderStage};

use super::guard;
use crate::harness::passes;

/// A module naga parsed and validated.
#[derive(Debug, Clone)]
pub struct Checked {
    pub module: Module,
    pub info: ModuleInfo,
    /// IR passes that changed the module.
    pub ir_passes: Vec<&'static str>,
}

/// Why naga did not produce a valid module.
#[derive(Debug, Clone)]
pub enum Failure {
    Parse(naga::front::glsl::ParseErrors),
    Validate(Box<naga::WithSpan<naga::valid::ValidationError>>),
    /// naga panicked; `stage` says in which part.
    Panic {
        stage: &'static str,
        message: String,
    },
}

/// Capabilities the validator allows: naga's defaults (what every Vulkan 1.0 device wgpu
/// supports offers). Shadertoy passes need nothing beyond them; a shader that does is reported.
pub fn capabilities() -> Capabilities {
    Capabilities::default()
}

/// Parses and validates `text` as one shader stage.
pub fn check(text: &str, stage: ShaderStage) -> Result<Checked, Failure> {
    let mut module = guard::catch(|| {
        let mut frontend = naga::front::glsl::Frontend::default();
        frontend.parse(&naga::front::glsl::Options::from(stage), text)
    })
    .map_err(|message| Failure::Panic {
        stage: "GLSL front end",
        message,
    })?
    .map_err(Failure::Parse)?;
    let ir_passes = passes::apply_ir(&mut module);
    let info = guard::catch(|| {
        Validator::new(ValidationFlags::all(), capabilities())
            .validate(&module)
            .map_err(Box::new)
    })
    .map_err(|message| Failure::Panic {
        stage: "validator",
        message,
    })?
    .map_err(Failure::Validate)?;
    Ok(Checked {
        module,
        info,
        ir_passes,
    })
}

/// Whether the module calls a math function naga's WGSL back end cannot write.
pub fn needs_wgsl_math_helpers(module: &Module) -> bool {
    let uses = |f: &naga::Function| {
        f.expressions.iter().any(|(_, e)| {
            matches!(
                e,
                naga::Expression::Math {
                    fun: naga::MathFunction::Outer,
                    ..
                }
            )
        })
    };
    module.functions.iter().any(|(_, f)| uses(f))
        || module.entry_points.iter().any(|e| uses(&e.function))
}
