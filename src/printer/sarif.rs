//! `--format sarif`: one [SARIF 2.1.0] log for the whole run, for code-scanning services
//! (GitHub code scanning, GitLab, Azure DevOps) and SARIF viewers.
//!
//! The log has one run:
//!
//! - `tool.driver`: `name` `sdf-normals`, `version` (and `semanticVersion`) of this build, and
//!   `rules`: every rule of `sdf-normals rules`, in code order, with `id` (the code), `name`,
//!   `shortDescription` (the summary), `fullDescription` (the first paragraph of the rule's
//!   "What it does"), `help` (`text` and `markdown`: the `sdf-normals explain` page) and
//!   `defaultConfiguration.level`. There is no `informationUri`: the crate names no home page.
//! - `results`: one per finding, in input order: `ruleId`, `ruleIndex` (into `rules`), `level`
//!   (`error`, `warning`, or `note` for a hint), `message.text`, one `locations` entry (its
//!   `message` is the span's label, when it has one) and `relatedLocations` for the other spans
//!   the human output shows. The first line of `message.text` is the finding's message; the
//!   lines after it are its `help: ...` and `note: ...`, where it has them.
//!   `properties.fix` is `"safe"` (applied by `sdf-normals fix`) or `"unsafe"` (applied with
//!   `--unsafe-fixes`) when a fix exists, and absent otherwise.
//! - `invocations[0]`: `executionSuccessful` is `false` when any file could not be checked;
//!   each such file is an error in `toolExecutionNotifications`, placed where the problem is
//!   when it has a place (a parse error in the Common tab is placed in the Common file). A
//!   parse error's notification has `descriptor.id` `parse`, declared in
//!   `tool.driver.notifications`.
//! - Regions are `startLine`, `startColumn`, `endLine`, `endColumn`: 1-based, the end exclusive
//!   (the character after the span), the same numbers as `--format json`. Columns count Unicode
//!   characters (a UTF-8 BOM is not one), which the run declares with `columnKind`
//!   `unicodeCodePoints` (SARIF's default would be UTF-16 code units).
//! - `artifactLocation.uri` is the path as given: a relative path stays relative, with
//!   `uriBaseId` `%SRCROOT%` (the directory `check` ran in; run it from the repository root
//!   for code scanning), an absolute one becomes a `file://` URI. Characters a URI cannot hold
//!   (spaces, `%`, `#`, `:`, non-ASCII) are percent-encoded. Standard input has no `uri`, only a
//!   `description`.
//!
//! The log holds no timestamp or machine path of its own: the same input gives the same bytes.
//!
//! [SARIF 2.1.0]: https://docs.oasis-open.org/sarif/sarif/v2.1.0/sarif-v2.1.0.html

use serde::Serialize;

use crate::check::FileReport;
use crate::diagnostic::{Applicability, Diagnostic, FileSpan, Severity, SourceSet};
use crate::rules;
use crate::source::SourceFile;

use super::{error_place, span_path};

/// The `$schema` of the log.
pub const SCHEMA: &str = "https://json.schemastore.org/sarif-2.1.0.json";

