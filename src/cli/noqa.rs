//! `check --add-noqa`: a `// sdf-normals: allow(CODE)` comment at the end of the line of every
//! current finding, the way `ruff --add-noqa` adopts a linter in an existing repository: the
//! next run is clean and only new findings are reported.
//!
//! The comments go at the end of the finding's own line, so no line moves and every other
//! comment keeps the lines it applies to. A line that already has an `allow(...)` gets the code
//! added to its list. A line that continues a macro (ends with `\`) cannot take a `//` comment
//! and is left alone with a note. The result is checked again before it is written: it must
//! report exactly the findings that were left alone, or the file is not changed.

use std::collections::BTreeMap;

use super::paths::{Input, PathError, Target};
use super::{EXIT_ERROR, EXIT_OK};
use sdf_normals::check::{self, CheckOptions, FileReport};
use sdf_normals::diagnostic::Diagnostic;
use sdf_normals::rules::RuleSettings;
use sdf_normals::source::{Origin, SourceFile};

const MARKER: &str = "sdf-normals: allow(";

/// The comments to add to one file.
#[derive(Debug, PartialEq)]
pub struct Plan {
    /// The text with the comments added.
    pub text: String,
    /// Codes added, counted once per line.
    pub added: usize,
    /// Findings left alone (an unused suppression's SN901, a finding in the Common tab or on a
    /// macro continuation line), which the new text still reports.
    pub left: usize,
    /// Why findings were left alone: (line, reason).
    pub notes: Vec<(usize, String)>,
}

/// Plans the comments for `diagnostics`, the findings `check` reported for `file`.
pub fn plan(file: &SourceFile, diagnostics: &[Diagnostic]) -> Plan {
    let mut by_line: BTreeMap<usize, Vec<&'static str>> = BTreeMap::new();
    let mut left = 0;
    let mut notes = Vec::new();
    for d in diagnostics {
        // SN901's fix is deleting the stale comment, not silencing it.
        if d.code == "SN901" || d.span.origin != Origin::User {
            left += 1;
            continue;
        }
        let (line, _) = file.line_col(d.span.range.start);
        by_line.entry(line).or_default().push(d.code);
    }
    let mut text = String::with_capacity(file.text().len() + 64 * by_line.len());
    let mut added = 0;
    // Codes given to the previous line: its comment already covers this line (a comment
    // applies to its own line and the next), and a second one would be unused.
    let mut previous: (usize, Vec<&'static str>) = (0, Vec::new());
    for (i, raw) in file.text().split_inclusive('\n').enumerate() {
        let number = i + 1;
        let Some(codes) = by_line.get_mut(&number) else {
            text.push_str(raw);
            continue;
        };
        if previous.0 + 1 == number {
            codes.retain(|c| !previous.1.contains(c));
        }
        let count = codes.len();
        codes.sort_unstable();
        codes.dedup();
        let body_len = raw.trim_end_matches(['\n', '\r']).len();
        let (body, eol) = raw.split_at(body_len);
        if body.trim_end().ends_with('\\') {
            left += count;
            notes.push((
                number,
                "the line continues a macro, where a `//` comment would end it".into(),
            ));
            text.push_str(raw);
            continue;
        }
        if codes.is_empty() {
            text.push_str(raw);
            continue;
        }
        let list = codes.join(", ");
        match existing_list_end(body) {
            Some(close) => {
                text.push_str(&body[..close]);
                text.push_str(", ");
                text.push_str(&list);
                text.push_str(&body[close..]);
            }
            None => {
                let kept = body.trim_end();
                text.push_str(kept);
                text.push_str("  // ");
                text.push_str(MARKER);
                text.push_str(&list);
                text.push(')');
                text.push_str(&body[kept.len()..]);
            }
        }
        text.push_str(eol);
        added += codes.len();
        previous = (number, codes.clone());
    }
    Plan {
        text,
        added,
        left,
        notes,
    }
}

/// Where the `)` of an `allow(...)` list already on the line is, when it is in a comment.
fn existing_list_end(body: &str) -> Option<usize> {
    let at = body.find(MARKER)?;
    let comment = [body.find("//"), body.find("/*")]
        .into_iter()
        .flatten()
        .min()?;
    if comment > at {
        return None;
    }
    let start = at + MARKER.len();
    body[start..].find(')').map(|close| start + close)
}

/// `check --add-noqa`: adds the comments to every file; exit 0, or 2 when a file could not be
/// read, parsed or written. `rules_for` gives a target's rule settings as `check` would run
/// them (`check` passes its own, so this module needs nothing from it and `check` alone
/// depends on `noqa`); `quiet` drops the notes and the summary.
pub fn run(
    targets: &[Target],
    path_errors: &[PathError],
    rules_for: impl Fn(&Target) -> RuleSettings,
    quiet: bool,
) -> i32 {
    let mut status = EXIT_OK;
    for e in path_errors {
        eprintln!("error: {}", e.describe());
        status = EXIT_ERROR;
    }
    let (mut added, mut files) = (0, 0);
    for target in targets {
        // `check` refuses standard input with --add-noqa before it gets here.
        let Input::File { path, .. } = &target.input else {
            continue;
        };
        let pass = target.pass.as_deref();
        let file = match super::multipass::load(path, pass) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("error: {e}");
                status = EXIT_ERROR;
                continue;
            }
        };
        let common = target.common.as_deref();
        let opts = CheckOptions {
            rules: rules_for(target),
            allow_no_normals: true,
        };
        let report = check::check_file(&file, common, &opts);
        if let Some(message) = error_of(&report) {
            eprintln!("error: {message} (file not changed)");
            status = EXIT_ERROR;
            continue;
        }
        let plan = plan(&file, &report.diagnostics);
        if !quiet {
            for (line, why) in &plan.notes {
                eprintln!("note: {}:{line}: left alone: {why}", file.name());
            }
        }
        if plan.added == 0 {
            continue;
        }
        // The proof: the new text parses and reports only what was left alone.
        let after = check::check_file(
            &SourceFile::new(file.name(), plan.text.as_str()),
            common,
            &opts,
        );
        if after.error.is_some() || after.diagnostics.len() != plan.left {
            eprintln!(
                "error: {}: the comments would not silence the findings as planned \
                 ({} left, {} expected); file not changed (please report it with the file)",
                file.name(),
                after.diagnostics.len(),
                plan.left
            );
            status = EXIT_ERROR;
            continue;
        }
        if let Err(e) = super::multipass::write(path, pass, file.text(), &plan.text) {
            eprintln!(
                "error: {}: could not write: {e} (file not changed)",
                file.name()
            );
            status = EXIT_ERROR;
            continue;
        }
        added += plan.added;
        files += 1;
    }
    if !quiet {
        eprintln!(
            "Added {added} allow comment{} to {files} file{}.",
            if added == 1 { "" } else { "s" },
            if files == 1 { "" } else { "s" }
        );
    }
    status
}

