//! The `ZERO` macro: which name a rewritten loop starts at, where its `#define` goes, and the
//! fixes for loops that start at a constant.

use std::ops::Range;

use super::Edit;
use crate::analysis::{Analysis, NormalFunction};
use crate::diagnostic::Applicability;
use crate::source::{Origin, SourceFile};

/// The body the tool defines `ZERO` with: 0 at run time, unknown to the compiler.
pub use crate::glsl::zero::BODY as ZERO_BODY;

/// Names tried, in order, when `ZERO` already means something else.
const FALLBACK_NAMES: &[&str] = &["ZEROI", "IZERO", "ZERO_", "SN_ZERO"];

/// The loop start macro a rewrite uses.
#[derive(Debug, Clone, Default)]
pub struct ZeroChoice {
    pub name: String,
    /// The macro must be defined (no suitable one exists).
    pub insert: bool,
    /// The macro is the user's constant `#define ZERO 0`: loops started at it are only fixed
    /// together with its SN203 edit.
    pub constant: bool,
}

/// The texts of a macro body's tokens.
fn body_tokens(body: &str) -> Vec<&str> {
    let toks = crate::source::lex::tokenize(body);
    toks.iter().map(|t| t.text(body)).collect()
}

/// The body of a `ZERO` macro that is a compile-time integer constant a loop can start at
/// (`0`, `int(0)`, `0u`), as [`crate::glsl::zero`] reads it.
pub fn is_constant_body(body: &str) -> bool {
    crate::glsl::zero::evaluate_integer(&body_tokens(body))
        .is_some_and(|v| v.is_constant() && v.value.is_some_and(|x| x >= 0.0))
}

/// `true` for a macro body that is the idiom, `min(iFrame, 0)` in any spelling.
pub fn is_runtime_zero(body: &str) -> bool {
    crate::glsl::zero::evaluate(&body_tokens(body)).is_runtime_zero()
}

/// Picks the macro: an existing correct one, `ZERO` if free, or a free fallback name. A macro
/// is usable only where it is defined: one whose `#define` comes after `before` (the first
/// function that will start a loop at it, composed text) does not count, and a fresh name is
/// defined above instead.
pub fn choose(analysis: &Analysis<'_>, before: usize) -> Result<ZeroChoice, String> {
    let unit = analysis.program.unit;
    let user_has_version = unit
        .composed
        .text()
        .lines()
        .any(|l| l.trim_start().starts_with("#version"));
    if user_has_version && !analysis.program.globals.contains_key("iFrame") {
        return Err(
            "the file has its own #version and declares no iFrame uniform to build ZERO from"
                .into(),
        );
    }
    let mut runtime: Vec<&str> = unit
        .macros
        .iter()
        .filter(|m| m.params.is_none() && is_runtime_zero(&m.body) && m.range.start < before)
        .map(|m| m.name.as_str())
        .collect();
    runtime.sort_by_key(|n| *n != "ZERO");
    if let Some(name) = runtime.first() {
        return Ok(ZeroChoice {
            name: name.to_string(),
            insert: false,
            constant: false,
        });
    }
    // `#define ZERO 0` is fixed in the same run (SN203), so loops may start at it.
    if let Some(m) = unit.macro_named("ZERO") {
        if is_constant_body(&m.body)
            && m.range.start < before
            && unit.composed.location(m.range.start).origin == Origin::User
        {
            return Ok(ZeroChoice {
                name: "ZERO".into(),
                insert: false,
                constant: true,
            });
        }
    }
    let used: std::collections::BTreeSet<&str> =
        crate::source::identifiers(unit.composed.text()).collect();
    for name in std::iter::once("ZERO").chain(FALLBACK_NAMES.iter().copied()) {
        if !used.contains(name) {
            return Ok(ZeroChoice {
                name: name.to_string(),
                insert: true,
                constant: false,
            });
        }
    }
    Err("no free name for the ZERO macro".into())
}

