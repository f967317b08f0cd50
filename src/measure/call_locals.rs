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
    let Some(f) = prog
        .functions
        .iter()
        .find(|f| f.name == n.name && f.def.is_some())
    else {
        return Ok(Vec::new());
    };
    let def = f.def.expect("filtered on a definition");
    let mut locals = HashMap::new();
    declared_in_compound(&def.statement, prog, &mut locals);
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

/// Names declared in a block and the blocks inside it, with their type's text (`None` for an
/// array, which needs more than the type to declare).
fn declared_in_compound(
    c: &ast::CompoundStatement,
    prog: &Program<'_>,
    out: &mut HashMap<String, Option<String>>,
) {
    for s in &c.statement_list {
        declared_in_statement(s, prog, out);
    }
}

fn declared_in_statement(
    s: &ast::Statement,
    prog: &Program<'_>,
    out: &mut HashMap<String, Option<String>>,
) {
    use ast::StatementData as S;
    match &s.content {
        S::Declaration(d) => declared(d, prog, out),
        S::Selection(sel) => match &sel.rest.content {
            ast::SelectionRestStatementData::Statement(a) => declared_in_statement(a, prog, out),
            ast::SelectionRestStatementData::Else(a, b) => {
                declared_in_statement(a, prog, out);
                declared_in_statement(b, prog, out);
            }
        },
        S::Switch(sw) => {
            for s in &sw.body {
                declared_in_statement(s, prog, out);
            }
        }
        S::Iteration(it) => match &it.content {
            ast::IterationStatementData::While(_, body)
            | ast::IterationStatementData::DoWhile(body, _) => {
                declared_in_statement(body, prog, out)
            }
            ast::IterationStatementData::For(init, _, body) => {
                if let ast::ForInitStatementData::Declaration(d) = &init.content {
                    declared(d, prog, out);
                }
                declared_in_statement(body, prog, out);
            }
        },
        S::Compound(c) => declared_in_compound(c, prog, out),
        S::Expression(_) | S::CaseLabel(_) | S::Jump(_) => {}
    }
}

fn declared(d: &ast::Declaration, prog: &Program<'_>, out: &mut HashMap<String, Option<String>>) {
    let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
        return;
    };
    let head = &list.head;
    let ty = prog.text(range_of(&head.ty.ty)).trim().to_string();
    if let Some(name) = &head.name {
        let array = head.array_specifier.is_some() || head.ty.ty.array_specifier.is_some();
        out.insert(name.0.to_string(), (!array).then(|| ty.clone()));
    }
    for t in &list.tail {
        let array = t.ident.array_spec.is_some() || head.ty.ty.array_specifier.is_some();
        out.insert(t.ident.ident.0.to_string(), (!array).then(|| ty.clone()));
    }
}
