//! `verify` on lavapipe for real: a correct rewrite passes with its few 1/255 differences, a
//! wrong one (one flipped tetrahedron vertex) is caught by both the images and the normals,
//! and the failure modes (no device) are one clear line; timeouts are in `verify_limit.rs`.

mod support;

use std::process::{Command, Output};
use std::time::Duration;

use sdf_normals::gpu::Worker;
use sdf_normals::image::compare::Verdict;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::{verify_fix, verify_pair, Shader, VerifyOptions};

fn worker() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(120))
}

fn load(p: &str) -> SourceFile {
    SourceFile::load(std::path::Path::new(p)).unwrap()
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn correct_rewrite_is_within_tolerance_and_its_normals_match() {
    let file = load("fixtures/check/tetrahedron.glsl");
    let report =
        verify_fix(&file, None, false, &VerifyOptions::default(), &worker()).expect("verify runs");
    assert_ne!(report.verdict, Verdict::Different, "{}", report.human());
    assert_eq!(report.frames.len(), 3);
    for f in &report.frames {
        assert!(f.max_channel_diff <= 2, "{}", report.human());
        assert!(
            f.differing_pixels < 2_000,
            "a correct rewrite moves at most a few hundred pixels: {}",
            report.human()
        );
        assert_eq!(f.bad_pixels, [0, 0]);
    }
    let probe = &report.normals[0];
    assert_eq!(probe.verdict, "same", "{}", report.human());
    let stats = probe.stats.as_ref().unwrap();
    assert!(
        stats.compared > 10_000,
        "the camera capture finds the visible surface: {}",
        stats.compared
    );
    assert!(stats.p99_deg < 0.05, "{}", report.human());
    assert!(report.timings.total_ms > 0.0 && report.timings.original.first_frame_ms > 0.0);
}

#[test]
fn one_flipped_vertex_is_caught() {
    let file = load("fixtures/check/tetrahedron.glsl");
    let fixed = sdf_normals::fix::fix_file(&file, None, false).unwrap().text;
    let wrong = support::flipped_vertex(&fixed);
    let out = tempfile::tempdir().unwrap();
    let opts = VerifyOptions {
        out_dir: Some(out.path().to_path_buf()),
        ..VerifyOptions::default()
    };
    let a = Shader { file, common: None };
    let b = Shader {
        file: SourceFile::new("wrong.glsl", wrong),
        common: None,
    };
    let report = verify_pair(&a, &b, None, &opts, &worker()).unwrap();
    assert_eq!(report.verdict, Verdict::Different);
    assert!(
        report
            .frames
            .iter()
            .all(|f| f.verdict == Verdict::Different),
        "{}",
        report.human()
    );
    assert_eq!(report.normals[0].verdict, "different");
    assert!(report.normals[0].stats.as_ref().unwrap().p50_deg > 1.0);
    let images = report.images.unwrap();
    assert_eq!(
        images.len(),
        9,
        "original, rewritten and difference for 3 frames"
    );
    for p in images {
        assert!(std::path::Path::new(&p).exists());
    }
}

#[test]
fn cli_compares_two_files_and_reports_json() {
    let o = run(&[
        "verify",
        "--format",
        "json",
        "--time",
        "0.5",
        "fixtures/check/tetrahedron_loop.glsl",
        "fixtures/check/tetrahedron_loop.glsl",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "identical");
    assert_eq!(v["frames"].as_array().unwrap().len(), 1);
    assert_eq!(v["frames"][0]["frame"], 30);
    assert_eq!(v["frames"][0]["differing_pixels"], 0);
    assert_eq!(v["normals"][0]["verdict"], "same");
    assert_eq!(v["normals"][0]["stats"]["max_deg"], 0.0);
    assert_eq!(v["device_type"], "Cpu");
}

#[test]
fn cli_verify_never_touches_the_file_and_exits_1_when_different() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("scene.glsl");
    std::fs::copy("fixtures/check/two_normals.glsl", &p).unwrap();
    let before = std::fs::read(&p).unwrap();
    let o = run(&["verify", "--size", "160x90", p.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(std::fs::read(&p).unwrap(), before);
    let o = run(&[
        "verify",
        "--size",
        "160x90",
        "fixtures/check/tetrahedron.glsl",
        "fixtures/check/sn001_flipped_vertex.glsl",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("verdict: different"));
}

#[test]
fn nothing_to_verify_when_fix_changes_nothing() {
    let o = run(&["verify", "fixtures/check/tetrahedron_loop.glsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("nothing to verify"));
}

#[test]
fn timeout_is_documented_with_its_default() {
    let o = run(&["verify", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    let at = help
        .find("--timeout <SECS>")
        .expect("--timeout in verify --help");
    assert!(help[at..].contains("[default: 60]"), "{help}");
}

fn git(dir: &std::path::Path, args: &[&str]) {
    let o = Command::new("git")
        .args(["-c", "user.name=t", "-c", "user.email=t@t"])
        .args(args)
        .current_dir(dir)
        .output()
        .expect("git runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_directory_verifies_each_file_and_ends_with_one_summary() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("sub")).unwrap();
    std::fs::copy("fixtures/check/tetrahedron.glsl", d.path().join("a.glsl")).unwrap();
    std::fs::copy(
        "fixtures/check/tetrahedron_loop.glsl",
        d.path().join("sub/loop.glsl"),
    )
    .unwrap();
    std::fs::write(d.path().join("notes.txt"), "not a shader").unwrap();
    let dir = d.path().to_str().unwrap();
    let o = run(&["verify", "--size", "160x90", "--time", "0", dir]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.contains("a.glsl (fixed) against"), "{out}");
    assert!(out.contains("loop.glsl: nothing was compared"), "{out}");
    assert!(
        out.ends_with("verified 2 files: 0 identical, 1 within tolerance, 0 different, 0 unverified, 1 with nothing compared, 0 not verified (errors)\n"),
        "{out}"
    );
    // A file that does not parse: reported, the others still verified, exit 2.
    std::fs::write(d.path().join("sub/broken.glsl"), "void mainImage( {").unwrap();
    let o = run(&[
        "verify", "--size", "160x90", "--time", "0", "--format", "json", dir,
    ]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let files = v["files"].as_array().unwrap();
    let status: Vec<&str> = files
        .iter()
        .map(|f| f["status"].as_str().unwrap())
        .collect();
    assert_eq!(
        status,
        ["within tolerance", "error", "nothing compared"],
        "{v}"
    );
    assert_eq!(files[0]["report"]["verdict"], "within tolerance");
    assert!(files[1]["message"]
        .as_str()
        .unwrap()
        .contains("broken.glsl"));
    assert_eq!(v["summary"]["files"], 3);
    assert_eq!(v["summary"]["errors"], 1);
}

#[test]
fn a_directory_against_a_revision_exits_1_when_a_file_differs() {
    let d = tempfile::tempdir().unwrap();
    for n in ["a.glsl", "b.glsl"] {
        std::fs::copy("fixtures/check/tetrahedron.glsl", d.path().join(n)).unwrap();
    }
    git(d.path(), &["init", "-q"]);
    git(d.path(), &["add", "."]);
    git(d.path(), &["commit", "-qm", "x"]);
    // a.glsl: rewritten in place by fix (verifies); b.glsl: a flipped vertex (different).
    let o = run(&["fix", d.path().join("a.glsl").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    std::fs::copy(
        "fixtures/check/sn001_flipped_vertex.glsl",
        d.path().join("b.glsl"),
    )
    .unwrap();
    let o = run(&[
        "verify",
        "--against",
        "--size",
        "160x90",
        "--time",
        "0",
        d.path().to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("1 within tolerance, 1 different"), "{out}");
}

#[test]
fn no_vulkan_device_is_one_line_and_exit_2() {
    let o = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["verify", "fixtures/check/tetrahedron.glsl"])
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("no Vulkan device") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
}

/// No Chromium for the browser backends: one line that says how to get one, exit 2, for each
/// way of naming it (`--chromium`, `$SDF_NORMALS_CHROMIUM`, `PATH`). The runs with one are in
/// tests/tools/browser.rs.
#[test]
fn a_missing_browser_is_one_line_and_exit_2() {
    let empty = tempfile::tempdir().unwrap();
    for (backend, extra, env) in [
        ("webgl2", vec!["--chromium", "/nonexistent/chromium"], None),
        ("all", vec![], Some("/nonexistent/chromium")),
        ("webgpu", vec![], None),
    ] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_sdf-normals"));
        cmd.args([
            "verify",
            "fixtures/check/tetrahedron.glsl",
            "--backend",
            backend,
        ])
        .args(&extra)
        .env("PATH", empty.path())
        .env_remove("SDF_NORMALS_CHROMIUM");
        if let Some(v) = env {
            cmd.env("SDF_NORMALS_CHROMIUM", v);
        }
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{backend}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{backend}: {err}");
        assert!(
            err.contains("apt-get install chromium")
                && err.contains("--chromium PATH")
                && err.contains("$SDF_NORMALS_CHROMIUM"),
            "{backend}: {err}"
        );
        let named = match (extra.is_empty(), env) {
            (false, _) => "--chromium /nonexistent/chromium",
            (true, Some(_)) => "$SDF_NORMALS_CHROMIUM=/nonexistent/chromium",
            (true, None) => "no Chromium found",
        };
        assert!(err.contains(named), "{backend}: {err}");
    }
}

/// A stand-in for Chromium (a shell script named with `--chromium`), for the two ways a browser
/// run ends without a result; the real browser's runs are in tests/tools/browser.rs.
fn fake_browser(dir: &std::path::Path, body: &str) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join("fake-chromium");
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn verify_with_browser(browser: &std::path::Path, timeout: &str) -> Output {
    let f = "fixtures/check/tetrahedron.glsl";
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args([
            "verify",
            f,
            f,
            "--backend",
            "webgl2",
            "--time",
            "1",
            "--timeout",
            timeout,
        ])
        .arg("--chromium")
        .arg(browser)
        .output()
        .unwrap()
}

#[test]
fn a_browser_that_dies_makes_the_verdict_unverified_with_its_last_words() {
    let dir = tempfile::tempdir().unwrap();
    let browser = fake_browser(dir.path(), "echo 'GPU process exploded' >&2; exit 7");
    let o = verify_with_browser(&browser, "30");
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "{out}");
    assert!(
        out.contains("unverified: webgl2: the browser exited before the page finished")
            && out.contains("GPU process exploded"),
        "{out}"
    );
    assert!(out.contains("verdict: unverified"), "{out}");
}

#[test]
fn a_browser_that_never_answers_is_killed_with_its_children_at_the_timeout() {
    let dir = tempfile::tempdir().unwrap();
    // A child of the browser that would outlive a kill of the browser alone.
    let marker = format!("{}.{}", 300 + std::process::id() % 100, std::process::id());
    let browser = fake_browser(
        dir.path(),
        &format!("sleep {marker} & sleep {marker}; wait"),
    );
    let t = std::time::Instant::now();
    let o = verify_with_browser(&browser, "2");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
    assert_eq!(o.status.code(), Some(3), "{out}");
    assert!(
        out.contains("the browser sent no result within --timeout 2 s (killed)"),
        "{out}"
    );
    let mut left = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let cmdline = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        if String::from_utf8_lossy(&cmdline).contains(&marker) {
            left.push(e.file_name());
        }
    }
    assert!(left.is_empty(), "processes of the browser left: {left:?}");
}

/// `--backend all` runs both browsers in one Chromium; when it hangs, the backend it hung on
/// is `unverified` at the timeout, and the backend after it gets a browser of its own: here a
/// second start of the stand-in, which dies with its own last words, so WebGPU's reason is
/// not WebGL2's.
#[test]
fn a_browser_that_hangs_on_one_backend_gives_the_next_a_fresh_browser() {
    let dir = tempfile::tempdir().unwrap();
    let started = dir.path().join("started");
    let marker = format!("{}.{}", 300 + std::process::id() % 100, std::process::id());
    let browser = fake_browser(
        dir.path(),
        &format!(
            "if [ -e '{s}' ]; then echo 'second start' >&2; exit 7; fi\ntouch '{s}'\nsleep {marker} & sleep {marker}; wait",
            s = started.display()
        ),
    );
    let f = "fixtures/check/tetrahedron.glsl";
    let t = std::time::Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["verify", f, f, "--backend", "all", "--time", "1"])
        .args(["--timeout", "2", "--probe", "off", "--format", "json"])
        .arg("--chromium")
        .arg(&browser)
        .output()
        .unwrap();
    assert!(t.elapsed() < Duration::from_secs(60), "{:?}", t.elapsed());
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "{out}");
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let b = &json["backends"];
    assert_eq!(b[0]["verdict"], "identical", "{out}");
    let why = |i: usize| {
        b[i]["report"]["unverified"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    };
    assert_eq!(b[1]["verdict"], "unverified", "{out}");
    assert!(
        why(1).starts_with("webgl2: the browser sent no result within --timeout 2 s"),
        "{out}"
    );
    assert_eq!(b[2]["verdict"], "unverified", "{out}");
    assert!(
        why(2).starts_with("webgpu: the browser exited before the page finished")
            && why(2).contains("second start"),
        "{out}"
    );
}

#[test]
fn every_check_fixture_and_its_fix_compile() {
    use sdf_normals::harness::{build, HarnessOptions};
    let mut names: Vec<_> = std::fs::read_dir("fixtures/check")
        .unwrap()
        .map(|e| e.unwrap().path())
        // The shaders, not the README that lists them.
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "glsl"))
        // SN902's fixtures lack their Common tab on purpose: they do not compile alone.
        .filter(|p| {
            !p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("sn902")
        })
        .collect();
    names.sort();
    for p in names {
        let file = SourceFile::load(&p).unwrap();
        let fixed = sdf_normals::fix::fix_file(&file, None, true).unwrap();
        for (label, f) in [
            ("original", file.clone()),
            ("fixed", SourceFile::new(file.name(), fixed.text)),
        ] {
            let mut h = build(&f, None, &HarnessOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            if let Err(e) = sdf_normals::emit::compile(&mut h) {
                panic!("{} ({label}) does not compile: {e}", p.display());
            }
        }
    }
}

#[test]
fn sphere_probe_traces_the_scene_and_compares_the_normals() {
    use sdf_normals::verify::{ProbeMode, Sphere};
    let file = load("fixtures/check/adaptive_vec2.glsl");
    let opts = VerifyOptions {
        width: 160,
        height: 90,
        frames: vec![(0.0, 0)],
        probe: ProbeMode::Sphere(Sphere {
            radius: 4.0,
            rays: 8192,
        }),
        ..VerifyOptions::default()
    };
    let report = verify_fix(&file, None, false, &opts, &worker()).unwrap();
    let probe = &report.normals[0];
    assert_eq!(
        (probe.source, probe.verdict),
        (Some("sphere"), "same"),
        "{}",
        report.human()
    );
    assert!(
        probe.stats.as_ref().unwrap().compared > 1000,
        "{}",
        report.human()
    );
}

/// `fixtures/verify/bumpy_rim.glsl` and its default fix, at one frame.
fn bumpy_rim() -> (SourceFile, String, VerifyOptions) {
    let file = load("fixtures/verify/bumpy_rim.glsl");
    let fixed = sdf_normals::fix::fix_file(&file, None, false).unwrap().text;
    assert!(fixed.contains("i<4"), "{fixed}");
    let opts = VerifyOptions {
        frames: vec![(0.0, 0)],
        ..VerifyOptions::default()
    };
    (file, fixed, opts)
}

#[test]
fn silhouette_flips_of_a_correct_rewrite_are_excused_when_the_normals_agree() {
    let (file, fixed, opts) = bumpy_rim();
    let a = Shader { file, common: None };
    let b = Shader {
        file: SourceFile::new("fixed.glsl", fixed),
        common: None,
    };
    let report = verify_pair(&a, &b, None, &opts, &worker()).unwrap();
    let f = &report.frames[0];
    // Without the classification these rim pixels made the verdict `different`.
    assert!(f.bad_pixels[0] + f.bad_pixels[1] > 0, "{}", report.human());
    assert!(
        f.silhouette_flips > 0 && f.shading_bad == 0,
        "{}",
        report.human()
    );
    assert!(f.flips_excused, "{}", report.human());
    assert_eq!(report.normals[0].verdict, "same");
    assert_eq!(
        report.verdict,
        Verdict::WithinTolerance,
        "{}",
        report.human()
    );
    let human = report.human();
    assert!(human.contains("silhouette flip"), "{human}");
    assert!(human.contains("note: up to"), "{human}");
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["frames"][0]["flips_excused"], true);
    assert!(json["frames"][0]["silhouette_flips"].as_u64().unwrap() > 0);
    assert!(json["note"].as_str().unwrap().contains("not the rewrite"));
}

#[test]
fn wrong_rewrites_stay_different_with_flips_in_the_picture() {
    let (file, fixed, opts) = bumpy_rim();
    let a = Shader { file, common: None };
    // A flipped vertex shades the whole ball differently: shading, not flips.
    let vertex = support::flipped_vertex(&fixed);
    // Ten times the epsilon: the fuzzy image metric sees only rim flips, but the normal probe
    // sees the bumps' normals move, so the flips are not excused.
    let epsilon = fixed.replace("map(p+0.0005*e)", "map(p+0.005*e)");
    for wrong in [vertex, epsilon] {
        assert_ne!(wrong, fixed);
        let b = Shader {
            file: SourceFile::new("wrong.glsl", wrong),
            common: None,
        };
        let report = verify_pair(&a, &b, None, &opts, &worker()).unwrap();
        assert_eq!(report.verdict, Verdict::Different, "{}", report.human());
        assert_eq!(report.normals[0].verdict, "different");
        assert!(!report.frames[0].flips_excused, "{}", report.human());
        assert!(report.note.is_none());
    }
}
