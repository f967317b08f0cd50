//! SN101: an epsilon too small for float precision.

use super::{eps, Context, Rule};
use crate::analysis::normal::MIN_RELATIVE_EPSILON as MIN_RELATIVE;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct EpsilonTooSmall;

/// An offset of fewer float steps than this (at the scene's far distance) quantises the
/// differences to a few bits.
const MIN_ULPS: f64 = 4.0;

const EXPLANATION: &str = "\
## What it does
Flags a normal epsilon below 1e-5, below a few float steps (ulps) at the distances the scene's
rays travel, or, for an adaptive `k*t`, a `k` so small that `k*t` is within a few ulps of `t`.

## Why is this bad?
A float has 24 significant bits: at distance `D` from the origin, positions are spaced
`2^(floor(log2 D) - 23)` apart. An offset of a few such steps makes each difference
`f(p + h) - f(p)` a few-bit number, and the normals turn to noise; an offset below one step
rounds away entirely, every sample is equal, the sum is zero and `normalize(vec3(0))` is NaN,
which shows as black or flickering pixels.

Below the absolute bound (`[epsilon] min`, 1e-5) this is a warning. Against the march's far
limit (the largest distance a loop compares the ray distance with) it is a hint: that limit
bounds the march, and most scenes hit nothing near it.

## Example
```glsl
const float EPS = 1e-7;
vec3 n = normalize(vec3(map(p + vec3(EPS,0,0)) - map(p), ...));
```
Use instead a relative epsilon, `0.001*t` with `t` the ray distance, or at least `1e-4`.

## Configuration
The bound (1e-5) is `[epsilon] min` in `sdf-normals.toml`, for scenes whose scale is not
about one unit.
";

impl Rule for EpsilonTooSmall {
    fn code(&self) -> &'static str {
        "SN101"
    }
    fn name(&self) -> &'static str {
        "epsilon-too-small"
    }
    fn severity(&self) -> Severity {
        Severity::Warning
    }
    fn summary(&self) -> &'static str {
        "epsilon below 1e-5 or below the float spacing at the scene's distances"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let help = "use an epsilon scaled with the ray distance (0.001*t), or at least 1e-4 for a unit-scale scene";
        let make = |message: String| {
            vec![
                Diagnostic::new(self.code(), self.severity(), message, ctx.name_span(n))
                    .with_label("epsilon too small")
                    .with_help(help),
            ]
        };
        if let Some(v) = n.epsilon.value {
            if v <= 0.0 {
                return make(format!(
                    "`{}` offsets its samples by zero: every sample is equal",
                    n.name
                ));
            }
            let min = ctx.settings.epsilon.min;
            // `1e-5` as written is 9.99999975e-6 in single precision, and a tetrahedron step
            // `0.5773*1e-5` is 0.99993e-5 along each vertex: at the bound, not below.
            if v < min * (1.0 - 1e-3) {
                return make(format!(
                    "{} below {}: single-precision noise dominates the normal",
                    super::step_is(n),
                    eps(min)
                ));
            }
            if let Some(far) = ctx.analysis.scene.far_distance {
                let ulp = float_spacing(far);
                if v < MIN_ULPS * ulp {
                    // The march's far limit bounds the distance, it is not where the surfaces
                    // are: most scenes never hit anything near it (a background sentinel such
                    // as `t > 1e5`), so this one is a hint.
                    return vec![Diagnostic::new(
                        self.code(),
                        Severity::Hint,
                        format!(
                            "{} {:.1} float steps at distance {} (spacing {})",
                            super::step_is(n),
                            v / ulp,
                            far,
                            eps(ulp)
                        ),
                        ctx.name_span(n),
                    )
                    .with_label("epsilon too small for far surfaces")
                    .with_help(help)
                    .with_note(
                        "the scene's march loop compares the ray distance with this value",
                    )];
                }
            }
        } else if n.epsilon.adaptive {
            if let Some(k) = relative_factor(n) {
                if k < MIN_RELATIVE {
                    return make(format!(
                        "adaptive epsilon {} is within a few float steps of the distance itself",
                        n.epsilon.describe()
                    ));
                }
            }
        }
        Vec::new()
    }
}

/// Spacing of f32 values around `x`.
pub fn float_spacing(x: f64) -> f64 {
    let x = (x.abs() as f32).max(f32::MIN_POSITIVE);
    let next = f32::from_bits(x.to_bits() + 1);
    (next - x) as f64
}

/// `k` of an epsilon `k*t` where `t` is a parameter named like a ray distance (an epsilon
/// parameter such as `h` is already an absolute size, not a factor).
pub(super) fn relative_factor(n: &NormalFunction) -> Option<f64> {
    let g = &n.geometry;
    let eps = g.scale.scale(g.radius?);
    let (mono, c) = eps.single_term()?;
    let [(atom, 1)] = mono.0.as_slice() else {
        return None;
    };
    match n.interpretation.atoms.get(*atom) {
        crate::analysis::poly::Atom::Param(name)
            if crate::analysis::scene::is_distance_name(name) =>
        {
            Some(c.abs())
        }
        _ => None,
    }
}
