//! SN301: a normal that is never normalized.

use super::{Context, Rule};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct NotNormalized;

const EXPLANATION: &str = "\
## What it does
Finds normal functions that return the raw finite-difference vector while some caller uses it
as is (or nothing calls them and nothing normalizes).

## Why is this bad?
The raw vector's length is `|∇f|` times the estimator's scale (`2h` for central differences,
`h` for forward, `4h/3·0.5773²…` for the tetrahedron): around `0.001`, not `1`. Lighting with
it gives a nearly black image, or, where the SDF is not a true distance (after domain warping,
smooth unions), brightness that follows the field's slope instead of the surface.

A vector about as long as the epsilon that a caller lights with (`dot`) or reflects or
refracts about as it is, is a warning. A gradient
divided by its step (about as long as the field's slope: 1 for an exact distance), a function
nothing calls, and a length the tool cannot read are hints: callers use gradients unnormalized
on purpose.

## Example
```glsl
return vec3(map(p + e.xyy) - map(p - e.xyy), ...);
```
Use instead:
```glsl
return normalize(vec3(map(p + e.xyy) - map(p - e.xyy), ...));
```
";

impl Rule for NotNormalized {
    fn code(&self) -> &'static str {
        "SN301"
    }
    fn name(&self) -> &'static str {
        "not-normalized"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "normal never normalized (neither in the function nor by its callers)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        if n.normalized || n.interpretation.result.is_none() {
            return Vec::new();
        }
        let calls = ctx.calls(n);
        let raw = calls
            .iter()
            .find(|c| !c.normalized_by_caller && !c.normalized_later);
        if !calls.is_empty() && raw.is_none() {
            return Vec::new();
        }
        // How long the raw vector is, against the gradient it estimates: `λ·h` for offsets `h`
        // weighted by `λ` (`2h` for a central difference, `1` once divided by its step).
        let gain = match (n.geometry.scale.as_const(), n.geometry.linear) {
            (Some(h), true) => Some((n.geometry.lambda() * h).abs()),
            _ => None,
        };
        // Certainly wrong only where a caller uses a vector about as long as the epsilon: a
        // gradient divided by its step is about as long as the distance field's slope (1 for
        // an exact SDF), which callers use on purpose (a length for the distance bound, a
        // velocity), and a function nothing calls shows nothing.
        let tiny = gain.is_some_and(|g| g < 0.1);
        // Certain only where that short vector is used as a unit normal: lit (`dot`), or
        // reflected or refracted about.
        let lit = calls
            .iter()
            .find(|c| !c.normalized_by_caller && !c.normalized_later && c.needs_unit);
        let severity = if lit.is_some() && tiny {
            Severity::Warning
        } else {
            Severity::Hint
        };
        let raw = lit.or(raw);
        let label = match gain {
            Some(g) if g < 0.1 => format!("its length is about {}, not 1", super::eps(g)),
            Some(_) => "a gradient, of the length of the field's slope".to_string(),
            None => "not normalized".to_string(),
        };
        let mut d = Diagnostic::new(
            self.code(),
            severity,
            format!("`{}` returns an unnormalized gradient", n.name),
            ctx.name_span(n),
        )
        .with_label(label)
        .with_help("wrap the returned vector in normalize(...)");
        if let Some(call) = raw {
            d = d.with_secondary(
                ctx.span(call.range.clone(), &n.name_range),
                "used without normalize here",
            );
        }
        vec![d]
    }
}
