//! `measure` says when lavapipe's loop limit (65,535 loop iterations per group of invocations,
//! all loops together) cut its camera capture or its cost renders short: the points or the
//! frame times there are not what a GPU would give.

use std::process::Command;

fn measure(scene: &str, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["measure", scene, "--format", "json", "--quiet"])
        .args(["--points", "64", "--cost-rounds", "1"])
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn warnings(j: &serde_json::Value) -> Vec<String> {
    j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_capture_and_cost_renders_cut_short_are_warned_about() {
    let j = measure("fixtures/measure/loop_limit_corner.glsl", &[]);
    let w = warnings(&j);
    let capture = w
        .iter()
        .find(|w| w.contains("camera capture"))
        .unwrap_or_else(|| panic!("{w:?}"));
    // The 16x16 corner, and the groups of invocations that share its budget: a few hundred
    // of the 57,600 pixels.
    assert!(capture.contains("lavapipe cut the loops"), "{capture}");
    assert!(capture.contains("of 57600 pixels"), "{capture}");
    let cost = w
        .iter()
        .find(|w| w.contains("cost renders"))
        .unwrap_or_else(|| panic!("{w:?}"));
    // Every variant runs the corner's loop, the pass as written included.
    assert!(cost.contains("your pass as written at"), "{cost}");
    assert!(cost.contains("tetrahedron_loop at"), "{cost}");
    // The measurement itself stands: the normals are measured away from the corner.
    assert!(j["recommendation"]["estimator"].is_string(), "{j}");
}

#[test]
fn a_scene_far_from_the_limit_gets_no_such_warning() {
    let j = measure("fixtures/check/tetrahedron.glsl", &[]);
    assert!(
        warnings(&j).iter().all(|w| !w.contains("lavapipe cut")),
        "{:?}",
        warnings(&j)
    );
}
