//! rustc-style terminal output: `severity[CODE]: message`, the `file:line:col` arrow, the source
//! line with the span underlined, then `help:` and `note:` lines.

use codespan_reporting::diagnostic::{Diagnostic as Rendered, Label, Severity as RSeverity};
use codespan_reporting::term::{self, Config};

use crate::diagnostic::{Applicability, Diagnostic, Severity, SourceSet};
use crate::source::Origin;

/// Renders one diagnostic as plain text (no colour), ending with a blank line.
pub fn render(diag: &Diagnostic, files: &SourceSet<'_>) -> String {
    let mut buf = termcolor::Buffer::no_color();
    match render_colored(diag, files, &mut buf) {
        Ok(()) => String::from_utf8_lossy(buf.as_slice()).into_owned(),
        Err(e) => format!(
            "{}: {}: {} ({e})\n",
            files.user.name(),
            diag.severity,
            diag.message
        ),
    }
}

/// Renders one diagnostic into `out`, with colours when `out` supports them.
pub fn render_colored(
    diag: &Diagnostic,
    files: &SourceSet<'_>,
    out: &mut dyn termcolor::WriteColor,
) -> std::io::Result<()> {
    let rendered = to_codespan(diag);
    let styles = term::Styles::default();
    let mut buf = if out.supports_color() {
        termcolor::Buffer::ansi()
    } else {
        termcolor::Buffer::no_color()
    };
    {
        let mut writer = term::StylesWriter::new(&mut buf, &styles);
        term::emit_to_write_style(&mut writer, &Config::default(), files, &rendered)
            .map_err(std::io::Error::other)?;
    }
    let mut bytes = buf.into_inner();
    // codespan has no "hint" severity: hints render as notes and are relabelled here.
    if diag.severity == Severity::Hint {
        let header_end = bytes
            .iter()
            .position(|&b| b == b'\n')
            .unwrap_or(bytes.len());
        if let Some(at) = bytes[..header_end].windows(4).position(|w| w == b"note") {
            bytes[at..at + 4].copy_from_slice(b"hint");
        }
    }
    out.write_all(&bytes)
}

fn to_codespan(diag: &Diagnostic) -> Rendered<Origin> {
    let severity = match diag.severity {
        Severity::Error => RSeverity::Error,
        Severity::Warning => RSeverity::Warning,
        Severity::Hint => RSeverity::Note,
    };
    let mut primary = Label::primary(diag.span.origin, diag.span.range.clone());
    if let Some(label) = &diag.label {
        primary = primary.with_message(label);
    }
    let mut labels = vec![primary];
    for (span, text) in &diag.secondary {
        labels.push(Label::secondary(span.origin, span.range.clone()).with_message(text));
    }
    let mut notes = Vec::new();
    if let Some(help) = &diag.help {
        notes.push(format!("help: {help}"));
    }
    if let Some(note) = &diag.note {
        notes.push(format!("note: {note}"));
    }
    match diag.applicability() {
        Some(Applicability::Safe) => notes.push("fix: available, run `sdf-normals fix`".into()),
        Some(Applicability::Unsafe) => notes.push(
            "fix: available with `sdf-normals fix --unsafe-fixes` (may change the result)".into(),
        ),
        None => {}
    }
    Rendered::new(severity)
        .with_code(diag.code)
        .with_message(&diag.message)
        .with_labels(labels)
        .with_notes(notes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostic::FileSpan;
    use crate::source::SourceFile;

    #[test]
    fn renders_code_position_excerpt_and_help() {
        let file = SourceFile::new("scene.glsl", "float a;\nvec3 n = calcNormal(p);\n");
        let d = Diagnostic::new(
            "SN999",
            Severity::Warning,
            "something odd",
            FileSpan::user(18..28),
        )
        .with_label("here")
        .with_help("do the other thing");
        let out = render(&d, &SourceSet::new(&file, None));
        assert!(out.starts_with("warning[SN999]: something odd\n"), "{out}");
        assert!(out.contains("┌─ scene.glsl:2:10"), "{out}");
        assert!(out.contains("vec3 n = calcNormal(p);"), "{out}");
        assert!(out.contains("^^^^^^^^^^ here"), "{out}");
        assert!(out.contains("= help: do the other thing"), "{out}");
    }
}
