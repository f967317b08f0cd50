//! Finds the normal functions of a pass by what they compute, not by their names.
//!
//! A normal function returns a `vec3` and evaluates one function (the SDF) at three or more
//! points offset from one of its vector parameters by an epsilon. Each candidate is run through
//! a symbolic interpreter ([`eval`]); the samples and the returned value then give the
//! estimator's geometry ([`geometry`]), which classifies it and which the rules judge.

pub mod ao;
pub mod builtins;
pub mod bump;
pub mod eval;
pub mod fresnel;
pub mod geometry;
pub mod height;
pub mod inline_size;
pub mod normal;
pub mod poly;
pub mod program;
pub mod sampling;
pub mod scene;
pub mod shadow;
pub mod triplanar;
pub mod value;

use std::collections::{BTreeMap, BTreeSet};

pub use normal::{Epsilon, Estimator, LoopBound, NormalFunction, SdfAccess};
pub use program::Program;

use crate::parse::ParsedUnit;
use crate::source::Origin;

/// Fewest samples of one function that make a normal estimator.
const MIN_SAMPLES: usize = 3;

/// The analysis of one pass.
#[derive(Debug)]
pub struct Analysis<'a> {
    pub program: Program<'a>,
    /// Normal functions defined in the user's file, in source order.
    pub normals: Vec<NormalFunction>,
    /// Normal functions defined in the Common tab (`--common`), checked with the pass but
    /// never rewritten by `fix` (the rewrite edits the user's file only).
    pub common_normals: Vec<NormalFunction>,
    pub scene: scene::SceneInfo,
    /// Calls of shadow marches whose start point the analysis can read (SN501).
    pub shadow_calls: Vec<shadow::ShadowCall>,
    /// AO taps stepping along a raw (unnormalized) normal (SN502).
    pub ao_steps: Vec<ao::AoStep>,
    /// Bump-perturbed normals lit without renormalizing (SN503).
    pub bump_uses: Vec<bump::BumpUse>,
    /// Triplanar blends whose `abs(nor)` weights are not divided by their sum (SN504).
    pub triplanar_blends: Vec<triplanar::TriplanarBlend>,
    /// Fresnel terms `1.0 - dot(nor, rd)` with `rd` the view ray (SN505).
    pub fresnel_terms: Vec<fresnel::FresnelTerm>,
    /// A normal and an edge/curvature term sampled separately at one point (SN506).
    pub redundant_sampling: Vec<sampling::RedundantSampling>,
    /// Names defined nowhere in the pass that may be why a normal function was not found.
    pub undefined: Vec<Undefined>,
}

/// What a float parameter of a normal function carries, by how the function and its calls
/// use it ([`Analysis::float_param`]).
#[derive(Debug, Clone, PartialEq)]
pub enum FloatParam {
    /// The ray distance: the epsilon scales with it (`0.001*t`), every call passes it the
    /// distance its point is marched to (`nor(ro + rd*t, t)`), or the body never reads it.
    RayDistance,
    /// Something else that every call passes as this one constant (a step `h` called with
    /// `0.001`).
    Constant(f64),
    /// This constant times the ray distance, at every call (`calcNormal(pos, 0.0002*t)`): the
    /// caller scales the epsilon itself, so the function's own `k*h` is `k*0.0002*t`, and the
    /// parameter is not the ray distance a `k*t` epsilon may be written in.
    ScaledRayDistance(f64),
    /// Something else (a sign `s` called with `inside ? -1.0 : 1.0`).
    Other,
}

