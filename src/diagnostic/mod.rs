//! Findings about a shader, in one shape for every producer (rules, the parser, naga) and every
//! printer (human, JSON).

pub mod files;
pub mod fix;

pub use fix::{Edit, Fix};

use std::fmt;
use std::ops::Range;

use serde::Serialize;

use crate::source::{Origin, SourceFile};

/// How much a finding matters; ordered so that `Hint < Warning < Error`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Hint,
    Warning,
    Error,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Hint => "hint",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }

    pub fn parse(s: &str) -> Option<Severity> {
        match s {
            "hint" => Some(Severity::Hint),
            "warning" => Some(Severity::Warning),
            "error" => Some(Severity::Error),
            _ => None,
        }
    }
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Whether applying a suggested fix keeps the program's result (as in rustc and ruff).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Applicability {
    /// Applied by `fix` by default: the result is provably the same.
    Safe,
    /// Applied only with `--unsafe-fixes`: the result may change.
    Unsafe,
}

/// A span in one of the files a diagnostic can point into.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileSpan {
    pub origin: Origin,
    pub range: Range<usize>,
}

impl FileSpan {
    pub fn user(range: Range<usize>) -> FileSpan {
        FileSpan {
            origin: Origin::User,
            range,
        }
    }
}

/// One finding: a stable code, a one-line message, where, and how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Stable rule code (`SN001`) or a tool error class (`parse`, `naga`).
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    pub span: FileSpan,
    /// Short text under the primary underline.
    pub label: Option<String>,
    /// Other places worth showing, each with its own label.
    pub secondary: Vec<(FileSpan, String)>,
    pub help: Option<String>,
    pub note: Option<String>,
    /// Set when `fix` can rewrite the finding away: the edit `fix` proves and applies.
    pub fix: Option<Fix>,
}

impl Diagnostic {
    pub fn new(
        code: &'static str,
        severity: Severity,
        message: impl Into<String>,
        span: FileSpan,
    ) -> Diagnostic {
        Diagnostic {
            code,
            severity,
            message: message.into(),
            span,
            label: None,
            secondary: Vec::new(),
            help: None,
            note: None,
            fix: None,
        }
    }

    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }

    pub fn with_secondary(mut self, span: FileSpan, label: impl Into<String>) -> Self {
        self.secondary.push((span, label.into()));
        self
    }

    pub fn with_fix(mut self, fix: Fix) -> Self {
        self.fix = Some(fix);
        self
    }

    /// Whether the finding's fix keeps the result, if it has one.
    pub fn applicability(&self) -> Option<Applicability> {
        self.fix.as_ref().map(Fix::applicability)
    }
}

/// The files a diagnostic may point into: the user's file and, if given, the Common tab.
#[derive(Debug, Clone, Copy)]
pub struct SourceSet<'a> {
    pub user: &'a SourceFile,
    pub common: Option<&'a SourceFile>,
}

impl<'a> SourceSet<'a> {
    pub fn new(user: &'a SourceFile, common: Option<&'a SourceFile>) -> Self {
        SourceSet { user, common }
    }

    /// The file an origin names; generated text is reported against the user's file.
    pub fn file(&self, origin: Origin) -> &'a SourceFile {
        match origin {
            Origin::Common => self.common.unwrap_or(self.user),
            Origin::User | Origin::Generated => self.user,
        }
    }

    /// 1-based start and end line/column of a span.
    pub fn position(&self, span: &FileSpan) -> Position {
        let file = self.file(span.origin);
        let (line, column) = file.line_col(span.range.start);
        let (end_line, end_column) = file.line_col(span.range.end);
        Position {
            line,
            column,
            end_line,
            end_column,
        }
    }
}

/// Where a span starts and ends, 1-based, columns in characters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Position {
    pub line: usize,
    pub column: usize,
    pub end_line: usize,
    pub end_column: usize,
}
