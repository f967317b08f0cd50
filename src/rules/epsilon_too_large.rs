//! SN102: an epsilon large enough to smooth away detail.

use super::{eps, Context, Rule};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, Severity};

pub struct EpsilonTooLarge;

const EXPLANATION: &str = "\
## What it does
Flags a normal epsilon above 0.05 (or an adaptive `k*t` with `k` above 0.05). Offsets from
0.01 to 0.05 are the deliberate rounding idiom (`vec2(0.015,-0.015)`): they soften edges the
way a small bevel would, and this rule leaves them alone.

## Why is this bad?
The estimator averages the field's slope over a ball of radius epsilon. Beyond a few hundredths
of the scene's unit, that ball spans real features: edges turn into wide gradients, thin parts
take the normal of what is behind them, and bump detail disappears. How large is too large
depends on the scene's scale, which the tool does not know (a terrain in hundreds of units, a
soft look on purpose), so the finding is a hint; raise it to a warning with `[severity]` in
`sdf-normals.toml` for a repository of unit-scale scenes.

## Example
```glsl
vec2 e = vec2(1.0, -1.0) * 0.5773 * 0.2;
```
Use instead:
```glsl
vec2 e = vec2(1.0, -1.0) * 0.5773 * 0.0005;   // or 0.015 for intentional rounding
```

## Configuration
The bound (0.05) is `[epsilon] max` in `sdf-normals.toml`, for scenes whose scale is not
about one unit.
";

impl Rule for EpsilonTooLarge {
    fn code(&self) -> &'static str {
        "SN102"
    }
    fn name(&self) -> &'static str {
        "epsilon-too-large"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "epsilon above 0.05 smooths away detail (0.01-0.05 rounding is allowed)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let max = ctx.settings.epsilon.max;
        let too_large = match n.epsilon.value {
            Some(v) => (v > max).then(|| {
                format!(
                    "{} above {}: the normal smooths away detail",
                    super::step_is(n),
                    eps(max)
                )
            }),
            None if n.epsilon.adaptive => super::epsilon_too_small::relative_factor(n)
                .filter(|k| *k > max)
                .map(|k| {
                    format!(
                        "adaptive epsilon {} grows to {}% of the ray distance",
                        n.epsilon.describe(),
                        eps(k * 100.0)
                    )
                }),
            None => None,
        };
        too_large
            .map(|message| {
                vec![Diagnostic::new(self.code(), self.severity(), message, ctx.name_span(n))
                    .with_label("epsilon too large")
                    .with_help("use 0.0005-0.001 for exact normals, or 0.01-0.02 for intentional edge rounding")]
            })
            .unwrap_or_default()
    }
}
