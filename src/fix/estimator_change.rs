//! `fix --estimator NAME [--epsilon EPS]`: puts another estimator in place of a normal
//! function's body, in the user's terms.
//!
//! Unlike the rule fixes this changes the image on purpose (another estimator rounds and
//! truncates differently), so it is never applied on its own: only the explicit request runs
//! it, and every edit it makes is marked unsafe. The declaration stays byte for byte (name,
//! parameters as written); the body is the one generator's ([`super::estimator`]) with the SDF
//! call the function makes (callee, accessor, extra arguments), normalized where the user's
//! is, and a loop started at the file's `ZERO` macro (defined when there is none). The step is
//! the `--epsilon` asked for, or else the user's own epsilon kept: the same sample distance,
//! written over the function's parameters (`0.001*t`) or as the constant it is.
//!
//! As with the other fixes, nothing is returned unproved: the rewritten file is parsed and
//! analysed again, and each rewritten function must be the requested form at the requested
//! sample distance, reading the same SDF. What `check` reports on it is returned beside it.

use std::collections::BTreeSet;

use serde::Serialize;

use super::estimator::{self, code_step, distance_per_step, PasteTarget, Step};
use super::{apply, parse_failure, Edit, FixError, FixOutcome, Skipped};
use crate::analysis::poly::Poly;
use crate::analysis::program::{range_of, ParamMode};
use crate::analysis::value::{Scalar, Ty};
use crate::analysis::{self, Analysis, Estimator, NormalFunction};
use crate::diagnostic::Applicability;
use crate::parse;
use crate::rewrite::verify::same_wrapper;
use crate::rewrite::{syntax, tetra_loop, user_spelling, zero};
use crate::rules::RuleSettings;
use crate::source::{compose::compose, Origin, SourceFile};

/// The code an estimator change is reported under (it fixes no rule's finding).
pub const CODE: &str = "estimator";

/// The forms `fix --estimator` writes, by the names `measure` reports them under.
pub const FORMS: [Estimator; 5] = [
    Estimator::Forward,
    Estimator::ReverseForward,
    Estimator::Central,
    Estimator::Tetrahedron,
    Estimator::TetrahedronLoop,
];

/// Reads an estimator name as `measure` prints it (`tetrahedron_loop`; `-` for `_` also).
pub fn parse_estimator(s: &str) -> Result<Estimator, String> {
    let key = s.trim().to_ascii_lowercase().replace(['-', ' '], "_");
    let names = || {
        FORMS
            .iter()
            .map(|e| e.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match Estimator::parse(&key) {
        Some(e) if FORMS.contains(&e) => Ok(e),
        Some(Estimator::CentralEdge) => Err(format!(
            "`{s}` is measured but not written by fix: it computes an edge value beside the normal that nothing in the shader reads (use central); one of: {}",
            names()
        )),
        _ => Err(format!("unknown estimator `{s}`; one of: {}", names())),
    }
}

/// The step asked for with `--epsilon`.
#[derive(Debug, Clone, PartialEq)]
pub enum EpsilonRequest {
    /// `0.001`: a constant sample distance.
    Fixed(f64),
    /// `0.001*t`: `k` times a float parameter of the function (the ray distance).
    Adaptive { k: f64, param: String },
}

impl EpsilonRequest {
    /// `1e-3`, or `1e-3*t` / `t*1e-3` for an epsilon that scales with the parameter `t`.
    pub fn parse(s: &str) -> Result<EpsilonRequest, String> {
        let number = |x: &str| -> Result<f64, String> {
            let v: f64 = x.trim().parse().map_err(|_| {
                format!("`{s}` is not a number or NUMBER*PARAMETER (`1e-3`, `1e-3*t`)")
            })?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(format!("`{s}`: the epsilon must be a positive number"))
            }
        };
        let Some((a, b)) = s.split_once('*') else {
            return number(s).map(EpsilonRequest::Fixed);
        };
        let is_name = |x: &str| {
            let x = x.trim();
            x.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
                && x.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        };
        let (k, param) = if is_name(b) {
            (number(a)?, b.trim())
        } else if is_name(a) {
            (number(b)?, a.trim())
        } else {
            return Err(format!(
                "`{s}`: an adaptive epsilon is NUMBER*PARAMETER (`1e-3*t`)"
            ));
        };
        Ok(EpsilonRequest::Adaptive {
            k,
            param: param.to_string(),
        })
    }
}

/// What `fix --estimator` is asked to do.
#[derive(Debug, Clone)]
pub struct EstimatorRequest {
    pub estimator: Estimator,
    /// `None` keeps each function's own epsilon.
    pub epsilon: Option<EpsilonRequest>,
    /// Only this normal function (default: every normal function of the file).
    pub function: Option<String>,
}

/// One function rewritten.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorChange {
    pub function: String,
    pub from: Estimator,
    pub to: Estimator,
    /// The step `h` as written in the new body (`0.0005`, `0.001*t`).
    pub epsilon: String,
    /// `true` when it is the function's own epsilon (no `--epsilon`).
    pub epsilon_kept: bool,
}

