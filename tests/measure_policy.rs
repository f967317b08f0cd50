//! One policy for `check`, `fix` and `measure`: the code `measure` recommends, put in place of
//! the user's normal function, passes `check` with no finding (no SN201 for an unrolled
//! tetrahedron, no SN103 for a fixed epsilon where the ray distance is passed, no SN302 where
//! the callers normalize), and it declares the function as the user did; where the caller has
//! the ray distance but does not pass it, the recommendation takes it, with the caller edits.
//! Pasted in, it compiles (`emit`).

mod measure_support;

use std::process::Command;

use measure_support::definition;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
}

fn json(args: &[&str], stdin: Option<&str>) -> serde_json::Value {
    use std::io::Write;
    let mut cmd = bin();
    cmd.args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    let mut input = child.stdin.take().unwrap();
    input.write_all(stdin.unwrap_or("").as_bytes()).unwrap();
    drop(input);
    let out = child.wait_with_output().unwrap();
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{args:?}: {e}\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// `text` with the recommendation of `m` (a measure JSON report) in place of the function
/// `name` defined on `line`, and its caller edits made.
fn paste(text: &str, m: &serde_json::Value, name: &str, line: usize) -> String {
    // The caller edits first: their lines are the original's, and every call follows the
    // definition (GLSL declares before use), whose range therefore does not move.
    let mut lines: Vec<String> = text.split_inclusive('\n').map(String::from).collect();
    for e in m["recommendation"]["caller_edits"].as_array().unwrap() {
        let l = e["line"].as_u64().unwrap() as usize - 1;
        let (before, after) = (e["before"].as_str().unwrap(), e["after"].as_str().unwrap());
        assert!(lines[l].contains(before), "line {}: {before}", l + 1);
        lines[l] = lines[l].replacen(before, after, 1);
    }
    let text: String = lines.concat();
    let code = m["recommendation"]["code"].as_str().unwrap();
    let range = definition(&text, name, line);
    format!("{}{code}{}", &text[..range.start], &text[range.end..])
}

fn emit_compiles(name: &str, text: &str) {
    let dir = std::env::temp_dir().join(format!("sn-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(std::path::Path::new(name).file_name().unwrap());
    std::fs::write(&path, text).unwrap();
    let out = bin()
        .arg("emit")
        .arg(&path)
        .args(["-o", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{name}: the pasted recommendation does not compile: {}\n{text}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn recommended_code_in_place_of_the_users_function_passes_check() {
    for (fixture, bound) in [
        // Issue 27's scene: an unrolled tetrahedron at 5e-4 called where the caller has `t`;
        // measure advised keeping it, check hinted SN201 and SN103.
        ("fixtures/measure/sphere_tetra.glsl", "0.5"),
        // A bound only central meets: SN401 hints at every central difference, and the
        // printed code carries the allow its explanation advises, with the measurement.
        ("fixtures/measure/sphere_tetra.glsl", "0.003"),
        ("fixtures/check/tetrahedron.glsl", "0.5"),
        ("fixtures/check/adaptive_vec2.glsl", "0.5"),
        ("fixtures/check/forward.glsl", "0.5"),
        ("fixtures/check/central.glsl", "0.5"),
    ] {
        let text = std::fs::read_to_string(fixture).unwrap();
        let before = json(&["check", "--format", "json", "--no-config", fixture], None);
        let normal = &before["files"][0]["normals"][0];
        let name = normal["function"].as_str().unwrap();
        let line = normal["line"].as_u64().unwrap() as usize;

        let m = json(
            &[
                "measure",
                fixture,
                "--format",
                "json",
                "--points",
                "64",
                "--no-cost",
                "--no-extremes",
                "--quiet",
                "--max-error",
                bound,
            ],
            None,
        );
        let code = m["recommendation"]["code"].as_str().unwrap();
        if bound == "0.003" {
            assert_eq!(m["recommendation"]["estimator"], "central", "{m:#}");
        }
        assert!(
            code.contains(&format!("vec3 {name}(")),
            "{fixture}: the recommendation keeps the name `{name}`:\n{code}"
        );
        let pasted = paste(&text, &m, name, line);
        let after = json(
            &[
                "check",
                "--format",
                "json",
                "--no-config",
                "--stdin-filename",
                fixture,
                "-",
            ],
            Some(&pasted),
        );
        let file = &after["files"][0];
        assert!(
            file["error"].is_null(),
            "{fixture}: {}\n{pasted}",
            file["error"]
        );
        // No exception: where the caller has `t` and the function is not passed it (SN103),
        // the recommendation takes it and lists the calls to change.
        let findings = file["diagnostics"].as_array().unwrap();
        assert!(
            findings.is_empty(),
            "{fixture}: measure recommended\n{code}\nand check reports {findings:#?}"
        );
        assert_eq!(
            file["normals"][0]["estimator"], m["recommendation"]["estimator"],
            "{fixture}: check classifies the pasted code as measure named it"
        );
        emit_compiles(fixture, &pasted);
    }
}

/// Issue 27: on the unit sphere with the unrolled tetrahedron at 5e-4, measure recommended
/// keeping exactly that, because the loop had no row at 5e-4 when the tie was broken. The
/// loop row now exists, and what is recommended is never the unrolled form.
#[test]
fn the_users_epsilon_is_measured_in_the_loop_form_too() {
    let m = json(
        &[
            "measure",
            "fixtures/measure/sphere_tetra.glsl",
            "--format",
            "json",
            "--points",
            "64",
            "--no-cost",
            "--no-extremes",
            "--quiet",
        ],
        None,
    );
    let rows = m["estimators"].as_array().unwrap();
    let at = |form: &str| {
        rows.iter().find(|r| {
            r["estimator"] == form
                && r["epsilon"]
                    .as_f64()
                    .is_some_and(|e| (e - 5e-4).abs() < 1e-9)
        })
    };
    let unrolled = at("tetrahedron").expect("the user's row");
    let looped = at("tetrahedron_loop").expect("the loop at the user's epsilon");
    assert_eq!(unrolled["current"], true);
    assert_eq!(looped["current"], false);
    assert_ne!(m["recommendation"]["estimator"], "tetrahedron", "{m:#}");
    // The function takes no `t`; its caller has one: k*t is measured at the scene's t and,
    // where recommended, comes with the caller edit.
    if m["recommendation"]["epsilon"] == "adaptive" {
        let edits = m["recommendation"]["caller_edits"].as_array().unwrap();
        assert_eq!(edits.len(), 1, "{m:#}");
        assert_eq!(edits[0]["after"], "calcNormal(pos, t)");
    }
}

/// A normal around a point it computes from a struct (`vec3 p = r.o + t*r.d`) cannot take a
/// body written around a parameter: the recommendation names the form and says why, with no
/// code to paste and no `fix` command, whatever the function is called. It was once told
/// apart by its name alone, so one called `calcNormal`, the name a new function gets, was
/// printed a body that replaced it and broke its callers.
#[test]
fn a_normal_around_a_point_it_computes_gets_no_body_whatever_its_name() {
    let scene = |name: &str| {
        format!(
            "float map(vec3 p) {{ return length(p) - 1.0; }}\n\
             struct Ray {{ vec3 o; vec3 d; }};\n\
             vec3 {name}(Ray r, float t) {{\n\
             \x20   float e = 0.001; vec3 p = r.o + t*r.d;\n\
             \x20   return normalize(vec3(map(vec3(p.x+e,p.y,p.z)) - map(vec3(p.x-e,p.y,p.z)),\n\
             \x20       map(vec3(p.x,p.y+e,p.z)) - map(vec3(p.x,p.y-e,p.z)),\n\
             \x20       map(vec3(p.x,p.y,p.z+e)) - map(vec3(p.x,p.y,p.z-e))));\n\
             }}\n\
             void mainImage(out vec4 c, in vec2 u) {{\n\
             \x20   vec2 uv = (u - 0.5*iResolution.xy) / iResolution.y;\n\
             \x20   vec3 ro = vec3(0, 0, 3), rd = normalize(vec3(uv, -1.5));\n\
             \x20   float t = 0.0;\n\
             \x20   for (int i = 0; i < 64; i++) {{ float h = map(ro + rd*t); if (h < 1e-4) break; t += h; }}\n\
             \x20   c = vec4({name}(Ray(ro, rd), t)*0.5 + 0.5, 1.0);\n\
             }}\n"
        )
    };
    let dir = tempfile::tempdir().unwrap();
    for name in ["calcNormal", "getNrm"] {
        let file = dir.path().join(format!("{name}.glsl"));
        std::fs::write(&file, scene(name)).unwrap();
        let m = json(
            &[
                "measure",
                "--no-cost",
                "--format",
                "json",
                file.to_str().unwrap(),
            ],
            None,
        );
        let r = &m["recommendation"];
        assert_eq!(r["code"], "", "{name}: {r}");
        assert!(r["apply"].is_null(), "{name}: {r}");
        let reason = r["reason"].as_str().unwrap();
        assert!(
            reason.contains(&format!("your {name} computes the point it samples around")),
            "{name}: {reason}"
        );
    }
}
