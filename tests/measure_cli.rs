//! `sdf-normals measure` from the command line: the JSON contract, plots, and one-line errors.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

fn num(v: &serde_json::Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

fn stats(v: &serde_json::Value, what: &str) {
    for k in ["mean", "p99", "max"] {
        let x = &v[k];
        assert!(x.is_number() || x.is_null(), "{what}.{k}: {x}");
    }
}

#[test]
fn json_has_the_stable_shape_and_plots_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args([
            "measure",
            "fixtures/check/forward.glsl",
            "--format",
            "json",
            "--points",
            "sphere,32",
        ])
        // Every form costed, so that every row has its cost fields (by default only the forms
        // whose cost can change the recommendation are; `not_costed_forms_say_why` below).
        .args(["--cost-rounds", "1", "--cost-all", "--quiet", "--plot"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(0), "{stderr}");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["scene"], "fixtures/check/forward.glsl");
    assert!(j["points"].as_u64().unwrap() > 0);
    assert_eq!(j["points_source"], "sphere");
    assert!(j["reference"].as_str().unwrap().contains("f64"));
    let forms = [
        "forward",
        "reverse_forward",
        "central",
        "tetrahedron",
        "tetrahedron_loop",
        "central_edge",
    ];
    let est = j["estimators"].as_array().unwrap();
    for f in forms {
        assert!(est.iter().any(|e| e["estimator"] == f), "{f} missing");
    }
    let mut adaptive = 0;
    for e in est {
        assert!(forms.contains(&e["estimator"].as_str().unwrap()));
        match &e["epsilon"] {
            serde_json::Value::String(s) => {
                assert_eq!(s, "adaptive");
                assert!(num(&e["adaptive_k"], "adaptive_k") > 0.0);
                adaptive += 1;
            }
            v => {
                assert!(num(v, "epsilon") > 0.0);
                assert!(e["adaptive_k"].is_null());
            }
        }
        assert!(e["samples"].as_u64().unwrap() >= 4);
        stats(&e["error_deg"], "error_deg");
        assert!(e["nan"].is_u64());
        assert!(e["spirv_words"].as_u64().unwrap() > 100);
        assert!(num(&e["pipeline_ms"], "pipeline_ms") >= 0.0);
        assert!(num(&e["frame_ms"], "frame_ms") > 0.0);
    }
    assert!(adaptive >= 6 * 4);
    // Costs are of the whole pass: each form in place of calcNormal, beside the pass as written.
    let written = &j["cost_as_written"];
    assert_eq!(written["basis"], "pass");
    let words = |c: &serde_json::Value| c["spirv_words"].as_u64().unwrap();
    let costs = j["costs"].as_array().unwrap();
    assert_eq!(costs.len(), forms.len());
    assert_eq!(j["not_costed"], serde_json::json!([]), "--cost-all");
    for c in costs {
        assert_eq!(c["basis"], "pass");
        for k in [
            "pipeline_vs_current",
            "first_frame_vs_current",
            "frame_vs_current",
        ] {
            assert!(num(&c[k], k) > 0.0, "{k}: {c}");
        }
        assert!(num(&c["first_frame_ms"], "first_frame_ms") > 0.0);
    }
    let cost = |f: &str| costs.iter().find(|c| c["estimator"] == f).unwrap();
    // The scene's own form, substituted, is the pass as written give or take its spelling
    // (the file stores the components one by one: 3.4 % more words, the same in every build);
    // a six-call form is a bigger pass than a four-call one, and the whole pass is far bigger
    // than a normal alone would be.
    let own = words(cost("forward")) as f64 / words(written) as f64;
    assert!(
        (0.95..1.0).contains(&own),
        "forward {own}x the pass as written"
    );
    assert!(words(cost("central")) > words(cost("forward")));
    assert!(words(written) > 1000, "{}", words(written));
    let ext = j["extremes"].as_array().unwrap();
    assert!(!ext.is_empty());
    for x in ext {
        num(&x["distance"], "distance");
        assert!(forms.contains(&x["estimator"].as_str().unwrap()));
        num(&x["epsilon"], "epsilon");
        stats(&x["error_deg"], "extremes error_deg");
        assert!(x["nan"].is_u64());
    }
    for d in [1.0, 100.0, 1e4] {
        assert!(ext
            .iter()
            .any(|x| x["case"] == "distance" && x["distance"] == d));
    }
    let rec = &j["recommendation"];
    assert!(forms.contains(&rec["estimator"].as_str().unwrap()));
    assert!(rec["epsilon"].is_number() || rec["epsilon"] == "adaptive");
    num(&rec["error_deg"], "recommendation.error_deg");
    assert!(!rec["reason"].as_str().unwrap().is_empty());

    for name in ["error_vs_epsilon", "error_vs_cost"] {
        let svg = std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("forward"),
            "{name}.svg"
        );
        let png = sdf_normals::image::RgbaImage::read_png(&dir.path().join(format!("{name}.png")))
            .unwrap();
        assert_eq!((png.width, png.height), (900, 600));
    }
}

fn fails_with(args: &[&str], env: &[(&str, &str)], needle: &str) {
    let out = bin().args(args).envs(env.iter().copied()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "not one line: {stderr}");
    assert!(stderr.contains(needle), "{stderr}");
}

#[test]
fn errors_are_one_line_with_positions() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let nomap = write(
        "nomap.glsl",
        "void mainImage(out vec4 c, in vec2 u) { c = vec4(u.x); }\n",
    );
    fails_with(
        &["measure", &nomap],
        &[],
        "no normal function found and no SDF",
    );
    let prose = write("prose.glsl", "Dear reader,\nthis is { not GLSL.\n");
    fails_with(&["measure", &prose], &[], "prose.glsl:2:1: invalid token");
    let unknown = write(
        "unknown.glsl",
        "float map(vec3 p) { return length(p) - r0; }\n",
    );
    fails_with(
        &["measure", &unknown],
        &[],
        "unknown.glsl:1:40: naga cannot compile",
    );
    fails_with(&["measure", "no/such/file.glsl"], &[], "no/such/file.glsl");
}

#[test]
fn no_vulkan_device_exits_2_with_one_line() {
    fails_with(
        &["measure", "fixtures/measure/sphere.glsl", "--points", "4"],
        &[("VK_ICD_FILENAMES", "/nonexistent/icd.json")],
        "no Vulkan device found",
    );
}

#[test]
fn camera_points_are_where_the_render_shades_with_its_own_t() {
    // adaptive_vec2.glsl: calcNormal(pos, t) with an epsilon of 0.001*t, called by the march.
    let run = |points: &str| {
        let out = bin()
            .args([
                "measure",
                "fixtures/check/adaptive_vec2.glsl",
                "--format",
                "json",
            ])
            .args(["--points", points, "--no-cost", "--no-extremes", "--quiet"])
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let camera = run("64");
    assert_eq!(camera["points_source"], "camera");
    assert!(
        camera["points"].as_u64().unwrap() > 32,
        "{}",
        camera["points"]
    );
    let sphere = run("sphere,64");
    assert_eq!(sphere["points_source"], "sphere");
    // The camera's t is the scene's own ray distance, not the probe sphere's (radius 6).
    let (tc, ts) = (
        num(&camera["ray_distance"], "t"),
        num(&sphere["ray_distance"], "t"),
    );
    assert!(
        tc > 0.0 && (tc - ts).abs() > 0.1,
        "camera t {tc}, sphere t {ts}"
    );
    let adaptive = camera["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["epsilon"] == "adaptive")
        .count();
    assert!(
        adaptive >= 6 * 4,
        "adaptive candidates measured at the camera's t"
    );
}
