//! SN901: a suppression comment that suppresses nothing.

use super::suppression::{Scope, Suppression};
use super::{Context, Rule};
use crate::analysis::NormalFunction;
use crate::diagnostic::{Diagnostic, FileSpan, Severity};

pub struct UnusedSuppression;

const EXPLANATION: &str = "\
## What it does
Finds codes in `// sdf-normals: allow(CODE)` and `// sdf-normals: allow-file(CODE)` comments
that suppress no finding: the code is not a rule, or the rule reports nothing where the
comment applies.

A suppression counts as used when the rule would have reported there, even if the rule is
switched off by `--ignore` or `sdf-normals.toml`, so turning a rule off does not make its
comments noisy.

## Why is this bad?
A stale suppression hides the next real finding of that rule at that place: after the normal
function was fixed or moved, the comment still silences it. A misspelt code suppresses
nothing and gives the reader false confidence.

## Example
```glsl
// sdf-normals: allow(SN201)
vec3 calcNormal(vec3 p) { /* already the loop form: SN201 never fires here */ }
```
Use instead: remove the comment, or only the codes it lists that are reported as unused.
";

impl Rule for UnusedSuppression {
    fn code(&self) -> &'static str {
        "SN901"
    }
    fn name(&self) -> &'static str {
        "unused-suppression"
    }
    fn severity(&self) -> Severity {
        Severity::Hint
    }
    fn summary(&self) -> &'static str {
        "suppression comment that suppresses nothing (or names no rule)"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    /// Findings are per comment, not per normal function: see [`finding`].
    fn check(&self, _: &Context<'_>, _: &NormalFunction) -> Vec<Diagnostic> {
        Vec::new()
    }
}

/// The finding for one suppression, if it is unused or names no rule.
pub fn finding(s: &Suppression) -> Option<Diagnostic> {
    let rule = UnusedSuppression;
    let comment = match s.scope {
        Scope::File => "allow-file",
        Scope::Line(_) => "allow",
    };
    let (message, label) = match s.rule {
        None => (
            format!("`{}` in `{comment}(...)` is not a rule code", s.code),
            "unknown code",
        ),
        Some(_) if s.used() => return None,
        Some(_) => (
            format!("`{comment}({})` suppresses nothing", s.code),
            "no finding here",
        ),
    };
    Some(
        Diagnostic::new(
            rule.code(),
            rule.severity(),
            message,
            FileSpan::user(s.range.clone()),
        )
        .with_label(label)
        .with_help("remove the code from the comment (or the whole comment)"),
    )
}