#[derive(Serialize)]
struct Log {
    #[serde(rename = "$schema")]
    schema: &'static str,
    version: &'static str,
    runs: [Run; 1],
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Run {
    tool: Tool,
    invocations: [Invocation; 1],
    column_kind: &'static str,
    results: Vec<SarifResult>,
}

#[derive(Serialize)]
struct Tool {
    driver: Driver,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Driver {
    name: &'static str,
    version: &'static str,
    semantic_version: &'static str,
    rules: Vec<Descriptor>,
    notifications: Vec<Descriptor>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Descriptor {
    id: &'static str,
    name: &'static str,
    short_description: Text,
    #[serde(skip_serializing_if = "Option::is_none")]
    full_description: Option<Formatted>,
    #[serde(skip_serializing_if = "Option::is_none")]
    help: Option<Formatted>,
    default_configuration: Configuration,
}

#[derive(Serialize)]
struct Configuration {
    level: &'static str,
}

#[derive(Serialize, Debug, PartialEq, Eq)]
struct Text {
    text: String,
}

impl Text {
    fn new(text: impl Into<String>) -> Text {
        Text { text: text.into() }
    }
}

#[derive(Serialize)]
struct Formatted {
    text: String,
    markdown: String,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct SarifResult {
    rule_id: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    rule_index: Option<usize>,
    level: &'static str,
    message: Text,
    locations: Vec<Location>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    related_locations: Vec<Location>,
    #[serde(skip_serializing_if = "Option::is_none")]
    properties: Option<ResultProperties>,
}

#[derive(Serialize)]
struct ResultProperties {
    #[serde(skip_serializing_if = "Option::is_none")]
    fix: Option<Applicability>,
    /// The pass of a whole shader the finding is in: `{"name", "index"}`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pass: Option<crate::multipass::PassRef>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Location {
    physical_location: PhysicalLocation,
    #[serde(skip_serializing_if = "Option::is_none")]
    message: Option<Text>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct PhysicalLocation {
    artifact_location: ArtifactLocation,
    #[serde(skip_serializing_if = "Option::is_none")]
    region: Option<Region>,
}

#[derive(Serialize, Debug, PartialEq, Eq)]
#[serde(rename_all = "camelCase")]
struct ArtifactLocation {
    #[serde(skip_serializing_if = "Option::is_none")]
    uri: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    uri_base_id: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    description: Option<Text>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Region {
    start_line: usize,
    start_column: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    end_line: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    end_column: Option<usize>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Invocation {
    execution_successful: bool,
    tool_execution_notifications: Vec<Notification>,
}

#[derive(Serialize)]
struct Notification {
    level: &'static str,
    message: Text,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    locations: Vec<Location>,
    #[serde(skip_serializing_if = "Option::is_none")]
    descriptor: Option<DescriptorReference>,
}

#[derive(Serialize)]
struct DescriptorReference {
    id: &'static str,
    index: usize,
}

/// The whole run as one SARIF log (pretty-printed JSON, newline-terminated).
pub fn render(reports: &[FileReport], common: Option<&SourceFile>) -> String {
    let mut results = Vec::new();
    let mut notifications = Vec::new();
    for (r, common) in super::files(reports, common) {
        if let Some(err) = &r.error {
            let place = error_place(r, err, common);
            let region = place.start.map(|s| Region {
                start_line: s.line,
                start_column: s.column,
                end_line: place.end.map(|e| e.line),
                end_column: place.end.map(|e| e.column),
            });
            notifications.push(Notification {
                level: "error",
                message: Text::new(place.message),
                locations: vec![Location {
                    physical_location: PhysicalLocation {
                        artifact_location: artifact_location(place.path),
                        region,
                    },
                    message: None,
                }],
                descriptor: place.parse.then_some(DescriptorReference {
                    id: "parse",
                    index: 0,
                }),
            });
        }
        let Some(src) = &r.source else { continue };
        let set = SourceSet::new(src, common);
        for d in &r.diagnostics {
            results.push(result(d, r, common, &set));
        }
    }
    let log = Log {
        schema: SCHEMA,
        version: "2.1.0",
        runs: [Run {
            tool: Tool {
                driver: Driver {
                    name: "sdf-normals",
                    version: env!("CARGO_PKG_VERSION"),
                    semantic_version: env!("CARGO_PKG_VERSION"),
                    rules: rules::ALL.iter().map(|rule| rule_descriptor(*rule)).collect(),
                    notifications: vec![Descriptor {
                        id: "parse",
                        name: "parse-error",
                        short_description: Text::new(
                            "the file is not GLSL that sdf-normals can parse, so it was not checked",
                        ),
                        full_description: None,
                        help: None,
                        default_configuration: Configuration { level: "error" },
                    }],
                },
            },
            invocations: [Invocation {
                execution_successful: notifications.is_empty(),
                tool_execution_notifications: notifications,
            }],
            column_kind: "unicodeCodePoints",
            results,
        }],
    };
    let mut s = serde_json::to_string_pretty(&log).expect("serialisable");
    s.push('\n');
    s
}

/// The SARIF `level` of a severity.
fn level(severity: Severity) -> &'static str {
    match severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Hint => "note",
    }
}

fn rule_descriptor(rule: &dyn rules::Rule) -> Descriptor {
    let explanation = rule.explanation().to_string();
    Descriptor {
        id: rule.code(),
        name: rule.name(),
        short_description: Text::new(rule.summary()),
        full_description: Some(match what_it_does(rule.explanation()) {
            Some(p) => Formatted {
                text: p.clone(),
                markdown: p,
            },
            None => Formatted {
                text: rule.summary().into(),
                markdown: rule.summary().into(),
            },
        }),
        help: Some(Formatted {
            text: explanation.clone(),
            markdown: explanation,
        }),
        default_configuration: Configuration {
            level: level(rule.severity()),
        },
    }
}

/// The first paragraph under `## What it does`, its lines joined with spaces.
fn what_it_does(markdown: &str) -> Option<String> {
    let mut lines = markdown
        .lines()
        .skip_while(|l| l.trim() != "## What it does");
    lines.next()?;
    let paragraph: Vec<&str> = lines
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(str::trim)
        .collect();
    (!paragraph.is_empty()).then(|| paragraph.join(" "))
}

fn result(
    d: &Diagnostic,
    report: &FileReport,
    common: Option<&SourceFile>,
    set: &SourceSet<'_>,
) -> SarifResult {
    let mut message = d.message.clone();
    if let Some(help) = &d.help {
        message.push_str("\nhelp: ");
        message.push_str(help);
    }
    if let Some(note) = &d.note {
        message.push_str("\nnote: ");
        message.push_str(note);
    }
    let location = |span: &FileSpan, label: Option<&str>| Location {
        physical_location: PhysicalLocation {
            artifact_location: artifact_location(pass_path(report, common, span)),
            region: Some({
                let p = set.position(span);
                Region {
                    start_line: p.line,
                    start_column: p.column,
                    end_line: Some(p.end_line),
                    end_column: Some(p.end_column),
                }
            }),
        },
        message: label.map(Text::new),
    };
    SarifResult {
        rule_id: d.code,
        rule_index: rules::ALL.iter().position(|r| r.code() == d.code),
        level: level(d.severity),
        message: Text::new(message),
        locations: vec![location(&d.span, d.label.as_deref())],
        related_locations: d
            .secondary
            .iter()
            .map(|(span, label)| location(span, Some(label)))
            .collect(),
        properties: (d.applicability().is_some() || report.pass.is_some()).then(|| {
            ResultProperties {
                fix: d.applicability(),
                pass: report.pass.clone(),
            }
        }),
    }
}

/// The file a span of `report` is in: for a pass of a JSON export, the export (its Common
/// pass included), not the `shader.json [Buffer A]` the text formats print.
fn pass_path<'a>(
    report: &'a FileReport,
    common: Option<&'a SourceFile>,
    span: &FileSpan,
) -> &'a str {
    match (&report.pass, span.origin) {
        (Some(p), crate::source::Origin::Common) => p
            .common_file
            .as_deref()
            .unwrap_or_else(|| span_path(report, common, span)),
        (Some(p), _) => &p.file,
        (None, _) => span_path(report, common, span),
    }
}

/// The `artifactLocation` of a path as the user gave it.
fn artifact_location(path: &str) -> ArtifactLocation {
    if path == "<stdin>" {
        return ArtifactLocation {
            uri: None,
            uri_base_id: None,
            description: Some(Text::new("standard input")),
        };
    }
    let path = if cfg!(windows) {
        path.replace('\\', "/")
    } else {
        path.to_string()
    };
    let bytes = path.as_bytes();
    let drive =
        bytes.len() >= 3 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' && bytes[2] == b'/';
    let (uri, base) = if drive {
        (
            format!("file:///{}:{}", &path[..1], encode(&path[2..])),
            None,
        )
    } else if let Some(unc) = path.strip_prefix("//").filter(|_| cfg!(windows)) {
        (format!("file://{}", encode(unc)), None)
    } else if path.starts_with('/') {
        (format!("file://{}", encode(&path)), None)
    } else {
        (encode(&path), Some("%SRCROOT%"))
    };
    ArtifactLocation {
        uri: Some(uri),
        uri_base_id: base,
        description: None,
    }
}

/// A path as a URI path: `/` and the characters RFC 3986 allows in a segment kept, except `:`
/// (a relative reference's first segment may not hold one); everything else percent-encoded
/// as UTF-8.
fn encode(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    for &b in path.as_bytes() {
        let keep = b.is_ascii_alphanumeric()
            || matches!(
                b,
                b'/' | b'-'
                    | b'.'
                    | b'_'
                    | b'~'
                    | b'!'
                    | b'$'
                    | b'&'
                    | b'\''
                    | b'('
                    | b')'
                    | b'*'
                    | b'+'
                    | b','
                    | b';'
                    | b'='
                    | b'@'
            );
        if keep {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostic::Fix;

    fn uri(path: &str) -> (Option<String>, Option<&'static str>) {
        let a = artifact_location(path);
        (a.uri, a.uri_base_id)
    }

    #[test]
    fn severities_map_to_levels() {
        assert_eq!(level(Severity::Error), "error");
        assert_eq!(level(Severity::Warning), "warning");
        assert_eq!(level(Severity::Hint), "note");
    }

    #[test]
    fn relative_paths_stay_relative_to_srcroot() {
        assert_eq!(
            uri("fixtures/check/a.glsl"),
            (Some("fixtures/check/a.glsl".into()), Some("%SRCROOT%"))
        );
        assert_eq!(
            uri("./my shaders/100%#1:µ.glsl"),
            (
                Some("./my%20shaders/100%25%231%3A%C2%B5.glsl".into()),
                Some("%SRCROOT%")
            )
        );
        assert_eq!(
            uri("/abs/a b.glsl"),
            (Some("file:///abs/a%20b.glsl".into()), None)
        );
        assert_eq!(
            artifact_location("<stdin>"),
            ArtifactLocation {
                uri: None,
                uri_base_id: None,
                description: Some(Text::new("standard input")),
            }
        );
    }

    #[test]
    fn windows_drive_paths_are_file_uris() {
        if cfg!(windows) {
            assert_eq!(
                uri(r"C:\s\a.glsl"),
                (Some("file:///C:/s/a.glsl".into()), None)
            );
        } else {
            assert_eq!(
                uri("C:/s/a.glsl"),
                (Some("file:///C:/s/a.glsl".into()), None)
            );
        }
    }

    #[test]
    fn full_description_is_the_first_paragraph_of_what_it_does() {
        let md = "## What it does\nLine one\nline two.\n\nMore.\n## Why\nx\n";
        assert_eq!(what_it_does(md).as_deref(), Some("Line one line two."));
        assert_eq!(what_it_does("no heading"), None);
        for rule in rules::ALL {
            assert!(
                what_it_does(rule.explanation()).is_some(),
                "{}",
                rule.code()
            );
        }
    }

    #[test]
    fn results_carry_rule_index_level_related_locations_and_fix() {
        let file = SourceFile::new("a.glsl", "float x;\nvec3 n;\n");
        let d = Diagnostic::new(
            rules::ALL[2].code(),
            Severity::Hint,
            "m",
            FileSpan::user(9..13),
        )
        .with_label("here")
        .with_help("h")
        .with_secondary(FileSpan::user(0..5), "there")
        .with_fix(Fix::replace("SN002", 0..5, "x", Applicability::Unsafe));
        let r = FileReport {
            pass: None,
            common: None,
            path: "a.glsl".into(),
            source: Some(file),
            normals: Vec::new(),
            diagnostics: vec![d],
            error: None,
        };
        let v: serde_json::Value = serde_json::from_str(&render(&[r], None)).unwrap();
        let run = &v["runs"][0];
        let res = &run["results"][0];
        assert_eq!(res["ruleIndex"], 2);
        assert_eq!(res["level"], "note");
        assert_eq!(res["message"]["text"], "m\nhelp: h");
        assert_eq!(res["locations"][0]["message"]["text"], "here");
        let region = &res["locations"][0]["physicalLocation"]["region"];
        assert_eq!(
            (
                &region["startLine"],
                &region["startColumn"],
                &region["endLine"],
                &region["endColumn"]
            ),
            (&2.into(), &1.into(), &2.into(), &5.into())
        );
        assert_eq!(res["relatedLocations"][0]["message"]["text"], "there");
        assert_eq!(res["properties"]["fix"], "unsafe");
        assert_eq!(run["invocations"][0]["executionSuccessful"], true);
        assert_eq!(run["columnKind"], "unicodeCodePoints");
        assert_eq!(
            run["tool"]["driver"]["rules"].as_array().map(Vec::len),
            Some(rules::ALL.len())
        );
    }
}