impl ZeroChoice {
    /// The `#define` to insert: after the `#version`/`#extension` lines when the file has them,
    /// else right before the first rewritten function (above its comment), unless that is
    /// inside a preprocessor conditional, in which case at the top of the file.
    pub fn insertion(
        &self,
        file: &SourceFile,
        first_use: usize,
        code: &'static str,
    ) -> Option<Edit> {
        if !self.insert {
            return None;
        }
        let newline = file.line_ending();
        let line = format!("#define {} {ZERO_BODY}{newline}", self.name);
        let text = file.text();
        let at = after_header_directives(text)
            .or_else(|| before_function(text, first_use))
            .unwrap_or(if file.has_bom() { 3 } else { 0 });
        Some(Edit {
            code,
            function: String::new(),
            range: at..at,
            replacement: line,
            applicability: Applicability::Safe,
        })
    }
}

/// Offset of the line after the last `#version` / `#extension` line that precedes any code.
fn after_header_directives(text: &str) -> Option<usize> {
    let mut offset = 0;
    let mut after = None;
    let mut in_comment = false;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start_matches('\u{feff}').trim();
        let next = offset + line.len();
        if in_comment {
            if t.contains("*/") {
                in_comment = false;
            }
        } else if t.starts_with("#version") || t.starts_with("#extension") {
            after = Some(next);
        } else if t.starts_with("/*") {
            in_comment = !t.contains("*/");
        } else if !(t.is_empty() || t.starts_with("//") || t.starts_with("precision")) {
            break;
        }
        offset = next;
    }
    if after == Some(text.len()) && !text.ends_with('\n') {
        return None;
    }
    after
}

/// The start of the line of `at`, moved above the comment lines directly on top of it; `None`
/// when that point is inside `#if`.
fn before_function(text: &str, at: usize) -> Option<usize> {
    let mut start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    loop {
        if start == 0 {
            break;
        }
        let prev_start = text[..start - 1].rfind('\n').map_or(0, |i| i + 1);
        let prev = text[prev_start..start].trim();
        if prev.starts_with("//") || prev.starts_with("/*") || prev.starts_with('*') {
            start = prev_start;
        } else {
            break;
        }
    }
    let mut depth = 0i32;
    for line in text[..start].lines() {
        let t = line.trim_start();
        if let Some(d) = t.strip_prefix('#') {
            let d = d.trim_start();
            if d.starts_with("if") {
                depth += 1;
            } else if d.starts_with("endif") {
                depth -= 1;
            }
        }
    }
    if depth != 0 {
        return None;
    }
    // A BOM stays the first thing in the file.
    Some(if start == 0 && text.starts_with('\u{feff}') {
        3
    } else {
        start
    })
}

/// The SN202 edit: start the loop at `zero` instead of the literal.
pub fn loop_bound_edit(
    analysis: &Analysis<'_>,
    n: &NormalFunction,
    zero: &str,
) -> Result<Edit, String> {
    let (text, range) = n
        .loop_init
        .as_ref()
        .ok_or("the loop has no initial value")?;
    if text.trim_end().ends_with(['u', 'U']) {
        return Err("the loop counter is unsigned; ZERO is an int".into());
    }
    let user = analysis
        .program
        .unit
        .composed
        .user_range(range.clone())
        .ok_or("the loop start comes from a macro or another file")?;
    Ok(Edit {
        code: "SN202",
        function: n.name.clone(),
        range: user,
        replacement: zero.to_string(),
        applicability: Applicability::Safe,
    })
}

