//! What a measurement is asked to do: the options every stage of [`super::run`] reads, and
//! their validation. A leaf of the measure module: the stages import it, it imports none of
//! them but the candidate epsilons it defaults to.

use super::candidates;
use super::error::MeasureError;

/// Where the measured surface points come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PointsSource {
    /// Where the scene's own render calls its normal function (its camera, its `t`).
    #[default]
    Camera,
    /// Probe rays from a sphere of viewpoints around the origin.
    Sphere,
}

impl PointsSource {
    pub fn as_str(self) -> &'static str {
        match self {
            PointsSource::Camera => "camera",
            PointsSource::Sphere => "sphere",
        }
    }
}

#[derive(Debug, Clone)]
pub struct MeasureOptions {
    /// Surface points to measure at.
    pub points: usize,
    /// Where they come from (the camera capture falls back to the sphere, with a warning, when
    /// the render does not call the normal function or it cannot be captured).
    pub points_source: PointsSource,
    /// Fixed epsilons swept.
    pub epsilons: Vec<f64>,
    /// Coefficients `k` of the adaptive epsilons `k * t`.
    pub adaptive_k: Vec<f64>,
    /// The accuracy the recommendation must meet: p99 angular error, degrees.
    pub max_error_deg: f64,
    /// `iTime` of the frame measured.
    pub time: f32,
    /// Radius of the sphere of viewpoints the probe rays start from.
    pub view_distance: f64,
    /// Radius of the ball at the origin the rays aim into.
    pub target_radius: f64,
    pub extremes: bool,
    /// Points per translated or synthetic extremes case.
    pub extreme_points: usize,
    /// Measure compile and run time (cold, one worker per measurement).
    pub cost: bool,
    pub cost_rounds: usize,
    /// Cost every form, not only those whose cost can matter to the recommendation (see
    /// [`super::recommend::forms_to_cost`]).
    pub cost_all: bool,
    /// Cost renders at once (each its own worker process; see [`super::cost::CostPlan`]).
    pub cost_parallel: usize,
    pub reference: ReferenceChoice,
    /// The epsilons `check` accepts; the recommendation stays inside them.
    pub epsilon_bounds: crate::rules::EpsilonBounds,
}

impl Default for MeasureOptions {
    fn default() -> MeasureOptions {
        MeasureOptions {
            points: 512,
            points_source: PointsSource::Camera,
            epsilons: candidates::default_sweep(),
            adaptive_k: candidates::DEFAULT_ADAPTIVE_K.to_vec(),
            max_error_deg: 0.5,
            time: 0.0,
            view_distance: 6.0,
            target_radius: 1.5,
            extremes: true,
            extreme_points: 64,
            cost: true,
            cost_rounds: 3,
            cost_all: false,
            cost_parallel: std::thread::available_parallelism().map_or(1, |n| n.get()),
            reference: ReferenceChoice::Auto,
            epsilon_bounds: crate::rules::EpsilonBounds::default(),
        }
    }
}

/// Which reference to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceChoice {
    /// f64 on the CPU when the interpreter can run the SDF, else the GPU fit.
    #[default]
    Auto,
    Cpu,
    Gpu,
}

pub(super) fn check_options(o: &MeasureOptions) -> Result<(), MeasureError> {
    let bad = |m: String| Err(MeasureError::Options(m));
    if o.points == 0 || o.points > 100_000 {
        return bad(format!("--points must be 1..=100000, not {}", o.points));
    }
    if o.epsilons.is_empty() && o.adaptive_k.is_empty() {
        return bad("no epsilons to sweep".into());
    }
    if let Some(e) = o
        .epsilons
        .iter()
        .chain(&o.adaptive_k)
        .find(|e| !(e.is_finite() && **e > 0.0 && **e < 1e3))
    {
        return bad(format!("epsilon {e} is not a positive offset"));
    }
    if !(o.max_error_deg.is_finite() && o.max_error_deg > 0.0) {
        return bad(format!(
            "--max-error must be positive, not {}",
            o.max_error_deg
        ));
    }
    if !(o.view_distance.is_finite() && o.view_distance > 0.0) {
        return bad(format!(
            "--view-distance must be positive, not {}",
            o.view_distance
        ));
    }
    Ok(())
}
