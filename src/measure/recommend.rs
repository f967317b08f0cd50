//! The recommendation: the cheapest estimator and epsilon that meet the accuracy asked for.
//!
//! Cheapest means fewest `map()` calls per normal first. Forms with the same count (forward,
//! reverse forward, tetrahedron and its loop) are equally cheap unless the measured steady
//! frame time says otherwise beyond the spread of the repeated measurements (every round of
//! one slower than every round of the other by [`SAME_COST`]); among equally cheap candidates the most accurate wins, which
//! is what makes the choice the same on every run.

use super::cost::{Costs, Noise, Ratios};
use super::estimators::{self, EpsilonChoice, PasteTarget};
use super::report::{short, CurrentReport, EstimatorRow, NotCosted, Recommendation};
use super::target::SdfCall;
use crate::analysis::normal::MIN_RELATIVE_EPSILON;
use crate::analysis::Estimator;
use crate::fix::ray_distance::Threading;
use crate::rules::EpsilonBounds;

/// Frame times within this factor of the fastest count as the same cost.
pub const SAME_COST: f64 = 1.25;

fn p99(r: &EstimatorRow) -> f64 {
    r.error_deg.p99.unwrap_or(f64::INFINITY)
}

/// Whether a row may be recommended. Epsilons `check` flags (SN101 below `bounds.min`, SN102
/// above `bounds.max`; 1e-5 and 0.05 unless `sdf-normals.toml` says otherwise) never are, and a fixed epsilon must also meet the bound at its neighbours in the
/// sweep: on a scene made mostly of planes any epsilon is exact at most points, so a tiny one
/// can pass by the luck of f32 rounding and still be noise on the curved rest.
fn recommendable(r: &EstimatorRow, rows: &[EstimatorRow], bounds: EpsilonBounds) -> bool {
    match r.epsilon.0 {
        EpsilonChoice::Adaptive(k) => (MIN_RELATIVE_EPSILON..=bounds.max).contains(&k),
        EpsilonChoice::Fixed(e) => {
            if !(bounds.min..=bounds.max).contains(&e) {
                return false;
            }
            let mut sweep: Vec<&EstimatorRow> = rows
                .iter()
                .filter(|o| {
                    o.estimator == r.estimator
                        && !o.current
                        && matches!(o.epsilon.0, EpsilonChoice::Fixed(_))
                })
                .collect();
            sweep.sort_by(|a, b| fixed(a).total_cmp(&fixed(b)));
            let Some(i) = sweep.iter().position(|o| fixed(o) == e) else {
                return true;
            };
            let below = i.checked_sub(1).map(|j| sweep[j].meets_bound);
            let above = sweep.get(i + 1).map(|o| o.meets_bound);
            below.unwrap_or(true) && above.unwrap_or(true)
        }
    }
}

/// Errors within this fraction of each other are the same accuracy: the unrolled tetrahedron
/// and its loop compute the same sum and differ only in the last bits of f32 rounding (seen:
/// p99 0.0124698 vs 0.0124691 deg), which must not pick the form.
pub const SAME_ERROR: f64 = 0.01;

/// `a` and `b` compared, equal when within [`SAME_ERROR`] of each other.
fn error_cmp(a: f64, b: f64) -> std::cmp::Ordering {
    if a.is_finite() && b.is_finite() && (a - b).abs() <= SAME_ERROR * a.abs().max(b.abs()) {
        std::cmp::Ordering::Equal
    } else {
        a.total_cmp(&b)
    }
}

/// More accurate first: p99, then the mean, then (for equal errors, as on planes where every
/// epsilon is exact) the epsilon nearest the conventional 1e-3, which leaves the most margin
/// to float noise on one side and to lost detail on the other; then the order of
/// [`estimators::FORMS`], so that equal candidates are always resolved the same way.
fn accuracy_order(a: &EstimatorRow, b: &EstimatorRow) -> std::cmp::Ordering {
    let mean = |r: &EstimatorRow| r.error_deg.mean.unwrap_or(f64::INFINITY);
    let margin = |r: &EstimatorRow| match r.epsilon.0 {
        EpsilonChoice::Fixed(e) => (e.log10() + 3.0).abs(),
        EpsilonChoice::Adaptive(_) => 0.0,
    };
    let form = |r: &EstimatorRow| estimators::FORMS.iter().position(|&f| f == r.estimator);
    error_cmp(p99(a), p99(b))
        .then(error_cmp(mean(a), mean(b)))
        .then(margin(a).total_cmp(&margin(b)))
        .then(form(a).cmp(&form(b)))
}

fn fixed(r: &EstimatorRow) -> f64 {
    match r.epsilon.0 {
        EpsilonChoice::Fixed(e) => e,
        EpsilonChoice::Adaptive(_) => f64::NAN,
    }
}

/// The rows the choice may pick from: a `k*t` epsilon in a function that is not passed `t`
/// would need a new parameter and every caller changed, so it is never recommended without
/// those edits, which exist only where the callers have the ray distance (`paste` then has
/// it). Pasted alone it did not compile.
fn eligible_rows(rows: &[EstimatorRow], paste: &PasteTarget) -> Vec<EstimatorRow> {
    let adaptive_ok = paste.ray_distance.is_some();
    rows.iter()
        .filter(|r| adaptive_ok || !matches!(r.epsilon.0, EpsilonChoice::Adaptive(_)))
        .cloned()
        .collect()
}

