//! What `check` and `fix` do with one input, and the properties that must hold for any input.
//! Shared by `robustness_properties`, `fuzz_regressions` and the fuzz target
//! (`fuzz/fuzz_targets/check_fix.rs` includes this file by path), so a crash the fuzzer finds
//! replays through exactly these steps.
//!
//! Everything here runs on the calling thread, which must have a large stack: call it inside
//! [`sdf_normals::parse::with_large_stack`].
//!
//! The properties:
//! - bytes that are not shader text (not UTF-8, a NUL) give a positioned load error;
//! - `check` returns a report with normal functions or an error, every span of it lies in its
//!   file on character boundaries, and both printers render it;
//! - `fix`'s output is the input with its edits spliced in and nothing else; when it changed
//!   something, the output parses again and a second `fix` changes nothing (one `fix` of the
//!   output, which fails where it does not parse).
//!
//! A panic anywhere is a failure too.

#![allow(dead_code)]

use std::ops::Range;
use std::path::Path;

use sdf_normals::check::{check_on_this_thread, CheckOptions, FileReport};
use sdf_normals::diagnostic::SourceSet;
use sdf_normals::fix::{check_and_plan, fix_file, FixError, FixOutcome};
use sdf_normals::printer::{human, json};
use sdf_normals::source::SourceFile;

/// In a fuzz input, the line that ends the Common tab: the bytes before it are the Common tab,
/// the bytes after it the Image pass. Without it the whole input is the Image pass.
pub const IMAGE_MARKER: &[u8] = b"\n//@@image\n";

/// The Common tab and the Image pass of a fuzz input.
pub fn split(bytes: &[u8]) -> (Option<&[u8]>, &[u8]) {
    match bytes
        .windows(IMAGE_MARKER.len())
        .position(|w| w == IMAGE_MARKER)
    {
        Some(at) => (Some(&bytes[..at]), &bytes[at + IMAGE_MARKER.len()..]),
        None => (None, bytes),
    }
}

/// How far an input got.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Reached {
    /// It was shader text (UTF-8, no NUL) in both tabs.
    pub loaded: bool,
    /// `check` found normal functions (and no error).
    pub normals: usize,
    /// `fix` rewrote something.
    pub fixed: bool,
}

/// A fuzz input, all the way: split, load, check, fix.
pub fn run_input(bytes: &[u8]) -> Reached {
    let (common, user) = split(bytes);
    let Some(user) = load("fuzz.glsl", user.to_vec()) else {
        return Reached::default();
    };
    let common = match common.map(|c| load("common.glsl", c.to_vec())) {
        Some(None) => return Reached::default(),
        Some(Some(c)) => Some(c),
        None => None,
    };
    let (report, fixed) = check_and_fix(&user, common.as_ref());
    Reached {
        loaded: true,
        normals: if report.error.is_none() {
            report.normals.len()
        } else {
            0
        },
        fixed,
    }
}

/// Loads bytes as `SourceFile::load` does; a refusal must be a positioned, named error.
pub fn load(name: &str, bytes: Vec<u8>) -> Option<SourceFile> {
    match SourceFile::from_bytes(name.to_string(), bytes, Path::new(name)) {
        Ok(f) => Some(f),
        Err(e) => {
            let report = FileReport::from_load_error(name.to_string(), &e);
            let error = report.error.expect("a load error is reported");
            assert!(!error.message.is_empty());
            assert!(error.position.is_some(), "{e}: no position");
            assert!(e.to_string().contains(name), "{e}");
            None
        }
    }
}

/// `check`, then `fix` (with `--unsafe-fixes` too when a fix was held back as unsafe), from
/// one parse as the language server does ([`check_and_plan`]): the parse is what an input costs,
/// and the fuzzer's rate is set by it. `fix` from its own parse ([`fix_file`], what the CLI
/// runs) is what the second round below calls, so both ways in are exercised. Returns the report
/// and whether a fix changed the text.
pub fn check_and_fix(user: &SourceFile, common: Option<&SourceFile>) -> (FileReport, bool) {
    let (report, planned) = check_and_plan(user, common, &CheckOptions::default());
    assert_report(&report, user, common);
    let Some(mut planned) = planned else {
        return (report, false);
    };
    let (changed, held_back) = round_trip(user, common, planned.outcome(&|_| true, false), false);
    let changed_unsafe =
        held_back && round_trip(user, common, planned.outcome(&|_| true, true), true).0;
    (report, changed || changed_unsafe)
}

