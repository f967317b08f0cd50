//! `--format concise`: one line per finding, as gcc and `ruff --output-format concise` print
//! them, for editors' error parsers and `grep`.
//!
//! ```text
//! PATH:LINE:COL: SEVERITY[CODE] MESSAGE
//! PATH:LINE:COL: SEVERITY[CODE] [*] MESSAGE
//! PATH[:LINE:COL]: error[parse] MESSAGE
//! PATH[:LINE:COL]: error: MESSAGE
//! Found 1 error, 0 warnings, 2 hints in 3 files.
//! ```
//!
//! - `SEVERITY` is `error`, `warning` or `hint`; `CODE` is the rule code (`SN001`). `LINE` and
//!   `COL` are 1-based, the column counted in characters (a UTF-8 BOM is not one), the same
//!   numbers as `--format json`'s `line` and `column`.
//! - `[*]` after the code marks a finding that `sdf-normals fix` rewrites by default (a safe
//!   fix). Findings with only an unsafe fix (`fix --unsafe-fixes`) have no marker.
//! - `PATH` is the file as given on the command line. A finding or parse error in the Common tab
//!   (`--common FILE`) names the Common file instead; a parse error there ends with
//!   `(in the Common tab, checking PATH)`.
//! - A file that could not be checked gets one line: `error[parse]` for a syntax error, with
//!   its position; `error:` for every other reason (not readable, not UTF-8 or binary, no
//!   normal function), with a position only where the reason has one.
//! - The message is one line (a line break in it is printed as a space); help and notes are
//!   not printed, `--format human` or `json` has them.
//! - Files are in input order, each one's lines in the order found; the last line is the
//!   summary, worded as in `--format human`.

use std::fmt::Write;

use crate::check::{FileError, FileReport};
use crate::diagnostic::Applicability;
use crate::source::SourceFile;

use super::{error_place, files, lines, one_line, span_path, with_summary};

/// The line of a file that could not be checked (`PATH[:LINE:COL]: error[parse] MESSAGE`).
pub fn file_error(r: &FileReport, err: &FileError, common: Option<&SourceFile>) -> String {
    let place = error_place(r, err, common);
    let mut out = place.path.to_string();
    if let Some(start) = place.start {
        let _ = write!(out, ":{}:{}", start.line, start.column);
    }
    let kind = if place.parse {
        "error[parse]"
    } else {
        "error:"
    };
    let _ = writeln!(out, ": {kind} {}", one_line(&place.message));
    out
}

/// Every file of the run that could not be checked, one [`file_error`] line each.
pub fn file_errors(reports: &[FileReport], common: Option<&SourceFile>) -> String {
    files(reports, common)
        .filter_map(|(r, common)| Some(file_error(r, r.error.as_ref()?, common)))
        .collect()
}

/// The whole run, one line per finding and failed file, then the summary line; every line ends
/// with `\n`.
pub fn render(reports: &[FileReport], common: Option<&SourceFile>) -> String {
    with_summary(findings(reports, common), reports)
}

/// [`render`] without the summary line (`--quiet`).
pub fn findings(reports: &[FileReport], common: Option<&SourceFile>) -> String {
    lines(reports, common, file_error, |r, common, d, p| {
        let fix = if d.applicability() == Some(Applicability::Safe) {
            " [*]"
        } else {
            ""
        };
        format!(
            "{}:{}:{}: {}[{}]{fix} {}\n",
            span_path(r, common, &d.span),
            p.line,
            p.column,
            d.severity,
            d.code,
            one_line(&d.message)
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::FileError;
    use crate::diagnostic::{Diagnostic, FileSpan, Fix, Severity};
    use crate::source::Origin;

    fn report(diagnostics: Vec<Diagnostic>) -> FileReport {
        FileReport {
            pass: None,
            common: None,
            path: "dir/a.glsl".into(),
            source: Some(SourceFile::new("dir/a.glsl", "float x;\nµvec3 n;\n")),
            normals: Vec::new(),
            diagnostics,
            error: None,
        }
    }

    #[test]
    fn one_line_per_finding_with_fix_marker_and_summary() {
        let r = report(vec![
            Diagnostic::new("SN201", Severity::Hint, "loop it", FileSpan::user(15..16))
                .with_fix(Fix::replace("SN201", 15..16, "x", Applicability::Safe))
                .with_help("not printed"),
            Diagnostic::new(
                "SN002",
                Severity::Warning,
                "two\nlines",
                FileSpan::user(0..5),
            )
            .with_fix(Fix::replace("SN002", 0..5, "x", Applicability::Unsafe)),
        ]);
        assert_eq!(
            render(&[r], None),
            "dir/a.glsl:2:6: hint[SN201] [*] loop it\n\
             dir/a.glsl:1:1: warning[SN002] two lines\n\
             Found 0 errors, 1 warning, 1 hint in 1 file.\n"
        );
    }

    #[test]
    fn common_spans_name_the_common_file() {
        let common = SourceFile::new("common.glsl", "// x\nfloat e = 0.0;\n");
        let span = FileSpan {
            origin: Origin::Common,
            range: 11..12,
        };
        let r = report(vec![Diagnostic::new(
            "SN203",
            Severity::Error,
            "zero",
            span,
        )]);
        assert_eq!(
            render(&[r], Some(&common)).lines().next(),
            Some("common.glsl:2:7: error[SN203] zero")
        );
    }

    #[test]
    fn file_errors() {
        let mut parse = report(vec![]);
        parse.error = Some(FileError {
            message: "unexpected `}`".into(),
            position: Some((2, 2)),
            span: Some(FileSpan::user(11..12)),
        });
        let mut load = report(vec![]);
        load.source = None;
        load.error = Some(FileError {
            message: "dir/a.glsl: no such file or directory".into(),
            position: None,
            span: None,
        });
        let mut utf8 = report(vec![]);
        utf8.source = None;
        utf8.error = Some(FileError {
            message: "not UTF-8 text".into(),
            position: Some((3, 4)),
            span: None,
        });
        assert_eq!(
            render(&[parse, load, utf8], None),
            "dir/a.glsl:2:2: error[parse] unexpected `}`\n\
             dir/a.glsl: error: no such file or directory\n\
             dir/a.glsl:3:4: error: not UTF-8 text\n\
             Found 0 errors, 0 warnings, 0 hints, 3 files not checked in 3 files.\n"
        );
    }
}
