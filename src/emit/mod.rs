//! The back ends, on top of the harness: from a [`Harness`] to a [`Compiled`] module (the one
//! naga validated while the harness was built, see [`crate::naga_front`]), and from that to
//! SPIR-V or WGSL.
//!
//! ```no_run
//! use sdf_normals::{emit, harness, source::SourceFile};
//! let user = SourceFile::load("scene.glsl".as_ref()).unwrap();
//! let mut h = harness::build(&user, None, &harness::HarnessOptions::default()).unwrap();
//! let compiled = emit::compile(&mut h).unwrap();
//! let words = emit::to_spirv(&compiled).unwrap();
//! # let _ = words;
//! ```
//!
//! Errors come back as [`Diagnostic`]s already mapped to the user's file (or the Common file),
//! ready for [`crate::printer::human::render`]. A naga panic is caught and becomes an internal
//! error naming the file.

use std::fmt;

use naga::valid::ModuleInfo;
use naga::{Module, ShaderStage};

use crate::diagnostic::{Diagnostic, FileSpan, Severity};
use crate::harness::{self, Harness};
use crate::naga_front::errors::{self, Anchor};
use crate::naga_front::{self, guard};

pub use crate::naga_front::{Checked, Failure};

/// A validated module, ready for the back ends (or for wgpu as naga IR).
#[derive(Debug, Clone)]
pub struct Compiled {
    pub module: Module,
    pub info: ModuleInfo,
    pub stage: ShaderStage,
    /// Every gap pass that changed something: source passes of the harness, then IR passes.
    pub passes: Vec<&'static str>,
    file: String,
    anchor: Anchor,
    /// The back ends may recurse as deep as the deepest expression: on an ordinary stack
    /// only when the source was shallow.
    shallow: bool,
    /// Where the module still passes a pointer to a component of a local (a call no gap pass
    /// could rewrite), in the user's file: naga's SPIR-V back end panics on it, and the
    /// internal error then names the construct and this place.
    component_pointer: Option<FileSpan>,
}

/// Why a harness did not compile, as diagnostics in the user's terms.
#[derive(Debug, Clone)]
pub struct EmitError {
    pub diagnostics: Vec<Diagnostic>,
}

impl EmitError {
    /// Whether the error is the tool's (or naga's) fault rather than the shader's.
    pub fn is_internal(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.code == errors::CODE_INTERNAL)
    }
}

impl fmt::Display for EmitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let messages: Vec<&str> = self
            .diagnostics
            .iter()
            .map(|d| d.message.as_str())
            .collect();
        f.write_str(&messages.join("; "))
    }
}

impl std::error::Error for EmitError {}

/// The harness's validated module, ready for the back ends: the one `build` validated (taken
/// out of [`Harness::validated`]), or, when there is none (naga rejected the text, or it was
/// taken already), naga's verdict on the text now, as diagnostics in the user's terms.
pub fn compile(harness: &mut Harness) -> Result<Compiled, EmitError> {
    let anchor = harness.anchor();
    let checked = match harness.validated.take() {
        Some(c) => Ok(c),
        None if harness.is_shallow() => harness::validate(harness.text.text(), harness.stage),
        None => {
            let text = harness.text.text().to_string();
            let stage = harness.stage;
            crate::parse::with_large_stack(move || harness::validate(&text, stage))
        }
    };
    match checked {
        Ok(c) => {
            let component_pointer = naga_front::component_pointer(&c.module).map(|span| {
                span.to_range()
                    .and_then(|r| errors::map_range(&harness.text, r))
                    .unwrap_or_else(|| FileSpan::user(anchor.range.clone()))
            });
            let mut passes = harness.passes.clone();
            for p in c.ir_passes {
                if !passes.contains(&p) {
                    passes.push(p);
                }
            }
            Ok(Compiled {
                module: c.module,
                info: c.info,
                stage: harness.stage,
                passes,
                file: harness.file_name.clone(),
                anchor,
                shallow: harness.is_shallow(),
                component_pointer,
            })
        }
        Err(failure) => {
            let mut diagnostics =
                errors::diagnostics(&failure, &harness.text, &anchor, &harness.file_name);
            if matches!(failure, naga_front::Failure::Panic { .. }) {
                // Which rewrites the text had been through: the first suspects of a panic.
                let passes = if harness.passes.is_empty() {
                    "none".to_string()
                } else {
                    harness.passes.join(", ")
                };
                for d in &mut diagnostics {
                    d.message
                        .push_str(&format!(" (gap passes applied: {passes})"));
                }
            }
            if let Some(first) = diagnostics.first_mut() {
                tell_declined(first, &harness.declined);
            }
            Err(EmitError { diagnostics })
        }
    }
}

