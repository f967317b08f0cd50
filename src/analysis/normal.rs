//! The public description of one normal function: what `check --format json` reports and what
//! the rules and the rewrite read.

use std::ops::Range;

use serde::Serialize;

use super::eval::Interpretation;
use super::geometry::{Family, Geometry};
use super::poly::{format_number, Atom};

/// The estimator forms the tool recognises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    Forward,
    ReverseForward,
    Central,
    Tetrahedron,
    TetrahedronLoop,
    CentralEdge,
    /// The normal of a heightfield: two horizontal axes differenced, the vertical component
    /// set to the step (`vec3(h(p - e.xyy) - h(p + e.xyy), 2.0*e.x, ...)`, `n.y = eps`, or a
    /// cross product of the two tangents).
    Heightfield,
    Unknown,
}

impl Estimator {
    pub fn as_str(self) -> &'static str {
        match self {
            Estimator::Forward => "forward",
            Estimator::ReverseForward => "reverse_forward",
            Estimator::Central => "central",
            Estimator::Tetrahedron => "tetrahedron",
            Estimator::TetrahedronLoop => "tetrahedron_loop",
            Estimator::CentralEdge => "central_edge",
            Estimator::Heightfield => "heightfield",
            Estimator::Unknown => "unknown",
        }
    }

    pub fn parse(s: &str) -> Option<Estimator> {
        [
            Estimator::Forward,
            Estimator::ReverseForward,
            Estimator::Central,
            Estimator::Tetrahedron,
            Estimator::TetrahedronLoop,
            Estimator::CentralEdge,
            Estimator::Heightfield,
            Estimator::Unknown,
        ]
        .into_iter()
        .find(|e| e.as_str() == s)
    }
}

/// How the loop variable of a loop-form estimator starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopBound {
    /// A macro such as `ZERO` (`#define ZERO (min(iFrame,0))`).
    ZeroMacro,
    /// `min(iFrame, 0)` written in place (either argument order).
    InlineMin,
    /// A compile-time constant such as `0`: the compiler unrolls the loop.
    Literal,
    /// Some other runtime value.
    Runtime,
}

/// The offset scale.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Epsilon {
    /// Distance from the evaluation point to each offset sample, when it is a constant.
    pub value: Option<f64>,
    /// The same distance as an expression (`0.001*t`, `eps`, `0.0005`).
    pub expr: String,
    /// `true` when it scales with a runtime argument (the ray distance, usually).
    pub adaptive: bool,
    /// The step as the author wrote it, when it is a constant: the offset along each axis
    /// (`0.04` in `k.xyy*0.04`, whose samples lie `0.0693` away), or the distance itself when
    /// that is the round number (`0.5773*0.0005`).
    pub written: Option<f64>,
    /// The same as an expression (`0.002*t`).
    pub written_expr: String,
}

impl Epsilon {
    /// The step in the author's terms, with the distance beside it when the two differ:
    /// `0.04 (samples 0.0693 away)`.
    pub fn describe(&self) -> String {
        if self.written_expr == self.expr {
            self.expr.clone()
        } else {
            format!("{} (samples {} away)", self.written_expr, self.expr)
        }
    }
}

/// How the estimator reads the distance field.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SdfAccess {
    pub callee: String,
    /// Accessor of a non-float return (`x` of a `vec2`, a struct field).
    pub accessor: Option<String>,
    /// Source text of the arguments other than the position, in order.
    pub extra_args: Vec<String>,
    /// Position of the position argument among the call's arguments.
    pub position_arg: usize,
    /// The position is passed inside another value (`m4(vec4(p + e, 0.0))`, a struct built
    /// around it): a call written `callee(p + offset)` would not be this one, so the rewrites
    /// and the probes, which write it that way, leave the function alone.
    #[serde(skip)]
    pub wrapped: bool,
}

