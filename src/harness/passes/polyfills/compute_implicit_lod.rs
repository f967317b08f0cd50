//! `compute_implicit_lod` (compute entries only): `texture(s, p)` and `texture(s, p, bias)`
//! become `textureLod(s, p, 0.0)`; `dFdx`, `dFdy` and `fwidth` become zero of their argument's
//! type.
//!
//! A compute shader has no derivatives, so implicit-LOD sampling and derivative functions are
//! forbidden there ("Uses operations forbidden at this stage"). Shadertoy SDFs sample textures
//! for displacement and terrain, and `measure` and `verify` evaluate those SDFs in compute
//! probes, where what is wanted is the function's value at the point, not its filtering: the
//! base level is the value a fragment shader would sample where neighbouring pixels hit nearby
//! points. A bias only shifts the level, so it goes too. Fragment entries are never touched:
//! there the derivatives mean something.
//!
//! The replacements are function-like macros defined before the code, so a call spelled in the
//! user's own macro body changes with every expansion, and no argument text moves.

use super::{rename, Calls};
use crate::harness::passes::{walked, Ctx, Family, Gap, Pass, Start};
use crate::source::edit::Edits;

pub const PASS: Pass = Pass {
    name: "compute_implicit_lod",
    family: Family::Polyfills,
    gap: "implicit-LOD sampling and derivatives are forbidden in a compute shader",
    start: Start::Hooks(start),
};

/// The compute footer declares the workgroup size; a Shadertoy pass never does.
fn is_compute(text: &str) -> bool {
    text.contains("layout(local_size_x")
}

const BUILTINS: [&str; 4] = ["texture", "dFdx", "dFdy", "fwidth"];

fn start<'a>(ctx: &'a Ctx<'a>) -> Option<Box<dyn Gap + 'a>> {
    if !is_compute(ctx.text) {
        return None;
    }
    walked(Calls::new(ctx, &BUILTINS)?, replace)
}

fn replace(found: Calls) -> Edits {
    let ctx = found.ctx();
    let mut edits = Edits::new();
    let mut defs = String::new();
    let texture = found.of("texture");
    for arity in [2, 3] {
        let calls: Vec<_> = texture
            .iter()
            .filter(|c| c.args.len() == arity)
            .cloned()
            .collect();
        if calls.is_empty() {
            continue;
        }
        let name = ctx.fresh(if arity == 2 {
            "sdfn_texture_lod0"
        } else {
            "sdfn_texture_bias_lod0"
        });
        defs.push_str(&if arity == 2 {
            format!("#define {name}(s, p) textureLod(s, p, 0.0)\n")
        } else {
            format!("#define {name}(s, p, bias) textureLod(s, p, 0.0)\n")
        });
        rename(&calls, &name, &mut edits);
    }
    for derivative in ["dFdx", "dFdy", "fwidth"] {
        let calls = found.of(derivative);
        if calls.is_empty() {
            continue;
        }
        let name = ctx.fresh(&format!("sdfn_{derivative}_zero"));
        // `0.0 * (e)` keeps `e`'s type (float or vector) and is 0 for every finite `e`.
        defs.push_str(&format!("#define {name}(e) (0.0 * (e))\n"));
        rename(calls, &name, &mut edits);
    }
    if !defs.is_empty() {
        edits.insert(
            ctx.helpers_at,
            format!("// sdf-normals: no derivatives in a compute shader\n{defs}"),
        );
    }
    edits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_texture_in_a_compute_sdf() {
        let out = assert_closes(&PASS, &repro("compute/compute_implicit_lod"));
        assert!(
            out.contains("#define sdfn_texture_lod0(s, p) textureLod(s, p, 0.0)"),
            "{out}"
        );
        assert!(
            out.contains("sdfn_texture_lod0(iChannel0, p.xz * 0.1)"),
            "{out}"
        );
        assert!(
            out.contains("sdfn_texture_bias_lod0(iChannel0, p.xz, 1.0)"),
            "{out}"
        );
        assert!(out.contains("sdfn_fwidth_zero(p.y)"), "{out}");
    }

    #[test]
    fn leaves_fragment_shaders_alone() {
        let frag = repro("compute/compute_implicit_lod")
            .replace(
                "layout(local_size_x = 1) in;\n",
                "layout(location = 0) out vec4 o;\n",
            )
            .replace("out_d[0] = ", "o = vec4(")
            .replace("map(vec3(1.0));", "map(vec3(1.0)));");
        assert!(!frag.contains("local_size_x"));
        assert_untouched(&PASS, &frag);
    }
}