fn error_of(report: &FileReport) -> Option<String> {
    let err = report.error.as_ref()?;
    Some(match err.position {
        Some((l, c)) => format!("{}:{l}:{c}: {}", report.path, err.message),
        None if err.message.starts_with(&report.path) => err.message.clone(),
        None => format!("{}: {}", report.path, err.message),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sdf_normals::diagnostic::{FileSpan, Severity};

    fn at(file: &SourceFile, code: &'static str, needle: &str) -> Diagnostic {
        let start = file.text().find(needle).unwrap();
        Diagnostic::new(
            code,
            Severity::Hint,
            "m",
            FileSpan::user(start..start + needle.len()),
        )
    }

    #[test]
    fn appends_merges_and_keeps_line_ends() {
        let f = SourceFile::new(
            "a.glsl",
            "float a = 1.0;  \r\nfloat b; // sdf-normals: allow(SN101)\r\n#define M(x) x \\\n  + 1.0\n",
        );
        let d = [
            at(&f, "SN103", "float a"),
            at(&f, "SN201", "1.0;"),
            at(&f, "SN102", "float b"),
            at(&f, "SN004", "#define"),
        ];
        let p = plan(&f, &d);
        assert_eq!(
            p.text,
            "float a = 1.0;  // sdf-normals: allow(SN103, SN201)  \r\n\
             float b; // sdf-normals: allow(SN101, SN102)\r\n\
             #define M(x) x \\\n  + 1.0\n"
        );
        assert_eq!((p.added, p.left), (3, 1));
        assert_eq!(p.notes.len(), 1);
        assert_eq!(p.notes[0].0, 3);
    }

    #[test]
    fn a_code_on_the_line_before_covers_the_next() {
        let f = SourceFile::new("a.glsl", "x1;\nx2;\nx3;\nx4;\n");
        let d = [
            at(&f, "SN103", "x1"),
            at(&f, "SN103", "x2"),
            at(&f, "SN201", "x2"),
            at(&f, "SN103", "x4"),
        ];
        let p = plan(&f, &d);
        assert_eq!(
            p.text,
            "x1;  // sdf-normals: allow(SN103)\nx2;  // sdf-normals: allow(SN201)\nx3;\n\
             x4;  // sdf-normals: allow(SN103)\n"
        );
        assert_eq!(p.added, 3);
    }
}
