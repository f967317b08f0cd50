//! `check`'s findings as LSP diagnostics: code, severity, range, related information for the
//! secondary labels, and a link to the rule's `explain` text.

use lsp_types::{
    CodeDescription, Diagnostic, DiagnosticRelatedInformation, DiagnosticSeverity, DiagnosticTag,
    Location, NumberOrString, Position, Range, Url,
};

use super::position::LineIndex;
use crate::check::FileReport;
use crate::config::ConfigError;
use crate::diagnostic::{self as lint, FileSpan, Severity};
use crate::source::{Origin, SourceFile};

/// `source` of every diagnostic the server publishes.
pub const SOURCE: &str = "sdf-normals";

/// The Common tab, when the server was started with one.
pub struct CommonTab<'a> {
    pub uri: Url,
    pub file: &'a SourceFile,
    pub index: &'a LineIndex,
}

/// Where the checked text and its companions are.
pub struct Context<'a> {
    pub uri: &'a Url,
    pub text: &'a str,
    pub index: &'a LineIndex,
    pub common: Option<CommonTab<'a>>,
    /// Per rule code, a URI of its `explain` text (see [`super::explain`]).
    pub explain: &'a dyn Fn(&str) -> Option<Url>,
}

impl Context<'_> {
    /// The location of a span: in this document, or in the Common tab.
    fn location(&self, span: &FileSpan) -> Option<Location> {
        match (span.origin, &self.common) {
            (Origin::Common, Some(c)) => Some(Location::new(
                c.uri.clone(),
                c.index.range(c.file.text(), &span.range),
            )),
            (Origin::Common, None) => None,
            (Origin::User | Origin::Generated, _) => Some(Location::new(
                self.uri.clone(),
                self.index.range(self.text, &span.range),
            )),
        }
    }
}

pub fn severity(s: Severity) -> DiagnosticSeverity {
    match s {
        Severity::Error => DiagnosticSeverity::ERROR,
        Severity::Warning => DiagnosticSeverity::WARNING,
        Severity::Hint => DiagnosticSeverity::HINT,
    }
}

const START: Range = Range {
    start: Position {
        line: 0,
        character: 0,
    },
    end: Position {
        line: 0,
        character: 0,
    },
};

/// One finding; a primary span in the Common tab is shown at the top of the document, with
/// the real place as related information.
pub fn convert(d: &lint::Diagnostic, cx: &Context<'_>) -> Diagnostic {
    let primary = cx.location(&d.span);
    let mut related: Vec<DiagnosticRelatedInformation> = Vec::new();
    let range = match &primary {
        Some(loc) if loc.uri == *cx.uri => loc.range,
        Some(loc) => {
            related.push(DiagnosticRelatedInformation {
                location: loc.clone(),
                message: d.label.clone().unwrap_or_else(|| "here".into()),
            });
            START
        }
        None => START,
    };
    related.extend(d.secondary.iter().filter_map(|(span, label)| {
        cx.location(span)
            .map(|location| DiagnosticRelatedInformation {
                location,
                message: label.clone(),
            })
    }));
    let mut message = d.message.clone();
    if let Some(help) = &d.help {
        message.push_str("\nhelp: ");
        message.push_str(help);
    }
    if let Some(fix) = d.applicability() {
        message.push_str(match fix {
            lint::Applicability::Safe => "\nfix: a quick fix is available",
            lint::Applicability::Unsafe => "\nfix: an unsafe quick fix is available",
        });
    }
    Diagnostic {
        range,
        severity: Some(severity(d.severity)),
        code: Some(NumberOrString::String(d.code.to_string())),
        code_description: (cx.explain)(d.code).map(|href| CodeDescription { href }),
        source: Some(SOURCE.into()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        // SN901 points at a suppression that does nothing: clients grey it out.
        tags: (d.code == "SN901").then(|| vec![DiagnosticTag::UNNECESSARY]),
        data: None,
    }
}

/// Everything a report says: its findings, and why it could not be checked, if it could not.
pub fn from_report(report: &FileReport, cx: &Context<'_>) -> Vec<Diagnostic> {
    let mut out: Vec<Diagnostic> = report.diagnostics.iter().map(|d| convert(d, cx)).collect();
    if let Some(err) = &report.error {
        let d = match &err.span {
            Some(span) => {
                lint::Diagnostic::new("parse", Severity::Error, &err.message, span.clone())
                    .with_label("here")
            }
            None => lint::Diagnostic::new(
                "internal",
                Severity::Error,
                &err.message,
                FileSpan::user(0..0),
            ),
        };
        out.push(convert(&d, cx));
    }
    out
}

/// A configuration that cannot be used, reported at the top of the document with the place in
/// the configuration file as related information.
pub fn from_config_error(e: &ConfigError) -> Diagnostic {
    let related =
        Url::from_file_path(std::path::absolute(&e.path).unwrap_or_else(|_| e.path.clone()))
            .ok()
            .map(|uri| {
                let (line, col) = e.position.unwrap_or((1, 1));
                let at = Position::new(line.saturating_sub(1) as u32, col.saturating_sub(1) as u32);
                vec![DiagnosticRelatedInformation {
                    location: Location::new(uri, Range::new(at, at)),
                    message: e.message.clone(),
                }]
            });
    Diagnostic {
        range: START,
        severity: Some(DiagnosticSeverity::ERROR),
        code: Some(NumberOrString::String("config".into())),
        code_description: None,
        source: Some(SOURCE.into()),
        message: format!("configuration not used: {e}"),
        related_information: related,
        tags: None,
        data: None,
    }
}
