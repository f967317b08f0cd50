//! `--format github`: GitHub Actions workflow commands, which the runner turns into annotations
//! on the pull request's diff.
//!
//! One command per finding:
//!
//! ```text
//! ::error file=PATH,line=L,col=C,endLine=EL,endColumn=EC,title=CODE::MESSAGE
//! ```
//!
//! - The command is the severity: `error` for errors, `warning` for warnings, `notice` for
//!   hints. `title` is the rule code.
//! - `line`/`col` are where the span starts, `endLine`/`endColumn` where it ends, exclusive
//!   (the character after it); 1-based, columns in characters, as in `--format json`. `PATH` is
//!   the file as given on the command line, or the Common file for a span in the Common tab.
//! - The message is the finding's message, then `help: ...`, `note: ...` and `fix: ...` lines
//!   where the finding has them (line breaks encoded as `%0A`, which GitHub shows as breaks).
//! - A finding in a pass of a Shadertoy JSON export is annotated on the export as a whole
//!   (`::notice file=shader.json,title=SN201 (Buffer A 16%3A6)::...`): its line and column
//!   count within the pass's code, not the file's, and go in the title.
//! - A file that could not be checked is one `::error file=PATH[,line=L,col=C]::MESSAGE`
//!   (with `endLine`/`endColumn` and `title=parse` for a parse error; a parse error in the
//!   Common tab is placed in the Common file).
//! - Escaping follows the runner's rules: in the message `%`, `\r` and `\n` become `%25`,
//!   `%0D` and `%0A`; in property values (`file`, `title`) `:` and `,` also become `%3A` and
//!   `%2C`.
//! - The last line is the summary of `--format human`, as plain text: the runner prints lines
//!   that are not commands in the log and ignores them otherwise.

use std::fmt::Write;

use crate::check::{FileError, FileReport};
use crate::diagnostic::{Applicability, Diagnostic, Severity};
use crate::source::SourceFile;

use super::{error_place, lines, span_path, with_summary};

/// The whole run: one workflow command per finding and failed file, then the summary line;
/// every line ends with `\n`.
pub fn render(reports: &[FileReport], common: Option<&SourceFile>) -> String {
    with_summary(findings(reports, common), reports)
}

/// [`render`] without the summary line (`--quiet`).
pub fn findings(reports: &[FileReport], common: Option<&SourceFile>) -> String {
    lines(reports, common, file_error, |r, common, d, p| {
        // A pass of a JSON export: its lines are not the export's, so the annotation is on
        // the file and the title says where in the pass.
        if let Some(pass) = r.pass.as_ref().filter(|pass| pass.file != r.path) {
            return format!(
                "::{} file={},title={}::{}\n",
                command(d.severity),
                escape_property(&pass.file),
                escape_property(&format!(
                    "{} ({} {}:{})",
                    d.code, pass.name, p.line, p.column
                )),
                escape_data(&message(d))
            );
        }
        format!(
            "::{} file={},line={},col={},endLine={},endColumn={},title={}::{}\n",
            command(d.severity),
            escape_property(span_path(r, common, &d.span)),
            p.line,
            p.column,
            p.end_line,
            p.end_column,
            escape_property(d.code),
            escape_data(&message(d))
        )
    })
}

/// The `::error` command of a file that could not be checked.
fn file_error(r: &FileReport, err: &FileError, common: Option<&SourceFile>) -> String {
    let place = error_place(r, err, common);
    let mut out = format!("::error file={}", escape_property(place.path));
    if let Some(s) = place.start {
        let _ = write!(out, ",line={},col={}", s.line, s.column);
    }
    if let Some(e) = place.end {
        let _ = write!(out, ",endLine={},endColumn={}", e.line, e.column);
    }
    if place.parse {
        out.push_str(",title=parse");
    }
    let _ = writeln!(out, "::{}", escape_data(&place.message));
    out
}

/// The workflow command for a severity.
fn command(severity: Severity) -> &'static str {
    match severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Hint => "notice",
    }
}

