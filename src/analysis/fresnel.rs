//! Fresnel terms with the view ray's sign wrong: `pow(1.0 - dot(nor, rd), 5.0)` where `rd` is
//! the direction the primary march stepped along to reach the point whose normal `nor` is.
//! There `dot(nor, rd) <= 0`, so `1.0 - dot(nor, rd)` runs from 1 at grazing angles to 2
//! facing the camera: the rim is inverted.
//!
//! Recorded only when every link is certain, in one function: `t` is defined once as the
//! call of a march (a function that samples `sdf(origin + dir*s)` of two of its parameters and
//! a local distance `s`) with plain variables `ro` and `rd` in those places, or is marched in
//! place (a loop of the function samples `sdf(ro + rd*t)`, tests for a hit, and only adds to
//! `t` from a constant start); the hit point `ro + rd*t` (a local defined once, or written in
//! place) is passed to a normal function of that same `sdf` that returns the outward unit
//! normal, kept in `nor` (defined once); `rd` is never written but by its one definition. A
//! march that negates the SDF or takes its `abs` (inside a surface, where the sign flips) is
//! not one.

use std::ops::Range;

use glsl_lang::ast::{self, BinaryOpData as B, ExprData as E};

use super::normal::NormalFunction;
use super::program::{range_of, Function, Program};
use super::scene::hit_tests;
use super::shadow::{
    definitions, float_const, for_each_expr, for_each_loop_condition, unit_normal, Def,
};

/// One fresnel term on the wrong side.
#[derive(Debug, Clone, PartialEq)]
pub struct FresnelTerm {
    pub function: String,
    /// The `1.0 - dot(nor, rd)` part, in the composed text.
    pub term_range: Range<usize>,
    pub term_text: String,
    /// The `dot(...)`, as written.
    pub dot_text: String,
    pub normal_var: String,
    pub ray_var: String,
    /// The primary march that stepped along `rd`, and its call.
    pub march: String,
    pub march_range: Range<usize>,
}

pub fn fresnel_terms(prog: &Program<'_>, normals: &[&NormalFunction]) -> Vec<FresnelTerm> {
    let mut out = Vec::new();
    let text = prog.unit.composed.text();
    for f in &prog.functions {
        let Some(def) = f.def else { continue };
        for_each_expr(def, &mut |e| {
            let Some(base) = pow_base(e) else {
                return;
            };
            let Some((one_minus, a, b, dot)) = one_minus_dot(base) else {
                return;
            };
            // `dot` is symmetric: either argument may be the normal.
            let Some((nor, rd, (march, march_range))) =
                [(&a, &b), (&b, &a)].into_iter().find_map(|(n, r)| {
                    Some((n.clone(), r.clone(), view_ray(prog, normals, f, def, n, r)?))
                })
            else {
                return;
            };
            let r = range_of(one_minus);
            if out.iter().any(|o: &FresnelTerm| o.term_range == r) {
                return;
            }
            out.push(FresnelTerm {
                function: f.name.clone(),
                term_text: text.get(r.clone()).unwrap_or("").to_string(),
                term_range: r,
                dot_text: text.get(range_of(dot)).unwrap_or("").to_string(),
                normal_var: nor,
                ray_var: rd,
                march,
                march_range,
            });
        });
    }
    out.sort_by_key(|t| t.term_range.start);
    out
}

/// The base of `pow(base, k)`, through a `clamp(x, 0, 1)` / `max(x, 0)` / `min(x, 1)` around
/// it.
fn pow_base(e: &ast::Expr) -> Option<&ast::Expr> {
    let E::FunCall(id, args) = &e.content else {
        return None;
    };
    if id.as_ident()?.0.as_str() != "pow" || args.len() != 2 {
        return None;
    }
    let mut base = &args[0];
    if let E::FunCall(id, inner) = &base.content {
        let name = id.as_ident()?.0.as_str();
        if matches!(name, "clamp" | "max" | "min") && !inner.is_empty() {
            base = &inner[0];
        }
    }
    Some(base)
}

