//! naga's errors in the user's terms: spans in the harness text mapped back to the user's file
//! (or the Common file), as [`Diagnostic`]s for the same renderer `check` uses.

use std::error::Error as _;
use std::ops::Range;

use super::Failure;
use crate::diagnostic::{Diagnostic, FileSpan, Severity};
use crate::source::compose::MappedText;
use crate::source::Origin;

/// Stable diagnostic codes of naga's errors and of internal errors (emit and the harness).
pub const CODE_NAGA: &str = "naga";
pub const CODE_INTERNAL: &str = "internal";

/// Where errors in harness-generated code are shown: the user's `mainImage`, or the file start.
#[derive(Debug, Clone)]
pub struct Anchor {
    pub range: Range<usize>,
}

/// The span in a user or Common file of a range of the harness text, or `None` when it lies in
/// generated code.
pub fn map_range(text: &MappedText, r: Range<usize>) -> Option<FileSpan> {
    let start = text.location(r.start);
    if start.origin == Origin::Generated {
        return None;
    }
    let end = text.end_location(r.end.max(r.start));
    let range = if end.origin == start.origin && end.offset >= start.offset {
        start.offset..end.offset
    } else {
        start.offset..start.offset
    };
    Some(FileSpan {
        origin: start.origin,
        range,
    })
}

fn generated_line(text: &MappedText, r: &Range<usize>) -> String {
    let t = text.text();
    let at = r.start.min(t.len());
    let line_start = t[..at].rfind('\n').map_or(0, |i| i + 1);
    let line_end = t[at..].find('\n').map_or(t.len(), |i| at + i);
    t[line_start..line_end].trim().to_string()
}

/// A diagnostic at `r` of the harness text, however the span maps.
fn at_range(
    text: &MappedText,
    r: Option<Range<usize>>,
    anchor: &Anchor,
    message: String,
) -> Diagnostic {
    match r.as_ref().and_then(|r| map_range(text, r.clone())) {
        Some(span) => Diagnostic::new(CODE_NAGA, Severity::Error, message, span),
        None => {
            let mut d = Diagnostic::new(
                CODE_NAGA,
                Severity::Error,
                message,
                FileSpan::user(anchor.range.clone()),
            );
            d.note = Some(match r {
                Some(r) => format!(
                    "naga points into code the harness generated: `{}` (see `sdf-normals emit --harness`)",
                    generated_line(text, &r)
                ),
                None => "naga gave no source location for this error".to_string(),
            });
            d
        }
    }
}

/// naga's constant evaluator names the builtin it refused (`acos built-in function argument is
/// out of valid range`) but gives no span: the first call of that builtin in the user's code.
fn folded_call_site(text: &MappedText, message: &str) -> Option<Range<usize>> {
    let name = message.strip_suffix(" built-in function argument is out of valid range")?;
    let t = text.text();
    let toks = crate::source::lex::tokenize(t);
    toks.windows(2)
        .find(|w| w[0].is(t, name) && w[1].is(t, "(") && map_range(text, w[0].range()).is_some())
        .map(|w| w[0].range())
}

/// naga says "Unknown function 'f'" both for a name nothing declares and for a call that no
/// overload of a declared `f` takes (an argument of another type): for a declared name, the
/// message says the second.
fn unknown_function(text: &str, message: &str) -> Option<String> {
    let name = message
        .strip_prefix("Unknown function '")?
        .strip_suffix('\'')?;
    let toks = crate::source::lex::tokenize(text);
    let declared = toks.windows(3).any(|w| {
        w[0].kind == crate::source::lex::TokKind::Ident
            && !matches!(w[0].text(text), "return" | "else" | "do")
            && w[1].is(text, name)
            && w[2].is(text, "(")
    });
    declared.then(|| {
        format!(
            "no overload of `{name}` takes these arguments: an argument's type differs from the parameter's (naga: \"{message}\")"
        )
    })
}

fn label(naga_label: &str) -> String {
    naga_label.replace("naga::ir::", "").to_lowercase()
}

/// The diagnostics for a failure on `text`; `file` names the user's file for internal errors.
pub fn diagnostics(
    failure: &Failure,
    text: &MappedText,
    anchor: &Anchor,
    file: &str,
) -> Vec<Diagnostic> {
    match failure {
        Failure::Parse(errors) => errors
            .errors
            .iter()
            .map(|e| {
                let message = e.kind.to_string();
                let r = e
                    .meta
                    .to_range()
                    .or_else(|| folded_call_site(text, &message));
                let message = unknown_function(text.text(), &message).unwrap_or(message);
                at_range(text, r, anchor, message)
            })
            .collect(),
        Failure::Validate(err) => {
            let mut message = err.as_inner().to_string();
            let mut source = err.as_inner().source();
            while let Some(s) = source {
                message.push_str(": ");
                message.push_str(&s.to_string());
                source = s.source();
            }
            let spans: Vec<_> = err
                .spans()
                .filter_map(|(span, l)| span.to_range().map(|r| (r, label(l))))
                .collect();
            // The innermost span (naga lists outermost first) is the most specific place.
            let Some((primary, primary_label)) = spans.last().cloned() else {
                return vec![at_range(text, None, anchor, message)];
            };
            let mut d = at_range(text, Some(primary), anchor, message);
            if d.note.is_none() {
                d.label = Some(primary_label);
            }
            for (r, l) in spans.iter().rev().skip(1) {
                if let Some(span) = map_range(text, r.clone()) {
                    if span != d.span {
                        d.secondary.push((span, l.clone()));
                    }
                }
            }
            vec![d]
        }
        Failure::Panic { stage, message } => vec![internal(file, stage, message, anchor)],
    }
}

/// An internal error: something inside naga or the tool panicked on this file.
pub fn internal(file: &str, stage: &str, message: &str, anchor: &Anchor) -> Diagnostic {
    Diagnostic::new(
        CODE_INTERNAL,
        Severity::Error,
        format!("internal error: naga's {stage} panicked on {file}: {message}"),
        FileSpan::user(anchor.range.start..anchor.range.start),
    )
    .with_note(
        "this is a bug in naga or sdf-normals, not in the shader; other files are unaffected",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::compose::TextBuilder;

    #[test]
    fn an_unknown_function_the_text_declares_is_a_call_no_overload_takes() {
        let text = "vec3 keep(vec3 v) { return v; }\nvoid main() { float x = keep(vec3(1.0)).x + blur(1.0); }\n";
        let m = unknown_function(text, "Unknown function 'keep'").unwrap();
        assert!(
            m.contains("no overload of `keep` takes these arguments"),
            "{m}"
        );
        assert_eq!(unknown_function(text, "Unknown function 'blur'"), None);
    }

    #[test]
    fn maps_user_and_generated_ranges() {
        let mut b = TextBuilder::new();
        b.push_generated("#version 450\n");
        b.push_source("float f() { return x; }", Origin::User, 10);
        let t = b.finish();
        let at = t.text().find('x').unwrap();
        assert_eq!(
            map_range(&t, at..at + 1),
            Some(FileSpan {
                origin: Origin::User,
                range: 29..30
            })
        );
        assert_eq!(map_range(&t, 0..3), None);
        let d = at_range(&t, Some(1..4), &Anchor { range: 5..9 }, "m".into());
        assert_eq!(d.span.range, 5..9);
        assert!(d.note.unwrap().contains("`#version 450`"));
    }
}
