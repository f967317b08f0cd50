//! `--format json`: one document for the whole run, in the stable shape users' scripts read.
//!
//! `{"files":[{"path", "normals":[...], "diagnostics":[{"code", "severity", "message", "line",
//! "column", "end_line", "end_column", "help"}], "error"}], "summary":{...}}`. Fields may be
//! added; none is renamed or changes meaning. A pass of a whole shader (a JSON export's or a
//! shader folder's) adds `"pass": {"name", "index"}`, and `path` is the file holding the pass
//! (the export itself: lines and columns are then within the pass's code).

use serde::Serialize;

use crate::check::{FileReport, NormalSummary};
use crate::diagnostic::{Applicability, Diagnostic, Severity, SourceSet};

#[derive(Serialize)]
struct Document<'a> {
    files: Vec<FileJson<'a>>,
    summary: Summary,
}

#[derive(Serialize)]
struct FileJson<'a> {
    path: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pass: Option<&'a crate::multipass::PassRef>,
    normals: &'a [NormalSummary],
    diagnostics: Vec<DiagnosticJson<'a>>,
    error: Option<String>,
    /// Position of the error, when it has one.
    error_position: Option<Pos>,
}

#[derive(Serialize)]
struct Pos {
    line: usize,
    column: usize,
}

#[derive(Serialize)]
struct DiagnosticJson<'a> {
    code: &'a str,
    severity: Severity,
    message: &'a str,
    line: usize,
    column: usize,
    end_line: usize,
    end_column: usize,
    help: Option<&'a str>,
    note: Option<&'a str>,
    /// `"safe"`, `"unsafe"` or null when `fix` cannot rewrite it.
    fix: Option<Applicability>,
}

#[derive(Serialize, Default)]
struct Summary {
    files: usize,
    errors: usize,
    warnings: usize,
    hints: usize,
    failed_files: usize,
}

/// The whole run as one JSON document (pretty-printed, newline-terminated).
pub fn render(reports: &[FileReport], common: Option<&crate::source::SourceFile>) -> String {
    let mut summary = Summary {
        files: reports.len(),
        ..Summary::default()
    };
    let files = reports
        .iter()
        .map(|r| {
            let common = r.common.as_ref().or(common);
            let diagnostics = match &r.source {
                Some(src) => {
                    let set = SourceSet::new(src, common);
                    r.diagnostics.iter().map(|d| diagnostic(d, &set)).collect()
                }
                None => Vec::new(),
            };
            for d in &r.diagnostics {
                match d.severity {
                    Severity::Error => summary.errors += 1,
                    Severity::Warning => summary.warnings += 1,
                    Severity::Hint => summary.hints += 1,
                }
            }
            if r.error.is_some() {
                summary.failed_files += 1;
            }
            FileJson {
                path: r.pass.as_ref().map_or(&r.path, |p| &p.file),
                pass: r.pass.as_ref(),
                normals: &r.normals,
                diagnostics,
                error: r.error.as_ref().map(|e| match e.position {
                    Some((l, c)) => format!("{l}:{c}: {}", e.message),
                    None => e.message.clone(),
                }),
                error_position: r
                    .error
                    .as_ref()
                    .and_then(|e| e.position)
                    .map(|(line, column)| Pos { line, column }),
            }
        })
        .collect();
    let mut s = serde_json::to_string_pretty(&Document { files, summary }).expect("serialisable");
    s.push('\n');
    s
}

fn diagnostic<'a>(d: &'a Diagnostic, files: &SourceSet<'_>) -> DiagnosticJson<'a> {
    let p = files.position(&d.span);
    DiagnosticJson {
        code: d.code,
        severity: d.severity,
        message: &d.message,
        line: p.line,
        column: p.column,
        end_line: p.end_line,
        end_column: p.end_column,
        help: d.help.as_deref(),
        note: d.note.as_deref(),
        fix: d.applicability(),
    }
}