/// `1.0 - dot(a, b)` with plain variables: the term, `a`, `b`, the `dot` call.
fn one_minus_dot(e: &ast::Expr) -> Option<(&ast::Expr, String, String, &ast::Expr)> {
    let E::Binary(op, one, dot) = &e.content else {
        return None;
    };
    if !matches!(op.content, B::Sub) || !is_one(one) {
        return None;
    }
    let E::FunCall(id, args) = &dot.content else {
        return None;
    };
    if id.as_ident()?.0.as_str() != "dot" || args.len() != 2 {
        return None;
    }
    let (E::Variable(a), E::Variable(b)) = (&args[0].content, &args[1].content) else {
        return None;
    };
    Some((e, a.0.to_string(), b.0.to_string(), dot))
}

fn is_one(e: &ast::Expr) -> bool {
    match e.content {
        E::FloatConst(c) => c == 1.0,
        E::IntConst(c) => c == 1,
        _ => false,
    }
}

/// The readings `(ro, rd, t)` of `ro + rd*t` / `ro + t*rd` / `rd*t + ro`: plain variables,
/// except that the distance may be the `.x` of a march's `vec2` result (`ro + rd*res.x`, then
/// `t` names that result). Which factor is the direction is not known from the expression:
/// both readings are given where both are plain variables.
fn ray(e: &ast::Expr) -> Vec<(String, String, String)> {
    let E::Binary(op, a, b) = &e.content else {
        return Vec::new();
    };
    if !matches!(op.content, B::Add) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for (o, step) in [(a, b), (b, a)] {
        let E::Variable(o) = &o.content else {
            continue;
        };
        let E::Binary(m, x, y) = &step.content else {
            continue;
        };
        if !matches!(m.content, B::Mult) {
            continue;
        }
        for (dir, t) in [(x, y), (y, x)] {
            if let (E::Variable(dir), Some(t)) = (&dir.content, factor(t)) {
                out.push((o.0.to_string(), dir.0.to_string(), t));
            }
        }
    }
    out
}

/// A plain variable, or `v.x`: the name.
fn factor(e: &ast::Expr) -> Option<String> {
    match &e.content {
        E::Variable(v) => Some(v.0.to_string()),
        E::Dot(v, field) if field.0.as_str() == "x" => match &v.content {
            E::Variable(v) => Some(v.0.to_string()),
            _ => None,
        },
        _ => None,
    }
}

/// The hit point in `e`: `(ro, rd, t)` when `e` is `ro + rd*t` or a local defined once so.
/// Which of the two factors is the direction is settled by the caller (the march call).
fn hit(
    prog: &Program<'_>,
    def: &ast::FunctionDefinition,
    e: &ast::Expr,
) -> Vec<(String, String, String)> {
    if let E::Variable(v) = &e.content {
        return match definitions(prog, def, v.0.as_str()).as_slice() {
            [Def::Init(Some(init)) | Def::Assign(init)] => ray(init),
            _ => Vec::new(),
        };
    }
    ray(e)
}

/// Whether `name` keeps one value in `def`: a parameter never written, or a local with one
/// definition.
fn single_valued(
    prog: &Program<'_>,
    f: &Function<'_>,
    def: &ast::FunctionDefinition,
    name: &str,
) -> bool {
    let defs = definitions(prog, def, name);
    let is_param = f.params.iter().any(|p| p.name == name);
    match defs.as_slice() {
        [] => is_param,
        [Def::Init(Some(_)) | Def::Assign(_)] => !is_param,
        _ => false,
    }
}

