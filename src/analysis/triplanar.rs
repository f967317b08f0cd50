//! Triplanar blends whose weights do not sum to 1: `w = abs(nor)` (or `pow(abs(nor), k)`)
//! defined once and used as `a*w.x + b*w.y + c*w.z` with no division by the weights' sum.

use std::ops::Range;

use glsl_lang::ast::{self, BinaryOpData as B, ExprData as E};

use super::program::{range_of, Program};
use super::shadow::{definitions, for_each_expr, product_factors, Def};
use crate::parse::visit::each_expr;

/// One blend with unnormalized weights.
#[derive(Debug, Clone, PartialEq)]
pub struct TriplanarBlend {
    pub function: String,
    /// The weights' definition (`pow(abs(nor), vec3(4.0))`), in the composed text.
    pub weights_range: Range<usize>,
    pub weights_text: String,
    pub weights_var: String,
    /// The blend `a*w.x + b*w.y + c*w.z`.
    pub blend_range: Range<usize>,
}

pub fn triplanar_blends(prog: &Program<'_>) -> Vec<TriplanarBlend> {
    let text = prog.unit.composed.text();
    let mut out = Vec::new();
    for f in &prog.functions {
        let Some(def) = f.def else { continue };
        // Sums something divides (`(... ) / (w.x + w.y + w.z)`) are normalized there.
        // So is anything divided by an expression that reads the weights, in any statement
        // (`col /= w.x + w.y + w.z` after `col = ...*w.x + ...`): such weights are skipped.
        let mut divided = Vec::new();
        let mut divisors: Vec<&ast::Expr> = Vec::new();
        for_each_expr(def, &mut |e| match &e.content {
            E::Binary(op, a, b) if matches!(op.content, B::Div) => {
                divided.push(range_of(a));
                divisors.push(b);
            }
            E::Assignment(_, op, b) if matches!(op.content, ast::AssignmentOpData::Div) => {
                divisors.push(b);
            }
            _ => {}
        });
        let reads = |e: &ast::Expr, w: &str| {
            let mut found = false;
            each_expr(e, |x| {
                if matches!(&x.content, E::Variable(v) if v.0.as_str() == w) {
                    found = true;
                }
            });
            found
        };
        let mut blends = Vec::new();
        for_each_expr(def, &mut |e| {
            if let Some(w) = blend_weights(e) {
                let r = range_of(e);
                if !divided.contains(&r)
                    && !blends
                        .iter()
                        .any(|(_, b): &(String, Range<usize>)| b.start <= r.start && r.end <= b.end)
                {
                    blends.push((w, r));
                }
            }
        });
        for (w, blend_range) in blends {
            // Defined once (a later `w /= ...` or `w = w / ...` would be the normalization).
            if divisors.iter().any(|d| reads(d, &w)) {
                continue;
            }
            let defs = definitions(prog, def, &w);
            let [Def::Init(Some(init))] = defs.as_slice() else {
                continue;
            };
            if !abs_weights(init) {
                continue;
            }
            let weights_range = range_of(*init);
            out.push(TriplanarBlend {
                function: f.name.clone(),
                weights_text: text.get(weights_range.clone()).unwrap_or("").to_string(),
                weights_range,
                weights_var: w,
                blend_range,
            });
        }
    }
    out.sort_by_key(|b| b.blend_range.start);
    out
}

/// `abs(n)` or `pow(abs(n), k)` for a plain variable `n`.
fn abs_weights(e: &ast::Expr) -> bool {
    let call = |e: &ast::Expr, name: &str| -> Option<Vec<ast::Expr>> {
        match &e.content {
            E::FunCall(id, args) if id.as_ident().is_some_and(|i| i.0.as_str() == name) => {
                Some(args.clone())
            }
            _ => None,
        }
    };
    let is_abs = |e: &ast::Expr| {
        call(e, "abs").is_some_and(|a| a.len() == 1 && matches!(a[0].content, E::Variable(_)))
    };
    is_abs(e) || call(e, "pow").is_some_and(|a| a.len() == 2 && is_abs(&a[0]))
}

/// `w` when `e` is a sum of exactly three terms, each a product holding one of `w.x`, `w.y`,
/// `w.z` (in any order) and nothing else of `w`.
fn blend_weights(e: &ast::Expr) -> Option<String> {
    let mut terms = Vec::new();
    sum_terms(e, &mut terms)?;
    if terms.len() != 3 {
        return None;
    }
    let mut var: Option<String> = None;
    let mut axes = Vec::new();
    for t in terms {
        let mut factors = Vec::new();
        product_factors(t, &mut factors)?;
        let comps: Vec<(String, String)> = factors
            .iter()
            .filter_map(|f| match &f.content {
                E::Dot(x, field) => match &x.content {
                    E::Variable(v) => Some((v.0.to_string(), field.0.to_string())),
                    _ => None,
                },
                _ => None,
            })
            .filter(|(_, field)| matches!(field.as_str(), "x" | "y" | "z"))
            .collect();
        let [(v, axis)] = comps.as_slice() else {
            return None;
        };
        // A blend weights something by each component (a texture sample, a colour): a sum of
        // the bare components, or of them times numbers, is a length or an SDF
        // (`q.x + q.y + q.z` of `q = abs(p)`, an octahedron), not a blend.
        let is_weight = |f: &ast::Expr| {
            matches!(&f.content, E::Dot(x, field)
                if matches!(&x.content, E::Variable(w) if w.0.as_str() == v.as_str())
                    && field.0.as_str() == axis.as_str())
        };
        let weighs_something = factors
            .iter()
            .any(|f| !is_weight(f) && !matches!(f.content, E::FloatConst(_) | E::IntConst(_)));
        if !weighs_something {
            return None;
        }
        match &var {
            Some(w) if w != v => return None,
            _ => var = Some(v.clone()),
        }
        axes.push(axis.clone());
    }
    axes.sort();
    (axes == ["x", "y", "z"]).then_some(var?)
}

/// The terms of a sum of at most three; `None` for a longer one, found without walking it
/// (every node of a 200,000-term sum is visited, so each visit must be constant-time).
fn sum_terms<'e>(e: &'e ast::Expr, out: &mut Vec<&'e ast::Expr>) -> Option<()> {
    sum_terms_within(e, out, 0)
}

fn sum_terms_within<'e>(
    e: &'e ast::Expr,
    out: &mut Vec<&'e ast::Expr>,
    depth: usize,
) -> Option<()> {
    match &e.content {
        E::Binary(op, a, b) if matches!(op.content, B::Add) => {
            if depth >= 2 || out.len() >= 3 {
                return None;
            }
            sum_terms_within(a, out, depth + 1)?;
            sum_terms_within(b, out, depth + 1)
        }
        _ => {
            out.push(e);
            Some(())
        }
    }
}