/// The result of an estimator change of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorOutcome {
    pub fix: FixOutcome,
    pub changes: Vec<EstimatorChange>,
    /// What `check` reports on the rewritten functions (`SN101 ...`): empty unless an
    /// `--epsilon` check flags was asked for.
    pub findings: Vec<String>,
}

/// Rewrites the normal functions of `file` (or the one `request.function` names) to
/// `request.estimator`. A function that cannot be rewritten is skipped with the reason; a
/// name that is not a normal function of the file is an error.
pub fn change_estimator(
    file: &SourceFile,
    common: Option<&SourceFile>,
    request: &EstimatorRequest,
    rules: &RuleSettings,
) -> Result<EstimatorOutcome, FixError> {
    let (file, common, request, rules) = (
        file.clone(),
        common.cloned(),
        request.clone(),
        rules.clone(),
    );
    parse::with_large_stack(move || on_this_thread(&file, common.as_ref(), &request, &rules))
}

/// A planned rewrite of one function, with what its proof checks.
struct Planned {
    edit: Edit,
    change: EstimatorChange,
    /// The sample distance the rewrite must have.
    distance: Named,
    normalizes: bool,
    /// The function returns the gradient itself, unnormalized.
    unit_gradient: bool,
    callee: String,
    /// Start of the function in the user's file (where a `#define ZERO` may go).
    anchor: usize,
}

fn on_this_thread(
    file: &SourceFile,
    common: Option<&SourceFile>,
    request: &EstimatorRequest,
    rules: &RuleSettings,
) -> Result<EstimatorOutcome, FixError> {
    let composed = compose(file, common);
    let unit = parse::parse(composed.clone()).map_err(|f| parse_failure(file, &composed, f))?;
    let analysis = analysis::analyze(&unit);
    let in_file = |n: &&NormalFunction| {
        composed.location(n.range.start).origin == Origin::User
            && request.function.as_ref().is_none_or(|f| &n.name == f)
    };
    let chosen: Vec<&NormalFunction> = analysis.normals.iter().filter(in_file).collect();
    if let Some(out) = with_ray_distance(&analysis, file, common, request, rules, &chosen)? {
        return Ok(out);
    }
    if let (Some(name), true) = (&request.function, chosen.is_empty()) {
        let found: Vec<&str> = analysis.normals.iter().map(|n| n.name.as_str()).collect();
        return Err(FixError::Rewrite {
            message: format!(
                "no normal function named `{name}` in this file (found: {})",
                if found.is_empty() {
                    "none".into()
                } else {
                    found.join(", ")
                }
            ),
        });
    }
    let zero = if request.estimator == Estimator::TetrahedronLoop {
        let first = chosen.iter().map(|n| n.range.start).min().unwrap_or(0);
        Some(zero::choose(&analysis, first))
    } else {
        None
    };
    let mut planned = Vec::new();
    let mut skipped = Vec::new();
    for n in &chosen {
        let skip = |reason: String| Skipped {
            code: CODE,
            function: n.name.clone(),
            reason,
        };
        let zero_name = match &zero {
            None => String::new(),
            Some(Err(why)) => {
                skipped.push(skip(why.clone()));
                continue;
            }
            Some(Ok(z)) if z.constant => {
                skipped.push(skip(format!(
                    "the loop would start at `{}`, a constant `#define {} 0` the compiler unrolls; run `sdf-normals fix` first (its SN203 fix makes it `min(iFrame,0)`)",
                    z.name, z.name
                )));
                continue;
            }
            Some(Ok(z)) => z.name.clone(),
        };
        let p = plan(&analysis, file, n, request, &zero_name).and_then(|p| {
            let insert = zero.as_ref().and_then(|z| z.as_ref().ok());
            prove(&analysis, file, common, &[&p], insert, rules).map(|_| p)
        });
        match p {
            Ok(p) => planned.push(p),
            Err(reason) => skipped.push(skip(reason)),
        }
    }
    if planned.is_empty() {
        return Ok(EstimatorOutcome {
            fix: FixOutcome {
                text: file.text().to_string(),
                edits: Vec::new(),
                skipped,
            },
            changes: Vec::new(),
            findings: Vec::new(),
        });
    }
    let refs: Vec<&Planned> = planned.iter().collect();
    let insert = zero.as_ref().and_then(|z| z.as_ref().ok());
    let (edits, text, findings) = prove(&analysis, file, common, &refs, insert, rules)
        .map_err(|message| FixError::Rewrite { message })?;
    Ok(EstimatorOutcome {
        fix: FixOutcome {
            text,
            edits,
            skipped,
        },
        changes: planned.into_iter().map(|p| p.change).collect(),
        findings,
    })
}

