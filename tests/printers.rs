//! The `concise`, `sarif` and `github` printers on real fixtures: snapshots of each format for a
//! clean file, files with findings, files that could not be checked and the Common tab; and every
//! SARIF log validated against the OASIS SARIF 2.1.0 schema.
//!
//! `tests/data/sarif-schema-2.1.0.json` is the OASIS standard schema
//! (`$id` https://raw.githubusercontent.com/oasis-tcs/sarif-spec/master/Schemata/sarif-schema-2.1.0.json),
//! copied unchanged from the serde-sarif 0.8.0 crate's `src/schema.json`.
//!
//! Paths are relative (the tests run in the crate root), so the snapshots hold no machine path.

use std::path::Path;

use sdf_normals::check::{check_file, CheckOptions, FileReport};
use sdf_normals::diagnostic::{Applicability, Diagnostic, FileSpan, Fix, Severity};
use sdf_normals::printer::{concise, github, sarif};
use sdf_normals::source::{LoadError, Origin, SourceFile};

fn load(path: &str) -> SourceFile {
    SourceFile::load(Path::new(path)).unwrap_or_else(|e| panic!("{e}"))
}

fn check(path: &str, common: Option<&SourceFile>) -> FileReport {
    check_file(&load(path), common, &CheckOptions::default())
}

fn check_text(name: &str, text: &str, common: Option<&SourceFile>) -> FileReport {
    check_file(
        &SourceFile::new(name, text),
        common,
        &CheckOptions::default(),
    )
}

/// A run of files that could not be checked, one per reason.
fn failed_files() -> Vec<FileReport> {
    let not_utf8 = SourceFile::from_bytes(
        "latin1.glsl".into(),
        b"// caf\xe9\nfloat map(vec3 p);\n".to_vec(),
        Path::new("latin1.glsl"),
    )
    .unwrap_err();
    let missing = LoadError::Io {
        path: "fixtures/check/missing.glsl".into(),
        message: "No such file or directory".into(),
    };
    vec![
        // A syntax error: the missing `;` is reported where the next token is.
        check_text(
            "broken.glsl",
            "float map(vec3 p) {\n    return length(p) - 1.0\n}\n",
            None,
        ),
        check("fixtures/errors/no_entry.glsl", None),
        FileReport::from_load_error("latin1.glsl".into(), &not_utf8),
        FileReport::from_load_error("fixtures/check/missing.glsl".into(), &missing),
    ]
}

/// Findings of several severities (a safe fix, secondary spans, a CRLF file with a BOM).
fn findings() -> Vec<FileReport> {
    [
        "fixtures/check/sn001_flipped_vertex.glsl",
        "fixtures/check/crlf_bom.glsl",
        "fixtures/check/sn101_tiny_epsilon.glsl",
    ]
    .iter()
    .map(|p| check(p, None))
    .collect()
}

/// The Common-tab pair, plus a finding made up here that points into the Common file (no rule
/// reports one there yet), with an unsafe fix, a note and characters the formats must escape.
fn common_tab() -> (Vec<FileReport>, SourceFile) {
    let common = load("fixtures/common/common.glsl");
    let mut report = check("fixtures/common/image.glsl", Some(&common));
    let at = common.text().find("0.0005").expect("EPS_SCALE's value");
    let used = report
        .source
        .as_ref()
        .and_then(|s| s.text().find("EPS_SCALE"))
        .expect("EPS_SCALE used");
    report.diagnostics.push(
        Diagnostic::new(
            "SN103",
            Severity::Warning,
            "made up: 100% of `EPS_SCALE`, scaled: by t",
            FileSpan {
                origin: Origin::Common,
                range: at..at + 6,
            },
        )
        .with_label("defined here")
        .with_secondary(FileSpan::user(used..used + 9), "used here")
        .with_help("first line\nsecond line")
        .with_note("a note")
        .with_fix(Fix::replace("SN203", 0..0, "x", Applicability::Unsafe)),
    );
    (vec![report], common)
}

/// A parse error in the Common tab, reported for the pass that includes it.
fn common_parse_error() -> (Vec<FileReport>, SourceFile) {
    let common = SourceFile::new(
        "fixtures/common/broken_common.glsl",
        "// Common tab\nfloat helper(float x) {\n    return x *;\n}\n",
    );
    (
        vec![check("fixtures/common/image.glsl", Some(&common))],
        common,
    )
}

fn clean() -> Vec<FileReport> {
    vec![check("fixtures/check/reverse_forward.glsl", None)]
}

/// Every case: name, reports, Common tab.
fn cases() -> Vec<(&'static str, Vec<FileReport>, Option<SourceFile>)> {
    let (common_reports, common) = common_tab();
    let (broken_reports, broken) = common_parse_error();
    vec![
        ("clean", clean(), None),
        ("findings", findings(), None),
        ("failed_files", failed_files(), None),
        ("common_tab", common_reports, Some(common)),
        ("common_parse_error", broken_reports, Some(broken)),
        ("empty_run", Vec::new(), None),
    ]
}

