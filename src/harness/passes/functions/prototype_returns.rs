//! `prototype_returns` (IR pass): a non-void function that is declared, never defined and never
//! called gets a body that returns the zero value of its type.
//!
//! GLSL allows a prototype without a definition as long as nothing calls it (glslang links
//! such a shader). naga keeps the declared function in the module with an empty body; SPIR-V
//! takes that, but the WGSL back end writes `fn spin(..) -> vec2<f32> {\n}`, which WGSL's
//! behaviour analysis rejects ("missing return at end of function": Tint, Chrome's WebGPU).
//! naga once tracked WGSL output without a final return as gfx-rs/naga#1053 (closed when the
//! WGSL spec's behaviour analysis made it an error); nothing in naga's GLSL front end or WGSL
//! writer fills in a body that was never written. Nothing runs the function, so the body
//! changes no result. A called function without a definition is left alone: glslang rejects
//! that shader, and naga's output for it is what the user gets.

use std::collections::HashSet;

use naga::{Block, Expression, Handle, Span, Statement};

pub const NAME: &str = "prototype_returns";

fn calls(block: &Block, out: &mut HashSet<Handle<naga::Function>>) {
    for s in block.iter() {
        match s {
            Statement::Call { function, .. } => {
                out.insert(*function);
            }
            Statement::Block(b) => calls(b, out),
            Statement::If { accept, reject, .. } => {
                calls(accept, out);
                calls(reject, out);
            }
            Statement::Switch { cases, .. } => cases.iter().for_each(|c| calls(&c.body, out)),
            Statement::Loop {
                body, continuing, ..
            } => {
                calls(body, out);
                calls(continuing, out);
            }
            _ => {}
        }
    }
}

/// Applies the pass; `true` when some function got a body.
pub fn apply(module: &mut naga::Module) -> bool {
    let empty = |f: &naga::Function| f.result.is_some() && f.body.is_empty();
    if !module.functions.iter().any(|(_, f)| empty(f)) {
        return false;
    }
    let mut called = HashSet::new();
    for (_, f) in module.functions.iter() {
        calls(&f.body, &mut called);
    }
    for e in &module.entry_points {
        calls(&e.function.body, &mut called);
    }
    let mut changed = false;
    for (h, f) in module.functions.iter_mut() {
        if !empty(f) || called.contains(&h) {
            continue;
        }
        let Some(ty) = f.result.as_ref().map(|r| r.ty) else {
            continue;
        };
        let zero = f
            .expressions
            .append(Expression::ZeroValue(ty), Span::UNDEFINED);
        f.body
            .push(Statement::Return { value: Some(zero) }, Span::UNDEFINED);
        changed = true;
    }
    changed
}

#[cfg(test)]
mod tests {
    use crate::harness;
    use crate::harness::passes::testing::repro;

    #[test]
    fn an_uncalled_prototype_returns_zero_and_a_called_one_is_left() {
        let src = repro("tint/prototype_without_definition");
        let c = harness::validate(&src, naga::ShaderStage::Fragment).unwrap();
        assert_eq!(c.ir_passes, vec![super::NAME]);
        let wgsl = naga::back::wgsl::write_string(
            &c.module,
            &c.info,
            naga::back::wgsl::WriterFlags::empty(),
        )
        .unwrap();
        assert!(
            wgsl.contains(
                "fn spin(p: vec2<f32>, a: f32) -> vec2<f32> {\n    return vec2<f32>();\n}"
            ),
            "{wgsl}"
        );
        // Defined functions keep their bodies.
        assert!(wgsl.contains("fn tint_of("), "{wgsl}");
        let called = "#version 450\nlayout(location=0) out vec4 o;\nfloat f(float x);\nvoid main() { o = vec4(f(1.0)); }\n";
        let c = harness::validate(called, naga::ShaderStage::Fragment).unwrap();
        assert!(c.ir_passes.is_empty(), "{:?}", c.ir_passes);
    }
}
