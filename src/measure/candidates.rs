//! The epsilons swept: fixed offsets log-spaced over the whole useful f32 range, and
//! adaptive `k * t` offsets that scale with the ray distance.

use super::estimators::EpsilonChoice;
use crate::analysis::{Epsilon, Estimator};

/// 13 fixed offsets, 1e-7 .. 1e-1, half a decade apart: from below f32 spacing at unit scale
/// (where every sample rounds to the same value) to visible rounding of edges.
pub fn default_sweep() -> Vec<f64> {
    (0..13).map(|k| 10f64.powf(-7.0 + 0.5 * k as f64)).collect()
}

/// Coefficients of adaptive offsets `k * t`.
pub const DEFAULT_ADAPTIVE_K: [f64; 4] = [1e-4, 3e-4, 1e-3, 3e-3];

/// One estimator at one epsilon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub estimator: Estimator,
    pub epsilon: EpsilonChoice,
    /// The user's own estimator and epsilon.
    pub current: bool,
}

impl Candidate {
    /// The offset at ray distance `t`.
    pub fn h(&self, t: f32) -> f32 {
        match self.epsilon {
            EpsilonChoice::Fixed(h) => h as f32,
            EpsilonChoice::Adaptive(k) => k as f32 * t,
        }
    }
}

/// The user's epsilon as a choice the probes can run: a constant, or `k*t` when the
/// expression is a constant times the ray distance.
pub fn current_epsilon(e: &Epsilon, ray_distance: Option<&str>) -> Option<EpsilonChoice> {
    if let Some(v) = e.value {
        return (v > 0.0 && v.is_finite()).then_some(EpsilonChoice::Fixed(v));
    }
    if !e.adaptive {
        return None;
    }
    let compact: String = e.expr.chars().filter(|c| !c.is_whitespace()).collect();
    let (k, var) = compact.split_once('*').and_then(|(a, b)| {
        a.parse::<f64>()
            .ok()
            .map(|k| (k, b))
            .or_else(|| b.parse().ok().map(|k| (k, a)))
    })?;
    let is_distance = ray_distance.map_or(var.len() <= 4, |t| t == var);
    (is_distance && k > 0.0 && k.is_finite()).then_some(EpsilonChoice::Adaptive(k))
}

/// The other spelling of the same sum: the unrolled tetrahedron and its loop.
fn twin(e: Estimator) -> Option<Estimator> {
    match e {
        Estimator::Tetrahedron => Some(Estimator::TetrahedronLoop),
        Estimator::TetrahedronLoop => Some(Estimator::Tetrahedron),
        _ => None,
    }
}

/// Every candidate of one form: the sweep, the adaptive coefficients and, when it is this
/// form or its other spelling (the tetrahedron's loop), the user's current epsilon (unless
/// already in the sweep). The twin needs the row: `check` asks for the loop (SN201), so where
/// the user's unrolled tetrahedron at their epsilon wins, the loop at that epsilon must be
/// there to be recommended instead (it was not, and measure advised keeping the unrolled one).
pub fn for_form(
    form: Estimator,
    sweep: &[f64],
    adaptive: &[f64],
    current: Option<(Estimator, EpsilonChoice)>,
) -> Vec<Candidate> {
    let mut out: Vec<Candidate> = sweep
        .iter()
        .map(|&h| Candidate {
            estimator: form,
            epsilon: EpsilonChoice::Fixed(h),
            current: false,
        })
        .chain(adaptive.iter().map(|&k| Candidate {
            estimator: form,
            epsilon: EpsilonChoice::Adaptive(k),
            current: false,
        }))
        .collect();
    if let Some((e, eps)) = current {
        if e == form || twin(e) == Some(form) {
            let same = |c: &Candidate| match (c.epsilon, eps) {
                (EpsilonChoice::Fixed(a), EpsilonChoice::Fixed(b))
                | (EpsilonChoice::Adaptive(a), EpsilonChoice::Adaptive(b)) => {
                    (a - b).abs() <= 1e-6 * b.abs()
                }
                _ => false,
            };
            let current = e == form;
            match out.iter_mut().find(|c| same(c)) {
                Some(c) => c.current = current,
                None => out.push(Candidate {
                    estimator: form,
                    epsilon: eps,
                    current,
                }),
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_spans_1e_7_to_1e_1() {
        let s = default_sweep();
        assert_eq!(s.len(), 13);
        assert!((s[0] - 1e-7).abs() < 1e-20);
        assert!((s[12] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn adaptive_expressions_become_k_times_t() {
        let e = Epsilon {
            value: None,
            expr: "0.001*t".into(),
            adaptive: true,
            written: None,
            written_expr: "0.001*t".into(),
        };
        assert_eq!(
            current_epsilon(&e, Some("t")),
            Some(EpsilonChoice::Adaptive(0.001))
        );
        let fixed = Epsilon {
            value: Some(5e-4),
            expr: "0.0005".into(),
            adaptive: false,
            written: Some(5e-4),
            written_expr: "0.0005".into(),
        };
        assert_eq!(
            current_epsilon(&fixed, None),
            Some(EpsilonChoice::Fixed(5e-4))
        );
    }

    #[test]
    fn the_current_epsilon_joins_its_form() {
        let c = for_form(
            Estimator::Tetrahedron,
            &[1e-3],
            &[],
            Some((Estimator::Tetrahedron, EpsilonChoice::Fixed(5e-4))),
        );
        assert_eq!(c.len(), 2);
        assert!(c[1].current);
        let c = for_form(
            Estimator::Central,
            &[1e-3],
            &[],
            Some((Estimator::Central, EpsilonChoice::Fixed(1e-3))),
        );
        assert_eq!(c.len(), 1);
        assert!(c[0].current);
        // The loop gets the user's unrolled epsilon too, as a candidate, not as theirs.
        let c = for_form(
            Estimator::TetrahedronLoop,
            &[1e-3],
            &[],
            Some((Estimator::Tetrahedron, EpsilonChoice::Fixed(5e-4))),
        );
        assert_eq!(c.len(), 2);
        assert_eq!(c[1].epsilon, EpsilonChoice::Fixed(5e-4));
        assert!(!c[1].current);
    }
}