/// The march (name, call range) proving that `rd` is the view ray at the point `nor` is the
/// outward unit normal of.
fn view_ray(
    prog: &Program<'_>,
    normals: &[&NormalFunction],
    f: &Function<'_>,
    def: &ast::FunctionDefinition,
    nor: &str,
    rd: &str,
) -> Option<(String, Range<usize>)> {
    if !unit_normal(prog, normals, def, nor) || !single_valued(prog, f, def, rd) {
        return None;
    }
    // `nor = calcNormal(pos)` or `normalize(calcNormal(pos))`, from an outward estimator.
    let nor_defs = definitions(prog, def, nor);
    let [Def::Init(Some(init)) | Def::Assign(init)] = nor_defs.as_slice() else {
        return None;
    };
    let mut call = *init;
    if let E::FunCall(id, args) = &call.content {
        if id.as_ident().is_some_and(|i| i.0.as_str() == "normalize") && args.len() == 1 {
            call = &args[0];
        }
    }
    let E::FunCall(id, args) = &call.content else {
        return None;
    };
    let name = id.as_ident()?.0.as_str();
    let n = normals.iter().find(|n| n.name == name)?;
    let g = &n.geometry;
    if g.up.is_some() || !g.linear || g.lambda() <= 0.0 {
        return None;
    }
    let nf = prog.functions.iter().find(|x| x.name == name)?;
    let at = nf.params.iter().position(|p| p.name == n.position_param)?;
    let point = args.get(at)?;
    for (ro, dir, t) in hit(prog, def, point) {
        if dir != rd {
            continue;
        }
        if let Some(r) = inline_march(prog, def, &n.sdf.callee, &ro, rd, &t) {
            return Some((f.name.clone(), r));
        }
        if !single_valued(prog, f, def, &t) {
            continue;
        }
        // `t` comes from a march along `rd` from `ro`.
        let t_defs = definitions(prog, def, &t);
        let [Def::Init(Some(tinit)) | Def::Assign(tinit)] = t_defs.as_slice() else {
            continue;
        };
        let E::FunCall(mid, margs) = &tinit.content else {
            continue;
        };
        let Some(mname) = mid.as_ident().map(|i| i.0.as_str()) else {
            continue;
        };
        let Some(m) = prog.functions.iter().find(|x| x.name == mname) else {
            continue;
        };
        let Some((o, d)) = stepped_params(m, &n.sdf.callee) else {
            continue;
        };
        let is_var = |e: Option<&&ast::Expr>, name: &str| matches!(e.map(|e| &e.content), Some(E::Variable(v)) if v.0.as_str() == name);
        let margs: Vec<&ast::Expr> = margs.iter().collect();
        if is_var(margs.get(o), &ro) && is_var(margs.get(d), rd) {
            return Some((mname.to_string(), range_of(tinit)));
        }
    }
    None
}

/// The loop of `def` that marches `ro + rd*t` itself: `t` starts at a constant of at least 0
/// and only grows (`t += h`), the function samples `sdf(ro + rd*t)` (never negated), and its
/// loops test for a hit. The range of that sample's argument.
fn inline_march(
    prog: &Program<'_>,
    def: &ast::FunctionDefinition,
    sdf: &str,
    ro: &str,
    rd: &str,
    t: &str,
) -> Option<Range<usize>> {
    let defs = definitions(prog, def, t);
    let mut inits = defs.iter().filter(|d| !matches!(d, Def::Other));
    let (Some(Def::Init(Some(start))), None) = (inits.next(), inits.next()) else {
        return None;
    };
    if float_const(start).is_none_or(|v| v < 0.0) {
        return None;
    }
    // Every other write of `t` is `t += ...`.
    let mut writes = 0;
    let mut grows = 0;
    for_each_expr(def, &mut |e| match &e.content {
        E::Assignment(lhs, op, _) if matches!(&lhs.content, E::Variable(v) if v.0.as_str() == t) => {
            writes += 1;
            if matches!(op.content, ast::AssignmentOpData::Add) {
                grows += 1;
            }
        }
        E::PostInc(x) | E::PostDec(x) | E::Unary(_, x) if matches!(&x.content, E::Variable(v) if v.0.as_str() == t) =>
        {
            writes += 1;
        }
        _ => {}
    });
    let others = defs.iter().filter(|d| matches!(d, Def::Other)).count();
    if grows == 0 || writes != grows || others != grows {
        return None;
    }
    let mut tests = 0;
    for_each_loop_condition(def, &mut |e| hit_tests(e, &mut |_| tests += 1));
    if tests == 0 {
        return None;
    }
    let mut sample = None;
    sdf_samples(def, sdf, &mut |a, readings| {
        if readings
            .iter()
            .any(|(o, d, s)| o == ro && d == rd && s == t)
        {
            sample.get_or_insert_with(|| range_of(a));
        }
    })?;
    sample
}