/// `--epsilon 'k*t'` for the one function chosen where `t` is not its parameter but the ray
/// distance every caller has (what SN103 reports): the function is passed it first
/// ([`ray_distance`](super::ray_distance)), the change is made on that text, and its edits are
/// returned as edits of the user's file, the parameter and the calls among them. `None` where
/// this does not apply (the usual path then explains why `t` is refused).
fn with_ray_distance(
    analysis: &Analysis<'_>,
    file: &SourceFile,
    common: Option<&SourceFile>,
    request: &EstimatorRequest,
    rules: &RuleSettings,
    chosen: &[&NormalFunction],
) -> Result<Option<EstimatorOutcome>, FixError> {
    let (Some(EpsilonRequest::Adaptive { param, .. }), [n]) = (&request.epsilon, chosen) else {
        return Ok(None);
    };
    let has_param = analysis
        .program
        .functions
        .iter()
        .any(|f| f.name == n.name && f.params.iter().any(|p| &p.name == param));
    if has_param {
        return Ok(None);
    }
    let Ok(t) = super::ray_distance::plan(analysis, file, n) else {
        return Ok(None);
    };
    if &t.param != param {
        return Ok(None);
    }
    let threaded = SourceFile::new(file.name(), t.apply(file.text()));
    let request = EstimatorRequest {
        function: Some(n.name.clone()),
        ..request.clone()
    };
    let mut out = on_this_thread(&threaded, common, &request, rules)?;
    if out.changes.is_empty() {
        // Nothing was rewritten: the user's file stays as it is, with the reasons.
        out.fix.text = file.text().to_string();
        return Ok(Some(out));
    }
    let mut edits: Vec<Edit> = out
        .fix
        .edits
        .drain(..)
        .map(|mut e| {
            e.range = t.to_original(e.range.start)..t.to_original(e.range.end);
            e
        })
        .collect();
    // The new parameter joins the body's edit (one edit per rewritten function, as `fix`
    // counts them); the calls' new argument is, like the `#define ZERO` line, an insertion
    // that belongs to no one function's rewrite.
    for (at, s) in &t.insertions {
        if *at == t.param_at {
            let body = edits
                .iter_mut()
                .find(|e| e.function == n.name && e.range.start >= *at)
                .ok_or_else(|| FixError::Rewrite {
                    message: format!("the rewrite of `{}` was not found", n.name),
                })?;
            body.replacement = format!(
                "{s}{}{}",
                &file.text()[*at..body.range.start],
                body.replacement
            );
            body.range.start = *at;
        } else {
            edits.push(Edit {
                code: CODE,
                function: String::new(),
                range: *at..*at,
                replacement: s.clone(),
                applicability: Applicability::Unsafe,
            });
        }
    }
    edits.sort_by_key(|e| (e.range.start, e.range.end));
    out.fix.edits = edits;
    Ok(Some(out))
}

/// The sample distance of `n`: its offsets' common factor times their distance in it.
fn distance(n: &NormalFunction) -> Poly {
    let g = &n.geometry;
    g.scale.scale(g.sample_radius())
}

