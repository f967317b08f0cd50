//! SN004: an estimator that returns the negative gradient.

use super::{Context, Rule};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct InwardNormal;

const EXPLANATION: &str = "\
## What it does
Finds normal functions whose samples are combined with the wrong sign, so that the result is
`-∇f`: the normal points into the surface.

## Why is this bad?
Every lighting term (`dot(n, l)`, reflections, the `pos + n*eps` offset that starts shadow and
AO rays) then works on the back side. Lit by a constant direction, an inward normal looks like
an outward one lit from the other side, and shaders often compensate where they call it (a
light vector that points away, `dot(-n, l)`), so the finding is a hint. It is a warning where a
caller steps a point along the normal by a positive amount (`pos + nor*0.01`, the start of a
shadow, AO or reflection ray), which certainly lands inside the surface.

It stays quiet when nothing calls the function, when every caller negates the result
(`-nrm(p)`, or `n = nrm(p); n = -n;`), and when every caller uses it only as `abs(n)`, `n*n` or
`dot(n, n)` (a normal shown as a colour), directly or through a local: there the sign changes
nothing on screen. Heightfield normals are not judged here: differencing a height and a
distance give opposite, equally right signs (SN006 judges the signs where the pass says which
the function is).

## Example
```glsl
float d1 = map(p - e.yxx), d2 = map(p + e.yxx);   // ... per axis
return normalize(vec3(d1 - d2, d3 - d4, d5 - d6));
```
Use instead:
```glsl
return normalize(vec3(d2 - d1, d4 - d3, d6 - d5));
```
";

impl Rule for InwardNormal {
    fn code(&self) -> &'static str {
        "SN004"
    }
    fn name(&self) -> &'static str {
        "inward-normal"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "normal estimator returns the negative gradient (points into the surface)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let g = &n.geometry;
        // A heightfield normal's sign depends on whether it differences a height or a
        // distance, which the samples alone do not say.
        if g.up.is_some() || !g.linear || g.lambda() >= 0.0 || g.anisotropy() > 1e-3 {
            return Vec::new();
        }
        // Follow the callers: a function nothing calls shows nothing, and one whose every
        // caller negates the result (`-nrm(p)`) or uses it only as `abs(n)` or squared shows
        // an outward normal, or none whose sign matters.
        let calls = ctx.analysis.scene.calls.get(&n.name);
        let Some(calls) = calls.filter(|c| c.iter().any(|c| !c.sign_insensitive && !c.negated))
        else {
            return Vec::new();
        };
        // Shading with an inward normal against a constant light looks like an outward one
        // lit from the other side, and callers compensate in ways that are not certain to
        // read (a light vector pointing away, `dot(-n, l)`): a hint. A caller that steps a
        // point along it (`p + n*0.01`, a shadow or AO ray's start) certainly lands inside
        // the surface: a warning there.
        let stepped = calls
            .iter()
            .find(|c| c.offsets_along && !c.negated && !c.sign_insensitive);
        let severity = if stepped.is_some() {
            Severity::Warning
        } else {
            Severity::Hint
        };
        let mut d = Diagnostic::new(
            self.code(),
            severity,
            format!(
                "`{}` returns the negative gradient: normals point into the surface",
                n.name
            ),
            ctx.name_span(n),
        )
        .with_label("inward normal")
        .with_help(
            "swap the operands of each difference (f(p + h) - f(p - h)), or negate the result",
        );
        if let Some(c) = stepped {
            d = d.with_secondary(
                ctx.span(c.range.clone(), &n.name_range),
                "a point is moved along it here, into the surface",
            );
        }
        vec![d]
    }
}