impl Analysis<'_> {
    /// What float parameter `index` of `n` carries; `None` when `n` has no such `in float`
    /// parameter. A probe passes the ray distance only to a [`FloatParam::RayDistance`], and
    /// only such a parameter is one a `k*t` epsilon may scale with: passing `t` to anything
    /// else measures another function than the scene calls.
    pub fn float_param(&self, n: &NormalFunction, index: usize) -> Option<FloatParam> {
        use glsl_lang::ast::ExprData as E;
        use poly::Atom;
        let f = self
            .program
            .functions
            .iter()
            .find(|f| f.name == n.name && f.def.is_some())?;
        let param = f.params.get(index).filter(|p| {
            p.ty == value::Ty::Scalar(value::Scalar::Float) && p.mode == program::ParamMode::In
        })?;
        let name = &param.name;
        let atoms = &n.interpretation.atoms;
        let sites: Vec<_> = self
            .program
            .calls
            .get(&n.name)
            .into_iter()
            .flatten()
            .filter(|s| s.args.len() == f.params.len())
            .collect();
        let calls = self.scene.calls.get(&n.name);
        // The distance the point of call `s` is marched to, by the name the caller has it.
        let ray_distance_at = |s: &program::CallSite<'_>| {
            calls
                .into_iter()
                .flatten()
                .find(|c| c.range == s.range)
                .and_then(|c| c.ray_distance.clone())
        };
        let is_variable = |e: &glsl_lang::ast::Expr, name: &str| matches!(&e.content, E::Variable(v) if v.0.as_str() == name);
        // `k*t` or `t*k` with `t` the call's ray distance: `Some(k)`.
        let scale_of_ray_distance = |s: &&program::CallSite<'_>| {
            let E::Binary(op, a, b) = &s.args[index].content else {
                return None;
            };
            if !matches!(op.content, glsl_lang::ast::BinaryOpData::Mult) {
                return None;
            }
            let t = ray_distance_at(s)?;
            let k = |e| eval::constant(&self.program, e).and_then(|v| v.as_const_scalar());
            match (is_variable(a, &t), is_variable(b, &t)) {
                (false, true) => k(a),
                (true, false) => k(b),
                _ => None,
            }
            .filter(|k| k.is_finite() && *k > 0.0)
        };
        let scales: Option<Vec<f64>> = sites.iter().map(scale_of_ray_distance).collect();
        if let Some(k) = scales.filter(|k| !k.is_empty() && k.windows(2).all(|w| w[0] == w[1])) {
            return Some(FloatParam::ScaledRayDistance(k[0]));
        }
        if n.geometry
            .scale
            .any_atom(|a| matches!(atoms.get(a), Atom::Param(p) if p == name))
        {
            return Some(FloatParam::RayDistance);
        }
        let passes_ray_distance = |s: &&program::CallSite<'_>| {
            ray_distance_at(s).is_some_and(|t| is_variable(s.args[index], &t))
        };
        if !sites.is_empty() && sites.iter().all(passes_ray_distance) {
            return Some(FloatParam::RayDistance);
        }
        let values: Option<Vec<f64>> = sites
            .iter()
            .map(|s| eval::constant(&self.program, s.args[index]).and_then(|v| v.as_const_scalar()))
            .collect();
        if let Some(values) = values.filter(|v| !v.is_empty()) {
            return Some(if values.windows(2).all(|w| w[0] == w[1]) {
                FloatParam::Constant(values[0])
            } else {
                FloatParam::Other
            });
        }
        let reads = f.def.is_none_or(|def| {
            let mut found = false;
            for st in &def.statement.statement_list {
                crate::parse::visit::each_expr_in_statement(st, |e| {
                    if let E::Variable(v) = &e.content {
                        found |= v.0.as_str() == name.as_str();
                    }
                });
            }
            found
        });
        Some(if reads {
            FloatParam::Other
        } else {
            FloatParam::RayDistance
        })
    }
}

/// A variable or function the pass uses and does not define (it is in a Common tab the pass
/// was checked without, usually).
#[derive(Debug, Clone, PartialEq)]
pub struct Undefined {
    pub name: String,
    /// The first use, in the composed text.
    pub range: std::ops::Range<usize>,
    /// The function that looks like a normal function and uses it; `None` for a call
    /// anywhere in a pass that has no normal function at all.
    pub function: Option<String>,
}

