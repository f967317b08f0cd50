//! The normal function's own variables in its SDF call. Every probe calls the SDF the way the
//! user's normal function does, but outside that function, so an argument naming one of its
//! locals (`float kk; map(p, kk)`, a material id the SDF reports through an `out` parameter)
//! has nothing to refer to in the probe.
//!
//! A local passed to an `out` or `inout` parameter only receives a value the distance does not
//! depend on; the probes declare a variable of that name and type at file scope (a shader
//! private global), so the call reads the same. Any other argument made from the function's
//! locals or parameters carries a value a probe cannot know, and is an error at the user's
//! normal function.

use std::collections::HashMap;

use glsl_lang::ast;

use crate::analysis::program::{range_of, ParamMode, Program};
use crate::analysis::NormalFunction;
use crate::parse::visit::{DeclKind, Declared, Visitor};
use crate::rewrite::tetra_loop::Wrap;

/// A variable the probes declare so that the SDF call compiles outside the normal function.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ProbeLocal {
    /// The type as the user declared it (`float`, `vec2`, a struct name).
    pub ty: String,
    pub name: String,
}

/// The locals of `n`'s SDF call the probes must declare, or why the call cannot be made
/// outside `n` (a one-line reason naming the argument).
/// `wrap` is the value the position reaches the SDF inside, which the probes rebuild around
/// their own point: what it reads beside the position must have a value outside `n` too.
pub fn probe_locals(
    prog: &Program<'_>,
    n: &NormalFunction,
    wrap: Option<&Wrap>,
) -> Result<Vec<ProbeLocal>, String> {
    let Some(f) = prog
        .functions
        .iter()
        .find(|f| f.name == n.name && f.def.is_some())
    else {
        return Ok(Vec::new());
    };
    let def = f.def.expect("filtered on a definition");
    let mut v = Locals {
        prog,
        out: HashMap::new(),
    };
    v.visit_function(def);
    let locals = v.out;
    let params: Vec<&str> = f.params.iter().map(|p| p.name.as_str()).collect();

    let is_own = |id: &str| locals.contains_key(id) || params.contains(&id);
    if let Some(w) = wrap {
        let own = crate::source::identifiers(&w.before)
            .chain(crate::source::identifiers(&w.after))
            .find(|id| is_own(id));
        if let Some(id) = own {
            return Err(format!(
                "`{}` passes its position to `{}` inside `{}`, and `{id}` has no value outside `{}`, \
                 where measure calls the SDF (measure a `map(vec3)` with --sdf)",
                n.name,
                n.sdf.callee,
                w.around(&n.position_param),
                n.name
            ));
        }
    }
    let arity = n.sdf.extra_args.len() + 1;
    let callee = prog.function(&n.sdf.callee, arity);
    let mut out: Vec<ProbeLocal> = Vec::new();
    for (k, arg) in n.sdf.extra_args.iter().enumerate() {
        // The index of this argument in the full call (the position argument sits among them).
        let index = if k >= n.sdf.position_arg { k + 1 } else { k };
        let mode = callee
            .and_then(|c| c.params.get(index))
            .map_or(ParamMode::In, |p| p.mode);
        if mode != ParamMode::In {
            if let Some(ty) = locals.get(arg.as_str()) {
                let ty = ty.clone().ok_or_else(|| {
                    format!(
                        "`{}` passes its local `{arg}` to `{}`, and `{arg}` is an array, which a \
                         probe cannot declare",
                        n.name, n.sdf.callee
                    )
                })?;
                if !out.iter().any(|l| l.name == *arg) {
                    out.push(ProbeLocal {
                        ty,
                        name: arg.clone(),
                    });
                }
                continue;
            }
        }
        if let Some(id) = crate::source::identifiers(arg).find(|id| is_own(id)) {
            let what = if params.contains(&id) {
                "parameter"
            } else {
                "local"
            };
            return Err(format!(
                "`{}` calls `{}` with `{arg}`, and its {what} `{id}` has no value outside `{}`, \
                 where measure calls the SDF (measure a `map(vec3)` with --sdf)",
                n.name, n.sdf.callee, n.name
            ));
        }
    }
    Ok(out)
}

/// The function's locals (in blocks, loops and switch bodies too), with their type's text
/// (`None` for an array, which needs more than the type to declare).
struct Locals<'p, 'a> {
    prog: &'p Program<'a>,
    out: HashMap<String, Option<String>>,
}

impl<'v> Visitor<'v> for Locals<'_, '_> {
    fn declare(&mut self, d: Declared<'v>) {
        if d.kind != DeclKind::Local {
            return;
        }
        let array = d.array.is_some() || d.ty.array_specifier.is_some();
        let ty = self.prog.text(range_of(d.ty)).trim().to_string();
        self.out
            .insert(d.name.0.to_string(), (!array).then_some(ty));
    }
    fn visit_expr(&mut self, _e: &'v ast::Expr) {}
}

#[cfg(test)]
mod tests {
    use crate::measure::{load_scene, SdfChoice};
    use crate::source::SourceFile;

    /// How measure's probes call the SDF of `src` at the point `q`, or why they cannot.
    fn probe_call(src: &str) -> Result<String, String> {
        let file = SourceFile::new("t.glsl", src);
        load_scene(&file, None, &SdfChoice::default())
            .map(|s| s.sdf.call("q"))
            .map_err(|e| e.to_string())
    }

    #[test]
    fn a_wrapped_position_is_rebuilt_around_the_probe_point_or_the_reason_named() {
        let tetra = |sdf: &str, params: &str, wrap: &str| {
            let at = |v: &str| wrap.replace('@', &format!("p + e.{v}"));
            format!(
                "{sdf}\nvec3 nrm(vec3 p{params}) {{\n    vec2 e = vec2(1.0, -1.0) * 0.001;\n    return normalize(e.xyy*{} + e.yyx*{} + e.yxy*{} + e.xxx*{});\n}}\nvoid mainImage(out vec4 o, in vec2 u) {{ o = vec4(nrm(vec3(u, 1.0){}), 1.0); }}\n",
                at("xyy"),
                at("yyx"),
                at("yxy"),
                at("xxx"),
                if params.is_empty() { "" } else { ", vec3(0.0, 0.0, 1.0)" }
            )
        };
        // A uniform beside the point has a value in every probe: the call keeps it.
        let vec4 = tetra(
            "vec2 scene(vec4 t) { return vec2(length(t.xyz) - 1.0 + 0.1*sin(t.w), 1.0); }",
            "",
            "scene(vec4(@, iTime)).x",
        );
        assert_eq!(probe_call(&vec4).as_deref(), Ok("scene(vec4(q, iTime)).x"));
        // The normal's own parameter beside the point has none: measure says which.
        let ray = tetra(
            "struct Ray { vec3 o; vec3 d; };\nfloat sceneR(Ray r) { return length(r.o) - 1.0 + 0.01*r.d.x; }",
            ", vec3 rd",
            "sceneR(Ray(@, rd))",
        );
        let why = probe_call(&ray).unwrap_err();
        assert!(
            why.contains("inside `Ray(p, rd)`, and `rd` has no value outside `nrm`"),
            "{why}"
        );
    }
}
