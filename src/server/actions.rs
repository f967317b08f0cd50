//! Code actions: each finding's fix as a quick fix, `source.fixAll.sdf-normals`, and
//! suppression comments for a line or the whole file.
//!
//! The fixes come from `fix` itself, planned on the check thread with the same configuration
//! as the findings; an action is only offered for the exact text it was planned on.

use std::collections::HashMap;

use lsp_types::{
    CodeAction, CodeActionKind, Diagnostic, DocumentChanges, OneOf,
    OptionalVersionedTextDocumentIdentifier, Position, Range, TextDocumentEdit, TextEdit, Url,
    WorkspaceEdit,
};

use super::documents::Document;
use super::worker::Fixes;
use crate::check::FileReport;
use crate::diagnostic::Applicability;
use crate::fix::Edit;

/// The kind of the fix-everything action (`editor.codeActionsOnSave` in VS Code).
pub const FIX_ALL: &str = "source.fixAll.sdf-normals";

/// What the actions are computed from: the document and the findings checked on its text.
pub struct Input<'a> {
    pub uri: &'a Url,
    pub doc: &'a Document,
    pub report: &'a FileReport,
    pub fixes: &'a Fixes,
    /// The published diagnostics, parallel to `report.diagnostics`.
    pub published: &'a [Diagnostic],
}

fn overlaps(a: &Range, b: &Range) -> bool {
    a.start <= b.end && b.start <= a.end
}

/// Whether an action of `kind` is wanted when the client asked `only` these kinds
/// (kinds are hierarchical: `source` covers `source.fixAll.sdf-normals`).
pub fn wanted(kind: &CodeActionKind, only: Option<&[CodeActionKind]>) -> bool {
    only.is_none_or(|only| {
        only.iter().any(|o| {
            kind.as_str() == o.as_str() || kind.as_str().starts_with(&format!("{}.", o.as_str()))
        })
    })
}

fn workspace_edit(input: &Input<'_>, edits: Vec<TextEdit>) -> WorkspaceEdit {
    WorkspaceEdit {
        document_changes: Some(DocumentChanges::Edits(vec![TextDocumentEdit {
            // The version lets the client refuse an edit planned on text it no longer has.
            text_document: OptionalVersionedTextDocumentIdentifier {
                uri: input.uri.clone(),
                version: Some(input.doc.version),
            },
            edits: edits.into_iter().map(OneOf::Left).collect(),
        }])),
        ..WorkspaceEdit::default()
    }
}

fn text_edits(doc: &Document, edits: &[&Edit]) -> Vec<TextEdit> {
    edits
        .iter()
        .map(|e| TextEdit {
            range: doc.index.range(&doc.text, &e.range),
            new_text: e.replacement.clone(),
        })
        .collect()
}

/// The normal function a finding at `line` (1-based) is in: the last one defined at or above.
fn function_at(report: &FileReport, line: usize) -> Option<&str> {
    report
        .normals
        .iter()
        .filter(|n| n.line <= line)
        .max_by_key(|n| n.line)
        .map(|n| n.function.as_str())
}