/// Analyses a parsed pass. Run it on the parser's large-stack thread: the interpreter recurses
/// over expressions.
pub fn analyze(unit: &ParsedUnit) -> Analysis<'_> {
    let program = Program::new(unit);
    let mut normals = Vec::new();
    let mut common_normals = Vec::new();
    let mut undefined = Vec::new();
    for f in &program.functions {
        // The position is a `vec3` parameter, or a point the body builds from a struct it is
        // given (`vec3 p = r.o + t*r.d` in `M(Ray r, float t)`).
        let positioned = f
            .params
            .iter()
            .any(|p| p.ty.is_vec3() || matches!(p.ty, value::Ty::Struct(_)));
        if f.def.is_none() || !f.ret.is_vec3() || !positioned {
            continue;
        }
        let origin = unit.composed.location(f.range.start).origin;
        if origin == Origin::Generated {
            continue;
        }
        let interp = eval::interpret(&program, f);
        let unknown_names = interp.undefined.clone();
        let stopped = interp.bail.is_some();
        let mut found = normal_function(&program, f, interp);
        if found.as_ref().is_none_or(|n| {
            n.estimator == Estimator::Unknown || (n.epsilon.adaptive && n.epsilon.value.is_none())
        }) {
            // An epsilon passed in (`vec3 norm(vec3 p, vec2 d)` called with `vec2(0.001, 0)`,
            // `grad(p, 0.001)`), or a loop start (`N(p, 0)`): when every call site passes the
            // same constant, use it. When the calls pass different constants, the function
            // is analysed once per call and reported with the epsilon of each.
            let sites = call_site_constants(&program, f);
            let distinct = sites.windows(2).any(|w| w[0].1 != w[1].1);
            let mut per_site = Vec::new();
            for (range, bound) in &sites {
                let interp = eval::interpret_with(&program, f, bound);
                match normal_function(&program, f, interp) {
                    Some(n) if n.estimator != Estimator::Unknown => per_site.push((range, n)),
                    _ => break,
                }
                if !distinct {
                    break;
                }
            }
            let complete = per_site.len() == if distinct { sites.len() } else { 1 };
            if !sites.is_empty() && complete {
                let epsilons: Vec<(std::ops::Range<usize>, Epsilon)> = per_site
                    .iter()
                    .map(|(r, n)| ((*r).clone(), n.epsilon.clone()))
                    .collect();
                let mut n = per_site.swap_remove(0).1;
                if distinct {
                    n.call_sites = epsilons;
                }
                found = Some(n);
            }
        }
        match found {
            Some(n) if origin == Origin::Common => common_normals.push(n),
            None if origin == Origin::Common => {}
            Some(n) => normals.push(n),
            // A function that returns a vec3 from a vec3, samples something three times or
            // more (or could not be followed, as a loop from an unknown `ZERO` cannot), and
            // uses a name the pass does not define: probably a normal function whose `ZERO`
            // or SDF lives in a Common tab.
            None if stopped || samples_something(&program, &f.name) => {
                for (name, range) in unknown_names {
                    undefined.push(Undefined {
                        name,
                        range,
                        function: Some(f.name.clone()),
                    });
                }
            }
            None => {}
        }
    }
    if normals.is_empty() && common_normals.is_empty() && undefined.is_empty() {
        undefined = undefined_functions(&program, unit);
    }
    let scene = scene::SceneInfo::new(&program, normals.iter().chain(&common_normals));
    let all: Vec<&NormalFunction> = normals.iter().chain(&common_normals).collect();
    let shadow_calls = shadow::shadow_calls(&program, &all);
    let ao_steps = ao::ao_steps(&program, &all);
    let bump_uses = bump::bump_uses(&program, &all);
    let triplanar_blends = triplanar::triplanar_blends(&program);
    let fresnel_terms = fresnel::fresnel_terms(&program, &all);
    let redundant_sampling = sampling::redundant_sampling(&program, &all);
    Analysis {
        program,
        normals,
        common_normals,
        scene,
        shadow_calls,
        ao_steps,
        bump_uses,
        triplanar_blends,
        fresnel_terms,
        redundant_sampling,
        undefined,
    }
}

/// Whether `caller` calls one function three times or more (a normal function's samples).
fn samples_something(prog: &Program<'_>, caller: &str) -> bool {
    prog.calls
        .values()
        .any(|sites| sites.iter().filter(|s| s.caller == caller).count() >= MIN_SAMPLES)
}

