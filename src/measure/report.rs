//! The measurement's result: what `--format json` prints (a stable shape; fields may be added)
//! and what the table and plots are drawn from.

use serde::{Serialize, Serializer};

use super::cost::FormCost;
use super::estimators::EpsilonChoice;
use super::stats::ErrorStats;
use crate::analysis::Estimator;

/// An epsilon in the JSON: the fixed offset as a number, or `"adaptive"` (with `adaptive_k`
/// beside it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpsilonField(pub EpsilonChoice);

impl Serialize for EpsilonField {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            EpsilonChoice::Fixed(h) => s.serialize_f64(h),
            EpsilonChoice::Adaptive(_) => s.serialize_str("adaptive"),
        }
    }
}

impl EpsilonField {
    pub fn adaptive_k(&self) -> Option<f64> {
        match self.0 {
            EpsilonChoice::Adaptive(k) => Some(k),
            EpsilonChoice::Fixed(_) => None,
        }
    }

    /// `3.16e-4` or `1e-3*t`.
    pub fn label(&self) -> String {
        match self.0 {
            EpsilonChoice::Fixed(h) => short(h),
            EpsilonChoice::Adaptive(k) => format!("{}*t", short(k)),
        }
    }
}

/// A number in three significant digits, scientific below 0.01.
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    if x.abs() >= 0.01 && x.abs() < 1e4 {
        let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorRow {
    pub estimator: Estimator,
    pub epsilon: EpsilonField,
    pub adaptive_k: Option<f64>,
    /// `map()` calls per normal.
    pub samples: usize,
    pub error_deg: ErrorStats,
    /// Estimates with a NaN or infinite component.
    pub nan: usize,
    pub spirv_words: Option<usize>,
    pub pipeline_ms: Option<f64>,
    pub frame_ms: Option<f64>,
    /// Lowest and highest steady frame time over the cost rounds.
    pub frame_ms_range: Option<[f64; 2]>,
    pub compile_ms: Option<f64>,
    /// Each cost divided by the lowest among the forms.
    pub pipeline_ratio: Option<f64>,
    pub frame_ratio: Option<f64>,
    pub compile_ratio: Option<f64>,
    /// The user's own estimator and epsilon.
    pub current: bool,
    /// No NaN and p99 within `--max-error`.
    pub meets_bound: bool,
}

/// One cell of the extremes table: one case, one estimator, one fixed epsilon.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtremeRow {
    /// `distance` (the scene translated this far from the origin), `sharp_edges` (the scene's
    /// points near edges and creases), `flat` (a clamped SDF: zero gradient) or
    /// `union_inside` (the seam inside a union of two spheres).
    pub case: String,
    /// Nominal distance of the points from the origin.
    pub distance: f64,
    pub median_distance: f64,
    /// f32 spacing at the median distance from the origin (kept for scripts; what decides
    /// whether an offset survives is the spacing of each coordinate, below).
    pub float_spacing: f64,
    /// f32 spacing of each coordinate (x, y, z) at the median point: an offset along an axis
    /// below half of that axis's spacing rounds away, and once every offset coordinate does,
    /// every sample is equal.
    pub coordinate_spacing: [f64; 3],
    pub estimator: Estimator,
    pub epsilon: f64,
    pub error_deg: ErrorStats,
    pub nan: usize,
    pub points: usize,
}

