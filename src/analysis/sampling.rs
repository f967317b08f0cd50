//! A normal and an edge or curvature term sampled separately at one point: `calcNormal(pos)`
//! (central differences, six samples) and `curvature(pos)` (the same six axis samples plus
//! the centre, combined into a Laplacian) in the same function, 13 SDF calls where one
//! function returning both needs 7.
//!
//! A tetrahedron normal (four samples) beside such a term is the same waste: the term's six
//! axis samples give a central normal as well, so one function needs 7 where the two take 11.
//!
//! Recorded only when it is certain that the samples are shared: the normal function is a
//! plain central difference or tetrahedron (no edge term of its own); the other function
//! returns a `float`
//! built from samples of the same SDF (same callee, same extra arguments) at exactly the six
//! axis offsets `±e` of the normal's epsilon, with at most one centre sample, and nothing else
//! of that SDF; both are called in one function with the same variable as the point, a
//! variable that holds one value there, not on the two sides of an `if`/`else`, in a `return`
//! or in a `switch`.

use std::ops::Range;

use super::eval;
use super::geometry;
use super::normal::{self, Estimator, NormalFunction};
use super::poly::Atom;
use super::program::{range_of, Function, Program};
use super::shadow::{definitions, walk_statements, Def};
use super::value::Value;
use glsl_lang::ast::ExprData as E;

/// One pair of functions sampling the same SDF at the same point.
#[derive(Debug, Clone, PartialEq)]
pub struct RedundantSampling {
    pub caller: String,
    /// The normal function and its sample count.
    pub normal: String,
    pub normal_samples: usize,
    pub normal_call: Range<usize>,
    /// The edge / curvature function and its sample count.
    pub term: String,
    pub term_samples: usize,
    pub term_call: Range<usize>,
    /// What one function computing both needs: the six axis samples, plus the centre when the
    /// term reads it.
    pub shared_samples: usize,
    pub sdf: String,
    /// The point both are called at.
    pub point: String,
    /// The normal is a tetrahedron: one function would take a central normal from the term's
    /// axis samples (at the term's step).
    pub from_tetrahedron: bool,
}

/// A float function sampling the SDF on a central stencil: samples, centre included, and
/// which parameter is the point.
struct Stencil {
    samples: usize,
    centre: bool,
    position_param: usize,
}

pub fn redundant_sampling(
    prog: &Program<'_>,
    normals: &[&NormalFunction],
) -> Vec<RedundantSampling> {
    let mut out = Vec::new();
    for n in normals {
        let tetrahedron = matches!(
            n.estimator,
            Estimator::Tetrahedron | Estimator::TetrahedronLoop
        ) && n.samples == 4;
        let central = n.estimator == Estimator::Central && n.samples == 6;
        if !(central || tetrahedron) || !n.extra_samples.is_empty() {
            continue;
        }
        // A central normal shares the term's samples only at its own step; a tetrahedron
        // shares none, and the combined function takes the term's step.
        let eps = match n.epsilon.value.filter(|_| !n.epsilon.adaptive) {
            Some(e) => (!tetrahedron).then_some(e),
            None if tetrahedron => None,
            None => continue,
        };
        let Some(nf) = prog.functions.iter().find(|f| f.name == n.name) else {
            continue;
        };
        let Some(n_at) = nf.params.iter().position(|p| p.name == n.position_param) else {
            continue;
        };
        for f in &prog.functions {
            if f.name == n.name || f.def.is_none() || !is_float(f) {
                continue;
            }
            let Some(st) = stencil(prog, f, n, eps) else {
                continue;
            };
            for ncall in prog.calls.get(&n.name).into_iter().flatten() {
                let Some(point) = point_var(ncall.args.get(n_at).copied()) else {
                    continue;
                };
                let Some(caller) = prog.functions.iter().find(|c| c.name == ncall.caller) else {
                    continue;
                };
                let Some(cdef) = caller.def else { continue };
                if !holds_one_value(prog, caller, cdef, &point) {
                    continue;
                }
                let same_point = prog.calls.get(&f.name).into_iter().flatten().find(|c| {
                    c.caller == ncall.caller
                        && point_var(c.args.get(st.position_param).copied()).as_deref()
                            == Some(point.as_str())
                });
                let Some(tcall) = same_point else { continue };
                if exclusive(cdef, &ncall.range, &tcall.range) {
                    continue;
                }
                if out
                    .iter()
                    .any(|o: &RedundantSampling| o.term_call == tcall.range)
                {
                    continue;
                }
                out.push(RedundantSampling {
                    caller: caller.name.clone(),
                    normal: n.name.clone(),
                    normal_samples: n.samples,
                    normal_call: ncall.range.clone(),
                    term: f.name.clone(),
                    term_samples: st.samples,
                    term_call: tcall.range.clone(),
                    shared_samples: 6 + usize::from(st.centre),
                    sdf: n.sdf.callee.clone(),
                    point,
                    from_tetrahedron: tetrahedron,
                });
            }
        }
    }
    out.sort_by_key(|r| r.term_call.start);
    out
}

