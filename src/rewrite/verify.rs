//! Proof that a rewrite kept the estimator: the output is parsed and analysed again, and each
//! rewritten function must sample the same SDF at the same offsets in the same order, with
//! weights equal to the source's or a positive multiple of them when the result is normalized.

use super::{Edit, FixError};
use crate::analysis::eval::{Interpretation, Wrapper};
use crate::analysis::geometry::weight_poly;
use crate::analysis::poly::{approx_eq, Atom, Poly};
use crate::analysis::value::Value;
use crate::analysis::{self, Analysis, Estimator, LoopBound, NormalFunction};
use crate::diagnostic::Applicability;
use crate::parse;
use crate::source::{compose::compose, SourceFile};

/// What a rewrite is proved against: the original's normal functions and how its composed
/// text maps to the user's file. Owned, so a proof can run after the parse and analysis of the
/// original are gone (the language server plans fixes on another thread than it checks on).
#[derive(Debug, Clone)]
pub struct Original {
    pub normals: Vec<NormalFunction>,
    pub composed: crate::source::Composed,
}

impl Original {
    pub fn of(analysis: &Analysis<'_>) -> Original {
        Original {
            normals: analysis.normals.clone(),
            composed: analysis.program.unit.composed.clone(),
        }
    }
}

/// Checks the rewritten `text` against the original.
pub fn rewritten(
    old: &Original,
    edits: &[Edit],
    text: &str,
    common: Option<&SourceFile>,
) -> Result<(), FixError> {
    let file = SourceFile::new("<rewritten>", text);
    let composed = compose(&file, common);
    let unit = parse::parse(composed.clone()).map_err(|f| {
        let at = composed.location(f.range.start).offset;
        let (line, column) = file.line_col(at);
        FixError::Rewrite {
            message: format!(
                "the rewritten shader does not parse ({line}:{column}: {}); nothing was written",
                f.message
            ),
        }
    })?;
    let new = analysis::analyze(&unit);
    let fail = |message: String| Err(FixError::Rewrite { message });
    // A file may define a function twice (overloads, or `#if` alternatives): the edit's
    // function is the same-named one whose text holds the edit, and its counterpart after the
    // rewrite is the one at the same place among those of that name.
    let composed = &old.composed;
    let holds = |n: &NormalFunction, e: &Edit| {
        composed
            .user_range(n.range.clone())
            .is_some_and(|r| r.start <= e.range.start && e.range.end <= r.end)
    };
    for e in edits {
        if e.function.is_empty() {
            continue;
        }
        let named = |normals: &'_ [NormalFunction]| -> Vec<usize> {
            (0..normals.len())
                .filter(|&i| normals[i].name == e.function)
                .collect()
        };
        let old_named = named(&old.normals);
        let Some(k) = old_named
            .iter()
            .position(|&i| holds(&old.normals[i], e))
            .or((!old_named.is_empty()).then_some(0))
        else {
            continue;
        };
        let before = &old.normals[old_named[k]];
        let Some(after) = named(&new.normals).get(k).map(|&i| &new.normals[i]) else {
            return fail(format!(
                "after the rewrite `{}` is no longer recognised; nothing was written",
                e.function
            ));
        };
        match e.code {
            "SN201" => {
                let exact = same_estimator(before, after).map_err(|why| FixError::Rewrite {
                    message: format!(
                        "the rewrite of `{}` would change it ({why}); nothing was written",
                        e.function
                    ),
                })?;
                if !exact && !before.normalized && e.applicability == Applicability::Safe {
                    return fail(format!(
                        "the rewrite of `{}` changes its unnormalized result; nothing was written",
                        e.function
                    ));
                }
            }
            "SN202" | "SN203" => {
                if after.loop_bound != Some(LoopBound::ZeroMacro) {
                    return fail(format!(
                        "after the fix `{}` still does not start at ZERO",
                        e.function
                    ));
                }
                if same_samples(before, after).is_err() {
                    return fail(format!(
                        "the loop fix changed the samples of `{}`",
                        e.function
                    ));
                }
            }
            _ => {}
        }
    }
    // Functions the fix did not touch are still what they were.
    for b in &old.normals {
        if edits.iter().any(|e| e.function == b.name) {
            continue;
        }
        match new.normals.iter().find(|n| n.name == b.name) {
            Some(a) if a.estimator == b.estimator && a.samples == b.samples => {}
            _ => {
                return fail(format!(
                    "the fix changed `{}`, which it was not meant to touch",
                    b.name
                ))
            }
        }
    }
    Ok(())
}

