//! `measure` on SDFs that real shaders write and probes find awkward: a normal function that
//! passes its own local to an `out` parameter of the SDF, and an SDF that reads a texture.

use std::process::Command;

fn measure(path: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["measure", path, "--format", "json", "--points", "64"])
        .args(["--no-cost", "--no-extremes", "--quiet"])
        .output()
        .unwrap()
}

fn json(path: &str) -> serde_json::Value {
    let out = measure(path);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{path}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every form measured at some epsilon with a sub-degree p99: the probes really ran the SDF.
fn every_form_measured(j: &serde_json::Value) {
    let est = j["estimators"].as_array().unwrap();
    for form in ["forward", "central", "tetrahedron", "tetrahedron_loop"] {
        let best = est
            .iter()
            .filter(|e| e["estimator"] == form)
            .filter_map(|e| e["error_deg"]["p99"].as_f64())
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1.0, "{form}: best p99 {best}");
    }
}

#[test]
fn a_local_passed_to_an_out_parameter_is_declared_by_the_probes() {
    // calcNormal declares `float kk;` and calls `map(p + e, kk)`: the probes call the SDF outside
    // calcNormal, where `kk` did not exist ("Unknown variable: kk").
    let j = json("fixtures/measure/out_local.glsl");
    assert_eq!(j["sdf"], "map(p, kk)");
    assert_eq!(j["points_source"], "camera");
    // The f64 interpreter runs the call too (the variable is a private global there).
    assert!(
        j["reference"].as_str().unwrap().contains("f64"),
        "{}",
        j["reference"]
    );
    assert_eq!(j["current"]["measured"], "as_written");
    every_form_measured(&j);
    // The printed function declares the local its SDF call writes, as the user's does.
    let code = j["recommendation"]["code"].as_str().unwrap();
    assert!(code.contains("    float kk;\n"), "{code}");
}

#[test]
fn the_whole_pass_cost_takes_a_substitute_calling_the_sdf_with_the_local() {
    // Each form in place of calcNormal calls `map(..., kk)` too: the pass must still compile.
    let out = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args([
            "measure",
            "fixtures/measure/out_local.glsl",
            "--format",
            "json",
        ])
        .args([
            "--points",
            "16",
            "--cost-rounds",
            "1",
            "--cost-all",
            "--no-extremes",
            "--quiet",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["cost_as_written"]["basis"], "pass", "{}", j["warnings"]);
    let costs = j["costs"].as_array().unwrap();
    assert_eq!(costs.len(), 6);
    assert!(costs.iter().all(|c| c["basis"] == "pass"));
}

#[test]
fn a_local_value_in_the_sdf_call_is_an_error_at_the_normal_function() {
    // `float id = 1.0; map(p, id)`: the distance may depend on `id`, which a probe cannot know.
    let text = std::fs::read_to_string("fixtures/measure/out_local.glsl")
        .unwrap()
        .replace(
            "float map(vec3 p, out float mat)",
            "float map(vec3 p, float mat)",
        )
        .replace("    mat = ball < floorPlane ? 1.0 : 2.0;\n", "")
        .replace("    float kk;", "    float kk = 1.0;")
        .replace(
            "float h = map(ro + rd*t, m);",
            "float h = map(ro + rd*t, 1.0);",
        );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("in_local.glsl");
    std::fs::write(&path, &text).unwrap();
    let line = 1 + text
        .lines()
        .position(|l| l.starts_with("vec3 calcNormal"))
        .unwrap();
    let out = measure(path.to_str().unwrap());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    // At `vec3 calcNormal(vec3 p)` in the user's file (not past its end, where the probe
    // code goes).
    let at = format!("in_local.glsl:{line}:6: `calcNormal` calls `map` with `kk`");
    assert!(stderr.contains(&at), "{stderr}");
    assert!(!stderr.contains("naga"), "{stderr}");
}

#[test]
fn an_sdf_that_reads_a_texture_measures_against_the_gpu_fit() {
    // map() samples iChannel0 and mainImage samples iChannel1 and takes fwidth: compute probes
    // read the base level and take zero derivatives, and the interpreter, which cannot read
    // textures, gives way to the f32 fit, saying so.
    let j = json("fixtures/measure/texture_sdf.glsl");
    assert_eq!(j["points_source"], "camera");
    assert!(j["points"].as_u64().unwrap() > 16, "{}", j["points"]);
    assert!(
        j["reference"].as_str().unwrap().contains("fit"),
        "{}",
        j["reference"]
    );
    let warnings = j["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("texture reads")),
        "{warnings:?}"
    );
    assert_eq!(j["current"]["measured"], "as_written");
    every_form_measured(&j);
}