/// One recognised normal function.
#[derive(Debug, Clone)]
pub struct NormalFunction {
    pub name: String,
    /// Definition range in the composed text.
    pub range: Range<usize>,
    pub name_range: Range<usize>,
    pub estimator: Estimator,
    pub samples: usize,
    pub sdf: SdfAccess,
    /// Per sample, in evaluation order: the offset divided by the epsilon distance.
    pub offsets: Vec<[f64; 3]>,
    pub epsilon: Epsilon,
    pub normalized: bool,
    /// How many times the result passes through `normalize` inside the function.
    pub normalize_count: u8,
    pub loop_bound: Option<LoopBound>,
    /// A large epsilon (0.01 to 0.05) that rounds edges on purpose.
    pub rounding: bool,
    /// Name of the vector parameter the samples are offset from (or of the local point, see
    /// `position_local`).
    pub position_param: String,
    /// The samples are offset from a point the function computes itself (`vec3 p = r.o +
    /// t*r.d` from a struct parameter), not from a parameter: `measure`, `fix` and the probes,
    /// which pass the point in, cannot place their own.
    pub position_local: bool,
    pub geometry: Geometry,
    pub interpretation: Interpretation,
    /// Indices (into `interpretation.samples`) of this estimator's samples: those the
    /// returned value is built from.
    pub sample_indices: Vec<usize>,
    /// Samples of the same SDF that do not reach the returned value (an edge term, or a
    /// centre sample computed and never subtracted).
    pub extra_samples: Vec<usize>,
    /// When the epsilon is a vector parameter and the calls pass different constants: each
    /// call (its range in the composed text) with the epsilon it gives. The rest of this
    /// description is the first call's.
    pub call_sites: Vec<(Range<usize>, Epsilon)>,
    /// Why interpretation stopped early, if it did.
    pub bail: Option<String>,
    /// Ranges in the composed text of the loop that produced the samples.
    pub loop_range: Option<Range<usize>>,
    /// Source text of the loop variable's initial value (`ZERO`, `min(iFrame,0)`, `0`).
    pub loop_init: Option<(String, Range<usize>)>,
}

impl NormalFunction {
    /// Why a rewrite or a probe that passes its own point to the function cannot handle it:
    /// the samples are offset from a point the function computes itself
    /// ([`NormalFunction::position_local`]). `None` when they are offset from a parameter.
    pub fn local_position_reason(&self) -> Option<String> {
        self.position_local.then(|| {
            format!(
                "its samples are taken around `{}`, a point it computes from its parameters, not a `vec3` parameter that a rewrite or a probe could pass its own point through",
                self.position_param
            )
        })
    }
}

/// Below this absolute offset single-precision noise shows in the normals of unit-scale scenes.
pub const MIN_EPSILON: f64 = 1e-5;
/// `k` in an adaptive `k*t` below which the offset is within a few ulps of `t` itself.
pub const MIN_RELATIVE_EPSILON: f64 = 8.0 * f32::EPSILON as f64;
/// Offsets of at least this size round edges visibly (the rounding idiom).
pub const ROUNDING_EPSILON: f64 = 0.01;
/// Above this size the normal loses real detail.
pub const LARGE_EPSILON: f64 = 0.05;

/// `edge_term`: samples of the SDF outside the returned value feed a value the function
/// hands out (an edge or curvature term computed beside the normal).
pub(super) fn estimator_of(
    g: &Geometry,
    from_loop: bool,
    bailed: bool,
    edge_term: bool,
) -> Estimator {
    if bailed {
        return Estimator::Unknown;
    }
    let centres = g.taps.iter().filter(|t| t.is_centre()).count();
    match g.family {
        Family::Tetrahedron if from_loop => Estimator::TetrahedronLoop,
        Family::Tetrahedron => Estimator::Tetrahedron,
        Family::Heightfield => Estimator::Heightfield,
        Family::Central if edge_term || (centres == 1 && g.taps.len() == 7) => {
            Estimator::CentralEdge
        }
        Family::Central => Estimator::Central,
        Family::Forward => {
            let negative = g
                .taps
                .iter()
                .filter(|t| t.axis().is_some_and(|a| a.1 < 0))
                .count();
            let positive = g
                .taps
                .iter()
                .filter(|t| t.axis().is_some_and(|a| a.1 > 0))
                .count();
            if negative > positive {
                Estimator::ReverseForward
            } else {
                Estimator::Forward
            }
        }
        Family::Unknown => Estimator::Unknown,
    }
}