/// Functions called in the user's file that neither the pass nor GLSL defines.
fn undefined_functions(prog: &Program<'_>, unit: &ParsedUnit) -> Vec<Undefined> {
    let mut out: Vec<Undefined> = Vec::new();
    for (name, sites) in &prog.calls {
        if prog.is_user_function(name)
            || prog.structs.contains_key(name)
            || builtins::is_glsl_function(name)
            || crate::glsl::shadertoy::is_function(name)
        {
            continue;
        }
        let first = sites
            .iter()
            .filter(|s| unit.composed.location(s.range.start).origin == Origin::User)
            .min_by_key(|s| s.range.start);
        if let Some(site) = first {
            out.push(Undefined {
                name: name.clone(),
                range: site.range.clone(),
                function: None,
            });
        }
    }
    out.sort_by_key(|u| u.range.start);
    out
}

/// Per call site, the constant each passes for the parameters (other than 3D positions) that
/// every call passes as a constant: `vec2(0.001, 0)` for `norm(p, vec2(0.001, 0))`, `0.001`
/// for `grad(p, 0.001)`. Empty when there is no such parameter.
fn call_site_constants(
    prog: &Program<'_>,
    f: &program::Function<'_>,
) -> Vec<(
    std::ops::Range<usize>,
    std::collections::HashMap<usize, value::Value>,
)> {
    let Some(sites) = prog.calls.get(&f.name) else {
        return Vec::new();
    };
    let sites: Vec<_> = sites
        .iter()
        .filter(|s| s.args.len() == f.params.len())
        .collect();
    let mut out: Vec<_> = sites
        .iter()
        .map(|s| (s.range.clone(), std::collections::HashMap::new()))
        .collect();
    let mut any = false;
    for (i, p) in f.params.iter().enumerate() {
        // Not a `vec3`: that is a position or a normal the caller computes (a test that
        // passes a constant one is not what the function is written for).
        let bindable = matches!(
            p.ty,
            value::Ty::Vector(value::Scalar::Float, 2 | 4)
                | value::Ty::Scalar(value::Scalar::Float | value::Scalar::Int)
        );
        // A later `vec3` may be an epsilon vector (`nor(p, e)` called with
        // `vec3(0.001, 0, 0)`): bound only when every call passes a small axis-aligned
        // constant, which no position or direction argument is.
        let first_vec3 = f.params.iter().position(|q| q.ty.is_vec3());
        let epsilon_vec3 = p.ty.is_vec3() && first_vec3 != Some(i);
        if !(bindable || epsilon_vec3) || p.mode != program::ParamMode::In {
            continue;
        }
        let values: Option<Vec<value::Value>> = sites
            .iter()
            .map(|s| eval::constant(prog, s.args[i]))
            .map(|v| v.filter(|v| !epsilon_vec3 || is_epsilon_vector(v)))
            .collect();
        if let Some(values) = values {
            any = true;
            for ((_, map), v) in out.iter_mut().zip(values) {
                map.insert(i, v);
            }
        }
    }
    if any {
        out
    } else {
        Vec::new()
    }
}

/// A constant `vec3` that reads as an epsilon vector: a zero component, and every other
/// component small (at most 0.1) and non-zero somewhere.
fn is_epsilon_vector(v: &value::Value) -> bool {
    let value::Value::Num { comps, .. } = v else {
        return false;
    };
    let cs: Option<Vec<f64>> = comps.iter().map(|c| c.as_const()).collect();
    cs.is_some_and(|cs| {
        cs.len() == 3
            && cs.contains(&0.0)
            && cs.iter().any(|c| *c != 0.0)
            && cs.iter().all(|c| c.abs() <= 0.1)
    })
}