/// Every action for the findings that touch `range`.
pub fn actions(
    input: &Input<'_>,
    range: &Range,
    only: Option<&[CodeActionKind]>,
) -> Vec<CodeAction> {
    // Fixes first, then suppressions: the menu leads with what repairs the code.
    let mut out = Vec::new();
    let mut suppressions = Vec::new();
    let by_code: HashMap<&str, _> = input.fixes.by_code.iter().map(|(c, f)| (*c, f)).collect();
    let normal_names: Vec<&str> = input
        .report
        .normals
        .iter()
        .map(|n| n.function.as_str())
        .collect();
    for (d, lsp) in input.report.diagnostics.iter().zip(input.published) {
        if !overlaps(&lsp.range, range) {
            continue;
        }
        if let (true, Some(outcome)) = (d.fix.is_some(), by_code.get(d.code)) {
            let line = lsp.range.start.line as usize + 1;
            let target = function_at(input.report, line);
            // This function's edits and the file-level ones they need (a `ZERO` macro), not
            // those of the file's other normal functions.
            let edits: Vec<&Edit> = outcome
                .edits
                .iter()
                .filter(|e| e.code == d.code)
                .filter(|e| {
                    Some(e.function.as_str()) == target
                        || !normal_names.contains(&e.function.as_str())
                })
                .collect();
            let kind = CodeActionKind::QUICKFIX;
            if !edits.is_empty() && wanted(&kind, only) {
                let safe = edits.iter().all(|e| e.applicability == Applicability::Safe);
                out.push(CodeAction {
                    title: format!(
                        "Fix {}{}{}",
                        d.code,
                        target.map_or(String::new(), |t| format!(" in `{t}`")),
                        if safe {
                            ""
                        } else {
                            " (unsafe: may change the result)"
                        }
                    ),
                    kind: Some(kind),
                    diagnostics: Some(vec![lsp.clone()]),
                    edit: Some(workspace_edit(input, text_edits(input.doc, &edits))),
                    is_preferred: Some(safe),
                    ..CodeAction::default()
                });
            }
        }
        if crate::rules::find(d.code).is_some() && d.code != "SN901" {
            let kind = CodeActionKind::QUICKFIX;
            if wanted(&kind, only) {
                if let Some(edit) =
                    suppress_line(&input.doc.text, input.doc, lsp.range.start.line, d.code)
                {
                    suppressions.push(CodeAction {
                        title: format!(
                            "Suppress {} on this line (`// sdf-normals: allow({})`)",
                            d.code, d.code
                        ),
                        kind: Some(kind.clone()),
                        diagnostics: Some(vec![lsp.clone()]),
                        edit: Some(workspace_edit(input, vec![edit])),
                        ..CodeAction::default()
                    });
                }
                suppressions.push(CodeAction {
                    title: format!(
                        "Suppress {} in this file (`// sdf-normals: allow-file({})`)",
                        d.code, d.code
                    ),
                    kind: Some(kind),
                    diagnostics: Some(vec![lsp.clone()]),
                    edit: Some(workspace_edit(
                        input,
                        vec![suppress_file(&input.doc.text, input.doc, d.code)],
                    )),
                    ..CodeAction::default()
                });
            }
        }
    }
    let kind = CodeActionKind::new(FIX_ALL);
    let fix_all = if let (Some(all), true) = (&input.fixes.all_safe, wanted(&kind, only)) {
        let edits: Vec<&Edit> = all.edits.iter().collect();
        Some(CodeAction {
            title: format!("Fix all safe sdf-normals findings ({} edits)", edits.len()),
            kind: Some(kind),
            edit: Some(workspace_edit(input, text_edits(input.doc, &edits))),
            ..CodeAction::default()
        })
    } else {
        None
    };
    out.extend(suppressions);
    out.extend(fix_all);
    out
}

const LINE_MARKER: &str = "sdf-normals: allow(";
const FILE_MARKER: &str = "sdf-normals: allow-file(";

/// Adds `code` to the marker's list: `, CODE` before its `)`, on the marker's own line.
fn extend_marker(
    text: &str,
    doc: &Document,
    marker_at: usize,
    marker: &str,
    code: &str,
) -> Option<TextEdit> {
    let after = marker_at + marker.len();
    let line_end = text[after..].find('\n').map_or(text.len(), |i| after + i);
    let close = after + text[after..line_end].find(')')?;
    let at = doc.index.position(text, close);
    Some(TextEdit {
        range: Range::new(at, at),
        new_text: format!(", {code}"),
    })
}

fn line_text<'t>(text: &'t str, doc: &Document, line: usize) -> &'t str {
    let start = doc.index.line_start(line, text);
    let end = doc.index.line_start(line + 1, text);
    &text[start..end]
}