pub(super) fn epsilon_of(g: &Geometry, interp: &Interpretation) -> Epsilon {
    if g.taps.is_empty() {
        // The offsets are not one step times constant directions: the step is not known,
        // which is not the same as zero.
        let expr = if g.scale.is_zero() {
            "unknown".to_string()
        } else {
            render_scale(&g.scale, interp)
        };
        return Epsilon {
            value: None,
            expr: expr.clone(),
            adaptive: false,
            written: None,
            written_expr: expr,
        };
    }
    let radius = g.sample_radius();
    let eps = g.scale.scale(radius);
    let adaptive = eps.any_atom(|a| match interp.atoms.get(a) {
        Atom::Param(_) => true,
        Atom::Opaque { uses_position, .. } => *uses_position,
        _ => false,
    });
    // The per-axis offset of the first off-centre sample: what `k.xyy*h` writes as `h`.
    let along_axis = g
        .taps
        .iter()
        .find(|t| !t.is_centre())
        .map(|t| t.k.iter().fold(0.0f64, |m, x| m.max(x.abs())))
        .unwrap_or(radius);
    let per_axis = g.scale.scale(along_axis);
    let written =
        if is_round(leading_coefficient(&per_axis)) || !is_round(leading_coefficient(&eps)) {
            per_axis
        } else {
            eps.clone()
        };
    match eps.as_const() {
        Some(v) => Epsilon {
            value: Some(round_sig(v.abs(), 6)),
            expr: format_number(round_sig(v.abs(), 3)),
            adaptive,
            written: written.as_const().map(|w| round_sig(w.abs(), 6)),
            written_expr: render_scale(&written, interp),
        },
        None => Epsilon {
            value: None,
            expr: render_scale(&eps, interp),
            adaptive,
            written: None,
            written_expr: render_scale(&written, interp),
        },
    }
}

/// The coefficient of a one-term length (`0.002` of `0.002*t`); `None` for a sum.
fn leading_coefficient(p: &super::poly::Poly) -> Option<f64> {
    match p.as_const() {
        Some(v) => Some(v),
        None => p.single_term().map(|(_, c)| c),
    }
}

/// A number an author would type: two significant digits at most (`0.0005`, `0.04`,
/// `0.0025`), unlike `0.0693` or `0.000289` that come out of a `√3` or a `0.5773`.
fn is_round(x: Option<f64>) -> bool {
    x.is_some_and(|x| x != 0.0 && ((round_sig(x, 2) - x) / x).abs() < 1e-3)
}

/// A symbolic length, readable and with a positive coefficient: `0.001*t`.
pub fn render_scale(eps: &super::poly::Poly, interp: &Interpretation) -> String {
    if let Some(v) = eps.as_const() {
        return format_number(round_sig(v.abs(), 3));
    }
    let sign = eps.terms().first().map_or(1.0, |t| t.1.signum());
    let terms: Vec<String> = eps
        .scale(sign)
        .terms()
        .iter()
        .map(|(m, c)| {
            let coef = round_sig(*c, 3);
            let mut s = String::new();
            if (coef - 1.0).abs() > 1e-12 || m.is_one() {
                s.push_str(&format_number(coef));
            }
            for &(a, e) in &m.0 {
                let name = interp.atoms.name(a);
                let piece = match e {
                    1 => name,
                    -1 => format!("/{name}"),
                    e => format!("pow({name},{e})"),
                };
                if !s.is_empty() && !piece.starts_with('/') {
                    s.push('*');
                }
                if s.is_empty() && piece.starts_with('/') {
                    s.push('1');
                }
                s.push_str(&piece);
            }
            s
        })
        .collect();
    terms.join("+")
}

/// Rounds to `digits` significant digits.
pub fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let magnitude = x.abs().log10().floor() as i32;
    let factor = 10f64.powi(digits - 1 - magnitude);
    (x * factor).round() / factor
}