/// What the choice weighs, before any cost is read.
struct Weighed<'a> {
    /// Some row meets the bound (at an epsilon that may be recommended).
    meets: bool,
    /// Where some row meets it: the candidates left to compare on frame time, then accuracy.
    cheap: Vec<&'a EstimatorRow>,
    /// The most accurate fixed epsilon left out because only `k*t` ones were weighed (SN103).
    fixed_left_out: Option<&'a EstimatorRow>,
    /// Where none meets it: the most accurate row, which is what is given.
    best_failing: Option<&'a EstimatorRow>,
}

/// The candidates of the choice from the eligible `rows`: those that meet the bound at an
/// epsilon `check` accepts, with the fewest `map()` calls, only `k*t` ones where the callers
/// have the ray distance and one is as cheap (SN103), and the loop alone where the loop and
/// the unrolled tetrahedron both pass at one epsilon. Nothing here reads a cost: frame time
/// decides only between these (see [`recommend`]), which is why only their forms are costed
/// ([`forms_to_cost`]).
fn weigh<'a>(rows: &'a [EstimatorRow], epsilon: EpsilonBounds, paste: &PasteTarget) -> Weighed<'a> {
    let passing: Vec<&EstimatorRow> = rows
        .iter()
        .filter(|r| r.meets_bound && recommendable(r, rows, epsilon))
        .collect();
    if passing.is_empty() {
        let best_of = |eligible: bool| {
            rows.iter()
                .filter(|r| r.nan == 0 && (!eligible || recommendable(r, rows, epsilon)))
                .min_by(|a, b| accuracy_order(a, b))
        };
        return Weighed {
            meets: false,
            cheap: Vec::new(),
            fixed_left_out: None,
            best_failing: best_of(true)
                .or_else(|| best_of(false))
                .or_else(|| rows.first()),
        };
    }
    let fewest = passing.iter().map(|r| r.samples).min().unwrap_or(0);
    let mut cheap: Vec<&EstimatorRow> = passing
        .iter()
        .copied()
        .filter(|r| r.samples == fewest)
        .collect();
    // Where the function is given the ray distance, `check` asks for an epsilon that scales
    // with it (SN103): recommend one when one is as cheap and meets the bound.
    let mut fixed_left_out = None;
    if paste.ray_distance.is_some()
        && cheap
            .iter()
            .any(|r| matches!(r.epsilon.0, EpsilonChoice::Adaptive(_)))
    {
        fixed_left_out = cheap
            .iter()
            .copied()
            .filter(|r| matches!(r.epsilon.0, EpsilonChoice::Fixed(_)))
            .min_by(|a, b| accuracy_order(a, b));
        cheap.retain(|r| matches!(r.epsilon.0, EpsilonChoice::Adaptive(_)));
    }
    // `check` reports every unrolled tetrahedron (SN201) and `fix` rewrites it into the
    // loop, which computes the same sum: where both spellings pass, only the loop is
    // weighed, so that rounding or timing noise between the two cannot pick the one
    // `check` flags.
    let twin_of = |r: &EstimatorRow| {
        cheap.iter().any(|l| {
            l.estimator == Estimator::TetrahedronLoop
                && r.estimator == Estimator::Tetrahedron
                && l.epsilon == r.epsilon
        })
    };
    let cheap = cheap.iter().copied().filter(|r| !twin_of(r)).collect();
    Weighed {
        meets: true,
        cheap,
        fixed_left_out,
        best_failing: None,
    }
}

/// Which forms' costs can matter, from the accuracy rows alone (before any cost is measured):
/// the candidates frame time decides between (`weigh`; where no form meets the bound, the
/// most accurate, which is given), the user's own form, and the tetrahedron in both spellings,
/// since `check` asks for the loop (SN201) and the report compares its compile with the
/// unrolled form's. Every other form is left out with the reason: each cold render of a big
/// pass pays the driver's whole compile (seconds on lavapipe), and no cost of those forms can
/// change the choice. The costed forms come in the order of [`estimators::FORMS`].
pub fn forms_to_cost(
    rows: &[EstimatorRow],
    epsilon: EpsilonBounds,
    paste: &PasteTarget,
    current: Option<Estimator>,
) -> (Vec<Estimator>, Vec<NotCosted>) {
    let eligible = eligible_rows(rows, paste);
    let w = weigh(&eligible, epsilon, paste);
    let mut wanted: Vec<Estimator> = w.cheap.iter().map(|r| r.estimator).collect();
    wanted.extend(w.best_failing.map(|r| r.estimator));
    wanted.extend(current);
    wanted.extend([Estimator::Tetrahedron, Estimator::TetrahedronLoop]);
    let passing = |f: Estimator| {
        eligible
            .iter()
            .filter(|r| r.estimator == f && r.meets_bound && recommendable(r, &eligible, epsilon))
            .map(|r| r.samples)
            .min()
    };
    let fewest = w.cheap.iter().map(|r| r.samples).min();
    let mut costed = Vec::new();
    let mut skipped = Vec::new();
    for f in estimators::FORMS {
        if wanted.contains(&f) {
            costed.push(f);
            continue;
        }
        let reason = match (passing(f), fewest) {
            (None, Some(_)) => "no epsilon of it meets the bound".to_string(),
            (None, None) => "no form meets the bound and it is not the most accurate".to_string(),
            (Some(n), Some(m)) if n > m => format!(
                "{n} map() calls per normal, more than the {m} of a form that meets the bound"
            ),
            (Some(_), _) if w.fixed_left_out.is_some() => {
                "it meets the bound only at fixed epsilons, and only k*t ones are weighed (SN103)"
                    .to_string()
            }
            (Some(_), _) => "not among the candidates the choice weighs".to_string(),
        };
        skipped.push(NotCosted {
            estimator: f,
            reason,
        });
    }
    (costed, skipped)
}

