//! SN506: a normal and an edge or curvature term sampled separately at the same point.

use super::{Context, Rule};
use crate::analysis::sampling::RedundantSampling as Pair;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct RedundantSampling;

const EXPLANATION: &str = "\
## What it does
Finds a central-difference normal function and a second function that returns an edge or
curvature term (a Laplacian: the same six axis samples, usually plus the centre) called at
the same point in the same function, each sampling the SDF on its own.

It reports only when the samples are provably the same: the same SDF with the same extra
arguments, the six offsets `±e` along the axes with the normal's own constant epsilon, at
most one centre sample, and the same variable as the point in both calls. A term taken at
another epsilon (a wider edge, on purpose), or at a point that changes between the calls,
is not reported. A tetrahedron normal (four samples) beside such a term is reported too: the
term's six axis samples give a central normal as well, so one function needs 7 calls where the
two take 4 + 7.

## Why is this bad?
It is not wrong, only slow: the SDF is usually the most expensive function of the shader,
and the second function evaluates it again at the six points the normal has just sampled
(13 calls where 7 do). One function that returns the normal and writes the term (an `out`
parameter) from the same samples costs the six axis samples plus the centre.

## Example
```glsl
vec3 nor = calcNormal(pos);       // 6 samples
float edg = curvature(pos);       // the same 6 + the centre
```
Use instead:
```glsl
vec3 calcNormal(vec3 p, out float edge) {
    vec2 e = vec2(0.001, 0.0);
    float d = map(p), a = map(p + e.xyy), b = map(p - e.xyy),
          c = map(p + e.yxy), f = map(p - e.yxy), g = map(p + e.yyx), h = map(p - e.yyx);
    edge = (a + b + c + f + g + h - 6.0 * d) / (e.x * e.x);
    return normalize(vec3(a - b, c - f, g - h));
}
```
";

impl Rule for RedundantSampling {
    fn code(&self) -> &'static str {
        "SN506"
    }
    fn name(&self) -> &'static str {
        "redundant-normal-sampling"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "a normal and a curvature term sample the SDF separately at one point"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    /// Not a finding about a normal function: see [`finding`].
    fn check(&self, _: &Context<'_>, _: &NormalFunction) -> Vec<Diagnostic> {
        Vec::new()
    }
}

/// The finding for one pair.
pub fn finding(ctx: &Context<'_>, p: &Pair) -> Diagnostic {
    let total = p.normal_samples + p.term_samples;
    Diagnostic::new(
        RedundantSampling.code(),
        RedundantSampling.severity(),
        format!(
            "`{}` ({} samples) and `{}` ({} samples) sample `{}` separately at `{}`: {total} calls where one function computing both needs {}",
            p.normal, p.normal_samples, p.term, p.term_samples, p.sdf, p.point, p.shared_samples
        ),
        ctx.span(p.term_call.clone(), &p.normal_call),
    )
    .with_label(format!("{} more samples of `{}`", p.term_samples, p.sdf))
    .with_secondary(
        ctx.span(p.normal_call.clone(), &p.term_call),
        "the same axis samples, taken here".to_string(),
    )
    .with_help(if p.from_tetrahedron {
        format!(
            "take the normal as a central difference from `{}`'s six axis samples, and the term from them{}, in one function",
            p.term,
            if p.shared_samples == 7 { " plus the centre" } else { "" }
        )
    } else {
        format!(
            "compute the term in `{}` from its six samples{} and hand it out through an `out float` parameter",
            p.normal,
            if p.shared_samples == 7 { " plus one at the centre" } else { "" }
        )
    })
}