fn normal_function(
    prog: &Program<'_>,
    f: &program::Function<'_>,
    mut interp: eval::Interpretation,
) -> Option<NormalFunction> {
    // Judge the estimate inside a guard, a sign or a normalizing helper (see
    // `Interpretation::estimate`).
    interp.result = interp.estimate();
    // The SDF is the function sampled most often around one parameter.
    let mut by_callee: BTreeMap<(&str, usize), Vec<usize>> = BTreeMap::new();
    for (i, s) in interp.samples.iter().enumerate() {
        by_callee
            .entry((s.callee.as_str(), s.position_param))
            .or_default()
            .push(i);
    }
    let ((callee, param), indices) = by_callee
        .into_iter()
        .max_by_key(|(_, v)| v.len())
        .filter(|(_, v)| v.len() >= MIN_SAMPLES)?;
    let callee = callee.to_string();
    let total = indices.len();
    let sdf_samples = indices.clone();
    // The estimator is what the function returns: samples that never reach the result (an
    // edge or curvature estimate at another epsilon, a centre sample for a Laplacian kept in
    // a global) are counted but not judged as part of the normal.
    let (samples, extra_samples) = match returned_samples(&interp) {
        Some(used) => {
            let (inside, outside): (Vec<usize>, Vec<usize>) =
                indices.iter().partition(|i| used.contains(i));
            if inside.len() >= MIN_SAMPLES {
                (inside, outside)
            } else {
                (indices, Vec::new())
            }
        }
        None => (indices, Vec::new()),
    };

    // Samples all at the point itself are the parts of an SDF (`min(sdA(p), sdB(p))` in a
    // `vec3 map` that returns `(d, id)`), not an estimator.
    if samples
        .iter()
        .all(|&i| interp.samples[i].offset.iter().all(|c| c.is_zero()))
    {
        return None;
    }
    let bailed = interp.bail.is_some();
    // A normal returns the gradient the samples estimate, and nothing else: a value that
    // depends on them otherwise (a colour lit with it, the nearest of three primitives, a
    // supersampled average) or that adds the position or another vector to them (a bump that
    // perturbs the caller's normal, a point) is some other function, which the rules about
    // estimators would misjudge.
    let single_vector = f.params.iter().filter(|p| p.ty.is_vec3()).count() == 1;
    if !bailed && result_shape(&interp, &sdf_samples, param, single_vector) != Shape::Estimate {
        return None;
    }
    let mut geometry = geometry::analyse(&interp, &samples, interp.result.as_ref());
    // An estimate reordered as a whole before it is normalized is judged in the frame it was
    // estimated in, where that one is consistent and the written one is not (a heightfield
    // made z-up with `.xzy`; dr2's `vec3(h - vec2(hx, hz), e).xzy` is consistent as written).
    if !geometry.is_consistent() {
        if let Some(before) = interp
            .result
            .as_ref()
            .and_then(|v| interp.before_reframing(v))
        {
            let g = geometry::analyse(&interp, &samples, Some(&before));
            if g.is_consistent() {
                interp.result = Some(before);
                geometry = g;
            }
        }
    }
    if !bailed && !estimates_a_gradient(&geometry) {
        return None;
    }
    let loop_index = interp.samples[samples[0]].loop_index;
    let from_loop = loop_index.is_some()
        && samples
            .iter()
            .all(|&i| interp.samples[i].loop_index == loop_index);
    // Extra samples are an edge term when their value can leave the function: through a
    // global (`edge = ...`) or an `out` parameter. A centre sample read only by a guard is not.
    let leaves = interp.writes_globals || f.params.iter().any(|p| p.mode != program::ParamMode::In);
    let edge_term = !extra_samples.is_empty() && leaves;
    let estimator = normal::estimator_of(&geometry, from_loop, bailed, edge_term);
    // Around a point the body computes (see `eval::Interp::local_position`), only a form the
    // tool knows is a normal: a march from a ray's origin (`P += D * d` in `sampleRay(Ray
    // ray)`) samples around a local too.
    if param >= f.params.len() && estimator == Estimator::Unknown {
        return None;
    }
    let epsilon = normal::epsilon_of(&geometry, &interp);
    let normalize_count = interp.result.as_ref().map_or(0, |v| v.normalized());

    let first = &interp.samples[samples[0]];
    let sdf = SdfAccess {
        callee,
        accessor: first.accessor.clone(),
        extra_args: first.extra_args(prog),
        position_arg: first.arg_index,
        wrapped: samples.iter().any(|&i| interp.samples[i].wrapper.is_some()),
    };

    let (loop_bound, loop_range, loop_init) = match (from_loop, loop_index) {
        (true, Some(li)) => {
            let rec = &interp.loops[li];
            let init = rec
                .init_range
                .clone()
                .map(|r| (prog.text(r.clone()).trim().to_string(), r));
            let bound = init.as_ref().map(|(text, _)| loop_bound_of(prog, text));
            (bound, Some(rec.range.clone()), init)
        }
        _ => (None, None, None),
    };

    let offsets = geometry
        .taps
        .iter()
        .map(|t| {
            let r = geometry.radius.unwrap_or(1.0).max(f64::MIN_POSITIVE);
            [t.k[0] / r, t.k[1] / r, t.k[2] / r].map(|x| normal::round_sig(x, 6))
        })
        .collect();
    let rounding = epsilon.value.is_some_and(|v| {
        (normal::ROUNDING_EPSILON..=normal::LARGE_EPSILON).contains(&normal::round_sig(v, 3))
    });
    Some(NormalFunction {
        name: f.name.clone(),
        range: f.range.clone(),
        name_range: f.name_range.clone(),
        estimator,
        samples: total,
        sdf,
        offsets,
        epsilon,
        normalized: normalize_count > 0,
        normalize_count,
        loop_bound,
        rounding,
        position_param: interp.params[param].clone(),
        position_local: param >= f.params.len(),
        geometry,
        bail: interp.bail.as_ref().map(|b| b.reason.clone()),
        interpretation: interp,
        sample_indices: samples,
        extra_samples,
        call_sites: Vec::new(),
        loop_range,
        loop_init,
    })
}

