//! SN902: a name the pass uses and does not define, where that keeps a normal function from
//! being checked.

use super::{Context, Rule};
use crate::analysis::{NormalFunction, Undefined};
use crate::diagnostic::{Diagnostic, Severity};

pub struct UndefinedName;

const EXPLANATION: &str = "\
## What it does
Reports a variable or function that the pass uses and nothing in it defines, when that is
why a normal function could not be checked: a function that samples something three times or
more and uses `ZERO` or `map` from elsewhere, or a pass with no normal function at all that
calls a function it does not define (a `calcNormal` in the Common tab).

A name the pass does define, where the tool could not follow the definition (a macro whose
expansion it does not read, a function inside an `#if` branch it drops), is a hint saying so
instead: no Common tab is missing.

## Why is this bad?
Shadertoy prepends the Common tab to every pass, so such a pass compiles there; checked on its
own, its normal function cannot be followed, and a directory walk or the pre-commit hook
(which allow files without normal functions) would otherwise skip it without a word, bugs
and all.

## Example
```glsl
// image.glsl; ZERO and map are in the Common tab, saved as shared.glsl
vec3 calcNormal(vec3 p) {
    vec3 n = vec3(0.0);
    for (int i = ZERO; i < 4; i++) { ... n += e * map(p + 0.0005 * e); }
    return normalize(n);
}
```
Use instead: save the Common tab as `common.glsl` (or `image.common.glsl`) beside the pass,
which `check`, `fix`, `measure` and the server pick up on their own; or map it in
`sdf-normals.toml` (`[common]` `\"image.glsl\" = \"shared.glsl\"`); or
`sdf-normals check --common shared.glsl image.glsl`.
";

impl Rule for UndefinedName {
    fn code(&self) -> &'static str {
        "SN902"
    }
    fn name(&self) -> &'static str {
        "undefined-name"
    }
    fn severity(&self) -> Severity {
        Severity::Warning
    }
    fn summary(&self) -> &'static str {
        "a name defined nowhere in the pass (a Common tab?) keeps a normal function from being checked"
    }
    fn explanation(&self) -> &'static str {
        EXPLANATION
    }

    /// Not a finding about a normal function: see [`finding`].
    fn check(&self, _: &Context<'_>, _: &NormalFunction) -> Vec<Diagnostic> {
        Vec::new()
    }
}

/// The finding for one undefined name.
pub fn finding(ctx: &Context<'_>, u: &Undefined) -> Diagnostic {
    // The pass does define the name, where the front end could not read it: a macro whose
    // expansion glsl-lang's preprocessor does not follow, or a function in an `#if` branch
    // it drops (`#if __VERSION__ > 120`). No Common tab is missing; a hint says what is.
    if defined_in_text(ctx.analysis.program.unit.composed.text(), &u.name) {
        return Diagnostic::new(
            UndefinedName.code(),
            Severity::Hint,
            format!(
                "`{}` is defined in this pass, but the tool could not follow that definition here",
                u.name
            ),
            ctx.span(u.range.clone(), &u.range),
        )
        .with_label("definition not followed")
        .with_help(
            "a macro expanded inside its own argument through other macros, or a definition in an `#if` branch the tool does not read; the functions that use it are not checked",
        );
    }
    let help = match &u.function {
        // Where a repository can say it once, for every pass: `common.glsl` or `[common]`.
        Some(f) => format!(
            "name the Common tab `common.glsl` beside this pass, map it in `[common]` of \
             sdf-normals.toml, or pass `--common FILE`, so that `{f}` can be checked"
        ),
        None => "name the Common tab `common.glsl` beside this pass, map it in `[common]` of \
                 sdf-normals.toml, or pass `--common FILE`; without it this pass has no normal \
                 function to check"
            .to_string(),
    };
    Diagnostic::new(
        UndefinedName.code(),
        UndefinedName.severity(),
        format!("`{}` is not defined here; is it in a Common tab?", u.name),
        ctx.span(u.range.clone(), &u.range),
    )
    .with_label("not defined in this pass")
    .with_help(help)
}

/// Whether `text` defines `name`: a `#define NAME`, or a function `TYPE NAME(` (in any branch).
fn defined_in_text(text: &str, name: &str) -> bool {
    use crate::source::lex::{self, TokKind};
    if !text.contains(name) {
        return false;
    }
    let toks = lex::tokenize(text);
    toks.iter().enumerate().any(|(i, t)| match t.kind {
        TokKind::Directive => lex::parse_define(text, t).is_some_and(|d| d.name == name),
        TokKind::Ident => {
            t.is(text, name)
                && i > 0
                && toks[i - 1].kind == TokKind::Ident
                && !toks[i - 1].is(text, "return")
                && toks.get(i + 1).is_some_and(|n| n.is(text, "("))
        }
        _ => false,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_name_defined_anywhere_in_the_text_is_defined() {
        let text = "#if 0\n#define SAT(x) clamp(x, 0.0, 1.0)\n#endif\n#if __VERSION__ > 120\nvec3 tint(float t) { return vec3(t); }\n#endif\nvoid f() { return tint(1.0); }";
        assert!(super::defined_in_text(text, "SAT"));
        assert!(super::defined_in_text(text, "tint"));
        assert!(!super::defined_in_text(text, "map"));
        assert!(!super::defined_in_text(
            "float f() { return map(1.0); }",
            "map"
        ));
    }
}
