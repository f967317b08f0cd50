//! SN203: a `ZERO` macro defined as a plain constant.

use super::{Context, Rule};
use crate::analysis::{LoopBound, NormalFunction};
use crate::diagnostic::{Diagnostic, FileSpan, Severity};
use crate::rewrite::zero::is_constant_body;

pub struct ZeroMacroConstant;

const EXPLANATION: &str = "\
## What it does
Finds the macro a normal loop starts at (usually `ZERO`) when it is defined as a constant,
`#define ZERO 0`.

## Why is this bad?
The macro exists to hide the loop's trip count from the compiler. Defined as `0` it hides
nothing: the loop is unrolled and the SDF inlined as if the loop were not there. Define it from
a uniform the compiler cannot know, which is 0 at run time.

What that costs is compile time, and it shows only when the SDF is large: as for SN201, the
finding is a warning from 200 calls in the inlined SDF, and a hint below. It is a hint too
where the file keeps `min(iFrame,0)` as the macro's other definition in a branch it switches
off (`#if 0 ... #else #define ZERO 0`): the constant is chosen on purpose.

## Example
```glsl
#define ZERO 0
```
Use instead:
```glsl
#define ZERO (min(iFrame,0))
```
";

impl Rule for ZeroMacroConstant {
    fn code(&self) -> &'static str {
        "SN203"
    }
    fn name(&self) -> &'static str {
        "zero-macro-constant"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "ZERO macro defined as a plain constant (#define ZERO 0)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    fn check(&self, ctx: &Context<'_>, n: &NormalFunction) -> Vec<Diagnostic> {
        let Some((name, use_range)) = super::loop_start(n, LoopBound::ZeroMacro) else {
            return Vec::new();
        };
        let unit = ctx.analysis.program.unit;
        let Some(m) = unit.macro_named(name.trim()) else {
            return Vec::new();
        };
        if !is_constant_body(&m.body) {
            return Vec::new();
        }
        let def = unit.composed.location(m.range.start);
        let span = match def.origin {
            crate::source::Origin::User => {
                let end = unit.composed.end_location(m.range.end).offset;
                let text = &ctx.file.text()[def.offset..end];
                FileSpan::user(def.offset..def.offset + text.trim_end().len())
            }
            _ => ctx.span(use_range.clone(), &n.name_range),
        };
        let chosen = has_runtime_alternative(ctx.file.text(), name.trim());
        let severity = if super::loop_form_pays(ctx.inline_size(n)) && !chosen {
            Severity::Warning
        } else {
            Severity::Hint
        };
        let d = Diagnostic::new(
            self.code(),
            severity,
            format!(
                "`{name}` is defined as the constant `{}`, so the loop in `{}` is unrolled",
                m.body, n.name
            ),
            span,
        )
        .with_label("compile-time constant")
        .with_secondary(
            ctx.span(use_range.clone(), &n.name_range),
            "used as the loop start here",
        )
        .with_help(format!("#define {name} (min(iFrame,0))"));
        // One edit redefines the macro, whichever loop starting at it reports it.
        vec![super::offered(d, ctx.plans().zero_macro_fix(name))]
    }
}

/// Whether `text` also defines `name` as `min(iFrame, 0)` (in a branch the preprocessor
/// drops: the active definition is the constant).
fn has_runtime_alternative(text: &str, name: &str) -> bool {
    use crate::source::lex::{self, TokKind};
    lex::tokenize(text)
        .iter()
        .filter(|t| t.kind == TokKind::Directive)
        .filter_map(|t| lex::parse_define(text, t))
        .any(|d| d.name == name && text[d.body].contains("iFrame"))
}