/// An object-like macro or a `const float` global defined before `before` (composed text) as
/// a literal that reads as the same `f32` as `value`.
fn named_constant(analysis: &Analysis<'_>, value: f64, before: usize) -> Option<String> {
    let same = |text: &str| {
        let t = text
            .trim()
            .trim_start_matches('(')
            .trim_end_matches(')')
            .trim();
        let t = t.strip_suffix(['f', 'F']).unwrap_or(t);
        t.parse::<f64>().is_ok_and(|x| x as f32 == value as f32)
    };
    let unit = analysis.program.unit;
    if let Some(m) = unit
        .macros
        .iter()
        .find(|m| m.params.is_none() && m.range.start < before && same(&m.body))
    {
        return Some(m.name.clone());
    }
    let text = unit.text();
    let mut globals: Vec<(&String, std::ops::Range<usize>)> = analysis
        .program
        .globals
        .iter()
        .filter(|(_, g)| {
            g.kind == crate::analysis::program::GlobalKind::Const
                && g.ty == Ty::Scalar(Scalar::Float)
        })
        .filter_map(|(name, g)| g.init.map(|e| (name, range_of(e))))
        .filter(|(_, r)| r.end <= before && same(&text[r.clone()]))
        .collect();
    globals.sort_by_key(|(_, r)| r.start);
    globals.first().map(|(name, _)| (*name).clone())
}

/// Whether `n` returns about the gradient itself: its sum is `λ · scale · ∇f`, and a function
/// written `.../(2.0*eps)` has `λ · scale = 1`.
fn is_unit_gradient(n: &NormalFunction) -> bool {
    n.geometry
        .scale
        .as_const()
        .is_some_and(|s| (s.abs() * n.geometry.lambda() - 1.0).abs() < 1e-2)
}

/// A polynomial with its atoms by name, sorted: comparable across two analyses.
type Named = Vec<(Vec<(String, i32)>, f64)>;

fn named(p: &Poly, atoms: &crate::analysis::poly::Atoms) -> Named {
    let mut terms: Named = p
        .terms()
        .iter()
        .map(|(m, c)| {
            let mut names: Vec<(String, i32)> =
                m.0.iter().map(|&(a, e)| (atoms.name(a), e)).collect();
            names.sort();
            (names, *c)
        })
        .collect();
    terms.sort_by(|a, b| a.0.cmp(&b.0));
    terms
}

/// Whether two distances are the same to the `f32` rounding of a literal.
fn same_distance(a: &Named, b: &Named) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|((ma, ca), (mb, cb))| ma == mb && ((ca - cb) / cb).abs() < 1e-5)
}