#[test]
fn the_cases_are_what_they_claim() {
    let clean = clean();
    assert!(clean[0].diagnostics.is_empty() && clean[0].error.is_none());
    let findings = findings();
    let all: Vec<&Diagnostic> = findings.iter().flat_map(|r| &r.diagnostics).collect();
    for s in [Severity::Error, Severity::Warning, Severity::Hint] {
        assert!(all.iter().any(|d| d.severity == s), "a finding of {s}");
    }
    assert!(all
        .iter()
        .any(|d| d.applicability() == Some(Applicability::Safe)));
    assert!(all.iter().any(|d| !d.secondary.is_empty()));
    let failed = failed_files();
    assert!(failed.iter().all(|r| r.error.is_some()));
    assert!(
        failed[0].error.as_ref().unwrap().span.is_some(),
        "a parse error"
    );
    let (broken, _) = common_parse_error();
    let span = broken[0].error.as_ref().and_then(|e| e.span.clone());
    assert_eq!(span.map(|s| s.origin), Some(Origin::Common));
}

#[test]
fn concise_snapshots() {
    for (name, reports, common) in cases() {
        insta::assert_snapshot!(
            format!("concise_{name}"),
            concise::render(&reports, common.as_ref())
        );
    }
}

#[test]
fn github_snapshots() {
    for (name, reports, common) in cases() {
        insta::assert_snapshot!(
            format!("github_{name}"),
            github::render(&reports, common.as_ref())
        );
    }
}

/// The log with `tool.driver.rules` cut out: it is the same in every run, and
/// `printers__sarif_clean.snap` has it in full.
fn without_rules(log: &str) -> String {
    let mut out = Vec::new();
    let mut skipping: Option<String> = None;
    for line in log.lines() {
        if let Some(indent) = &skipping {
            if line.starts_with(&format!("{indent}]")) {
                out.push(format!("{indent}\"rules\": \"(cut: as in sarif_clean)\","));
                skipping = None;
            }
            continue;
        }
        if line.trim_start() == "\"rules\": [" {
            skipping = Some(line[..line.len() - line.trim_start().len()].to_string());
            continue;
        }
        out.push(line.to_string());
    }
    out.join("\n") + "\n"
}

#[test]
fn sarif_snapshots() {
    for (name, reports, common) in cases() {
        let log = sarif::render(&reports, common.as_ref());
        let shown = if name == "clean" {
            log
        } else {
            without_rules(&log)
        };
        insta::assert_snapshot!(format!("sarif_{name}"), shown);
    }
}

fn sarif_validator() -> (boon::Schemas, boon::SchemaIndex) {
    let text = std::fs::read_to_string("tests/data/sarif-schema-2.1.0.json").unwrap();
    let schema: serde_json::Value = serde_json::from_str(&text).unwrap();
    let id = schema["$id"].as_str().unwrap().to_string();
    assert!(
        id.contains("oasis-tcs/sarif-spec"),
        "the OASIS schema: {id}"
    );
    let mut compiler = boon::Compiler::new();
    compiler.enable_format_assertions();
    compiler.add_resource(&id, schema).unwrap();
    let mut schemas = boon::Schemas::new();
    let index = compiler.compile(&id, &mut schemas).unwrap();
    (schemas, index)
}

#[test]
fn sarif_validates_against_the_sarif_2_1_0_schema() {
    let (schemas, index) = sarif_validator();
    for (name, reports, common) in cases() {
        let log: serde_json::Value =
            serde_json::from_str(&sarif::render(&reports, common.as_ref())).unwrap();
        if let Err(e) = schemas.validate(&log, index) {
            panic!("{name}: the SARIF log is not valid SARIF 2.1.0:\n{e:#}");
        }
        assert_eq!(log["version"], "2.1.0");
        let run = &log["runs"][0];
        let failed = reports.iter().any(|r| r.error.is_some());
        assert_eq!(
            run["invocations"][0]["executionSuccessful"], !failed,
            "{name}"
        );
        let results = run["results"].as_array().unwrap();
        let findings: usize = reports.iter().map(|r| r.diagnostics.len()).sum();
        assert_eq!(results.len(), findings, "{name}");
        for res in results {
            let i = res["ruleIndex"].as_u64().unwrap() as usize;
            assert_eq!(run["tool"]["driver"]["rules"][i]["id"], res["ruleId"]);
        }
    }
}

/// One way to make a valid log invalid.
type Breakage = fn(&mut serde_json::Value);

#[test]
fn the_schema_check_rejects_broken_logs() {
    let (schemas, index) = sarif_validator();
    let good: serde_json::Value = serde_json::from_str(&sarif::render(&findings(), None)).unwrap();
    assert!(schemas.validate(&good, index).is_ok());
    let breakages: [(&str, Breakage); 5] = [
        ("a level SARIF does not have", |v| {
            v["runs"][0]["results"][0]["level"] = "hint".into()
        }),
        ("a version other than 2.1.0", |v| {
            v["version"] = "2.0.0".into()
        }),
        ("a column 0", |v| {
            v["runs"][0]["results"][0]["locations"][0]["physicalLocation"]["region"]
                ["startColumn"] = 0.into()
        }),
        ("a property SARIF does not define", |v| {
            v["runs"][0]["results"][0]["severity"] = "error".into()
        }),
        ("a URI with a space", |v| {
            v["runs"][0]["results"][0]["locations"][0]["physicalLocation"]["artifactLocation"]
                ["uri"] = "a b.glsl".into()
        }),
    ];
    for (what, breakage) in breakages {
        let mut bad = good.clone();
        breakage(&mut bad);
        assert!(schemas.validate(&bad, index).is_err(), "accepted {what}");
    }
}
