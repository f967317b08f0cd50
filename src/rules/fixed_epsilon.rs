//! SN103: a fixed epsilon where the caller has the ray distance.

use super::{Context, Rule};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct FixedEpsilon;

const EXPLANATION: &str = "\
## What it does
Finds normal functions with a constant epsilon that are called with a position built as
`ro + rd*t`, where the ray distance `t` is at hand.

## Why is this bad?
A constant epsilon is right at one distance only. Near the camera it is larger than a pixel's
footprint and blurs detail; far away it falls below the float spacing of the position and the
normal turns to noise. Scaling with the distance (`eps*t`) keeps the offset about one pixel
wide everywhere, which is what the image can show.

## Example
```glsl
vec3 calcNormal(vec3 p) { vec2 e = vec2(1,-1)*0.5773*0.0005; ... }
vec3 nor = calcNormal(ro + rd*t);
```
Use instead:
```glsl
vec3 calcNormal(vec3 p, float t) { vec2 e = vec2(1,-1)*0.5773*0.0005*t; ... }
vec3 nor = calcNormal(ro + rd*t, t);
```
";

impl Rule for FixedEpsilon {
    fn code(&self) -> &'static str {
        "SN103"
    }
    fn name(&self) -> &'static str {
        "fixed-epsilon"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "fixed epsilon where the caller has the ray distance (suggest eps*t)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        if n.epsilon.adaptive || n.epsilon.value.is_none() || n.rounding {
            return Vec::new();
        }
        let Some(call) = ctx.calls(n).iter().find(|c| c.ray_distance.is_some()) else {
            return Vec::new();
        };
        let t = call.ray_distance.as_deref().unwrap_or("t");
        vec![Diagnostic::new(
            self.code(),
            self.severity(),
            format!(
                "`{}` uses a fixed epsilon of {}; its caller has the ray distance `{t}`",
                n.name,
                n.epsilon.describe()
            ),
            ctx.name_span(n),
        )
        .with_label("fixed epsilon")
        .with_secondary(
            ctx.span(call.range.clone(), &n.name_range),
            format!("called with a point at distance `{t}`"),
        )
        .with_help(format!(
            "pass `{t}` and scale the epsilon with it: {}*{t}",
            n.epsilon.written_expr
        ))]
    }
}