fn in_file(span: &Range<usize>, file: &SourceFile) -> bool {
    let t = file.text();
    span.start <= span.end
        && span.end <= t.len()
        && t.is_char_boundary(span.start)
        && t.is_char_boundary(span.end)
}

/// `check` as the CLI runs it, rendered both ways.
pub fn check(user: &SourceFile, common: Option<&SourceFile>) -> FileReport {
    let report = check_on_this_thread(user, common, &CheckOptions::default());
    assert_report(&report, user, common);
    report
}

/// The properties of a `check` report: normal functions or an error, every span in its file on
/// character boundaries, and both printers render it.
fn assert_report(report: &FileReport, user: &SourceFile, common: Option<&SourceFile>) {
    assert_eq!(report.path, user.name());
    assert!(
        report.error.is_some() || !report.normals.is_empty(),
        "a report has normal functions or an error"
    );
    let set = SourceSet::new(user, common);
    for d in &report.diagnostics {
        let spans = std::iter::once(&d.span).chain(d.secondary.iter().map(|(s, _)| s));
        for s in spans {
            let file = set.file(s.origin);
            assert!(
                in_file(&s.range, file),
                "{}: span {:?} outside {} ({} bytes)",
                d.code,
                s.range,
                file.name(),
                file.text().len()
            );
        }
        assert!(!human::render(d, &set).is_empty());
    }
    if let Some(span) = report.error.as_ref().and_then(|e| e.span.as_ref()) {
        let file = set.file(span.origin);
        assert!(in_file(&span.range, file), "error span {:?}", span.range);
    }
    json::render(std::slice::from_ref(report), common);
}

/// `fix` and the properties it guarantees for any input. Returns whether it changed the text,
/// and whether it held a fix back as unsafe.
pub fn fix_round_trip(
    user: &SourceFile,
    common: Option<&SourceFile>,
    unsafe_fixes: bool,
) -> (bool, bool) {
    round_trip(
        user,
        common,
        fix_file(user, common, unsafe_fixes),
        unsafe_fixes,
    )
}

/// The properties of one `fix` outcome `out` of `user`: the output is the input with its edits
/// spliced in and nothing else, and, when it changed, a second `fix` (from its own parse, so
/// the output parses) changes nothing.
fn round_trip(
    user: &SourceFile,
    common: Option<&SourceFile>,
    out: Result<FixOutcome, FixError>,
    unsafe_fixes: bool,
) -> (bool, bool) {
    let Ok(out) = out else {
        return (false, false);
    };
    let held_back = out.skipped.iter().any(|s| s.reason.starts_with("unsafe"));
    // The output is the input with the edits spliced in, in order, and nothing else.
    let (text, mut expect, mut at) = (user.text(), String::new(), 0);
    for e in &out.edits {
        assert!(
            at <= e.range.start && e.range.start <= e.range.end,
            "{:?}",
            e.range
        );
        expect.push_str(&text[at..e.range.start]);
        expect.push_str(&e.replacement);
        at = e.range.end;
    }
    expect.push_str(&text[at..]);
    assert_eq!(out.text, expect, "bytes outside the edits changed");
    if !out.changed() {
        return (false, held_back);
    }
    // The second `fix` parses the output (a parse failure is its `Err`, with the position):
    // one parse checks both that the output parses and that it is a fixed point.
    let rewritten = SourceFile::new(user.name(), out.text.clone());
    let second = fix_file(&rewritten, common, unsafe_fixes).unwrap_or_else(|e| {
        panic!(
            "fix output does not parse, or a second fix failed: {e}\n{}",
            out.text
        )
    });
    assert!(
        !second.changed(),
        "second fix changed {:?}\n{}",
        second.edits,
        out.text
    );
    (true, held_back)
}