fn plan(
    analysis: &Analysis<'_>,
    file: &SourceFile,
    n: &NormalFunction,
    request: &EstimatorRequest,
    zero: &str,
) -> Result<Planned, String> {
    match n.estimator {
        Estimator::Unknown => {
            return Err("its samples are not an estimator form the tool recognises".into())
        }
        Estimator::Heightfield => {
            return Err(
                "it is a heightfield normal (two axes differenced, the third set); a 3D estimator would sample the vertical too"
                    .into(),
            )
        }
        _ => {}
    }
    if let Some(why) = n.local_position_reason() {
        return Err(why);
    }
    // The value the position reaches the SDF inside (`vec4(p + e, iTime)`), rebuilt around
    // each of the new form's points; `prove` compares what it holds.
    let wrap = tetra_loop::wrapper_of(&analysis.program, n)?;
    if !n.geometry.is_consistent() {
        return Err(format!(
            "its samples are not a consistent {} (see `check`); fix that first",
            n.estimator.as_str()
        ));
    }
    let prog = &analysis.program;
    let composed = &prog.unit.composed;
    let text = prog.unit.text();
    let f = prog
        .function_at(&n.name, &n.range)
        .ok_or("its definition was not found")?;
    let def = f.def.ok_or("it has no body")?;
    let range = composed
        .user_range(range_of(&def.statement))
        .ok_or("its body comes from a macro or the Common tab")?;
    let anchor = composed.user_range(f.range.clone()).map_or(0, |r| r.start);
    let mut locals = BTreeSet::new();
    for st in &def.statement.statement_list {
        locals.extend(syntax::statement_names(st).declares);
    }
    let wrap_text = wrap
        .iter()
        .flat_map(|w| [w.before.clone(), w.after.clone()]);
    for arg in n.sdf.extra_args.iter().cloned().chain(wrap_text) {
        if let Some(l) = crate::source::identifiers(&arg).find(|id| locals.contains(*id)) {
            return Err(format!(
                "its SDF call passes `{l}`, a local of the function the new body would not declare"
            ));
        }
    }
    let declarations: Vec<String> = def
        .prototype
        .parameters
        .iter()
        .map(|p| text[range_of(p)].trim().to_string())
        .collect();
    let mut target = PasteTarget {
        name: n.name.clone(),
        declarations,
        position: n.position_param.clone(),
        ray_distance: None,
        normalizes: n.normalize_count > 0,
        zero: zero.to_string(),
        define_zero: false,
        cannot_replace: None,
    };
    let to = request.estimator;
    // The step `h` as written, whether it is a constant, the sample distance it gives, and
    // whether it is the user's own.
    let (written, constant, distance, kept) = match &request.epsilon {
        Some(EpsilonRequest::Fixed(x)) => (
            crate::glsl::float::literal(*x),
            true,
            vec![(Vec::new(), f64::from(*x as f32) * distance_per_step(to))],
            false,
        ),
        Some(EpsilonRequest::Adaptive { k, param }) => {
            let ok = f.params.iter().any(|p| {
                &p.name == param && p.ty == Ty::Scalar(Scalar::Float) && p.mode == ParamMode::In
            });
            if !ok {
                let floats: Vec<&str> = f
                    .params
                    .iter()
                    .filter(|p| p.ty == Ty::Scalar(Scalar::Float))
                    .map(|p| p.name.as_str())
                    .collect();
                return Err(format!(
                    "--epsilon {k}*{param}: `{param}` is not a float parameter of `{}` ({})",
                    n.name,
                    if floats.is_empty() {
                        "it has none: pass the ray distance, or give a constant epsilon".into()
                    } else {
                        format!("it has {}", floats.join(", "))
                    }
                ));
            }
            target.ray_distance = Some(param.clone());
            let d = vec![(
                vec![(param.clone(), 1)],
                f64::from(*k as f32) * distance_per_step(to),
            )];
            let text = format!("{}*{param}", crate::glsl::float::literal(*k));
            (text, false, d, false)
        }
        None => {
            let d = distance(n);
            let lead = match d.as_const() {
                Some(v) => v,
                None => d.single_term().map_or(1.0, |(_, c)| c),
            };
            if !(lead.is_finite() && lead > 0.0) {
                return Err(format!(
                    "its epsilon `{}` is not a positive step; give one with --epsilon",
                    n.epsilon.expr
                ));
            }
            // The user's distance in the new form's step: `0.5773*0.0005` is `h = 0.0005`.
            let h = d.scale(code_step(to, lead) / lead);
            let written = tetra_loop::glsl_poly(&h, &n.interpretation.atoms)
                .map_err(|e| format!("{e}; give one with --epsilon"))?;
            if let Some(l) = crate::source::identifiers(&written).find(|id| locals.contains(*id)) {
                return Err(format!(
                    "its epsilon reads `{l}`, a local the new body would not declare; give one with --epsilon"
                ));
            }
            let constant = h.as_const().is_some();
            // A constant the file names (`#define EPS 0.0007`, `const float EPS = ...`) is
            // written by that name.
            let written = h
                .as_const()
                .and_then(|v| named_constant(analysis, v, n.range.start))
                .unwrap_or(written);
            (
                written,
                constant,
                named(&h.scale(distance_per_step(to)), &n.interpretation.atoms),
                true,
            )
        }
    };
    let sdf = |pos: &str| {
        let wrapped = wrap.as_ref().map(|w| w.around(pos));
        let pos = wrapped.as_deref().unwrap_or(pos);
        let mut args: Vec<&str> = n.sdf.extra_args.iter().map(String::as_str).collect();
        args.insert(n.sdf.position_arg.min(args.len()), pos);
        let mut s = format!("{}({})", n.sdf.callee, args.join(", "));
        if let Some(a) = &n.sdf.accessor {
            s.push('.');
            s.push_str(a);
        }
        s
    };
    let step = Step::Expr {
        text: written.clone(),
        constant,
    };
    // A function that returns the gradient itself (its sum divided by the step, length
    // about 1) keeps doing so; one that returns the raw sum for its callers to normalize
    // returns the new raw sum.
    let unit_gradient = !target.normalizes && is_unit_gradient(n);
    let body = estimator::user_body_as(to, &sdf, &step, &target, unit_gradient);
    let body = body.strip_suffix('\n').unwrap_or(&body);
    let body = body.replace('\n', file.line_ending());
    let replacement = user_spelling(composed, file, &body)?;
    Ok(Planned {
        edit: Edit {
            code: CODE,
            function: n.name.clone(),
            range,
            replacement,
            applicability: Applicability::Unsafe,
        },
        change: EstimatorChange {
            function: n.name.clone(),
            from: n.estimator,
            to,
            epsilon: written,
            epsilon_kept: kept,
        },
        distance,
        normalizes: target.normalizes,
        unit_gradient,
        callee: n.sdf.callee.clone(),
        anchor,
    })
}

