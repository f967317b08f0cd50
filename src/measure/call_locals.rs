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

/// A variable the probes declare so that the SDF call compiles outside the normal function.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ProbeLocal {
    /// The type as the user declared it (`float`, `vec2`, a struct name).
    pub ty: String,
    pub name: String,
}

/// The locals of `n`'s SDF call the probes must declare, or why the call cannot be made
/// outside `n` (a one-line reason naming the argument).
pub fn probe_locals(prog: &Program<'_>, n: &NormalFunction) -> Result<Vec<ProbeLocal>, String> {
    // A probe calls the SDF at a point of its own, written as the position argument.
    if n.sdf.wrapped {
        return Err(
            "the position reaches the SDF inside another value (a `vec4`, a struct), which a probe cannot call it with"
                .into(),
        );
    }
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

    let arity = n.sdf.extra_args.len() + 1;
    let callee = prog.function(&n.sdf.callee, arity);
    let mut out: Vec<ProbeLocal> = Vec::new();
    for (k, arg) in n.sdf.extra_args.iter().enumerate() {
        // The index of this argument in the full call (the position argument sits among them).
        let index = if k >= n.sdf.position_arg { k + 1 } else { k };
        let mode = callee
            .and_then(|c| c.params.get(index))
            .map_or(ParamMode::In, |p| p.mode);
        let is_own = |id: &str| locals.contains_key(id) || params.contains(&id);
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