/// `Ok(true)` when `after` is the loop form of `before` with identical terms, `Ok(false)` when
/// its terms are a positive multiple of them; `Err` says what differs.
pub fn same_estimator(before: &NormalFunction, after: &NormalFunction) -> Result<bool, String> {
    if after.estimator != Estimator::TetrahedronLoop {
        return Err(format!("it became {}", after.estimator.as_str()));
    }
    if after.normalized != before.normalized {
        return Err("normalization changed".into());
    }
    same_samples(before, after)?;
    // Weights: one common ratio, positive.
    let (Some(bw), Some(aw)) = (
        before
            .interpretation
            .result
            .as_ref()
            .and_then(|v| v.comps()),
        after.interpretation.result.as_ref().and_then(|v| v.comps()),
    ) else {
        return Err("the result is not a vector".into());
    };
    let mut ratio: Option<Key> = None;
    for (&sb, &sa) in before.sample_indices.iter().zip(&after.sample_indices) {
        for c in 0..3 {
            let wb = weight_poly(&before.interpretation, &bw[c], sb);
            let wa = weight_poly(&after.interpretation, &aw[c], sa);
            if wb.is_zero() && wa.is_zero() {
                continue;
            }
            let r = wb
                .div(&wa)
                .ok_or("a weight is not a multiple of the loop's")?;
            let key = key(&r, &before.interpretation);
            match &ratio {
                None => ratio = Some(key),
                Some(k) if same_key(k, &key) => {}
                Some(_) => return Err("the terms are weighted differently".into()),
            }
        }
    }
    let ratio = ratio.ok_or("no weights")?;
    if ratio.iter().any(|(_, c)| *c <= 0.0) {
        return Err("the terms change sign".into());
    }
    // The same terms to `f32` precision, the precision the GPU computes them in: a weight
    // factor the loop writes as the one literal `2.8865002e-4` is what the source's
    // `0.5773*0.0005` rounds to in `f32`, not its exact `f64` product.
    let one = |r: f64| approx_eq(r, 1.0) || (r - 1.0).abs() <= 2.0 * f64::from(f32::EPSILON);
    Ok(ratio.len() == 1 && ratio[0].0.is_empty() && one(ratio[0].1))
}

/// The same SDF, accessor, extra arguments and offsets, in the same order.
fn same_samples(before: &NormalFunction, after: &NormalFunction) -> Result<(), String> {
    if before.sdf != after.sdf {
        return Err(format!(
            "the SDF call changed from `{}` to `{}`",
            before.sdf.callee, after.sdf.callee
        ));
    }
    if before.samples != after.samples {
        return Err(format!(
            "{} samples became {}",
            before.samples, after.samples
        ));
    }
    for (i, (&sb, &sa)) in before
        .sample_indices
        .iter()
        .zip(&after.sample_indices)
        .enumerate()
    {
        let ob = &before.interpretation.samples[sb].offset;
        let oa = &after.interpretation.samples[sa].offset;
        for c in 0..3 {
            if !same_key_f32(
                &key(&ob[c], &before.interpretation),
                &key(&oa[c], &after.interpretation),
            ) {
                return Err(format!("sample {} is at a different offset", i + 1));
            }
        }
        same_wrapper(
            before.interpretation.samples[sb].wrapper.as_ref(),
            &before.interpretation,
            after.interpretation.samples[sa].wrapper.as_ref(),
            &after.interpretation,
        )
        .map_err(|why| format!("sample {} {why}", i + 1))?;
    }
    Ok(())
}

