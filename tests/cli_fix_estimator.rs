//! `fix --estimator NAME [--epsilon EPS]`: every form `measure` names, written in the user's
//! terms, recognised as that form and clean under `check`; `--diff`, `--format json` and
//! in-place writes as for the other fixes; bad requests are exit 2 with the reason.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const FORMS: [&str; 5] = [
    "forward",
    "reverse_forward",
    "central",
    "tetrahedron",
    "tetrahedron_loop",
];

/// The hint `check` gives on a form itself, whatever the code: central samples six times
/// (SN401), the unrolled tetrahedron inlines the SDF four times (SN201).
fn form_hint(form: &str) -> Option<&'static str> {
    match form {
        "central" => Some("SN401"),
        "tetrahedron" => Some("SN201"),
        _ => None,
    }
}

/// `check --format json` of `text` (written next to a copy of the Common tab, if any):
/// the diagnostics' codes and the normal functions as (name, estimator).
fn check(text: &str, common: Option<&str>) -> (Vec<String>, Vec<(String, String)>) {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("rewritten.glsl");
    std::fs::write(&p, text).unwrap();
    let mut args = vec!["check", "--format", "json", p.to_str().unwrap()];
    if let Some(c) = common {
        args.extend(["--common", c]);
    }
    let o = run(&args);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("check prints JSON");
    let f = &v["files"][0];
    let codes = f["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["code"].as_str().unwrap().to_string())
        .collect();
    let normals = f["normals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| {
            (
                n["function"].as_str().unwrap().to_string(),
                n["estimator"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    (codes, normals)
}

#[test]
fn every_form_is_that_form_and_check_finds_nothing_on_it() {
    // A central normal with an adaptive step, a tetrahedron reading `map(...).x`, a pair of
    // unnormalized gradients (one scaled to unit length), and an epsilon macro of the Common
    // tab. Findings the original already has on what the rewrite keeps (SN103: a fixed
    // epsilon where the caller has the ray distance; SN301: a raw gradient) stay; nothing new.
    let cases: [(&str, Option<&str>, &[&str]); 4] = [
        ("fixtures/check/central.glsl", None, &[]),
        ("fixtures/check/adaptive_vec2.glsl", None, &[]),
        ("fixtures/check/sn502_clean.glsl", None, &["SN103", "SN301"]),
        (
            "fixtures/scenes/common_library.glsl",
            Some("fixtures/scenes/common_library.common.glsl"),
            &["SN103"],
        ),
    ];
    for (fixture, common, kept) in cases {
        for form in FORMS {
            let mut args = vec!["fix", "--estimator", form, "--stdout", fixture];
            if let Some(c) = common {
                args.extend(["--common", c]);
            }
            let o = run(&args);
            assert_eq!(o.status.code(), Some(0), "{fixture} {form}: {}", stderr(&o));
            let text = String::from_utf8(o.stdout).unwrap();
            assert_ne!(
                text,
                std::fs::read_to_string(fixture).unwrap(),
                "{fixture} {form}"
            );
            let (codes, normals) = check(&text, common);
            assert!(!normals.is_empty(), "{fixture} {form}");
            for (function, estimator) in &normals {
                assert_eq!(estimator, form, "{fixture}: `{function}`:\n{text}");
            }
            let unexpected: Vec<&String> = codes
                .iter()
                .filter(|c| !kept.contains(&c.as_str()) && Some(c.as_str()) != form_hint(form))
                .collect();
            assert!(
                unexpected.is_empty(),
                "{fixture} {form}: check reports {unexpected:?} on\n{text}"
            );
        }
    }
}

#[test]
fn the_declaration_sdf_call_and_epsilon_stay_the_users() {
    let o = run(&[
        "fix",
        "--estimator",
        "tetrahedron-loop",
        "--stdout",
        "fixtures/check/central.glsl",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    // The declaration byte for byte, the step over the user's `t`, the file's first ZERO.
    assert!(
        text.contains("vec3 getNormal(vec3 p, float t)\n{\n    float h = 0.0005*t;\n"),
        "{text}"
    );
    assert!(
        text.contains("#define ZERO (min(iFrame,0))\nvec3 getNormal"),
        "{text}"
    );
    // The loop in the one spelling `fix` also writes for SN201.
    assert!(text.contains("for( int i=ZERO; i<4; i++ )"), "{text}");
    // A distance read through an accessor keeps it.
    let o = run(&[
        "fix",
        "--estimator",
        "forward",
        "--stdout",
        "fixtures/check/adaptive_vec2.glsl",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("float h = 0.001*t;"), "{text}");
    assert!(text.contains("float d = map(pos).x;"), "{text}");
    // Line endings and a BOM are the file's.
    let o = run(&[
        "fix",
        "--estimator",
        "tetrahedron_loop",
        "--stdout",
        "fixtures/check/crlf_bom.glsl",
    ]);
    let bytes = o.stdout;
    assert!(bytes.starts_with("\u{feff}".as_bytes()));
    let lf = bytes.iter().filter(|&&b| b == b'\n').count();
    let crlf = bytes.windows(2).filter(|w| w == b"\r\n").count();
    assert!(lf > 10 && lf == crlf, "{lf} newlines, {crlf} CRLF");
    // `--epsilon`, fixed or over a float parameter.
    for (eps, line) in [
        ("2e-3", "const float h = 0.002;"),
        ("3e-4*t", "float h = 0.0003*t;"),
    ] {
        let o = run(&[
            "fix",
            "--estimator",
            "central",
            "--epsilon",
            eps,
            "--stdout",
            "fixtures/check/central.glsl",
        ]);
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.contains(line), "{eps}: {text}");
    }
}

#[test]
fn diff_writes_nothing_and_json_names_the_change() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("scene.glsl");
    std::fs::copy("fixtures/check/central.glsl", &p).unwrap();
    let before = std::fs::read(&p).unwrap();
    let o = run(&[
        "fix",
        "--estimator",
        "forward",
        "--diff",
        p.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "a change would apply: {}",
        stderr(&o)
    );
    let diff = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(
        diff.contains("-    vec2 o = vec2(0.0005*t, 0.0);"),
        "{diff}"
    );
    assert!(diff.contains("+    float h = 0.0005*t;"), "{diff}");
    assert!(stderr(&o).contains("Would rewrite 1 function in 1 file."));
    assert_eq!(std::fs::read(&p).unwrap(), before, "--diff writes nothing");

    let o = run(&[
        "fix",
        "--estimator",
        "forward",
        "--format",
        "json",
        p.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = &v["files"][0];
    assert_eq!(f["changed"], true);
    assert_eq!(f["fixes"][0]["code"], "estimator");
    assert_eq!(f["fixes"][0]["applicability"], "unsafe");
    let c = &f["estimator_changes"][0];
    assert_eq!(
        (
            &c["function"],
            &c["from"],
            &c["to"],
            &c["epsilon"],
            &c["epsilon_kept"]
        ),
        (
            &serde_json::json!("getNormal"),
            &serde_json::json!("central"),
            &serde_json::json!("forward"),
            &serde_json::json!("0.0005*t"),
            &serde_json::json!(true)
        )
    );
    assert_eq!(v["summary"]["written"], true);
    // Written in place: now a forward normal; asking again rewrites it into itself.
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(
        text.contains("vec3 n = vec3(map(p + vec3(h, 0.0, 0.0))"),
        "{text}"
    );
    let o = run(&["fix", "--estimator", "central", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("`getNormal` (forward -> central, epsilon 0.0005*t, kept)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_requests_are_exit_2_with_the_reason() {
    let f = "fixtures/check/central.glsl";
    let o = run(&["fix", "--estimator", "fastest", f]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(
            "unknown estimator `fastest`; one of: forward, reverse_forward, central, tetrahedron, tetrahedron_loop"
        ),
        "{}",
        stderr(&o)
    );
    let o = run(&["fix", "--estimator", "central", "--epsilon=-1", f]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("positive"), "{}", stderr(&o));
    let o = run(&[
        "fix",
        "--estimator",
        "central",
        "--function",
        "calcNormal",
        f,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o)
            .contains("no normal function named `calcNormal` in this file (found: getNormal)"),
        "{}",
        stderr(&o)
    );
    // --epsilon means nothing without --estimator.
    let o = run(&["fix", "--epsilon", "1e-3", f]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_normal_around_a_point_it_computes_is_left_alone_with_why() {
    // `shadeNormal(Hit hit, float dist)` samples around `q = hit.origin + dist * hit.dir`:
    // the new body would sample around a parameter that is not there.
    let f = "fixtures/check/recall_local_position.glsl";
    let original = std::fs::read_to_string(f).unwrap();
    let o = run(&["fix", "--estimator", "tetrahedron", "--stdout", f]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout), original);
    assert!(
        stderr(&o).contains("`shadeNormal` (estimator) left alone: its samples are taken around `q`, a point it computes from its parameters"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn function_picks_one_of_several_normals() {
    let f = "fixtures/check/two_normals.glsl";
    let original = std::fs::read_to_string(f).unwrap();
    let o = run(&[
        "fix",
        "--estimator",
        "central",
        "--function",
        "coarseNormal",
        "--stdout",
        f,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let (_, normals) = check(&text, None);
    assert_eq!(
        normals,
        [
            ("coarseNormal".to_string(), "central".to_string()),
            ("calcNormal".to_string(), "tetrahedron".to_string())
        ]
    );
    // The other function is left byte for byte.
    let tail = |t: &str| t[t.find("vec3 calcNormal").unwrap()..].to_string();
    assert_eq!(tail(&text), tail(&original));
    // Without --function, both.
    let o = run(&["fix", "--estimator", "central", "--stdout", f]);
    let (_, normals) = check(&String::from_utf8(o.stdout).unwrap(), None);
    assert!(normals.iter().all(|(_, e)| e == "central"), "{normals:?}");
}

#[test]
fn measures_recommendation_applies_with_the_arguments_it_prints() {
    // measure -> `recommendation.apply` -> fix: the function becomes what measure named, and
    // check finds nothing new on it but the form's own hint (SN103 on the fixed-epsilon
    // tetrahedron is the original's: its caller has `t`, the function is not passed it).
    for fixture in [
        "fixtures/check/tetrahedron.glsl",
        "fixtures/check/central.glsl",
    ] {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("scene.glsl");
        std::fs::copy(fixture, &p).unwrap();
        let (before, _) = check(&std::fs::read_to_string(fixture).unwrap(), None);
        let o = run(&[
            "measure",
            p.to_str().unwrap(),
            "--format",
            "json",
            "--points",
            "64",
            "--no-cost",
            "--no-extremes",
            "--quiet",
        ]);
        let m: serde_json::Value = serde_json::from_slice(&o.stdout).expect("measure prints JSON");
        let rec = &m["recommendation"];
        let apply = rec["apply"]
            .as_str()
            .expect("fix can write the recommendation");
        let args: Vec<String> = apply
            .split_whitespace()
            .skip(1)
            .map(|a| a.trim_matches('\'').to_string())
            .collect();
        assert_eq!(args[..2], ["fix", "--estimator"], "{apply}");
        let mut argv: Vec<&str> = args.iter().map(String::as_str).collect();
        argv.push(p.to_str().unwrap());
        let o = run(&argv);
        assert_eq!(o.status.code(), Some(0), "{apply}: {}", stderr(&o));
        let text = std::fs::read_to_string(&p).unwrap();
        let (codes, normals) = check(&text, None);
        let form = rec["estimator"].as_str().unwrap();
        assert_eq!(normals[0].1, form, "{fixture}: {apply}:\n{text}");
        let new: Vec<&String> = codes
            .iter()
            .filter(|c| !before.contains(c) && Some(c.as_str()) != form_hint(form))
            .collect();
        assert!(
            new.is_empty(),
            "{fixture}: {apply}: check reports {new:?} on\n{text}"
        );
    }
}
