//! SN302: a normal normalized twice.

use super::{Context, Rule};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct NormalizedTwice;

const EXPLANATION: &str = "\
## What it does
Finds normals passed through `normalize` twice: twice inside the function, or once inside and
again by a caller (`normalize(calcNormal(p))`).

## Why is this bad?
The second `normalize` does nothing but cost a reciprocal square root per pixel, and suggests
the author did not know the function already returns a unit vector.

## Example
```glsl
vec3 calcNormal(vec3 p) { ...; return normalize(n); }
vec3 nor = normalize(calcNormal(pos));
```
Use instead:
```glsl
vec3 nor = calcNormal(pos);
```
";

impl Rule for NormalizedTwice {
    fn code(&self) -> &'static str {
        "SN302"
    }
    fn name(&self) -> &'static str {
        "normalized-twice"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "normal normalized twice (in the function and again by a caller)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        if n.normalize_count >= 2 {
            return vec![Diagnostic::new(
                self.code(),
                self.severity(),
                format!(
                    "`{}` normalizes its result {} times",
                    n.name, n.normalize_count
                ),
                ctx.name_span(n),
            )
            .with_label("redundant normalize")
            .with_help("normalize once")];
        }
        if n.normalize_count == 0 {
            return Vec::new();
        }
        let calls = ctx.calls(n);
        calls
            .iter()
            .filter(|c| c.normalized_by_caller)
            .take(1)
            .map(|c| {
                Diagnostic::new(
                    self.code(),
                    self.severity(),
                    format!(
                        "`{}` already returns a unit vector; normalizing it again does nothing",
                        n.name
                    ),
                    ctx.span(c.range.clone(), &n.name_range),
                )
                .with_label("second normalize")
                .with_secondary(ctx.name_span(n), "normalizes its result already")
                .with_help("drop the outer normalize(...)")
            })
            .collect()
    }
}