/// The user's current estimator beside the recommendation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurrentReport {
    pub function: String,
    pub line: usize,
    pub estimator: Estimator,
    /// Its epsilon as written (`0.0005`, `0.001*t`).
    pub epsilon: String,
    pub samples: usize,
    /// Its measured error: the function itself, as written, when a probe can call it (see
    /// `measured`).
    pub error_deg: Option<ErrorStats>,
    pub nan: Option<usize>,
    /// `as_written` (its own code ran), `as_form` (its form at its epsilon ran: it takes
    /// arguments the probe cannot supply) or `no`.
    pub measured: String,
    /// Its form's costs (as in `estimators`), when measured.
    pub spirv_words: Option<usize>,
    pub pipeline_ms: Option<f64>,
    pub compile_ms: Option<f64>,
    pub frame_ms: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recommendation {
    pub estimator: Estimator,
    pub epsilon: EpsilonField,
    pub adaptive_k: Option<f64>,
    /// Its p99 error in degrees.
    pub error_deg: f64,
    pub samples: usize,
    /// Whether it meets `--max-error` (when nothing does, the most accurate is given).
    pub meets_bound: bool,
    pub reason: String,
    pub spirv_words: Option<usize>,
    pub pipeline_ms: Option<f64>,
    pub compile_ms: Option<f64>,
    pub frame_ms: Option<f64>,
    /// The estimator as GLSL for the user's SDF.
    pub code: String,
    /// The `sdf-normals fix` arguments that put it in place of the current normal function
    /// (the file goes last), when `fix --estimator` can write it.
    pub apply: Option<String>,
    /// The calls to change with it: set when the code takes the ray distance the function
    /// was not passed (`calcNormal(ro + rd*t)` -> `calcNormal(ro + rd*t, t)`); `apply` makes
    /// them too. Empty otherwise.
    pub caller_edits: Vec<crate::fix::ray_distance::CallerEdit>,
}

/// A form whose cost is not measured, and why (see `recommend::forms_to_cost`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NotCosted {
    pub estimator: Estimator,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub scene: String,
    /// The pass measured, when `scene` is a Shadertoy JSON export (its name and index).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pass: Option<crate::multipass::PassRef>,
    /// The SDF call measured, e.g. `map(p)`.
    pub sdf: String,
    /// Surface points with a reliable reference normal.
    pub points: usize,
    /// Where they come from: `camera` (the scene's own render) or `sphere` (probe rays).
    pub points_source: super::options::PointsSource,
    /// Points traced but left out (no reliable reference: a crease within the reference's
    /// step, a vanishing gradient).
    pub excluded_points: usize,
    /// Points near sharp features (see the `sharp_edges` extremes).
    pub sharp_points: usize,
    pub reference: String,
    /// Per-point error bounds of the reference over the points used.
    pub reference_error_deg: ErrorStats,
    pub adapter: String,
    /// Median ray distance `t` of the points: what the adaptive epsilons `k*t` scale with (the
    /// scene's own `t` for camera points; for sphere points the probe rays start on a sphere
    /// of radius `--view-distance`; NaN, `null` in JSON, for camera points of a normal function that takes no
    /// ray distance).
    pub ray_distance: f64,
    pub max_error_deg: f64,
    pub current: Option<CurrentReport>,
    pub estimators: Vec<EstimatorRow>,
    /// Per form: its cost in your pass (`basis` `pass`: the form in place of your normal
    /// function, the whole pass rendered) or of the normal alone (`normal_alone`).
    pub costs: Vec<FormCost>,
    /// Your pass as written, measured beside the forms (`null` when the costs are of the
    /// normal alone, or not measured).
    pub cost_as_written: Option<FormCost>,
    /// The pass as written measured again beside itself, over the first: the noise the
    /// costs' ranges are widened by (`null` without whole-pass costs).
    pub cost_self_check: Option<super::cost::Ratios>,
    /// The forms whose cost was not measured, each with why: none can change the choice (a
    /// form with more `map()` calls than one that meets the bound, one that meets it nowhere);
    /// empty without costs, and with `--cost-all`.
    pub not_costed: Vec<NotCosted>,
    pub extremes: Vec<ExtremeRow>,
    pub recommendation: Recommendation,
    pub warnings: Vec<String>,
}

impl Report {
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"error\": \"cannot serialise the report: {e}\"}}"));
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(short(3.1622776e-4), "3.16e-4");
        assert_eq!(short(0.5), "0.5");
        assert_eq!(short(0.0123), "0.0123");
        assert_eq!(short(1e-7), "1e-7");
        assert_eq!(short(12.5), "12.5");
    }

    #[test]
    fn epsilons_serialise_as_number_or_adaptive() {
        let f = serde_json::to_string(&EpsilonField(EpsilonChoice::Fixed(0.001))).unwrap();
        assert_eq!(f, "0.001");
        let a = serde_json::to_string(&EpsilonField(EpsilonChoice::Adaptive(0.001))).unwrap();
        assert_eq!(a, "\"adaptive\"");
    }
}
