//! SN201's one policy, read by `check` and `measure` from one threshold: a warning where one
//! inlined copy of the SDF is big enough for the loop form to compile measurably faster, a
//! hint below, and `measure` printing the loop form where it recommends a tetrahedron and
//! saying which side of the threshold the scene is.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

/// (severity, message) of the SN201 finding on `path`.
fn sn201(path: &str) -> (String, String) {
    let out = bin()
        .args(["check", path, "--format", "json"])
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{path}: {e}: {}", String::from_utf8_lossy(&out.stderr)));
    let d = j["files"][0]["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "SN201")
        .unwrap_or_else(|| panic!("{path}: no SN201"))
        .clone();
    (
        d["severity"].as_str().unwrap().to_string(),
        d["message"].as_str().unwrap().to_string(),
    )
}

#[test]
fn a_large_sdf_gets_a_warning_with_its_size_and_a_small_one_the_hint() {
    // complex_city's map() is 472 calls once inlined, fixtures/check/tetrahedron.glsl's 10.
    let threshold = sdf_normals::rules::LOOP_PAYS_FROM_CALLS;
    assert!(10 < threshold && threshold <= 472);
    let (sev, msg) = sn201("fixtures/scenes/complex_city.glsl");
    assert_eq!(sev, "warning", "{msg}");
    assert!(msg.contains("(472 calls once inlined)"), "{msg}");
    assert!(msg.contains("compiles faster"), "{msg}");
    let (sev, msg) = sn201("fixtures/check/tetrahedron.glsl");
    assert_eq!(sev, "hint", "{msg}");
    assert!(!msg.contains("compiles faster"), "{msg}");
}

#[test]
fn a_severity_override_still_wins_over_the_policy() {
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(
        "fixtures/scenes/complex_city.glsl",
        d.path().join("city.glsl"),
    )
    .unwrap();
    std::fs::write(
        d.path().join("sdf-normals.toml"),
        "[severity]\nSN201 = \"error\"\n",
    )
    .unwrap();
    let out = bin()
        .current_dir(d.path())
        .args(["check", "city.glsl", "--format", "json"])
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let d = j["files"][0]["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "SN201")
        .unwrap()
        .clone();
    assert_eq!(d["severity"], "error", "{d}");
}

#[test]
fn measure_prints_the_loop_and_says_which_side_of_the_threshold_the_sdf_is() {
    let out = bin()
        .args([
            "measure",
            "fixtures/check/tetrahedron.glsl",
            "--format",
            "json",
        ])
        .args(["--points", "48", "--no-cost", "--no-extremes", "--quiet"])
        .args(["--max-error", "5"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rec = &j["recommendation"];
    // The 4-call forms all meet 5 deg; the tetrahedron is the most accurate of them here, and
    // is recommended in the loop form whatever the size (SN201 fires on every unrolled one).
    assert_eq!(rec["estimator"], "tetrahedron_loop", "{rec}");
    let t = sdf_normals::rules::LOOP_PAYS_FROM_CALLS;
    let reason = rec["reason"].as_str().unwrap();
    assert!(
        reason.contains(&format!(
            "at 10 calls per inlined copy it is below SN201's {t}"
        )),
        "{reason}"
    );
    assert!(rec["code"].as_str().unwrap().contains("for( int i="));
}