/// The message with its help, note and fix lines.
fn message(d: &Diagnostic) -> String {
    let mut text = d.message.clone();
    if let Some(help) = &d.help {
        text.push_str("\nhelp: ");
        text.push_str(help);
    }
    if let Some(note) = &d.note {
        text.push_str("\nnote: ");
        text.push_str(note);
    }
    match d.applicability() {
        Some(Applicability::Safe) => text.push_str("\nfix: available, run `sdf-normals fix`"),
        Some(Applicability::Unsafe) => text.push_str(
            "\nfix: available with `sdf-normals fix --unsafe-fixes` (may change the result)",
        ),
        None => {}
    }
    text
}

/// A command's message (after `::`): `%`, `\r` and `\n` encoded.
fn escape_data(text: &str) -> String {
    escape(text, false)
}

/// A command's property value: as [`escape_data`], and `:` and `,` encoded.
fn escape_property(text: &str) -> String {
    escape(text, true)
}

/// `text` with the runner's escapes: those of a message, and in a `property` value also those
/// of its separators.
fn escape(text: &str, property: bool) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '%' => out.push_str("%25"),
            '\r' => out.push_str("%0D"),
            '\n' => out.push_str("%0A"),
            ':' if property => out.push_str("%3A"),
            ',' if property => out.push_str("%2C"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::FileError;
    use crate::diagnostic::{FileSpan, Fix};

    #[test]
    fn escapes_data_and_properties() {
        assert_eq!(
            escape_data("100% a, b: c\r\nd"),
            "100%25 a, b: c%0D%0Ad",
            "data keeps `,` and `:`"
        );
        assert_eq!(escape_property("C:\\x,y%\n.glsl"), "C%3A\\x%2Cy%25%0A.glsl");
        assert_eq!(
            escape_data("%0A"),
            "%250A",
            "already-encoded text is encoded again"
        );
    }

    #[test]
    fn severities_map_to_commands() {
        assert_eq!(command(Severity::Error), "error");
        assert_eq!(command(Severity::Warning), "warning");
        assert_eq!(command(Severity::Hint), "notice");
    }

    #[test]
    fn one_command_per_finding_escaped() {
        let path = "dir,1/a:b.glsl";
        let r = FileReport {
            pass: None,
            common: None,
            path: path.into(),
            source: Some(SourceFile::new(path, "float x;\nvec3 n;\n")),
            normals: Vec::new(),
            diagnostics: vec![
                Diagnostic::new(
                    "SN103",
                    Severity::Hint,
                    "50% off, a: b",
                    FileSpan::user(14..15),
                )
                .with_help("line 1\nline 2")
                .with_fix(Fix::replace(
                    "SN002",
                    14..15,
                    "x",
                    Applicability::Unsafe,
                )),
                Diagnostic::new("SN001", Severity::Error, "e", FileSpan::user(0..13)),
            ],
            error: None,
        };
        assert_eq!(
            render(&[r], None),
            "::notice file=dir%2C1/a%3Ab.glsl,line=2,col=6,endLine=2,endColumn=7,title=SN103\
             ::50%25 off, a: b%0Ahelp: line 1%0Aline 2%0Afix: available with \
             `sdf-normals fix --unsafe-fixes` (may change the result)\n\
             ::error file=dir%2C1/a%3Ab.glsl,line=1,col=1,endLine=2,endColumn=5,title=SN001::e\n\
             Found 1 error, 0 warnings, 1 hint in 1 file.\n"
        );
    }

    #[test]
    fn file_errors_are_errors_with_a_position_where_known() {
        let parse = FileReport {
            pass: None,
            common: None,
            path: "a.glsl".into(),
            source: Some(SourceFile::new("a.glsl", "float x\n")),
            normals: Vec::new(),
            diagnostics: Vec::new(),
            error: Some(FileError {
                message: "expected `;`".into(),
                position: Some((2, 1)),
                span: Some(FileSpan::user(8..8)),
            }),
        };
        let missing = FileReport {
            pass: None,
            common: None,
            path: "b.glsl".into(),
            source: None,
            normals: Vec::new(),
            diagnostics: Vec::new(),
            error: Some(FileError {
                message: "no such file or directory".into(),
                position: None,
                span: None,
            }),
        };
        assert_eq!(
            render(&[parse, missing], None),
            "::error file=a.glsl,line=2,col=1,endLine=2,endColumn=1,title=parse::expected `;`\n\
             ::error file=b.glsl::no such file or directory\n\
             Found 0 errors, 0 warnings, 0 hints, 2 files not checked in 2 files.\n"
        );
    }
}