/// Whether the two calls may not both run: on the two sides of an `if`/`else`, either in a
/// `return` (the function hands out one of them), or anywhere in one `switch` (its cases are
/// not followed).
fn exclusive(def: &glsl_lang::ast::FunctionDefinition, a: &Range<usize>, b: &Range<usize>) -> bool {
    use glsl_lang::ast::{SelectionRestStatementData as R, StatementData as S};
    let within = |r: &Range<usize>, x: &Range<usize>| r.start <= x.start && x.end <= r.end;
    let mut apart = false;
    walk_statements(
        &def.statement.statement_list,
        &mut |st| match &st.content {
            S::Selection(sel) => {
                if let R::Else(then, other) = &sel.rest.content {
                    let (t, o) = (range_of(then.as_ref()), range_of(other.as_ref()));
                    if (within(&t, a) && within(&o, b)) || (within(&t, b) && within(&o, a)) {
                        apart = true;
                    }
                }
            }
            // `if (debug) return calcNormal(p); return vec3(curvature(p));`: one of them.
            S::Jump(j) if matches!(j.content, glsl_lang::ast::JumpStatementData::Return(_)) => {
                let r = range_of(st);
                if within(&r, a) || within(&r, b) {
                    apart = true;
                }
            }
            S::Switch(_) => {
                let r = range_of(st);
                if within(&r, a) && within(&r, b) {
                    apart = true;
                }
            }
            _ => {}
        },
        &mut |_| {},
    );
    apart
}

fn is_float(f: &Function<'_>) -> bool {
    matches!(f.ret, super::value::Ty::Scalar(super::value::Scalar::Float))
}

fn point_var(e: Option<&glsl_lang::ast::Expr>) -> Option<String> {
    match &e?.content {
        E::Variable(v) => Some(v.0.to_string()),
        _ => None,
    }
}

fn holds_one_value(
    prog: &Program<'_>,
    f: &Function<'_>,
    def: &glsl_lang::ast::FunctionDefinition,
    name: &str,
) -> bool {
    let is_param = f.params.iter().any(|p| p.name == name);
    match definitions(prog, def, name).as_slice() {
        [] => is_param,
        [Def::Init(Some(_)) | Def::Assign(_)] => !is_param,
        _ => false,
    }
}

/// `f` samples `n`'s SDF only on the six axis offsets of `eps` (any one constant step when
/// `None`), and at most once at the point itself, and returns a float built from those samples.
fn stencil(
    prog: &Program<'_>,
    f: &Function<'_>,
    n: &NormalFunction,
    eps: Option<f64>,
) -> Option<Stencil> {
    let interp = eval::interpret(prog, f);
    if interp.bail.is_some() || interp.samples.is_empty() {
        return None;
    }
    let first = &interp.samples[0];
    let param = first.position_param;
    let same_sdf = interp.samples.iter().all(|s| {
        s.callee == n.sdf.callee
            && s.position_param == param
            && s.accessor == n.sdf.accessor
            && s.arg_index == n.sdf.position_arg
            && s.extra_args(prog) == n.sdf.extra_args
    });
    if !same_sdf || !f.params.get(param)?.ty.is_vec3() {
        return None;
    }
    let all: Vec<usize> = (0..interp.samples.len()).collect();
    let g = geometry::analyse(&interp, &all, None);
    let centres = g.taps.iter().filter(|t| t.is_centre()).count();
    if g.taps.len() != all.len() || centres > 1 || g.taps.len() - centres != 6 {
        return None;
    }
    let mut axes: Vec<(usize, i8)> = g.taps.iter().filter_map(|t| t.axis()).collect();
    axes.sort();
    axes.dedup();
    if axes.len() != 6 || g.radius.is_none() {
        return None;
    }
    let e = normal::epsilon_of(&g, &interp);
    let differs = |v: f64| eps.is_some_and(|eps| (v - eps).abs() > 1e-9 * eps.abs().max(1e-12));
    if e.adaptive || e.value.is_none_or(differs) {
        return None;
    }
    // The value returned reads the samples (an edge or curvature term, not a side effect).
    let Some(Value::Num { comps, .. }) = &interp.result else {
        return None;
    };
    if comps.len() != 1
        || !comps[0]
            .atoms()
            .any(|a| matches!(interp.atoms.get(a), Atom::Sample(_)) || interp.atoms.uses_samples(a))
    {
        return None;
    }
    Some(Stencil {
        samples: all.len(),
        centre: centres == 1,
        position_param: param,
    })
}

#[cfg(test)]
mod tests {
    use crate::analysis::analyze;
    use crate::parse::{parse, with_large_stack};
    use crate::source::{compose::compose, SourceFile};

    fn read(path: &str) -> Vec<String> {
        let file = SourceFile::load(std::path::Path::new(path)).expect("fixture loads");
        with_large_stack(move || {
            let unit = parse(compose(&file, None)).expect("parses");
            analyze(&unit)
                .redundant_sampling
                .into_iter()
                .map(|r| {
                    format!(
                        "{}: {} {} + {} {} at {} -> {}",
                        r.caller,
                        r.normal,
                        r.normal_samples,
                        r.term,
                        r.term_samples,
                        r.point,
                        r.shared_samples
                    )
                })
                .collect()
        })
    }

    #[test]
    fn a_laplacian_beside_a_central_normal_is_read_with_its_counts() {
        assert_eq!(
            read("fixtures/check/sn506_redundant_sampling.glsl"),
            ["mainImage: calcNormal 6 + curvature 7 at pos -> 7"]
        );
    }

    #[test]
    fn a_laplacian_beside_a_tetrahedron_normal_is_read_with_its_counts() {
        assert_eq!(
            read("fixtures/check/sn506_tetrahedron_edge.glsl"),
            ["mainImage: calcNormal 4 + edgeTerm 7 at pos -> 7"]
        );
    }

    #[test]
    fn other_steps_points_and_fields_are_not_pairs() {
        assert!(read("fixtures/check/sn506_clean.glsl").is_empty());
        // The normal that already computes its edge term from its own samples.
        assert!(read("fixtures/scenes/laplacian_fractal.glsl").is_empty());
    }
}
