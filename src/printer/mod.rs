//! One printer per output format, all reading the same [`Diagnostic`]s.
//!
//! `check`'s formats: [`human`] (the default), [`json`], [`concise`] (one line per finding),
//! [`sarif`] (SARIF 2.1.0, for code-scanning services) and [`github`] (GitHub Actions workflow
//! commands). Each module's documentation is the contract of its format.

pub mod concise;
pub mod diff;
pub mod github;
pub mod human;
pub mod json;
pub mod sarif;

use std::borrow::Cow;

use crate::check::{FileError, FileReport};
use crate::diagnostic::{Applicability, Diagnostic, FileSpan, Position, Severity, SourceSet};
use crate::source::{Origin, SourceFile};

/// The closing line of a text report, without its line end: `All checks passed (N files).` or
/// `Found N errors, N warnings, N hints[, N files not checked] in N files.`
pub fn summary(reports: &[FileReport]) -> String {
    let (mut errors, mut warnings, mut hints) = (0, 0, 0);
    for d in reports.iter().flat_map(|r| &r.diagnostics) {
        match d.severity {
            Severity::Error => errors += 1,
            Severity::Warning => warnings += 1,
            Severity::Hint => hints += 1,
        }
    }
    let failed = reports.iter().filter(|r| r.error.is_some()).count();
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    let files = plural(reports.len(), "file");
    if errors + warnings + hints == 0 && failed == 0 {
        return format!("All checks passed ({files}).");
    }
    let mut parts = vec![
        plural(errors, "error"),
        plural(warnings, "warning"),
        plural(hints, "hint"),
    ];
    if failed > 0 {
        parts.push(format!("{} not checked", plural(failed, "file")));
    }
    format!("Found {} in {files}.", parts.join(", "))
}

/// `findings`, then the summary line ([`summary`]), ended with `\n` as each finding's line is.
pub(crate) fn with_summary(mut findings: String, reports: &[FileReport]) -> String {
    findings.push_str(&summary(reports));
    findings.push('\n');
    findings
}

/// Each file of the run with the Common tab its spans read against: the file's own
/// (`[common]` in sdf-normals.toml), or else the run's.
pub(crate) fn files<'a>(
    reports: &'a [FileReport],
    common: Option<&'a SourceFile>,
) -> impl Iterator<Item = (&'a FileReport, Option<&'a SourceFile>)> {
    reports
        .iter()
        .map(move |r| (r, r.common.as_ref().or(common)))
}

/// The lines of a text format, each ended with `\n`: for each file of the run, `error`'s when it
/// could not be checked, then `finding`'s for each of its findings (given the file, its Common
/// tab, the finding and where it is).
pub(crate) fn lines(
    reports: &[FileReport],
    common: Option<&SourceFile>,
    error: impl Fn(&FileReport, &FileError, Option<&SourceFile>) -> String,
    finding: impl Fn(&FileReport, Option<&SourceFile>, &Diagnostic, Position) -> String,
) -> String {
    let mut out = String::new();
    for (r, common) in files(reports, common) {
        if let Some(err) = &r.error {
            out.push_str(&error(r, err, common));
        }
        let Some(src) = &r.source else { continue };
        let set = SourceSet::new(src, common);
        for d in &r.diagnostics {
            out.push_str(&finding(r, common, d, set.position(&d.span)));
        }
    }
    out
}

/// The line after the summary that says how many findings `sdf-normals fix` rewrites:
/// `N fixable with `sdf-normals fix`.`, with ` (N more with `--unsafe-fixes`)` for those only
/// `fix --unsafe-fixes` rewrites; `None` when there are none.
pub fn fixable(reports: &[FileReport]) -> Option<String> {
    let count = |a: Applicability| {
        reports
            .iter()
            .flat_map(|r| &r.diagnostics)
            .filter(|d| d.applicability() == Some(a))
            .count()
    };
    match (count(Applicability::Safe), count(Applicability::Unsafe)) {
        (0, 0) => None,
        (0, u) => Some(format!(
            "{u} fixable with `sdf-normals fix --unsafe-fixes`."
        )),
        (s, 0) => Some(format!("{s} fixable with `sdf-normals fix`.")),
        (s, u) => Some(format!(
            "{s} fixable with `sdf-normals fix` ({u} more with `--unsafe-fixes`)."
        )),
    }
}

/// The name of the file a span of `report` points into: the Common tab's for
/// [`Origin::Common`] (when one is given), the report's path otherwise.
pub(crate) fn span_path<'a>(
    report: &'a FileReport,
    common: Option<&'a SourceFile>,
    span: &FileSpan,
) -> &'a str {
    match (span.origin, common) {
        (Origin::Common, Some(c)) => c.name(),
        _ => &report.path,
    }
}

/// A 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LineCol {
    pub line: usize,
    pub column: usize,
}

/// Where a [`FileError`] is, for printers that attach one location to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ErrorPlace<'a> {
    /// The file the error is in: the Common tab's name for an error in the Common tab.
    pub path: &'a str,
    pub start: Option<LineCol>,
    /// Set when the error has a span (parse errors).
    pub end: Option<LineCol>,
    /// The message, without a leading copy of the place printed with it.
    pub message: String,
    /// `true` for a parse error (code `parse`); load errors and "no normal function" have none.
    pub parse: bool,
}

