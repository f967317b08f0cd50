//! `const_smoothstep_edges` (IR pass): `smoothstep(e, e, x)` with two equal constant edges
//! becomes `step(e, x)`.
//!
//! GLSL leaves `smoothstep` undefined when `edge0 >= edge1`; its formula,
//! `t = clamp((x - e0) / (e1 - e0), 0, 1)`, divides by zero for equal edges, which GPUs turn
//! into 0 below the edge and 1 above it (glslang does not fold a call whose `x` varies, so the
//! driver computes exactly that), and Shadertoy renders the call as a step. WGSL makes equal
//! constant edges a shader-creation error ("smoothstep called with 'low' (0.0) equal to 'high'
//! (0.0)": Tint, Chrome's WebGPU) and requires a defined result, so the module says what the
//! GPU computes: `step(e, x)`, 0 below the edge and 1 from it on (at `x == e` the GLSL formula
//! is 0/0, undefined). Reversed constant edges (`smoothstep(1.0, 0.0, x)`) are defined by the
//! same formula, WGSL accepts them, and they are left alone, as are vector edges equal in some
//! components only.

use naga::{Expression, Handle, Literal, MathFunction};

pub const NAME: &str = "const_smoothstep_edges";

/// The components of a constant float scalar or vector, if `h` is one.
fn components(
    module: &naga::Module,
    arena: &naga::Arena<Expression>,
    h: Handle<Expression>,
    depth: u8,
) -> Option<Vec<f64>> {
    if depth > 8 {
        return None;
    }
    let global = |h| components(module, &module.global_expressions, h, depth + 1);
    match arena[h] {
        Expression::Literal(Literal::F32(v)) => Some(vec![f64::from(v)]),
        Expression::Literal(Literal::F64(v) | Literal::AbstractFloat(v)) => Some(vec![v]),
        Expression::Constant(c) => global(module.constants[c].init),
        Expression::ZeroValue(ty) => match module.types[ty].inner {
            naga::TypeInner::Scalar(_) => Some(vec![0.0]),
            naga::TypeInner::Vector { size, .. } => Some(vec![0.0; size as usize]),
            _ => None,
        },
        Expression::Splat { size, value } => {
            let v = components(module, arena, value, depth + 1)?;
            (v.len() == 1).then(|| vec![v[0]; size as usize])
        }
        Expression::Compose { ref components, .. } => {
            let mut out = Vec::new();
            for &c in components {
                out.extend(self::components(module, arena, c, depth + 1)?);
            }
            Some(out)
        }
        _ => None,
    }
}

fn fix_function(module: &naga::Module, f: &mut naga::Function) -> bool {
    let mut found = Vec::new();
    for (h, e) in f.expressions.iter() {
        let Expression::Math {
            fun: MathFunction::SmoothStep,
            arg,
            arg1: Some(high),
            arg2: Some(x),
            ..
        } = *e
        else {
            continue;
        };
        let (Some(lo), Some(hi)) = (
            components(module, &f.expressions, arg, 0),
            components(module, &f.expressions, high, 0),
        ) else {
            continue;
        };
        if lo.len() == hi.len() && lo == hi {
            found.push((h, arg, x));
        }
    }
    for &(h, edge, x) in &found {
        f.expressions[h] = Expression::Math {
            fun: MathFunction::Step,
            arg: edge,
            arg1: Some(x),
            arg2: None,
            arg3: None,
        };
    }
    !found.is_empty()
}

/// Applies the pass to every function; `true` when something changed.
pub fn apply(module: &mut naga::Module) -> bool {
    let mut changed = false;
    let mut functions = std::mem::take(&mut module.functions);
    for (_, f) in functions.iter_mut() {
        changed |= fix_function(module, f);
    }
    module.functions = functions;
    let mut entries = std::mem::take(&mut module.entry_points);
    for e in entries.iter_mut() {
        changed |= fix_function(module, &mut e.function);
    }
    module.entry_points = entries;
    changed
}

#[cfg(test)]
mod tests {
    use crate::harness;
    use crate::harness::passes::testing::repro;

    #[test]
    fn equal_constant_edges_become_a_step_and_others_stay() {
        let src = repro("tint/smoothstep_equal_edges");
        let c = harness::validate(&src, naga::ShaderStage::Fragment).unwrap();
        assert!(c.ir_passes.contains(&super::NAME), "{:?}", c.ir_passes);
        let wgsl = naga::back::wgsl::write_string(
            &c.module,
            &c.info,
            naga::back::wgsl::WriterFlags::empty(),
        )
        .unwrap();
        assert_eq!(wgsl.matches("step(").count(), 4, "{wgsl}");
        assert_eq!(wgsl.matches("smoothstep(").count(), 1, "{wgsl}");
        assert!(wgsl.contains("smoothstep(1f, 0f,"), "{wgsl}");
    }
}
