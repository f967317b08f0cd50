//! SN502: an ambient-occlusion loop stepping along a normal that is not unit length.

use super::{eps, Context, Rule};
use crate::analysis::ao::AoStep;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct AoUnnormalizedNormal;

const EXPLANATION: &str = "\
## What it does
Finds loops that sample the distance field along a normal, `map(pos + h*nor)` (ambient
occlusion, thickness, or a step-back along the surface), where `nor` is the raw result of a
normal function that does not normalize it, passed in without `normalize` on that path.

It reports only what it can be sure of: the normal function is a linear finite difference
with a constant epsilon whose result has the same length in every direction (about `2*eps`
for central differences), far from 1 (below 0.1). A difference divided by its step (length
about 1), an adaptive epsilon, a normal written twice or built any other way is not reported.

## Why is this bad?
AO compares the distance at `pos + h*nor` with `h`: with `|nor|` around `0.002`, every tap
lands a few thousandths of `h` away from the surface, `map()` returns about 0 there, and the
surface looks fully occluded (black), whatever the scene.

## Example
```glsl
vec3 calcNormal(vec3 p) { return vec3(map(p + e.xyy) - map(p - e.xyy), ...); }
float ao = calcAO(pos, calcNormal(pos));   // calcAO steps map(pos + h*nor)
```
Use instead:
```glsl
float ao = calcAO(pos, normalize(calcNormal(pos)));
```

## Fix safety
Unsafe: `sdf-normals fix --unsafe-fixes` wraps the raw normal where it enters the loop in
`normalize(...)`. The taps then land where they were meant to, which changes the image.
";

impl Rule for AoUnnormalizedNormal {
    fn code(&self) -> &'static str {
        "SN502"
    }
    fn name(&self) -> &'static str {
        "ao-unnormalized-normal"
    }
    fn severity(&self) -> Severity {
        Severity::Warning
    }
    fn summary(&self) -> &'static str {
        "an AO loop steps map(pos + h*nor) along a normal that is not normalized"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    /// Not a finding about a normal function: see [`finding`].
    fn check(&self, _: &Context<'_>, _: &NormalFunction) -> Vec<Diagnostic> {
        Vec::new()
    }
}

/// The finding for one AO tap along a raw normal.
pub fn finding(ctx: &Context<'_>, s: &AoStep) -> Diagnostic {
    Diagnostic::new(
        AoUnnormalizedNormal.code(),
        AoUnnormalizedNormal.severity(),
        format!(
            "`{}` steps `{}` along `{}`, the raw result of `{}` (length about {}, not 1)",
            s.function,
            s.step_text,
            s.normal_var,
            s.normal_fn,
            eps(s.length)
        ),
        ctx.span(s.source_range.clone(), &s.step_range),
    )
    .with_label("not normalized on this path")
    .with_secondary(
        ctx.span(s.step_range.clone(), &s.source_range),
        format!("each tap lands {}·h from the surface", eps(s.length)),
    )
    .with_help(format!(
        "normalize it: wrap this in normalize(...), or return normalize(...) from `{}`",
        s.normal_fn
    ))
}
