//! Bump-mapped normals lit without renormalizing: `dot(nor + k*grad, lig)` or a local
//! `bn = nor + k*grad` that reaches a `dot` with no `normalize` on the way. Recorded only
//! where `nor` is certainly a unit normal (a normalized normal function's result, defined once)
//! and the perturbation is not a constant.

use std::ops::Range;

use glsl_lang::ast::{self, BinaryOpData as B, ExprData as E};

use super::normal::NormalFunction;
use super::program::{range_of, Program};
use super::shadow::{definitions, for_each_expr, product_factors, unit_normal, Def};

/// One lighting `dot` of a perturbed, unnormalized normal.
#[derive(Debug, Clone, PartialEq)]
pub struct BumpUse {
    pub function: String,
    /// The perturbed normal as written (`nor + grad*0.004`), in the composed text.
    pub bump_range: Range<usize>,
    pub bump_text: String,
    /// The unit normal it starts from.
    pub normal_var: String,
    /// The local holding it, when the `dot` reads a local.
    pub local: Option<String>,
    /// The `dot(...)` that uses it.
    pub use_range: Range<usize>,
}

pub fn bump_uses(prog: &Program<'_>, normals: &[&NormalFunction]) -> Vec<BumpUse> {
    let mut out = Vec::new();
    let text = prog.unit.composed.text();
    for f in &prog.functions {
        let Some(def) = f.def else { continue };
        // Arguments of the pass's own colour functions (`palette(dot(n + k, eye) * 2.)`, an
        // iridescence lookup): a `dot` in one picks a colour, and the length there may be the
        // effect; over the public passes both SN503 warnings were this.
        let mut lookups: Vec<Range<usize>> = Vec::new();
        for_each_expr(def, &mut |e| {
            let E::FunCall(id, args) = &e.content else {
                return;
            };
            let colour = id.as_ident().is_some_and(|i| {
                prog.function(i.0.as_str(), args.len()).is_some_and(|g| {
                    g.ret.is_vec3()
                        || g.ret == super::value::Ty::Vector(super::value::Scalar::Float, 4)
                })
            });
            if colour {
                lookups.extend(args.iter().map(range_of));
            }
        });
        let mut found = Vec::new();
        for_each_expr(def, &mut |e| {
            let E::FunCall(id, args) = &e.content else {
                return;
            };
            if id.as_ident().is_none_or(|i| i.0.as_str() != "dot") || args.len() != 2 {
                return;
            }
            let r = range_of(e);
            if lookups.iter().any(|l| l.start <= r.start && r.end <= l.end) {
                return;
            }
            // `dot(bn, bn)` is a squared length, not lighting.
            if let (E::Variable(x), E::Variable(y)) = (&args[0].content, &args[1].content) {
                if x.0 == y.0 {
                    return;
                }
            }
            for a in args {
                let (bump, local) = match &a.content {
                    E::Variable(v) => {
                        let defs = definitions(prog, def, v.0.as_str());
                        match defs.as_slice() {
                            [Def::Init(Some(init))] => (*init, Some(v.0.to_string())),
                            _ => continue,
                        }
                    }
                    _ => (a, None),
                };
                let Some(nor) = perturbed(bump) else { continue };
                if !unit_normal(prog, normals, def, &nor) {
                    continue;
                }
                let r = range_of(bump);
                found.push(BumpUse {
                    function: f.name.clone(),
                    bump_text: text.get(r.clone()).unwrap_or("").to_string(),
                    bump_range: r,
                    normal_var: nor,
                    local,
                    use_range: range_of(e),
                });
            }
        });
        // One finding per perturbed normal, at its first lighting use.
        for b in found {
            if !out.iter().any(|o: &BumpUse| o.bump_range == b.bump_range) {
                out.push(b);
            }
        }
    }
    out.sort_by_key(|b| b.bump_range.start);
    out
}

/// `nor` in `nor + k*grad` / `k*grad + nor` / `nor + grad`, where the added term holds a
/// variable other than `nor` or a call (it varies; a constant offset is not a bump).
fn perturbed(e: &ast::Expr) -> Option<String> {
    let E::Binary(op, a, b) = &e.content else {
        return None;
    };
    if !matches!(op.content, B::Add | B::Sub) {
        return None;
    }
    let sides: &[(&ast::Expr, &ast::Expr)] = if matches!(op.content, B::Add) {
        &[(a, b), (b, a)]
    } else {
        &[(a, b)]
    };
    sides.iter().find_map(|(n, term)| {
        let E::Variable(nor) = &n.content else {
            return None;
        };
        let mut factors = Vec::new();
        product_factors(term, &mut factors)?;
        let varies = factors.iter().any(|f| match &f.content {
            E::Variable(v) => v.0.as_str() != nor.0.as_str(),
            E::FunCall(..) | E::Dot(..) => true,
            _ => false,
        });
        // The perturbation must not mention the normal (`nor + nor*k` only rescales it).
        let mentions = factors
            .iter()
            .any(|f| matches!(&f.content, E::Variable(v) if v.0.as_str() == nor.0.as_str()));
        (varies && !mentions).then(|| nor.0.to_string())
    })
}
