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
        Severity::Warning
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
        let calls = ctx
            .analysis
            .scene
            .calls
            .get(&n.name)
            .map(Vec::as_slice)
            .unwrap_or(&[]);
        let raw = calls.iter().find(|c| !c.normalized_by_caller);
        if !calls.is_empty() && raw.is_none() {
            return Vec::new();
        }
        let mut d = Diagnostic::new(
            self.code(),
            self.severity(),
            format!("`{}` returns an unnormalized gradient", n.name),
            ctx.name_span(n),
        )
        .with_label("length is about the epsilon, not 1")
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