/// The samples the returned value is built from, when it is a polynomial in them; `None` when
/// some sample reaches it through a step the interpreter does not model (then every sample
/// may count).
fn returned_samples(interp: &eval::Interpretation) -> Option<BTreeSet<usize>> {
    let value::Value::Num { comps, .. } = interp.result.as_ref()? else {
        return None;
    };
    let mut used = BTreeSet::new();
    for comp in comps {
        for a in comp.atoms() {
            match interp.atoms.get(a) {
                poly::Atom::Sample(i) => {
                    used.insert(*i);
                }
                _ if interp.atoms.uses_samples(a) => return None,
                _ => {}
            }
        }
    }
    Some(used)
}

/// What a candidate returns, as a function of its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    /// A (normalized) sum of the SDF's samples with weights made of constants, epsilons and
    /// scalar parameters, plus terms of the same (a heightfield's `eps`, a centre sample passed
    /// in): an estimate of the gradient.
    Estimate,
    /// Something the samples feed in a way the interpreter does not keep linear.
    NotLinear,
    /// The samples plus, or weighted by, another vector parameter (a perturbed normal,
    /// `normalize(n + k*grad)`), or weighted by the position.
    Perturbs,
}

/// `position` is the parameter the SDF is sampled around; `single_vector`, that it is the
/// only `vec3` parameter (so a term of the position the interpreter keeps opaque, `rand(p.yz)`,
/// is of that one). Detail added to the estimate (`+ fbm(p)*0.1`, `p*1e-5` against a zero
/// length) leaves it an estimate, judged on its SDF samples.
fn result_shape(
    interp: &eval::Interpretation,
    sdf_samples: &[usize],
    position: usize,
    single_vector: bool,
) -> Shape {
    let Some(value::Value::Num { comps, .. }) = interp.result.as_ref() else {
        return Shape::NotLinear;
    };
    let atoms = &interp.atoms;
    let mut shape = Shape::Estimate;
    for comp in comps {
        // Terms of the SDF's samples themselves, which a correction needs beside it.
        let direct = comp.terms().iter().any(|(mono, _)| {
            mono.0.iter().any(|(a, e)| {
                *e == 1 && matches!(atoms.get(*a), poly::Atom::Sample(i) if sdf_samples.contains(i))
            })
        });
        for (mono, _) in comp.terms() {
            let with_samples: Vec<&(poly::AtomId, i32)> = mono
                .0
                .iter()
                .filter(|(a, _)| atoms.uses_samples(*a))
                .collect();
            let positional = mono
                .0
                .iter()
                .any(|(a, _)| !atoms.uses_samples(*a) && atoms.uses_position(*a));
            // A term of another vector parameter (the normal a bump is given).
            let other_vector = mono.0.iter().any(|(a, _)| match atoms.get(*a) {
                poly::Atom::Position { param, .. } => *param != position,
                poly::Atom::Opaque {
                    uses_position: true,
                    uses_samples: false,
                    ..
                } => !single_vector,
                _ => false,
            });
            // A correction along another vector by an amount the samples decide
            // (`grad - max(0.0, dot(grad, rd)) * rd`, which turns a normal that faces away
            // from the camera): the estimate beside it is still the normal's.
            let correction = other_vector
                && direct
                && !with_samples.is_empty()
                && with_samples
                    .iter()
                    .all(|(a, _)| !matches!(atoms.get(*a), poly::Atom::Sample(_)));
            match with_samples.as_slice() {
                _ if correction => {}
                [] if other_vector => shape = Shape::Perturbs,
                [] => {}
                [(a, 1)] => match atoms.get(*a) {
                    poly::Atom::Sample(i) if sdf_samples.contains(i) && !positional => {}
                    // Weighted by the position: not a gradient estimate.
                    poly::Atom::Sample(i) if sdf_samples.contains(i) => shape = Shape::Perturbs,
                    // Another function's samples added as detail (`fbm(p + e)`), or the
                    // samples a bump takes around the normal it is given.
                    poly::Atom::Sample(i) => {
                        if interp.samples[*i].position_param != position {
                            shape = Shape::Perturbs
                        }
                    }
                    _ => return Shape::NotLinear,
                },
                _ => return Shape::NotLinear,
            }
        }
    }
    shape
}