/// Applies `planned` (with the `#define` a loop needs) and proves the result: each rewritten
/// function is the requested form, consistent, reading the same SDF at the planned distance,
/// normalized where the original was. Returns the edits, the text, and what `check` reports
/// on the rewritten functions.
fn prove(
    old: &Analysis<'_>,
    file: &SourceFile,
    common: Option<&SourceFile>,
    planned: &[&Planned],
    zero: Option<&zero::ZeroChoice>,
    rules: &RuleSettings,
) -> Result<(Vec<Edit>, String, Vec<String>), String> {
    let mut edits: Vec<Edit> = planned.iter().map(|p| p.edit.clone()).collect();
    if let (Some(z), Some(first)) = (zero, planned.iter().map(|p| p.anchor).min()) {
        if let Some(insert) = z.insertion(file, first, CODE) {
            edits.push(insert);
        }
    }
    edits.sort_by_key(|e| (e.range.start, e.range.end));
    if edits.windows(2).any(|w| w[0].range.end > w[1].range.start) {
        return Err("the `#define` of the loop start would land inside a rewritten body".into());
    }
    let text = apply(file.text(), &edits);
    let new_file = SourceFile::new(file.name(), text.as_str());
    let composed = compose(&new_file, common);
    let unit = parse::parse(composed.clone()).map_err(|f| {
        let (line, column) = new_file.line_col(composed.location(f.range.start).offset);
        format!(
            "the rewritten shader does not parse ({line}:{column}: {}); nothing was written",
            f.message
        )
    })?;
    let new = analysis::analyze(&unit);
    let mut findings = Vec::new();
    let diagnostics = crate::rules::run(&new, &new_file, rules);
    for p in planned {
        let name = &p.change.function;
        // The same-named function at the same place among those of that name.
        let index = old
            .normals
            .iter()
            .filter(|n| &n.name == name)
            .position(|n| {
                old.program
                    .unit
                    .composed
                    .user_range(n.range.clone())
                    .is_some_and(|r| r.start <= p.edit.range.start && p.edit.range.end <= r.end)
            })
            .unwrap_or(0);
        let Some(n) = new.normals.iter().filter(|n| &n.name == name).nth(index) else {
            return Err(format!(
                "`{name}` is no longer recognised as a normal function after the rewrite; nothing was written"
            ));
        };
        let fail = |what: String| {
            Err(format!(
                "the rewritten `{name}` {what}; nothing was written"
            ))
        };
        if n.estimator != p.change.to || !n.geometry.is_consistent() {
            return fail(format!(
                "reads as {} ({}), not a consistent {}",
                n.estimator.as_str(),
                if n.geometry.is_consistent() {
                    "consistent"
                } else {
                    "inconsistent"
                },
                p.change.to.as_str()
            ));
        }
        if n.sdf.callee != p.callee {
            return fail(format!("samples `{}`, not `{}`", n.sdf.callee, p.callee));
        }
        // Every new sample passes its point inside the value the original's did, holding the
        // same beside it (the original's four build it alike, or it was not planned).
        if let Some(b) = old.normals.iter().filter(|n| &n.name == name).nth(index) {
            let bw = b
                .sample_indices
                .first()
                .and_then(|&i| b.interpretation.samples[i].wrapper.as_ref());
            for (k, &i) in n.sample_indices.iter().enumerate() {
                let aw = n.interpretation.samples[i].wrapper.as_ref();
                if let Err(why) = same_wrapper(bw, &b.interpretation, aw, &n.interpretation) {
                    return fail(format!("sample {} {why}", k + 1));
                }
            }
        }
        if (n.normalize_count > 0) != p.normalizes {
            return fail("changed whether it normalizes".into());
        }
        if p.unit_gradient && !is_unit_gradient(n) {
            return fail("no longer returns the gradient at its length".into());
        }
        let same = same_distance(&named(&distance(n), &n.interpretation.atoms), &p.distance);
        if !same {
            return fail(format!(
                "samples {} away, not the planned distance",
                n.epsilon.expr
            ));
        }
        let range = new_composed_user_range(&new, n);
        for d in &diagnostics {
            if d.span.origin == Origin::User
                && range
                    .as_ref()
                    .is_some_and(|r| r.start <= d.span.range.start && d.span.range.start < r.end)
            {
                findings.push(format!("{} on `{name}`: {}", d.code, d.message));
            }
        }
    }
    Ok((edits, text, findings))
}