/// The SN203 edit for macro `name` when it is a constant: its body becomes [`ZERO_BODY`].
pub fn zero_macro_edit(
    analysis: &Analysis<'_>,
    file: &SourceFile,
    name: &str,
) -> Result<Option<(Edit, Vec<String>)>, String> {
    let unit = analysis.program.unit;
    let Some(m) = unit.macro_named(name) else {
        return Ok(None);
    };
    if !is_constant_body(&m.body) {
        return Ok(None);
    }
    let body = body_range(file, analysis, &m.range, name)?;
    let reasons = other_uses(file.text(), name);
    let applicability = if reasons.is_empty() {
        Applicability::Safe
    } else {
        Applicability::Unsafe
    };
    Ok(Some((
        Edit {
            code: "SN203",
            function: String::new(),
            range: body,
            replacement: ZERO_BODY.to_string(),
            applicability,
        },
        reasons,
    )))
}

/// Byte range (in the user's file) of a `#define`'s replacement text.
fn body_range(
    file: &SourceFile,
    analysis: &Analysis<'_>,
    directive: &Range<usize>,
    name: &str,
) -> Result<Range<usize>, String> {
    let composed = &analysis.program.unit.composed;
    let range = composed
        .user_range(directive.clone())
        .ok_or("the macro is defined in the Common tab; fix it there")?;
    let text = &file.text()[range.clone()];
    let after_name = text
        .find(name)
        .ok_or("the macro's definition was not found")?
        + name.len();
    let rest = &text[after_name..];
    let lead = rest.len() - rest.trim_start().len();
    let mut body = rest.trim_start();
    for cut in ["//", "/*", "\r", "\n"] {
        if let Some(i) = body.find(cut) {
            body = &body[..i];
        }
    }
    let start = range.start + after_name + lead;
    Ok(start..start + body.trim_end().len())
}

/// Uses of macro `name` other than its definition and loop starts: places where a constant
/// may be required (array sizes, `const` initialisers).
fn other_uses(text: &str, name: &str) -> Vec<String> {
    let mut reasons = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        if code.trim_start().starts_with('#') {
            continue;
        }
        for (at, _) in code.match_indices(name) {
            let before = code[..at].chars().last();
            let after = code[at + name.len()..].chars().next();
            let boundary =
                |c: Option<char>| c.is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_'));
            if !boundary(before) || !boundary(after) {
                continue;
            }
            let prefix: String = code[..at].chars().filter(|c| !c.is_whitespace()).collect();
            let in_loop_start = prefix.rfind("for(").is_some_and(|f| {
                let decl = &prefix[f + 4..];
                decl.ends_with('=') && !decl.contains(';')
            });
            if !in_loop_start {
                reasons.push(format!(
                    "`{name}` is also used on line {} where a constant may be required",
                    i + 1
                ));
                break;
            }
        }
    }
    reasons
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_runtime_zero_bodies() {
        assert!(is_runtime_zero("(min(iFrame,0))"));
        assert!(is_runtime_zero("min(0, iFrame)"));
        assert!(!is_runtime_zero("0"));
        assert!(!is_runtime_zero("(min(iFrame,1))"));
    }

    #[test]
    fn header_directives_come_first() {
        let t = "#version 300 es\n#extension GL_X : enable\nfloat x;\n";
        assert_eq!(after_header_directives(t), Some(41));
        assert_eq!(after_header_directives("float x;\n"), None);
    }

    #[test]
    fn insertion_goes_above_the_comment_of_the_function() {
        let t = "float a;\n// normal\n// more\nvec3 n(){}\n";
        assert_eq!(before_function(t, t.find("vec3").unwrap()), Some(9));
        let t = "#if 1\nvec3 n(){}\n#endif\n";
        assert_eq!(before_function(t, t.find("vec3").unwrap()), None);
    }

    #[test]
    fn finds_uses_that_need_a_constant() {
        assert!(other_uses(
            "#define ZERO 0\nfor (int i = ZERO; i < 4; i++) {}\n",
            "ZERO"
        )
        .is_empty());
        assert_eq!(
            other_uses("#define ZERO 0\nfloat a[ZERO+4];\n", "ZERO").len(),
            1
        );
    }
}
