//! The recommendation: the cheapest estimator and epsilon that meet the accuracy asked for.
//!
//! Cheapest means fewest `map()` calls per normal first. Forms with the same count (forward,
//! reverse forward, tetrahedron and its loop) are equally cheap unless the measured steady
//! frame time says otherwise by more than [`SAME_COST`]; among equally cheap candidates the
//! most accurate wins, which is what makes the choice robust to timing noise.

use super::estimators::{self, EpsilonChoice};
use super::report::{short, CurrentReport, EstimatorRow, Recommendation};
use super::target::SdfCall;
use crate::analysis::normal::MIN_RELATIVE_EPSILON;
use crate::analysis::Estimator;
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

/// More accurate first: p99, then the mean, then (for equal errors, as on planes where every
/// epsilon is exact) the epsilon nearest the conventional 1e-3, which leaves the most margin
/// to float noise on one side and to lost detail on the other.
fn accuracy_order(a: &EstimatorRow, b: &EstimatorRow) -> std::cmp::Ordering {
    let mean = |r: &EstimatorRow| r.error_deg.mean.unwrap_or(f64::INFINITY);
    let margin = |r: &EstimatorRow| match r.epsilon.0 {
        EpsilonChoice::Fixed(e) => (e.log10() + 3.0).abs(),
        EpsilonChoice::Adaptive(_) => 0.0,
    };
    p99(a)
        .total_cmp(&p99(b))
        .then(mean(a).total_cmp(&mean(b)))
        .then(margin(a).total_cmp(&margin(b)))
}

fn fixed(r: &EstimatorRow) -> f64 {
    match r.epsilon.0 {
        EpsilonChoice::Fixed(e) => e,
        EpsilonChoice::Adaptive(_) => f64::NAN,
    }
}

pub fn recommend(
    rows: &[EstimatorRow],
    bound: f64,
    epsilon: EpsilonBounds,
    sdf: &SdfCall,
    current: Option<&CurrentReport>,
) -> Recommendation {
    let passing: Vec<&EstimatorRow> = rows
        .iter()
        .filter(|r| r.meets_bound && recommendable(r, rows, epsilon))
        .collect();
    let (chosen, meets) = if passing.is_empty() {
        let best_of = |eligible: bool| {
            rows.iter()
                .filter(|r| r.nan == 0 && (!eligible || recommendable(r, rows, epsilon)))
                .min_by(|a, b| accuracy_order(a, b))
        };
        let best = best_of(true)
            .or_else(|| best_of(false))
            .or_else(|| rows.first());
        (best, false)
    } else {
        let fewest = passing.iter().map(|r| r.samples).min().unwrap_or(0);
        let cheap: Vec<&EstimatorRow> = passing
            .iter()
            .copied()
            .filter(|r| r.samples == fewest)
            .collect();
        let fastest = cheap
            .iter()
            .filter_map(|r| r.frame_ms)
            .fold(f64::INFINITY, f64::min);
        let pick = cheap
            .iter()
            .copied()
            .filter(|r| r.frame_ms.is_none_or_fast(fastest))
            .min_by(|a, b| accuracy_order(a, b));
        (pick, true)
    };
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
        };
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
            s.push_str(&format!(
                "; {} also do, and it is the most accurate of those within {}% of the fastest frame time",
                same.join(", "),
                ((SAME_COST - 1.0) * 100.0).round()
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
    if r.estimator == Estimator::Tetrahedron {
        if let Some(l) = rows.iter().find(|o| {
            o.estimator == Estimator::TetrahedronLoop && o.epsilon == r.epsilon && o.meets_bound
        }) {
            if let (Some(a), Some(b)) = (r.compile_ms, l.compile_ms) {
                if b < a {
                    reason.push_str(&format!(
                        "; the loop form compiles {:.2}x faster here (same samples), worth it for a large map()",
                        a / b
                    ));
                }
            }
        }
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
                if let (Some(a), Some(b)) = (c.frame_ms, r.frame_ms) {
                    reason.push_str(&format!(", frame time {:.2}x", a / b));
                }
                if let (Some(a), Some(b)) = (c.compile_ms, r.compile_ms) {
                    reason.push_str(&format!(
                        " and compile time {:.2}x the recommendation's",
                        a / b
                    ));
                }
            }
            _ => reason.push_str(&format!(
                "; your {} ({}) could not be measured",
                c.function,
                c.estimator.as_str()
            )),
        }
    }
    let code = estimators::user_function(r.estimator, &|q| sdf.call(q), r.epsilon.0);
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
    }
}

trait FastEnough {
    fn is_none_or_fast(&self, fastest: f64) -> bool;
}

impl FastEnough for Option<f64> {
    fn is_none_or_fast(&self, fastest: f64) -> bool {
        match self {
            Some(ms) => !fastest.is_finite() || *ms <= fastest * SAME_COST,
            None => true,
        }
    }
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
            samples: if e == Estimator::Central { 6 } else { 4 },
            error_deg: ErrorStats {
                mean: Some(p99 / 2.0),
                p99: Some(p99),
                max: Some(p99 * 2.0),
            },
            nan: 0,
            spirv_words: None,
            pipeline_ms: None,
            frame_ms: None,
            compile_ms: None,
            pipeline_ratio: None,
            frame_ratio: None,
            compile_ratio: None,
            current: false,
            meets_bound: meets,
        }
    }

    fn sdf() -> SdfCall {
        SdfCall {
            callee: "map".into(),
            accessor: None,
            extra_args: Vec::new(),
            position_arg: 0,
        }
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
        let r = recommend(&rows, 0.5, EpsilonBounds::default(), &sdf(), None);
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
        let r = recommend(&rows, 0.5, EpsilonBounds::default(), &sdf(), None);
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
        let r = recommend(&rows, 0.5, EpsilonBounds::default(), &sdf(), None);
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
        let r = recommend(&rows, 0.5, bounds, &sdf(), None);
        assert_eq!(r.epsilon.0, EpsilonChoice::Fixed(1e-3));
        let r = recommend(&rows, 0.5, EpsilonBounds::default(), &sdf(), None);
        assert_eq!(r.epsilon.0, EpsilonChoice::Fixed(3e-4));
    }
}
