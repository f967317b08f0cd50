//! The recommendation: the cheapest estimator and epsilon that meet the accuracy asked for.
//!
//! Cheapest means fewest `map()` calls per normal first. Forms with the same count (forward,
//! reverse forward, tetrahedron and its loop) are equally cheap unless the measured steady
//! frame time says otherwise by more than [`SAME_COST`]; among equally cheap candidates the
//! most accurate wins, which is what makes the choice robust to timing noise.

use super::estimators::{self, EpsilonChoice};
use super::report::{short, CurrentReport, EstimatorRow, Recommendation};
use super::target::SdfCall;
use crate::analysis::Estimator;

/// Frame times within this factor of the fastest count as the same cost.
pub const SAME_COST: f64 = 1.25;

fn p99(r: &EstimatorRow) -> f64 {
    r.error_deg.p99.unwrap_or(f64::INFINITY)
}

pub fn recommend(
    rows: &[EstimatorRow],
    bound: f64,
    sdf: &SdfCall,
    current: Option<&CurrentReport>,
) -> Recommendation {
    let passing: Vec<&EstimatorRow> = rows.iter().filter(|r| r.meets_bound).collect();
    let (chosen, meets) = if passing.is_empty() {
        let best = rows
            .iter()
            .filter(|r| r.nan == 0)
            .min_by(|a, b| p99(a).total_cmp(&p99(b)))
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
            .min_by(|a, b| p99(a).total_cmp(&p99(b)));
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