/// Adds to naga's error what the gap passes found and left, and why: each in the note, and
/// where it sits as a secondary span.
fn tell_declined(d: &mut Diagnostic, declined: &[harness::passes::Declined]) {
    for x in declined {
        let line = format!("gap pass `{}`: {}", x.pass, x.message);
        d.note = Some(match d.note.take() {
            Some(n) => format!("{n}\n{line}"),
            None => line,
        });
        if let Some(span) = &x.span {
            if *span != d.span {
                d.secondary
                    .push((span.clone(), format!("`{}` stops here", x.pass)));
            }
        }
    }
}

/// SPIR-V options: naga's defaults, with debug names always on (they help reading a
/// disassembly and cost the driver nothing).
pub fn spirv_options() -> naga::back::spv::Options<'static> {
    let mut o = naga::back::spv::Options::default();
    o.flags |= naga::back::spv::WriterFlags::DEBUG;
    o
}

fn backend_error(c: &Compiled, what: &str, message: String) -> EmitError {
    EmitError {
        diagnostics: vec![Diagnostic::new(
            errors::CODE_NAGA,
            Severity::Error,
            format!("naga's {what} back end failed: {message}"),
            FileSpan::user(c.anchor.range.clone()),
        )],
    }
}

/// A back end panicked: the internal error says which gap passes had changed the text and,
/// when the module holds the construct known to cause it, names it at the user's line.
fn backend_panic(c: &Compiled, what: &str, message: String) -> EmitError {
    let passes = if c.passes.is_empty() {
        "none".to_string()
    } else {
        c.passes.join(", ")
    };
    let mut d = errors::internal(
        &c.file,
        &format!("{what} back end"),
        &format!("{message} (gap passes applied: {passes})"),
        &c.anchor,
    );
    if let Some(span) = &c.component_pointer {
        d.message.push_str(
            "; construct: a component of a local (vector lane, struct field or array element) passed to an out/inout parameter, which pass component_out_args could not rewrite here",
        );
        d.span = span.clone();
        d.help = Some(
            "copy the component into a local, pass that, and assign it back after the call"
                .to_string(),
        );
    }
    EmitError {
        diagnostics: vec![d],
    }
}

/// Runs a back end on `c`'s module, on a large stack when the source was deep.
fn run_backend<T: Send + 'static>(
    c: &Compiled,
    f: fn(&Module, &ModuleInfo) -> T,
) -> Result<T, String> {
    if c.shallow {
        return guard::catch(|| f(&c.module, &c.info));
    }
    let (module, info) = (c.module.clone(), c.info.clone());
    crate::parse::with_large_stack(move || guard::catch(|| f(&module, &info)))
}

/// The module as SPIR-V words.
pub fn to_spirv(c: &Compiled) -> Result<Vec<u32>, EmitError> {
    run_backend(c, |m, i| {
        naga::back::spv::write_vec(m, i, &spirv_options(), None).map_err(|e| e.to_string())
    })
    .map_err(|m| backend_panic(c, "SPIR-V", m))?
    .map_err(|e| backend_error(c, "SPIR-V", e))
}

/// The module as WGSL text.
pub fn to_wgsl(c: &Compiled) -> Result<String, EmitError> {
    if let Some(span) = &c.component_pointer {
        // naga would write `f(&v.y)`, which WGSL forbids (no pointer to a vector component):
        // say so here rather than hand out a module every WebGPU implementation rejects.
        return Err(EmitError {
            diagnostics: vec![Diagnostic::new(
                errors::CODE_NAGA,
                Severity::Error,
                "cannot write WGSL: a component of a local (vector lane, struct field or array element) is passed to an out/inout parameter, and pass component_out_args could not rewrite this call",
                span.clone(),
            )
            .with_help("copy the component into a local, pass that, and assign it back after the call")],
        });
    }
    let body = run_backend(c, |m, i| {
        naga::back::wgsl::write_string(m, i, naga::back::wgsl::WriterFlags::empty())
            .map_err(|e| e.to_string())
    })
    .map_err(|m| backend_panic(c, "WGSL", m))?
    .map_err(|e| backend_error(c, "WGSL", e))?;
    let body = f32_max_literals(body);
    if c.stage == ShaderStage::Fragment {
        if let Some(found) = naga_front::uniformity::nonuniform_derivative(&c.module) {
            return Ok(format!("{}{body}", uniformity_opt_out(&found)));
        }
    }
    Ok(body)
}

