//! naga's half below the harness: its GLSL front end and validator on a harness text, the
//! panic guard around them, and their errors mapped back to the user's files.
//!
//! The harness asks this layer whether naga accepts its text (and whether the module still
//! needs the gap passes); [`crate::emit`] sits on top and writes the validated module out
//! (SPIR-V, WGSL). Nothing here knows the harness: the IR passes to run between the front end
//! and the validator are the caller's.

pub mod errors;
pub mod guard;
pub mod uniformity;

use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use naga::{Module, ShaderStage};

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

/// IR rewrites run on a module fresh from the front end, before validation; each returns the
/// names of the passes that changed something.
pub type IrPasses = fn(&mut Module) -> Vec<&'static str>;

/// Capabilities the validator allows: naga's defaults (what every Vulkan 1.0 device wgpu
/// supports offers). Shadertoy passes need nothing beyond them; a shader that does is reported.
pub fn capabilities() -> Capabilities {
    Capabilities::default()
}

/// Parses `text` as one shader stage, runs `ir_passes` on the module, and validates it.
pub fn check(text: &str, stage: ShaderStage, ir_passes: IrPasses) -> Result<Checked, Failure> {
    let mut module = guard::catch(|| {
        let mut frontend = naga::front::glsl::Frontend::default();
        frontend.parse(&naga::front::glsl::Options::from(stage), text)
    })
    .map_err(|message| Failure::Panic {
        stage: "GLSL front end",
        message,
    })?
    .map_err(Failure::Parse)?;
    let ir_passes = ir_passes(&mut module);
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

/// Whether a module naga validated still needs the gap passes: it calls a math function naga's
/// WGSL back end cannot write, has a switch case falling through, or passes a pointer to a component of a local (naga's SPIR-V
/// back end panics on that, and WGSL cannot express it).
pub fn needs_gap_passes(module: &Module) -> bool {
    needs_wgsl_math_helpers(module) || passes_component_pointer(module) || falls_through(module)
}

/// Whether a switch case with statements falls through into the next: fine in SPIR-V, but
/// naga's WGSL back end cannot write it.
pub fn falls_through(module: &Module) -> bool {
    fn block(b: &naga::Block) -> bool {
        b.iter().any(|s| match s {
            naga::Statement::Switch { cases, .. } => cases
                .iter()
                .any(|c| (c.fall_through && !c.body.is_empty()) || block(&c.body)),
            naga::Statement::Block(inner) => block(inner),
            naga::Statement::If { accept, reject, .. } => block(accept) || block(reject),
            naga::Statement::Loop {
                body, continuing, ..
            } => block(body) || block(continuing),
            _ => false,
        })
    }
    module.functions.iter().any(|(_, f)| block(&f.body))
        || module.entry_points.iter().any(|e| block(&e.function.body))
}

/// Whether some call passes a pointer into a local (a vector component, struct field or array
/// element of a local variable or of a pointer argument): what `f(q.y)` into an `inout`
/// parameter becomes.
pub fn passes_component_pointer(module: &Module) -> bool {
    component_pointer(module).is_some()
}

/// The span (in naga's input) of the first argument [`passes_component_pointer`] finds.
pub fn component_pointer(module: &Module) -> Option<naga::Span> {
    fn into_local(f: &naga::Function, module: &Module, e: naga::Handle<naga::Expression>) -> bool {
        let mut cur = e;
        let mut steps = 0;
        loop {
            match f.expressions[cur] {
                naga::Expression::Access { base, .. }
                | naga::Expression::AccessIndex { base, .. } => {
                    steps += 1;
                    cur = base;
                }
                naga::Expression::LocalVariable(_) => return steps > 0,
                naga::Expression::FunctionArgument(i) => {
                    let ty = f.arguments[i as usize].ty;
                    return steps > 0
                        && matches!(module.types[ty].inner, naga::TypeInner::Pointer { .. });
                }
                _ => return false,
            }
        }
    }
    fn block(f: &naga::Function, module: &Module, b: &naga::Block) -> Option<naga::Span> {
        b.iter().find_map(|s| match s {
            naga::Statement::Call { arguments, .. } => arguments
                .iter()
                .find(|&&a| into_local(f, module, a))
                .map(|&a| f.expressions.get_span(a)),
            naga::Statement::Block(inner) => block(f, module, inner),
            naga::Statement::If { accept, reject, .. } => {
                block(f, module, accept).or_else(|| block(f, module, reject))
            }
            naga::Statement::Switch { cases, .. } => {
                cases.iter().find_map(|c| block(f, module, &c.body))
            }
            naga::Statement::Loop {
                body, continuing, ..
            } => block(f, module, body).or_else(|| block(f, module, continuing)),
            _ => None,
        })
    }
    module
        .functions
        .iter()
        .find_map(|(_, f)| block(f, module, &f.body))
        .or_else(|| {
            module
                .entry_points
                .iter()
                .find_map(|e| block(&e.function, module, &e.function.body))
        })
}

/// Whether the module calls a math function naga's WGSL back end cannot write (`outerProduct`,
/// `isnan`, `isinf`).
pub fn needs_wgsl_math_helpers(module: &Module) -> bool {
    let uses = |f: &naga::Function| {
        f.expressions.iter().any(|(_, e)| {
            matches!(
                e,
                naga::Expression::Math {
                    fun: naga::MathFunction::Outer,
                    ..
                } | naga::Expression::Relational {
                    fun: naga::RelationalFunction::IsNan | naga::RelationalFunction::IsInf,
                    ..
                }
            )
        })
    };
    module.functions.iter().any(|(_, f)| uses(f))
        || module.entry_points.iter().any(|e| uses(&e.function))
}