/// The value around a wrapped position is rebuilt as it was: the same type, the position in
/// the same field, and every other component or field the same value. `fix --estimator`'s
/// proof asks it too.
pub fn same_wrapper(
    b: Option<&Wrapper>,
    bi: &Interpretation,
    a: Option<&Wrapper>,
    ai: &Interpretation,
) -> Result<(), String> {
    let (b, a) = match (b, a) {
        (None, None) => return Ok(()),
        (Some(b), Some(a)) => (b, a),
        (Some(b), None) => {
            return Err(format!("no longer passes the position inside a `{}`", b.ty))
        }
        (None, Some(a)) => return Err(format!("now passes the position inside a `{}`", a.ty)),
    };
    if b.ty != a.ty || b.slot != a.slot || b.rest.len() != a.rest.len() {
        return Err(format!(
            "passes the position inside another value (`{}` became `{}`)",
            b.ty, a.ty
        ));
    }
    for (vb, va) in b.rest.iter().zip(&a.rest) {
        let (Some(kb), Some(ka)) = (value_keys(vb, bi), value_keys(va, ai)) else {
            return Err(format!(
                "passes a `{}` beside the position that cannot be compared",
                b.ty
            ));
        };
        if kb.len() != ka.len() || !kb.iter().zip(&ka).all(|(x, y)| same_key_f32(x, y)) {
            return Err(format!(
                "passes a different value beside the position in its `{}`",
                b.ty
            ));
        }
    }
    Ok(())
}

/// A value as keys, component by component and field by field (a struct's name as one more
/// key); `None` for a value the analysis does not follow, which cannot be compared.
fn value_keys(v: &Value, interp: &Interpretation) -> Option<Vec<Key>> {
    match v {
        Value::Num { comps, .. } => Some(comps.iter().map(|c| key(c, interp)).collect()),
        Value::Struct { name, fields } => {
            let mut out = vec![vec![(vec![(format!("struct:{name}"), 0)], 0.0)]];
            for f in fields {
                out.extend(value_keys(f, interp)?);
            }
            Some(out)
        }
        Value::Array(items) => {
            let mut out = vec![vec![(vec![("array".to_string(), 0)], items.len() as f64)]];
            for f in items {
                out.extend(value_keys(f, interp)?);
            }
            Some(out)
        }
        Value::Sdf { .. } | Value::Opaque(_) => None,
    }
}

/// A polynomial with its atoms named, comparable across two interpretations.
type Key = Vec<(Vec<(String, i32)>, f64)>;

fn key(p: &Poly, interp: &Interpretation) -> Key {
    let mut k: Key = p
        .terms()
        .iter()
        .map(|(m, c)| {
            let mut atoms: Vec<(String, i32)> = m
                .0
                .iter()
                .map(|&(a, e)| {
                    let name = match interp.atoms.get(a) {
                        Atom::Position { param, comp } => format!("pos:{param}:{comp}"),
                        Atom::Sample(i) => format!("sample:{i}"),
                        Atom::Param(n) => format!("param:{n}"),
                        Atom::Global(n) => format!("global:{n}"),
                        Atom::Opaque { text, .. } => format!("opaque:{}", text.replace(' ', "")),
                    };
                    (name, e)
                })
                .collect();
            atoms.sort();
            (atoms, *c)
        })
        .collect();
    k.sort_by(|a, b| a.0.cmp(&b.0));
    k
}

fn same_key(a: &Key, b: &Key) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.0 == y.0 && approx_eq(x.1, y.1))
}

/// The same offsets to `f32` precision, the precision the GPU computes them in: a loop built
/// from the proved value writes `0.5773*0.0005` as the one literal `2.8865002e-4`, which is
/// what the source's product rounds to in `f32`, not its exact `f64` value.
fn same_key_f32(a: &Key, b: &Key) -> bool {
    let close =
        |x: f64, y: f64| (x - y).abs() <= 2.0 * f64::from(f32::EPSILON) * x.abs().max(y.abs());
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.0 == y.0 && (approx_eq(x.1, y.1) || close(x.1, y.1)))
}