/// The function as the user wrote it, where `paste` is it passed the ray distance: the
/// declaration a fixed epsilon is printed with, and the caller edits an adaptive one needs.
#[derive(Clone, Copy)]
pub struct AsWritten<'a> {
    pub paste: &'a PasteTarget,
    pub threading: &'a Threading,
}

// Each input is one the choice reads and they have no common owner: the rows, the two bounds,
// where the result is pasted (and as written), the current function and the timing noise.
#[allow(clippy::too_many_arguments)]
pub fn recommend(
    rows: &[EstimatorRow],
    bound: f64,
    epsilon: EpsilonBounds,
    sdf: &SdfCall,
    paste: &PasteTarget,
    as_written: Option<AsWritten<'_>>,
    current: Option<&CurrentReport>,
    noise: Noise,
) -> Recommendation {
    let rows_owned = eligible_rows(rows, paste);
    let rows = &rows_owned[..];
    let Weighed {
        meets,
        cheap,
        fixed_left_out,
        best_failing,
    } = weigh(rows, epsilon, paste);
    // What the reason must say about how the pick was made: the forms left out as slower, and
    // how many candidates accuracy then decided between.
    let mut slower: Vec<&str> = Vec::new();
    let mut weighed = 0;
    let chosen = if !meets {
        best_failing
    } else {
        let fastest = cheap
            .iter()
            .copied()
            .filter(|r| r.frame_ms.is_some_and(f64::is_finite))
            .min_by(|a, b| a.frame_ms.unwrap().total_cmp(&b.frame_ms.unwrap()));
        let (kept, dropped): (Vec<&EstimatorRow>, Vec<&EstimatorRow>) = cheap
            .iter()
            .copied()
            .partition(|r| !fastest.is_some_and(|f| slower_beyond_noise(r, f, noise.frame)));
        slower = dropped
            .iter()
            .map(|r| r.estimator.as_str())
            .filter(|e| !kept.iter().any(|k| k.estimator.as_str() == *e))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        weighed = kept.len();
        kept.into_iter().min_by(|a, b| accuracy_order(a, b))
    };
    // `check` reports every unrolled tetrahedron (SN201: a warning where the SDF is big enough
    // for the loop to compile faster, a hint below) and `fix` rewrites it into the loop: the
    // two compute the same sum, so the loop is what is recommended and printed.
    let chosen = chosen.map(|r| {
        if r.estimator != Estimator::Tetrahedron {
            return r;
        }
        rows.iter()
            .find(|l| {
                l.estimator == Estimator::TetrahedronLoop
                    && l.epsilon == r.epsilon
                    && l.meets_bound == r.meets_bound
            })
            .unwrap_or(r)
    });
    let Some(r) = chosen else {
        return Recommendation {
            estimator: Estimator::Unknown,
            epsilon: super::report::EpsilonField(EpsilonChoice::Fixed(0.0)),
            adaptive_k: None,
            error_deg: f64::NAN,
            samples: 0,
            meets_bound: false,
            reason: "nothing was measured".into(),
            spirv_words: None,
            pipeline_ms: None,
            compile_ms: None,
            frame_ms: None,
            code: String::new(),
            apply: None,
            caller_edits: Vec::new(),
        };
    };
    // A fixed epsilon keeps the declaration as written; `k*t` takes the ray distance, with the
    // caller edits where the function was not passed it.
    let (paste, caller_edits) = match (r.epsilon.0, as_written) {
        (EpsilonChoice::Fixed(_), Some(w)) => (w.paste, Vec::new()),
        (EpsilonChoice::Adaptive(_), Some(w)) => (paste, w.threading.calls.clone()),
        _ => (paste, Vec::new()),
    };
    let mut reason = if meets {
        let same: Vec<&str> = rows
            .iter()
            .filter(|o| o.meets_bound && o.samples == r.samples && o.estimator != r.estimator)
            .map(|o| o.estimator.as_str())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let mut s = format!(
            "{} with epsilon {}: p99 {} deg <= {} deg with {} map() calls per normal, the fewest that meet the bound",
            r.estimator.as_str(),
            r.epsilon.label(),
            short(p99(r)),
            short(bound),
            r.samples
        );
        if !same.is_empty() {
            s.push_str(&format!("; {} also do", same.join(", ")));
        }
        if let Some(f) = fixed_left_out {
            s.push_str(&format!(
                "; only k*t epsilons were weighed, as SN103 asks where the callers have the ray distance (the most accurate fixed one, {} at {}, has p99 {} deg)",
                f.estimator.as_str(),
                f.epsilon.label(),
                short(p99(f))
            ));
        }
        if !slower.is_empty() {
            s.push_str(&format!(
                "; {} left out as measurably slower (every round's frame time more than {}% above the fastest form's slowest{})",
                slower.join(", "),
                ((SAME_COST - 1.0) * 100.0).round(),
                if noise.frame > 1.0 {
                    format!(", and beyond the {}x the self-check put identical code apart", short(noise.frame))
                } else {
                    String::new()
                }
            ));
        }
        if weighed > 1 {
            s.push_str(&format!(
                "; it is the most accurate of the {weighed} candidates left (p99 within {}% counts as equal)",
                (SAME_ERROR * 100.0).round()
            ));
        }
        s
    } else {
        format!(
            "no estimator meets {} deg on this scene; the most accurate is {} with epsilon {} (p99 {} deg)",
            short(bound),
            r.estimator.as_str(),
            r.epsilon.label(),
            short(p99(r))
        )
    };
    if r.estimator == Estimator::TetrahedronLoop {
        let pays = crate::rules::loop_form_pays(sdf.inlined_calls);
        reason.push_str(&format!(
            "; printed in the loop form `check` asks for (SN201): the same sum as the unrolled \
             tetrahedron with one copy of {} in the compiled shader; at {} calls per inlined \
             copy it is {} SN201's {} from which the benchmark measured the loop compiling \
             faster{}",
            sdf.callee,
            sdf.inlined_calls,
            if pays { "at least" } else { "below" },
            crate::rules::LOOP_PAYS_FROM_CALLS,
            if pays {
                ""
            } else {
                " (below it the two forms cost the same within noise)"
            }
        ));
    }
    if let Some(c) = current {
        match (&c.error_deg, c.measured.as_str()) {
            (Some(e), m) if m != "no" => {
                reason.push_str(&format!(
                    "; your {} ({}, epsilon {}) has p99 {} deg with {} calls",
                    c.function,
                    c.estimator.as_str(),
                    c.epsilon,
                    e.p99.map_or("n/a (all NaN)".into(), short),
                    c.samples
                ));
            }
            _ => reason.push_str(&format!(
                "; your {} ({}) could not be measured",
                c.function,
                c.estimator.as_str()
            )),
        }
    }
    if !caller_edits.is_empty() {
        let t = paste.ray_distance.as_deref().unwrap_or("t");
        reason.push_str(&format!(
            "; it takes the ray distance `{t}` your callers have (SN103), so each call passes it: {}",
            caller_edits
                .iter()
                .map(|e| format!("line {}: `{}` -> `{}`", e.line, e.before, e.after))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let code = with_call_locals(
        estimators::user_function(r.estimator, &|q| sdf.call(q), r.epsilon.0, paste),
        &sdf.declarations(),
    );
    // SN401 hints at every central difference, and its own advice is to keep central and
    // allow the hint where the scene needs the accuracy: measure has just measured that it
    // does, so the printed function carries the allow with the measurement (one policy: the
    // code measure prints gets no finding from `check`).
    let code = if r.estimator == Estimator::Central {
        let why = if meets {
            format!("no 4-call form meets p99 <= {} deg here", short(bound))
        } else {
            format!(
                "no form meets p99 <= {} deg here; central is the most accurate",
                short(bound)
            )
        };
        with_allow(code, &paste.name, &format!("allow(SN401) measured: {why}"))
    } else {
        code
    };
    let mut apply =
        current.and_then(|c| fix_arguments(r.estimator, r.epsilon.0, paste, &c.function));
    // The printed body stands in for the user's function only where it can (see
    // `PasteTarget::cannot_replace`): around a point the function computes, neither the body
    // nor `fix` can replace it, so the form is named and the body left out. Asked of the
    // target itself, not read from its name: such a function may be called `calcNormal` too.
    let mut code = code;
    if let (Some(c), Some(_)) = (current, &paste.cannot_replace) {
        reason.push_str(&format!(
            "; your {} computes the point it samples around, so no body written around a parameter can replace it: change its samples by hand",
            c.function
        ));
        code = String::new();
        apply = None;
    }
    Recommendation {
        estimator: r.estimator,
        epsilon: r.epsilon,
        adaptive_k: r.adaptive_k,
        error_deg: p99(r),
        samples: r.samples,
        meets_bound: meets,
        reason,
        spirv_words: r.spirv_words,
        pipeline_ms: r.pipeline_ms,
        compile_ms: r.compile_ms,
        frame_ms: r.frame_ms,
        code,
        apply,
        caller_edits,
    }
}

/// What the costs say about the recommended form `chosen`, each ratio with its spread (see
/// [`Ratio`](super::cost::Ratio)): its pass against the pass as written and, for the loop form, its first frame
/// (which holds the compile) against the unrolled tetrahedron's. Empty without costs.
pub fn cost_clauses(costs: &Costs, chosen: Estimator) -> String {
    let mut out = String::new();
    let Some(c) = costs.forms.iter().find(|c| c.estimator == chosen) else {
        return out;
    };
    let parts = |r: &Ratios| {
        [
            ("pipeline", r.pipeline),
            ("first frame", r.first_frame),
            ("frame", r.frame),
        ]
        .iter()
        .filter_map(|(name, r)| r.map(|r| format!("{name} {}", r.text())))
        .collect::<Vec<_>>()
        .join(", ")
    };
    if let Some(v) = &c.vs_current {
        out.push_str(&format!(
            "; its pass over yours as written (ranges over the rounds, widened by the self-check): {}",
            parts(v)
        ));
    }
    if chosen == Estimator::TetrahedronLoop {
        if let Some(u) = costs
            .forms
            .iter()
            .find(|u| u.estimator == Estimator::Tetrahedron)
        {
            let noise = Noise::of(costs.self_check.as_ref());
            if let Some(r) = c.ratios(u, noise).first_frame {
                out.push_str(&format!(
                    "; its first frame (which holds the compile) over the unrolled form's: {}",
                    r.text()
                ));
            }
        }
    }
    out
}

/// `fix --estimator NAME --epsilon EPS --function NAME`: what writes `e` at `eps` in place of
/// `function` (the same generator as the printed code); `None` where `fix` cannot (a form it
/// does not write, an adaptive epsilon the function has no ray distance for).
fn fix_arguments(
    e: Estimator,
    eps: EpsilonChoice,
    paste: &PasteTarget,
    function: &str,
) -> Option<String> {
    use crate::analysis::poly::format_number;
    if !crate::fix::estimator_change::FORMS.contains(&e) {
        return None;
    }
    let eps = match eps {
        EpsilonChoice::Fixed(h) => format_number(h),
        EpsilonChoice::Adaptive(k) => {
            format!("'{}*{}'", format_number(k), paste.ray_distance.as_ref()?)
        }
    };
    Some(format!(
        "sdf-normals fix --estimator {} --epsilon {eps} --function {function}",
        e.as_str()
    ))
}

/// Whether `r` is slower than `fastest` by more than timing noise: even its quickest round is
/// over [`SAME_COST`] times the fastest's slowest. Steady frame times on lavapipe wander by up
/// to 3x between rounds on a loaded machine (seen: 3.1-8.8 ms for one form in one run), so a
/// choice resting on medians, or on ranges that merely do not overlap, changed from run to run
/// between forms that do the same work; such forms count as equally fast, and accuracy, which
/// is deterministic, decides. Identical code measured against itself (the self-check) can land
/// further apart than that: `frame_noise`, its factor, widens the margin the same way it
/// widens every printed ratio. Without a range (no cost rounds) nothing is beyond noise.
fn slower_beyond_noise(r: &EstimatorRow, fastest: &EstimatorRow, frame_noise: f64) -> bool {
    let margin = SAME_COST
        * if frame_noise.is_finite() {
            frame_noise.max(1.0)
        } else {
            1.0
        };
    match (r.frame_ms_range, fastest.frame_ms_range) {
        (Some([r_lo, _]), Some([_, f_hi])) => r_lo > f_hi * margin,
        _ => false,
    }
}

/// `code` with `// sdf-normals: ALLOW` on the line above the declaration of `name`, where a
/// suppression covers the whole function.
fn with_allow(code: String, name: &str, allow: &str) -> String {
    let decl = format!(" {name}(");
    let Some(at) = code.find(&decl) else {
        return code;
    };
    let line = code[..at].rfind('\n').map_or(0, |i| i + 1);
    let mut out = code;
    out.insert_str(line, &format!("// sdf-normals: {allow}\n"));
    out
}

/// `code` with the locals its SDF call writes through `out` parameters (`float kk;`) declared
/// at the top of the body, as the user's function declares them: the printed function must
/// compile where it is pasted.
fn with_call_locals(code: String, locals: &str) -> String {
    if locals.is_empty() {
        return code;
    }
    let Some(open) = code.find("{\n") else {
        return code;
    };
    let indented: String = locals.lines().map(|l| format!("    {l}\n")).collect();
    let mut out = code;
    out.insert_str(open + 2, &indented);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::stats::ErrorStats;

    fn row(e: Estimator, eps: f64, p99: f64, meets: bool) -> EstimatorRow {
        EstimatorRow {
            estimator: e,
            epsilon: super::super::report::EpsilonField(EpsilonChoice::Fixed(eps)),
            adaptive_k: None,
            samples: estimators::samples(e),
            error_deg: ErrorStats {
                mean: Some(p99 / 2.0),
                p99: Some(p99),
                max: Some(p99 * 2.0),
            },
            nan: 0,
            spirv_words: None,
            pipeline_ms: None,
            frame_ms: None,
            frame_ms_range: None,
            compile_ms: None,
            pipeline_ratio: None,
            frame_ratio: None,
            compile_ratio: None,
            current: false,
            meets_bound: meets,
        }
    }

    /// The recommendation for `rows` at 0.5 deg, default bounds, a new `calcNormal`.
    fn rec(rows: &[EstimatorRow]) -> Recommendation {
        rec_with(
            rows,
            EpsilonBounds::default(),
            &sdf(),
            &PasteTarget::default(),
        )
    }

    /// [`recommend`] at the bound 0.5 with no measured cost, for one scene's bounds, SDF call
    /// and paste target.
    fn rec_with(
        rows: &[EstimatorRow],
        bounds: EpsilonBounds,
        sdf: &SdfCall,
        paste: &PasteTarget,
    ) -> Recommendation {
        recommend(rows, 0.5, bounds, sdf, paste, None, None, Noise::default())
    }

    fn sdf() -> SdfCall {
        SdfCall {
            callee: "map".into(),
            accessor: None,
            extra_args: Vec::new(),
            position_arg: 0,
            locals: Vec::new(),
            wrap: None,
            // A scene big enough for the loop form to pay (SN201 fires).
            inlined_calls: 100,
        }
    }

    /// `rows` with the cost fields of the forms `forms_to_cost` leaves out cleared, as `measure`
    /// leaves them; and those forms with their reasons.
    fn costed_only(
        rows: &[EstimatorRow],
        paste: &PasteTarget,
        current: Option<Estimator>,
    ) -> (Vec<EstimatorRow>, Vec<NotCosted>) {
        let (costed, skipped) = forms_to_cost(rows, EpsilonBounds::default(), paste, current);
        for f in estimators::FORMS {
            assert_ne!(
                costed.contains(&f),
                skipped.iter().any(|n| n.estimator == f),
                "{f:?} is either costed or not"
            );
        }
        let rows = rows
            .iter()
            .cloned()
            .map(|mut r| {
                if !costed.contains(&r.estimator) {
                    r.frame_ms = None;
                    r.frame_ms_range = None;
                }
                r
            })
            .collect();
        (rows, skipped)
    }

    #[test]
    fn the_forms_left_out_of_the_cost_cannot_change_the_recommendation() {
        let adaptive = |mut r: EstimatorRow, k: f64| {
            r.epsilon = super::super::report::EpsilonField(EpsilonChoice::Adaptive(k));
            r
        };
        let with_t = PasteTarget {
            ray_distance: Some("t".into()),
            ..PasteTarget::default()
        };
        let no_t = PasteTarget::default();
        // Each case: rows with every form timed, where the user's form is, and what must be
        // left out. Forward is timed far slower than the rest in every case, so that a form
        // left out which the choice did weigh would change it.
        let cases: Vec<(&str, Vec<EstimatorRow>, &PasteTarget, Vec<Estimator>)> = vec![
            (
                "four-call forms pass; central is more accurate with six calls",
                vec![
                    timed(row(Estimator::Forward, 1e-3, 0.1, true), 30.0, 29.0, 31.0),
                    timed(
                        row(Estimator::ReverseForward, 1e-3, 0.15, true),
                        10.0,
                        9.0,
                        11.0,
                    ),
                    timed(
                        row(Estimator::Tetrahedron, 1e-3, 0.2, true),
                        10.0,
                        9.0,
                        11.0,
                    ),
                    timed(
                        row(Estimator::TetrahedronLoop, 1e-3, 0.2, true),
                        10.0,
                        9.0,
                        11.0,
                    ),
                    timed(row(Estimator::Central, 1e-3, 0.01, true), 10.0, 9.0, 11.0),
                    timed(
                        row(Estimator::CentralEdge, 1e-3, 0.01, true),
                        10.0,
                        9.0,
                        11.0,
                    ),
                ],
                &no_t,
                vec![Estimator::Central, Estimator::CentralEdge],
            ),
            (
                "only k*t epsilons are weighed where the callers have t",
                vec![
                    timed(row(Estimator::Forward, 1e-3, 0.05, true), 30.0, 29.0, 31.0),
                    timed(
                        adaptive(row(Estimator::TetrahedronLoop, 1e-3, 0.3, true), 1e-4),
                        10.0,
                        9.0,
                        11.0,
                    ),
                    timed(
                        adaptive(row(Estimator::Tetrahedron, 1e-3, 0.3, true), 1e-4),
                        10.0,
                        9.0,
                        11.0,
                    ),
                    timed(row(Estimator::Central, 1e-3, 0.01, true), 10.0, 9.0, 11.0),
                ],
                &with_t,
                vec![
                    Estimator::Forward,
                    Estimator::ReverseForward,
                    Estimator::Central,
                    Estimator::CentralEdge,
                ],
            ),
            (
                "nothing meets the bound: the most accurate is given",
                vec![
                    timed(row(Estimator::Forward, 1e-3, 0.9, false), 30.0, 29.0, 31.0),
                    timed(
                        row(Estimator::Tetrahedron, 1e-3, 0.8, false),
                        10.0,
                        9.0,
                        11.0,
                    ),
                    timed(row(Estimator::Central, 1e-3, 0.6, false), 10.0, 9.0, 11.0),
                ],
                &no_t,
                vec![
                    Estimator::Forward,
                    Estimator::ReverseForward,
                    Estimator::CentralEdge,
                ],
            ),
        ];
        for (what, rows, paste, left_out) in cases {
            let full = rec_with(&rows, EpsilonBounds::default(), &sdf(), paste);
            let (partial, skipped) = costed_only(&rows, paste, Some(Estimator::Tetrahedron));
            let skipped_forms: Vec<Estimator> = skipped.iter().map(|n| n.estimator).collect();
            assert_eq!(skipped_forms, left_out, "{what}: {skipped:?}");
            assert!(skipped.iter().all(|n| !n.reason.is_empty()), "{what}");
            let part = rec_with(&partial, EpsilonBounds::default(), &sdf(), paste);
            assert_eq!(
                (full.estimator, full.epsilon, &full.reason),
                (part.estimator, part.epsilon, &part.reason),
                "{what}"
            );
        }
        // The user's form is costed whatever its accuracy, and the reasons say why the others
        // are not.
        let rows = vec![
            row(Estimator::Forward, 1e-3, 0.1, true),
            row(Estimator::Central, 1e-3, 0.9, false),
            row(Estimator::CentralEdge, 1e-3, 0.01, true),
        ];
        let (costed, skipped) = forms_to_cost(
            &rows,
            EpsilonBounds::default(),
            &no_t,
            Some(Estimator::Central),
        );
        assert_eq!(
            costed,
            vec![
                Estimator::Forward,
                Estimator::Central,
                Estimator::Tetrahedron,
                Estimator::TetrahedronLoop
            ]
        );
        let why = |e: Estimator| {
            skipped
                .iter()
                .find(|n| n.estimator == e)
                .map(|n| n.reason.clone())
        };
        assert_eq!(
            why(Estimator::ReverseForward).as_deref(),
            Some("no epsilon of it meets the bound")
        );
        assert_eq!(
            why(Estimator::CentralEdge).as_deref(),
            Some("7 map() calls per normal, more than the 4 of a form that meets the bound")
        );
    }

    #[test]
    fn never_recommends_an_epsilon_check_flags() {
        // Forward passes only at 1e-7 (below SN101's floor) and 0.1 (above SN102's ceiling);
        // the tetrahedron passes in the middle of its sweep.
        let rows = vec![
            row(Estimator::Forward, 1e-7, 0.0, true),
            row(Estimator::Forward, 1e-3, 0.9, false),
            row(Estimator::Forward, 0.1, 0.1, true),
            row(Estimator::Tetrahedron, 1e-4, 0.3, true),
            row(Estimator::Tetrahedron, 3e-4, 0.05, true),
            row(Estimator::Tetrahedron, 1e-3, 0.2, true),
        ];
        let r = rec(&rows);
        assert_eq!(
            (r.estimator, r.epsilon.0),
            (Estimator::Tetrahedron, EpsilonChoice::Fixed(3e-4))
        );
    }

    #[test]
    fn a_fixed_epsilon_needs_passing_neighbours() {
        // 1e-3 passes alone between two failures: luck, not a setting to use.
        let rows = vec![
            row(Estimator::Forward, 1e-4, 0.9, false),
            row(Estimator::Forward, 1e-3, 0.01, true),
            row(Estimator::Forward, 1e-2, 0.9, false),
            row(Estimator::Central, 1e-3, 0.2, true),
            row(Estimator::Central, 1e-2, 0.3, true),
        ];
        let r = rec(&rows);
        assert_eq!(r.estimator, Estimator::Central);
    }

    #[test]
    fn equal_errors_prefer_the_conventional_epsilon() {
        let rows = vec![
            row(Estimator::Forward, 1e-5, 0.0, true),
            row(Estimator::Forward, 1e-4, 0.0, true),
            row(Estimator::Forward, 1e-3, 0.0, true),
            row(Estimator::Forward, 1e-2, 0.0, true),
        ];
        let r = rec(&rows);
        assert_eq!(r.epsilon.0, EpsilonChoice::Fixed(1e-3));
    }

    #[test]
    fn configured_bounds_move_the_floor() {
        // The same rows as above: a project whose floor is 5e-4 loses the tetrahedron's 3e-4.
        let rows = vec![
            row(Estimator::Tetrahedron, 1e-4, 0.3, true),
            row(Estimator::Tetrahedron, 3e-4, 0.05, true),
            row(Estimator::Tetrahedron, 1e-3, 0.2, true),
            row(Estimator::Tetrahedron, 3e-3, 0.3, true),
        ];
        let bounds = EpsilonBounds {
            min: 5e-4,
            max: 0.05,
        };
        let r = rec_with(&rows, bounds, &sdf(), &PasteTarget::default());
        assert_eq!(r.epsilon.0, EpsilonChoice::Fixed(1e-3));
        let r = rec(&rows);
        assert_eq!(r.epsilon.0, EpsilonChoice::Fixed(3e-4));
    }

    fn timed(mut r: EstimatorRow, median: f64, lo: f64, hi: f64) -> EstimatorRow {
        r.frame_ms = Some(median);
        r.frame_ms_range = Some([lo, hi]);
        r
    }

    #[test]
    fn frame_times_within_noise_do_not_decide() {
        // Forward is more accurate; the tetrahedron's median is 30% faster, but the rounds
        // overlap (noise), so accuracy decides, whichever form happened to be faster.
        for (f_ms, t_ms) in [(13.0, 10.0), (10.0, 13.0)] {
            let rows = vec![
                timed(row(Estimator::Forward, 1e-3, 0.1, true), f_ms, 9.0, 14.0),
                timed(
                    row(Estimator::Tetrahedron, 1e-3, 0.2, true),
                    t_ms,
                    9.5,
                    13.5,
                ),
            ];
            let r = rec(&rows);
            assert_eq!(r.estimator, Estimator::Forward, "{}", r.reason);
        }
        // Clearly apart in every round: the faster one wins although less accurate.
        let rows = vec![
            timed(row(Estimator::Forward, 1e-3, 0.1, true), 20.0, 19.0, 21.0),
            timed(
                row(Estimator::Tetrahedron, 1e-3, 0.2, true),
                10.0,
                9.5,
                10.5,
            ),
        ];
        let r = rec(&rows);
        assert_eq!(r.estimator, Estimator::Tetrahedron, "{}", r.reason);
    }

    #[test]
    fn rounding_differences_between_equivalent_forms_do_not_decide() {
        // Reverse forward is "more accurate" by 6e-7 deg: the same accuracy; the fixed form
        // order decides, whichever row comes first.
        let t = row(Estimator::Forward, 1e-3, 0.0124698, true);
        let l = row(Estimator::ReverseForward, 1e-3, 0.0124691, true);
        for rows in [vec![t.clone(), l.clone()], vec![l, t]] {
            let r = rec(&rows);
            assert_eq!(r.estimator, Estimator::Forward, "{}", r.reason);
        }
        // A real difference still counts.
        let rows = vec![
            row(Estimator::Forward, 1e-3, 0.0125, true),
            row(Estimator::Tetrahedron, 1e-3, 0.0110, true),
        ];
        let r = rec(&rows);
        assert_eq!(r.estimator, Estimator::Tetrahedron);
    }

    #[test]
    fn the_loop_form_reason_says_which_side_of_sn201s_threshold_the_sdf_is() {
        let rows = vec![
            row(Estimator::Tetrahedron, 1e-3, 0.1, true),
            row(Estimator::TetrahedronLoop, 1e-3, 0.1, true),
        ];
        let with_size = |inlined_calls| {
            let sdf = SdfCall {
                inlined_calls,
                ..sdf()
            };
            rec_with(
                &rows,
                EpsilonBounds::default(),
                &sdf,
                &PasteTarget::default(),
            )
        };
        let small = with_size(crate::rules::LOOP_PAYS_FROM_CALLS - 1);
        assert_eq!(
            small.estimator,
            Estimator::TetrahedronLoop,
            "{}",
            small.reason
        );
        assert!(
            small.reason.contains("is below SN201's"),
            "{}",
            small.reason
        );
        let big = with_size(crate::rules::LOOP_PAYS_FROM_CALLS);
        assert_eq!(big.estimator, Estimator::TetrahedronLoop, "{}", big.reason);
        assert!(big.reason.contains("is at least SN201's"), "{}", big.reason);
    }

    #[test]
    fn the_tetrahedron_is_recommended_in_the_loop_form_check_asks_for() {
        let rows = vec![
            row(Estimator::Forward, 1e-3, 0.3, true),
            row(Estimator::Tetrahedron, 1e-3, 0.1, true),
            row(Estimator::TetrahedronLoop, 1e-3, 0.1, true),
        ];
        let paste = PasteTarget {
            name: "getNormal".into(),
            declarations: vec!["vec3 pos".into(), "float t".into()],
            position: "pos".into(),
            ray_distance: Some("t".into()),
            normalizes: false,
            zero: "ZERO".into(),
            define_zero: false,
            cannot_replace: None,
        };
        let r = rec_with(&rows, EpsilonBounds::default(), &sdf(), &paste);
        assert_eq!(r.estimator, Estimator::TetrahedronLoop, "{}", r.reason);
        // In the user's terms: their name, parameters and ZERO, and no normalize where their
        // callers do it.
        assert!(
            r.code.starts_with("vec3 getNormal(vec3 pos, float t)\n"),
            "{}",
            r.code
        );
        // The loop as `fix` writes it (the one spelling, `rewrite::forms::TetraLoop`).
        assert!(r.code.contains("for( int i=ZERO; i<4; i++ )"), "{}", r.code);
        assert!(r.code.contains("map(pos+e*h)"), "{}", r.code);
        assert!(r.code.contains("return n;"), "{}", r.code);
    }

    #[test]
    fn an_adaptive_epsilon_is_preferred_where_the_function_has_the_ray_distance() {
        let mut adaptive = row(Estimator::Forward, 1e-3, 0.2, true);
        adaptive.epsilon = super::super::report::EpsilonField(EpsilonChoice::Adaptive(1e-3));
        let rows = vec![row(Estimator::Forward, 1e-3, 0.1, true), adaptive];
        let none = rec(&rows);
        assert_eq!(none.epsilon.0, EpsilonChoice::Fixed(1e-3));
        let paste = PasteTarget {
            ray_distance: Some("t".into()),
            ..PasteTarget::default()
        };
        let with_t = rec_with(&rows, EpsilonBounds::default(), &sdf(), &paste);
        assert_eq!(
            with_t.epsilon.0,
            EpsilonChoice::Adaptive(1e-3),
            "{}",
            with_t.reason
        );
        assert!(
            with_t.code.contains("float h = 0.001 * t;"),
            "{}",
            with_t.code
        );
    }

    #[test]
    fn a_measured_central_carries_the_sn401_allow() {
        // Only central meets the bound: SN401 would hint at the printed code, and its advice
        // for a scene that needs the accuracy is to allow it, which measure has measured.
        let rows = vec![
            row(Estimator::Tetrahedron, 1e-3, 0.9, false),
            row(Estimator::Central, 1e-3, 0.2, true),
        ];
        let r = rec(&rows);
        assert_eq!(r.estimator, Estimator::Central);
        assert!(
            r.code.starts_with(
                "// sdf-normals: allow(SN401) measured: no 4-call form meets p99 <= 0.5 deg here\nvec3 calcNormal("
            ),
            "{}",
            r.code
        );
        // A tetrahedron gets none.
        let rows = vec![row(Estimator::Tetrahedron, 1e-3, 0.1, true)];
        assert!(!rec(&rows).code.contains("allow("));
    }

    #[test]
    fn the_fix_arguments_write_the_recommendation() {
        let t = PasteTarget {
            ray_distance: Some("dist".into()),
            ..PasteTarget::default()
        };
        let apply = |e, eps| fix_arguments(e, eps, &t, "getNormal");
        assert_eq!(
            apply(Estimator::TetrahedronLoop, EpsilonChoice::Adaptive(1e-4)).as_deref(),
            Some("sdf-normals fix --estimator tetrahedron_loop --epsilon '0.0001*dist' --function getNormal")
        );
        assert_eq!(
            apply(Estimator::Forward, EpsilonChoice::Fixed(3.16e-4)).as_deref(),
            Some("sdf-normals fix --estimator forward --epsilon 0.000316 --function getNormal")
        );
        // `fix` does not write the edge form, nor `k*t` without a `t` to scale by.
        assert_eq!(
            apply(Estimator::CentralEdge, EpsilonChoice::Fixed(1e-3)),
            None
        );
        let no_t = PasteTarget::default();
        assert_eq!(
            fix_arguments(
                Estimator::Forward,
                EpsilonChoice::Adaptive(1e-3),
                &no_t,
                "f"
            ),
            None
        );
    }
}