/// A suppression for a finding on 0-based `line`: a comment on the line above (which covers
/// its own line and the next), or the code added to a marker already there.
pub fn suppress_line(text: &str, doc: &Document, line: u32, code: &str) -> Option<TextEdit> {
    let line = line as usize;
    for l in [Some(line), line.checked_sub(1)].into_iter().flatten() {
        let start = doc.index.line_start(l, text);
        if let Some(i) = line_text(text, doc, l).find(LINE_MARKER) {
            return extend_marker(text, doc, start + i, LINE_MARKER, code);
        }
    }
    // A new line inside a continued `#define` would end the macro.
    if line > 0 && line_text(text, doc, line - 1).trim_end().ends_with('\\') {
        return None;
    }
    let this = line_text(text, doc, line);
    let indent: String = this
        .chars()
        .take_while(|c| *c == ' ' || *c == '\t')
        .collect();
    let newline = if this.ends_with("\r\n") { "\r\n" } else { "\n" };
    let at = Position::new(line as u32, 0);
    Some(TextEdit {
        range: Range::new(at, at),
        new_text: format!("{indent}// {LINE_MARKER}{code}){newline}"),
    })
}

/// A file-wide suppression: the code added to an existing `allow-file(...)`, or a new one on
/// the first line.
pub fn suppress_file(text: &str, doc: &Document, code: &str) -> TextEdit {
    if let Some(edit) = text
        .find(FILE_MARKER)
        .and_then(|i| extend_marker(text, doc, i, FILE_MARKER, code))
    {
        return edit;
    }
    let newline = if text.contains("\r\n") { "\r\n" } else { "\n" };
    // After a byte-order mark, which must stay first.
    let at = doc
        .index
        .position(text, if text.starts_with('\u{feff}') { 3 } else { 0 });
    TextEdit {
        range: Range::new(at, at),
        new_text: format!("// {FILE_MARKER}{code}){newline}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::server::position::LineIndex;

    fn doc(text: &str) -> Document {
        Document {
            text: text.into(),
            version: 1,
            generation: 1,
            index: LineIndex::new(text),
        }
    }

    fn apply(text: &str, d: &Document, e: &TextEdit) -> String {
        let start = d.index.offset(text, e.range.start);
        let end = d.index.offset(text, e.range.end);
        format!("{}{}{}", &text[..start], e.new_text, &text[end..])
    }

    #[test]
    fn a_line_suppression_goes_above_with_the_same_indent_or_extends_one_there() {
        let text = "void f() {\r\n    x = 1;\r\n}\r\n";
        let d = doc(text);
        let e = suppress_line(text, &d, 1, "SN103").unwrap();
        assert_eq!(
            apply(text, &d, &e),
            "void f() {\r\n    // sdf-normals: allow(SN103)\r\n    x = 1;\r\n}\r\n"
        );
        let text = "// sdf-normals: allow(SN201)\nvec3 calcNormal() {}\n";
        let d = doc(text);
        let e = suppress_line(text, &d, 1, "SN103").unwrap();
        assert_eq!(
            apply(text, &d, &e),
            "// sdf-normals: allow(SN201, SN103)\nvec3 calcNormal() {}\n"
        );
        // Inside a continued macro a new comment line would cut it: no line action.
        let text = "#define N(p) \\\n  normalize(p)\n";
        assert!(suppress_line(text, &doc(text), 1, "SN302").is_none());
    }

    #[test]
    fn a_file_suppression_goes_first_or_extends_the_existing_one() {
        let text = "#version 300 es\nvoid main() {}\n";
        let d = doc(text);
        let e = suppress_file(text, &d, "SN201");
        assert!(apply(text, &d, &e).starts_with("// sdf-normals: allow-file(SN201)\n#version"));
        let text = "float a;\n// sdf-normals: allow-file(SN101)\n";
        let d = doc(text);
        let e = suppress_file(text, &d, "SN201");
        assert_eq!(
            apply(text, &d, &e),
            "float a;\n// sdf-normals: allow-file(SN101, SN201)\n"
        );
    }

    #[test]
    fn only_filters_by_kind_hierarchy() {
        let fix_all = CodeActionKind::new(FIX_ALL);
        assert!(wanted(&fix_all, None));
        assert!(wanted(&fix_all, Some(&[CodeActionKind::SOURCE])));
        assert!(wanted(&fix_all, Some(&[CodeActionKind::SOURCE_FIX_ALL])));
        assert!(!wanted(&fix_all, Some(&[CodeActionKind::QUICKFIX])));
        assert!(!wanted(
            &CodeActionKind::QUICKFIX,
            Some(&[CodeActionKind::SOURCE])
        ));
    }
}