/// Calls `f` with every argument of a call of `sdf` in `def` that reads as a ray, with its
/// readings. `None` when some call of `sdf` is negated or under `abs` (a march inside the
/// surface, where the normal points the other way relative to the ray).
fn sdf_samples<'a>(
    def: &'a ast::FunctionDefinition,
    sdf: &str,
    f: &mut impl FnMut(&'a ast::Expr, Vec<(String, String, String)>),
) -> Option<()> {
    let is_sdf_call = |e: &ast::Expr| {
        let e = match &e.content {
            E::Dot(x, _) => x,
            _ => e,
        };
        matches!(&e.content, E::FunCall(id, _) if id.as_ident().is_some_and(|i| i.0.as_str() == sdf))
    };
    let mut inside = false;
    for_each_expr(def, &mut |e| match &e.content {
        E::Unary(op, x) if matches!(op.content, ast::UnaryOpData::Minus) && is_sdf_call(x) => {
            inside = true
        }
        E::FunCall(id, args) => {
            let name = id.as_ident().map(|i| i.0.as_str());
            if name == Some("abs") && args.first().is_some_and(&is_sdf_call) {
                inside = true;
            }
            if name == Some(sdf) {
                for a in args {
                    let readings = ray(a);
                    if !readings.is_empty() {
                        f(a, readings);
                    }
                }
            }
        }
        _ => {}
    });
    (!inside).then_some(())
}

/// `(origin, direction)` parameter indices of a march that samples `sdf(origin +
/// direction*s)` with `s` a local, when there is exactly one such pair.
fn stepped_params(m: &Function<'_>, sdf: &str) -> Option<(usize, usize)> {
    let def = m.def?;
    let mut found: Option<(usize, usize)> = None;
    let mut ambiguous = false;
    sdf_samples(def, sdf, &mut |_, readings| {
        let idx = |n: &str| m.params.iter().position(|p| p.name == n);
        for (o, d, s) in readings {
            // The distance is the march's own local, the origin and direction its parameters.
            let (Some(o), Some(d), None) = (idx(&o), idx(&d), idx(&s)) else {
                continue;
            };
            match found {
                Some(p) if p != (o, d) => ambiguous = true,
                _ => found = Some((o, d)),
            }
        }
    })?;
    found.filter(|_| !ambiguous)
}

#[cfg(test)]
mod tests {
    use crate::analysis::analyze;
    use crate::parse::{parse, with_large_stack};
    use crate::source::{compose::compose, SourceFile};

    /// `function: term (march)` for every term read in `path`.
    fn read(path: &str) -> Vec<String> {
        let file = SourceFile::load(std::path::Path::new(path)).expect("fixture loads");
        with_large_stack(move || {
            let unit = parse(compose(&file, None)).expect("parses");
            analyze(&unit)
                .fresnel_terms
                .into_iter()
                .map(|t| format!("{}: {} ({})", t.function, t.term_text, t.march))
                .collect()
        })
    }

    #[test]
    fn view_ray_terms_are_found_through_a_march_call_and_an_inline_march() {
        assert_eq!(
            read("fixtures/check/sn505_fresnel_view_ray.glsl"),
            [
                "reflection: 1.0 - dot(nor, rd) (reflection)",
                "mainImage: 1.0 - dot(nor, rd) (march)",
                "mainImage: 1.0 - dot(rd, nor) (march)",
            ]
        );
    }

    #[test]
    fn right_signs_and_unknown_directions_are_not_read() {
        assert!(read("fixtures/check/sn505_clean.glsl").is_empty());
    }
}