fn new_composed_user_range(
    new: &Analysis<'_>,
    n: &NormalFunction,
) -> Option<std::ops::Range<usize>> {
    new.program.unit.composed.user_range(n.range.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "float map(vec3 p){ return length(p) - 1.0; }\n";

    fn change(src: &str, to: Estimator, eps: Option<&str>) -> EstimatorOutcome {
        let text =
            format!("{SCENE}{src}void mainImage(out vec4 c, in vec2 f){{ c = vec4(0.0); }}\n");
        let request = EstimatorRequest {
            estimator: to,
            epsilon: eps.map(|e| EpsilonRequest::parse(e).unwrap()),
            function: None,
        };
        change_estimator(
            &SourceFile::new("t.glsl", text),
            None,
            &request,
            &RuleSettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn names_as_measure_prints_them() {
        assert_eq!(
            parse_estimator("tetrahedron-loop"),
            Ok(Estimator::TetrahedronLoop)
        );
        assert_eq!(parse_estimator("Central"), Ok(Estimator::Central));
        let e = parse_estimator("central_edge").unwrap_err();
        assert!(e.contains("use central"), "{e}");
        let e = parse_estimator("fwd").unwrap_err();
        assert!(
            e.contains("unknown estimator `fwd`; one of: forward, reverse_forward"),
            "{e}"
        );
    }

    #[test]
    fn epsilons_fixed_and_adaptive() {
        assert_eq!(
            EpsilonRequest::parse("1e-3"),
            Ok(EpsilonRequest::Fixed(1e-3))
        );
        let t = EpsilonRequest::Adaptive {
            k: 2e-4,
            param: "t".into(),
        };
        assert_eq!(EpsilonRequest::parse("2e-4*t").as_ref(), Ok(&t));
        assert_eq!(EpsilonRequest::parse(" t * 2e-4 ").as_ref(), Ok(&t));
        assert!(EpsilonRequest::parse("-1e-3").is_err());
        assert!(EpsilonRequest::parse("0").is_err());
        assert!(EpsilonRequest::parse("1e-3*t*t").is_err());
    }

    #[test]
    fn a_position_inside_a_vec4_is_rebuilt_at_every_new_sample() {
        let tetra = |last: &str| {
            format!(
                "float map4(vec4 q){{ return length(q.xyz) - 1.0 + 0.05*sin(q.w); }}\nvec3 calcNormal(in vec3 pos)\n{{\n    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;\n    return normalize(e.xyy*map4(vec4(pos + e.xyy, iTime)) + e.yyx*map4(vec4(pos + e.yyx, iTime)) + e.yxy*map4(vec4(pos + e.yxy, iTime)) + e.xxx*map4(vec4(pos + e.xxx, {last})));\n}}\n"
            )
        };
        let o = change(&tetra("iTime"), Estimator::Central, None);
        assert_eq!(o.changes.len(), 1, "{:?}", o.fix.skipped);
        assert!(
            o.fix
                .text
                .contains("map4(vec4(pos + e.xyy, iTime)) - map4(vec4(pos - e.xyy, iTime))"),
            "{}",
            o.fix.text
        );
        // Built differently in one sample: no one value to rebuild, and the note quotes both.
        let o = change(&tetra("0.0"), Estimator::Central, None);
        assert!(o.changes.is_empty(), "{}", o.fix.text);
        let why = &o.fix.skipped[0].reason;
        assert!(
            why.contains("`vec4(pos + e.xyy, iTime)` and `vec4(pos + e.xxx, 0.0)`"),
            "{why}"
        );
    }

    #[test]
    fn the_tetrahedron_step_is_kept_in_the_users_terms() {
        // `0.5773*0.0005` lies 0.00049995 away: as a central step that is the user's 0.0005.
        let o = change(
            "vec3 calcNormal(in vec3 pos)\n{\n    vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;\n    return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) + e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));\n}\n",
            Estimator::Central,
            None,
        );
        assert_eq!(o.changes.len(), 1, "{:?}", o.fix.skipped);
        assert_eq!(o.changes[0].epsilon, "0.0005");
        assert!(o.changes[0].epsilon_kept);
        assert!(
            o.fix
                .text
                .contains("vec3 calcNormal(in vec3 pos)\n{\n    const float h = 0.0005;\n"),
            "{}",
            o.fix.text
        );
        assert!(o.fix.text.contains("map(pos + e.xyy) - map(pos - e.xyy)"));
        assert!(
            o.findings.iter().all(|f| f.starts_with("SN401")),
            "{:?}",
            o.findings
        );
    }

    #[test]
    fn callers_that_normalize_keep_doing_it() {
        let o = change(
            "vec3 calcNormal(vec3 p)\n{\n    vec2 e = vec2(0.001, 0.0);\n    return vec3(map(p + e.xyy) - map(p - e.xyy), map(p + e.yxy) - map(p - e.yxy), map(p + e.yyx) - map(p - e.yyx));\n}\nvec3 shade(vec3 p){ return normalize(calcNormal(p)); }\n",
            Estimator::Forward,
            Some("2e-3"),
        );
        assert_eq!(o.changes.len(), 1, "{:?}", o.fix.skipped);
        assert!(
            o.fix.text.contains("const float h = 0.002;"),
            "{}",
            o.fix.text
        );
        assert!(o.fix.text.contains("    return n;\n"), "{}", o.fix.text);
        assert!(!o.fix.text.contains("normalize(n)"), "{}", o.fix.text);
    }

    #[test]
    fn an_sdf_call_passing_a_local_is_left_alone_with_the_reason() {
        let o = change(
            "float map2(vec3 p, out float m){ m = 1.0; return length(p) - 1.0; }\nvec3 calcNormal(vec3 p)\n{\n    float kk;\n    vec2 e = vec2(0.001, 0.0);\n    return normalize(vec3(map2(p + e.xyy, kk) - map2(p - e.xyy, kk), map2(p + e.yxy, kk) - map2(p - e.yxy, kk), map2(p + e.yyx, kk) - map2(p - e.yyx, kk)));\n}\n",
            Estimator::Forward,
            None,
        );
        assert!(o.changes.is_empty());
        assert!(!o.fix.changed());
        assert!(
            o.fix.skipped[0].reason.contains("passes `kk`, a local"),
            "{:?}",
            o.fix.skipped
        );
    }

    #[test]
    fn an_adaptive_epsilon_needs_a_float_parameter() {
        let o = change(
            "vec3 calcNormal(vec3 p)\n{\n    vec2 e = vec2(0.001, 0.0);\n    return normalize(vec3(map(p + e.xyy) - map(p - e.xyy), map(p + e.yxy) - map(p - e.yxy), map(p + e.yyx) - map(p - e.yyx)));\n}\n",
            Estimator::Forward,
            Some("1e-3*t"),
        );
        assert!(!o.fix.changed());
        assert!(
            o.fix.skipped[0]
                .reason
                .contains("`t` is not a float parameter"),
            "{:?}",
            o.fix.skipped
        );
    }

    #[test]
    fn a_function_not_passed_t_gets_it_where_every_caller_has_it() {
        // SN103's case: `calcNormal(ro + rd*t)` with a fixed epsilon. `--epsilon 1e-3*t` adds
        // the parameter and passes `t` at the call, as `measure` lists the edit.
        let text = format!(
            "{SCENE}vec3 calcNormal(vec3 p)\n{{\n    vec2 e = vec2(0.001, 0.0);\n    return normalize(vec3(map(p + e.xyy) - map(p - e.xyy), map(p + e.yxy) - map(p - e.yxy), map(p + e.yyx) - map(p - e.yyx)));\n}}\nvoid mainImage(out vec4 c, in vec2 f)\n{{\n    vec3 ro = vec3(0.0, 0.0, 3.0), rd = vec3(0.0, 0.0, -1.0);\n    float t = 2.0;\n    c = vec4(calcNormal(ro + rd*t), 1.0);\n}}\n"
        );
        let request = EstimatorRequest {
            estimator: Estimator::Forward,
            epsilon: Some(EpsilonRequest::parse("1e-3*t").unwrap()),
            function: Some("calcNormal".into()),
        };
        let o = change_estimator(
            &SourceFile::new("t.glsl", text.clone()),
            None,
            &request,
            &RuleSettings::default(),
        )
        .unwrap();
        assert!(o.fix.changed(), "{:?}", o.fix.skipped);
        assert!(
            o.fix.text.contains("vec3 calcNormal(vec3 p, float t)"),
            "{}",
            o.fix.text
        );
        assert!(
            o.fix.text.contains("calcNormal(ro + rd*t, t)"),
            "{}",
            o.fix.text
        );
        assert!(o.fix.text.contains("0.001*t"), "{}", o.fix.text);
        // The edits are of the user's text: applied to it, they give the same file.
        let mut applied = text.clone();
        for e in o.fix.edits.iter().rev() {
            applied.replace_range(e.range.clone(), &e.replacement);
        }
        assert_eq!(applied, o.fix.text);
        // One rewrite of one function, as `fix` counts them.
        assert_eq!(o.changes.len(), 1);
    }
}
