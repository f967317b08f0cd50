//! SN202: a loop-form normal whose loop starts at a compile-time constant.

use super::{Context, Rule};
use crate::analysis::{LoopBound, NormalFunction};
use crate::diagnostic::{Diagnostic, Severity};

pub struct ConstantLoopBound;

const EXPLANATION: &str = "\
## What it does
Finds normal loops whose start (and so whose trip count) the compiler can see, such as
`for (int i = 0; i < 4; i++)`.

## Why is this bad?
A loop with a constant trip count of 4 is unrolled by every shader compiler, and the SDF is
inlined four times exactly as in the unrolled form: the loop then costs readability and saves
nothing. Starting at `ZERO`, defined as `min(iFrame,0)`, hides the trip count.

What that costs is compile time, and it shows only when the SDF is large: as for SN201, the
finding is a warning from 200 calls in the inlined SDF, and a hint below.

## Example
```glsl
for (int i = 0; i < 4; i++) { ... }
```
Use instead:
```glsl
#define ZERO (min(iFrame,0))
for (int i = ZERO; i < 4; i++) { ... }
```
";

impl Rule for ConstantLoopBound {
    fn code(&self) -> &'static str {
        "SN202"
    }
    fn name(&self) -> &'static str {
        "constant-loop-bound"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "normal loop with a compile-time constant bound (the compiler unrolls it anyway)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let Some((text, range)) = super::loop_start(n, LoopBound::Literal) else {
            return Vec::new();
        };
        let severity = if super::loop_form_pays(ctx.inline_size(n)) {
            Severity::Warning
        } else {
            Severity::Hint
        };
        let d = Diagnostic::new(
            self.code(),
            severity,
            format!(
                "the normal loop in `{}` starts at the constant `{text}`: the compiler unrolls it",
                n.name
            ),
            ctx.span(range.clone(), &n.name_range),
        )
        .with_label("compile-time constant")
        .with_help("start the loop at ZERO, with #define ZERO (min(iFrame,0))");
        vec![super::offered(d, ctx.fix_for(self.code(), n))]
    }
}