/// Where `err` (the error of `report`) is and what to say about it.
///
/// A parse error in the Common tab is placed in the Common file; `check` writes that file's
/// `name:line:col: ` before the message, which is dropped here and replaced by
/// ` (in the Common tab, checking PATH)` so the checked file is still named.
pub(crate) fn error_place<'a>(
    report: &'a FileReport,
    err: &'a FileError,
    common: Option<&'a SourceFile>,
) -> ErrorPlace<'a> {
    let parse = err.span.is_some();
    let span = err.span.as_ref().filter(|s| match s.origin {
        Origin::Common => common.is_some(),
        Origin::User | Origin::Generated => true,
    });
    if let (Some(src), Some(span)) = (&report.source, span) {
        let p = SourceSet::new(src, common).position(span);
        let path = span_path(report, common, span);
        let mut message = err.message.clone();
        if span.origin == Origin::Common {
            let prefix = format!("{path}:{}:{}: ", p.line, p.column);
            if let Some(rest) = message.strip_prefix(&prefix) {
                message = rest.to_string();
            }
            message.push_str(&format!(" (in the Common tab, checking {})", report.path));
        }
        return ErrorPlace {
            path,
            start: Some(LineCol {
                line: p.line,
                column: p.column,
            }),
            end: Some(LineCol {
                line: p.end_line,
                column: p.end_column,
            }),
            message,
            parse,
        };
    }
    let message = err
        .message
        .strip_prefix(&format!("{}: ", report.path))
        .unwrap_or(&err.message)
        .to_string();
    ErrorPlace {
        path: &report.path,
        start: err.position.map(|(line, column)| LineCol { line, column }),
        end: None,
        message,
        parse,
    }
}

/// `text` with every line break (`\r\n`, `\n`, `\r`) replaced by one space.
pub(crate) fn one_line(text: &str) -> Cow<'_, str> {
    if !text.contains(['\n', '\r']) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(text.replace("\r\n", " ").replace(['\n', '\r'], " "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostic::{Diagnostic, Fix};

    fn report(diagnostics: Vec<Diagnostic>, error: Option<FileError>) -> FileReport {
        FileReport {
            pass: None,
            common: None,
            path: "a.glsl".into(),
            source: Some(SourceFile::new("a.glsl", "float x;\n")),
            normals: Vec::new(),
            diagnostics,
            error,
        }
    }

    fn diag(severity: Severity) -> Diagnostic {
        Diagnostic::new("SN999", severity, "m", FileSpan::user(0..1))
    }

    #[test]
    fn summary_wording_matches_the_human_printer() {
        assert_eq!(summary(&[]), "All checks passed (0 files).");
        assert_eq!(
            summary(&[report(vec![], None)]),
            "All checks passed (1 file)."
        );
        let failed = FileError {
            message: "no".into(),
            position: None,
            span: None,
        };
        assert_eq!(
            summary(&[
                report(vec![diag(Severity::Error), diag(Severity::Hint)], None),
                report(vec![diag(Severity::Hint)], Some(failed)),
            ]),
            "Found 1 error, 0 warnings, 2 hints, 1 file not checked in 2 files."
        );
        assert_eq!(
            summary(&[report(vec![diag(Severity::Warning)], None)]),
            "Found 0 errors, 1 warning, 0 hints in 1 file."
        );
    }

    #[test]
    fn fixable_counts_safe_and_unsafe_fixes() {
        let with = |a| {
            let mut d = diag(Severity::Hint);
            d.fix = Some(Fix::replace("SN201", 0..0, "x", a));
            d
        };
        assert_eq!(fixable(&[report(vec![diag(Severity::Error)], None)]), None);
        let safe = report(
            vec![with(Applicability::Safe), with(Applicability::Safe)],
            None,
        );
        assert_eq!(
            fixable(std::slice::from_ref(&safe)).as_deref(),
            Some("2 fixable with `sdf-normals fix`.")
        );
        let unsafe_only = report(vec![with(Applicability::Unsafe)], None);
        assert_eq!(
            fixable(std::slice::from_ref(&unsafe_only)).as_deref(),
            Some("1 fixable with `sdf-normals fix --unsafe-fixes`.")
        );
        assert_eq!(
            fixable(&[safe, unsafe_only]).as_deref(),
            Some("2 fixable with `sdf-normals fix` (1 more with `--unsafe-fixes`).")
        );
    }

    #[test]
    fn common_tab_errors_are_placed_in_the_common_file() {
        let common = SourceFile::new("common.glsl", "// c\nfloat f( {\n");
        let err = FileError {
            message: "common.glsl:2:10: unexpected `{`".into(),
            position: None,
            span: Some(FileSpan {
                origin: Origin::Common,
                range: 14..15,
            }),
        };
        let r = report(vec![], Some(err.clone()));
        let place = error_place(&r, &err, Some(&common));
        assert_eq!(place.path, "common.glsl");
        assert_eq!(
            place.start,
            Some(LineCol {
                line: 2,
                column: 10
            })
        );
        assert_eq!(
            place.end,
            Some(LineCol {
                line: 2,
                column: 11
            })
        );
        assert_eq!(
            place.message,
            "unexpected `{` (in the Common tab, checking a.glsl)"
        );
        assert!(place.parse);
        // Without the Common file the span cannot be placed: the report's file, no position.
        let place = error_place(&r, &err, None);
        assert_eq!((place.path, place.start), ("a.glsl", None));
        assert_eq!(place.message, err.message);
    }

    #[test]
    fn one_line_joins_lines() {
        assert_eq!(one_line("a\r\nb\nc\rd"), "a b c d");
        assert!(matches!(one_line("abc"), Cow::Borrowed("abc")));
    }
}
