//! SN505: a fresnel term `1.0 - dot(nor, rd)` with `rd` the view ray, so the rim is inverted.

use super::{Context, Rule};
use crate::analysis::fresnel::FresnelTerm;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct FresnelSign;

const EXPLANATION: &str = "\
## What it does
Finds a fresnel term `pow(1.0 - dot(nor, rd), k)` (also inside `clamp(..., 0.0, 1.0)`,
`max(..., 0.0)` or `min(..., 1.0)`) where `rd` is the direction of the camera ray that hit
the surface and `nor` is the outward unit normal at that hit.

It reports only what it can prove in one function: `t` comes from a march called with `ro`
and `rd` in the places where the march steps `ro + rd*t`, or from a loop in the same function
that samples `map(ro + rd*t)`, tests for a hit and only grows `t` from a constant; the hit
point `ro + rd*t` is what the normal function is evaluated at; that normal function returns
the outward normal; and `rd` is not changed (a `rd = reflect(rd, nor)` in between makes it
silent). A direction passed in from elsewhere, a term in another function, or
`1.0 - dot(nor, -rd)` is not reported. There is no automatic fix: the edit changes the image.

## Why is this bad?
The camera ray points into the surface, so `dot(nor, rd)` is at most 0: `1.0 - dot(nor, rd)`
runs from 1 at grazing angles to 2 facing the camera. The fresnel factor is then largest in
the middle of every object and smallest on its rim, the opposite of the effect, and above 1.
The view vector that fresnel wants points from the surface to the eye, `-rd`.

## Example
```glsl
float t = march(ro, rd);
vec3 pos = ro + rd * t;
vec3 nor = calcNormal(pos);
float fre = pow(1.0 - dot(nor, rd), 5.0);
```
Use instead:
```glsl
float fre = pow(1.0 + dot(nor, rd), 5.0);    // or 1.0 - dot(nor, -rd)
```

## Fix safety
Unsafe: `sdf-normals fix --unsafe-fixes` turns `1.0 - dot(nor, rd)` into `1.0 + dot(nor, rd)`.
The rim moves to the silhouette, which changes the image.
";

impl Rule for FresnelSign {
    fn code(&self) -> &'static str {
        "SN505"
    }
    fn name(&self) -> &'static str {
        "fresnel-view-sign"
    }
    fn severity(&self) -> Severity {
        Severity::Warning
    }
    fn summary(&self) -> &'static str {
        "a fresnel term 1.0 - dot(nor, rd) with rd the view ray: the rim is inverted"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    /// Not a finding about a normal function: see [`finding`].
    fn check(&self, _: &Context<'_>, _: &NormalFunction) -> Vec<Diagnostic> {
        Vec::new()
    }
}

/// The finding for one fresnel term.
pub fn finding(ctx: &Context<'_>, t: &FresnelTerm) -> Diagnostic {
    let (nor, rd) = (&t.normal_var, &t.ray_var);
    Diagnostic::new(
        FresnelSign.code(),
        FresnelSign.severity(),
        format!(
            "`{}` uses the view ray `{rd}`, which points into the surface: `{}` is at most 0, so the term is 2 facing the camera and 1 at the rim",
            t.term_text, t.dot_text
        ),
        ctx.span(t.term_range.clone(), &t.march_range),
    )
    .with_label("rim on the wrong side")
    .with_secondary(
        ctx.span(t.march_range.clone(), &t.term_range),
        format!("the primary march steps along `{rd}`"),
    )
    .with_help(format!(
        "use the direction towards the eye: `1.0 + dot({nor}, {rd})` or `1.0 - dot({nor}, -{rd})`"
    ))
}