/// WGSL's opt-out of derivative uniformity: it turns off the error WGSL makes of a derivative
/// (implicit-LOD sampling, `dFdx`, `fwidth`, ...) in non-uniform control flow.
pub const DERIVATIVE_UNIFORMITY_OFF: &str = "diagnostic(off, derivative_uniformity);";

/// The opt-out, with a comment saying why this module needs it. It is written only when the
/// module takes a derivative in control flow WGSL cannot prove uniform
/// ([`naga_front::uniformity`]): every WebGPU implementation rejects such a module (Tint, in
/// Chrome, with "'textureSample' must only be called from uniform control flow"). GLSL allows
/// it, leaving the value undefined only where neighbouring pixels take different paths, and
/// Shadertoy code samples in branches and loops all the time; the directive gives WGSL exactly
/// GLSL's rule, so the module computes what the GLSL computes. naga and wgpu accept it too.
fn uniformity_opt_out(found: &naga_front::uniformity::Found) -> String {
    format!(
        "// sdf-normals: `{}` {} in control flow that is not uniform (neighbouring pixels may take\n// different paths there): GLSL allows that, WGSL's uniformity analysis does not.\n{DERIVATIVE_UNIFORMITY_OFF}\n\n",
        found.function, found.what
    )
}

/// The exact decimal of `f32::MAX` as naga writes it, and a spelling WGSL takes for it.
const F32_MAX_SHORTEST: &str = "340282350000000000000000000000000000000f";
const F32_MAX_EXACT: &str = "0x1.fffffep+127f";

/// naga's WGSL writer prints `f32::MAX` (GLSL's `3.402823466e+38`, FLT_MAX) as the shortest
/// decimal that rounds to it, `340282350000000000000000000000000000000f`, which as an exact
/// number is above `f32::MAX`; Tint rejects it ("value cannot be represented as 'f32'").
/// Upstream: gfx-rs/wgpu#10106 (open). The literal becomes the hex float of the same value,
/// exactly `f32::MAX`. Only whole literals change (the digits are not part of a longer number
/// or a name).
fn f32_max_literals(wgsl: String) -> String {
    if !wgsl.contains(F32_MAX_SHORTEST) {
        return wgsl;
    }
    let mut out = String::with_capacity(wgsl.len());
    let mut rest = wgsl.as_str();
    while let Some(i) = rest.find(F32_MAX_SHORTEST) {
        let before = rest[..i].chars().next_back();
        let after = rest[i + F32_MAX_SHORTEST.len()..].chars().next();
        let whole = !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
            && !after.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
        out.push_str(&rest[..i]);
        out.push_str(if whole {
            F32_MAX_EXACT
        } else {
            F32_MAX_SHORTEST
        });
        rest = &rest[i + F32_MAX_SHORTEST.len()..];
    }
    out.push_str(rest);
    out
}

/// SPIR-V words as little-endian bytes, as a `.spv` file holds them.
pub fn spirv_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_max_is_written_as_its_exact_hex_float() {
        let w = "var d: f32 = 340282350000000000000000000000000000000f;\nlet e = -340282350000000000000000000000000000000f;\nlet x1340282350000000000000000000000000000000f = 0;\n".to_string();
        let out = f32_max_literals(w);
        assert!(out.contains("var d: f32 = 0x1.fffffep+127f;"), "{out}");
        assert!(out.contains("let e = -0x1.fffffep+127f;"), "{out}");
        assert!(
            out.contains("x1340282350000000000000000000000000000000f"),
            "{out}"
        );
        // The spelling is f32::MAX exactly, as a WGSL front end reads it.
        let m = naga::front::wgsl::parse_str(&format!("const M: f32 = {F32_MAX_EXACT};")).unwrap();
        let (_, k) = m.constants.iter().next().unwrap();
        assert_eq!(
            m.global_expressions[k.init],
            naga::Expression::Literal(naga::Literal::F32(f32::MAX))
        );
    }
}
