//! Angular error statistics.

use serde::Serialize;

/// Mean, 99th percentile and maximum of the angular error in degrees over the finite
/// estimates; `None` (JSON `null`) when there was none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ErrorStats {
    pub mean: Option<f64>,
    pub p99: Option<f64>,
    pub max: Option<f64>,
}

/// Errors of one candidate over a set of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub error: ErrorStats,
    /// Estimates with a NaN or infinite component (`normalize(0)` and worse).
    pub non_finite: usize,
    /// Points that counted (finite or not).
    pub points: usize,
}

impl Summary {
    /// `errors` holds one entry per point: the error in degrees, or `None` for a non-finite
    /// estimate.
    pub fn of(errors: &[Option<f64>]) -> Summary {
        let mut finite: Vec<f64> = errors.iter().flatten().copied().collect();
        let non_finite = errors.len() - finite.len();
        finite.sort_by(f64::total_cmp);
        let error = if finite.is_empty() {
            ErrorStats::default()
        } else {
            let n = finite.len();
            // Nearest rank: the smallest value with at least 99% of the values at or below it.
            let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
            ErrorStats {
                mean: Some(finite.iter().sum::<f64>() / n as f64),
                p99: Some(finite[rank - 1]),
                max: Some(finite[n - 1]),
            }
        };
        Summary {
            error,
            non_finite,
            points: errors.len(),
        }
    }

    /// Usable: every estimate finite and the 99th percentile within `bound` degrees.
    pub fn meets(&self, bound: f64) -> bool {
        self.non_finite == 0 && self.error.p99.is_some_and(|p| p <= bound)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_is_nearest_rank() {
        let e: Vec<Option<f64>> = (1..=200).map(|i| Some(i as f64)).collect();
        let s = Summary::of(&e);
        assert_eq!(s.error.p99, Some(198.0));
        assert_eq!(s.error.max, Some(200.0));
        assert_eq!(s.error.mean, Some(100.5));
        assert_eq!(s.non_finite, 0);
    }

    #[test]
    fn all_non_finite_gives_no_statistics() {
        let s = Summary::of(&[None, None]);
        assert_eq!(s.error, ErrorStats::default());
        assert_eq!(s.non_finite, 2);
        assert!(!s.meets(1.0));
    }
}
