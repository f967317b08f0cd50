//! SN503: a bump-perturbed normal used for lighting without `normalize`.

use super::{Context, Rule};
use crate::analysis::bump::BumpUse;
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct BumpNotRenormalized;

const EXPLANATION: &str = "\
## What it does
Finds a unit normal perturbed by adding a varying term (`nor + k*grad`, `nor - grad*k`, a
bump or detail-normal gradient) that then reaches a `dot(...)` (diffuse, specular, fresnel)
without passing through `normalize`: directly, `dot(nor + k*grad, lig)`, or through a local
defined once, `vec3 bn = nor + k*grad; ... dot(bn, lig)`.

It reports only a `nor` that is certainly unit length: a local defined once as the result of
a normal function that normalizes (or as `normalize(calcNormal(p))`). A local that is
normalized later, a perturbation that only rescales the normal, or a `dot(bn, bn)` is not
reported.

## Why is this bad?
`|nor + k*grad|` is `sqrt(1 + 2k nor·grad + k²|grad|²)`, not 1: lighting gets brighter where
the bump is steep and a `clamp(dot(...), 0, 1)` saturates there, so the bump map shows as
blotches in brightness instead of shading, and specular highlights grow with the slope.

## Example
```glsl
vec3 bn = nor + 0.3 * grad;
float dif = clamp(dot(bn, lig), 0.0, 1.0);
```
Use instead:
```glsl
vec3 bn = normalize(nor + 0.3 * grad);
```

## Fix safety
Unsafe: `sdf-normals fix --unsafe-fixes` wraps the bumped normal in `normalize(...)`. The
lighting then sees a unit normal, which changes the image.
";

impl Rule for BumpNotRenormalized {
    fn code(&self) -> &'static str {
        "SN503"
    }
    fn name(&self) -> &'static str {
        "bump-not-renormalized"
    }
    fn severity(&self) -> Severity {
        Severity::Warning
    }
    fn summary(&self) -> &'static str {
        "a bump-perturbed normal (nor + k*grad) lit without normalize"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    /// Not a finding about a normal function: see [`finding`].
    fn check(&self, _: &Context<'_>, _: &NormalFunction) -> Vec<Diagnostic> {
        Vec::new()
    }
}

/// The finding for one perturbed normal.
pub fn finding(ctx: &Context<'_>, b: &BumpUse) -> Diagnostic {
    let what = match &b.local {
        Some(l) => format!("`{l}` = `{}`", b.bump_text),
        None => format!("`{}`", b.bump_text),
    };
    Diagnostic::new(
        BumpNotRenormalized.code(),
        BumpNotRenormalized.severity(),
        format!(
            "{what} perturbs the unit normal `{}` and is lit without normalize: its length is not 1",
            b.normal_var
        ),
        ctx.span(b.bump_range.clone(), &b.use_range),
    )
    .with_label("not unit length")
    .with_secondary(ctx.span(b.use_range.clone(), &b.bump_range), "used for lighting here")
    .with_help(format!("wrap it in normalize: normalize({})", b.bump_text))
}