/// Whether the samples can estimate a gradient at all. A normal estimator differences
/// samples taken at different points: samples along one line that are never subtracted
/// (`vec3(hash(p), hash(p + 1.5), hash(p + 2.5))`) are a vector helper, and so is any linear
/// result that never subtracts one sample from another (`fbm3`, a colour function), except
/// the forward difference that skips the centre sample: a normal with a known bias.
fn estimates_a_gradient(g: &geometry::Geometry) -> bool {
    if g.taps.is_empty() {
        // Offsets that are not one epsilon times constant vectors: nothing to judge.
        return true;
    }
    if g.is_curl() || g.is_planar_gradient() {
        return false;
    }
    match g.offset_rank() {
        // Every sample at one and the same (non-zero: see the caller) offset: no helper does
        // that on purpose, a normal whose epsilon vector is `vec2(1, 1)` does.
        0 => true,
        // Differences along one line are a broken normal (`vec3 e = vec3(0.001)` puts every
        // sample on the diagonal), which the rules must still see.
        1 => g.linear && g.differences(),
        _ => !g.linear || g.differences() || g.skips_centre() || g.centre_param.is_some(),
    }
}

/// Classifies a loop variable's initial value as written: a macro, the `ZERO` idiom in place
/// or a constant, as [`crate::glsl::zero`] reads them.
fn loop_bound_of(prog: &Program<'_>, text: &str) -> LoopBound {
    let toks = crate::source::lex::tokenize(text);
    let texts: Vec<&str> = toks.iter().map(|t| t.text(text)).collect();
    if let [name] = texts.as_slice() {
        if prog.unit.macro_named(name).is_some() {
            return LoopBound::ZeroMacro;
        }
        if let Some(g) = prog.globals.get(*name) {
            if g.kind == program::GlobalKind::Const {
                return LoopBound::Literal;
            }
        }
    }
    let zero = crate::glsl::zero::evaluate(&texts);
    let constant = crate::glsl::zero::evaluate_integer(&texts)
        .is_some_and(|v| v.is_constant() && v.value.is_some_and(|v| v >= 0.0));
    if zero.is_runtime_zero() {
        LoopBound::InlineMin
    } else if constant {
        LoopBound::Literal
    } else {
        LoopBound::Runtime
    }
}

#[cfg(test)]
mod tests;
