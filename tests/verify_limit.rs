//! What `verify` cannot compare it says so: images that differ only where lavapipe's loop
//! limit cut the renders short are `unverified` (exit 3), never `different`; a job that runs
//! past `--timeout` is `unverified` too, with what was compared before, and leaves no worker
//! process behind.

use std::process::Command;
use std::time::Duration;

use sdf_normals::gpu::{
    ComputeJob, ComputeOutput, GpuError, GpuRunner, RenderJob, RenderOutput, Worker, LOOP_LIMIT,
};
use sdf_normals::image::compare::Verdict;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::{verify_fix, VerifyOptions};

fn worker() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(300))
}

fn load(p: &str) -> SourceFile {
    SourceFile::load(std::path::Path::new(p)).unwrap()
}

/// One frame at a small size: the limit is per invocation, so the size does not change it.
fn small() -> VerifyOptions {
    VerifyOptions {
        width: 96,
        height: 54,
        frames: vec![(0.0, 0)],
        ..VerifyOptions::default()
    }
}

#[test]
fn a_scene_cut_short_by_the_loop_limit_is_unverified_not_different() {
    let file = load("fixtures/verify/loop_limit.glsl");
    let report = verify_fix(&file, None, false, &small(), &worker()).expect("verify runs");
    let human = report.human();
    let f = &report.frames[0];
    let loops = f.loops.as_ref().expect("the renders count their loops");
    // Every pixel runs the 70,000-step haze loop, so both renders spend the whole budget.
    assert_eq!(loops.limited_pixels, [96 * 54, 96 * 54], "{human}");
    // The haze loop stops at 65,535; the loop form's own loop still enters its body once
    // after that (a loop always does), which the count sees.
    assert_eq!(
        loops.max_iterations,
        [LOOP_LIMIT, LOOP_LIMIT + 1],
        "{human}"
    );
    // The loop form is cut after one of its four samples: the images differ, and everywhere
    // they do, the renders were cut short.
    assert!(f.bad_pixels[0] + f.bad_pixels[1] > 100, "{human}");
    assert_eq!(f.verdict, Verdict::Unverified, "{human}");
    assert_eq!(report.verdict, Verdict::Unverified, "{human}");
    // The normal probe evaluates the functions themselves, where no loop runs long.
    assert_eq!(report.normals[0].verdict, "same", "{human}");
    let why = report.unverified.as_deref().unwrap();
    assert!(why.contains("lavapipe cut the loops short"), "{why}");
    assert!(why.contains("--adapter NAME"), "{why}");
    assert!(human.contains("verdict: unverified"), "{human}");
    assert!(
        human.contains("cut them short at up to 5184 / 5184 pixels per frame"),
        "{human}"
    );
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["verdict"], "unverified");
    assert_eq!(json["frames"][0]["verdict"], "unverified");
    assert_eq!(json["loops"]["limit"], LOOP_LIMIT);
    assert!(json["unverified"]
        .as_str()
        .unwrap()
        .contains("not comparable"));
}

#[test]
fn a_rewrite_far_from_the_limit_verifies_as_before_and_reports_its_counts() {
    let file = load("fixtures/check/tetrahedron.glsl");
    let report = verify_fix(&file, None, false, &small(), &worker()).unwrap();
    assert_eq!(
        report.verdict,
        Verdict::WithinTolerance,
        "{}",
        report.human()
    );
    assert!(report.unverified.is_none());
    let l = report.loops.as_ref().unwrap();
    assert_eq!(l.limited_pixels, [0, 0]);
    // The march's steps, and the loop form's four more per normal.
    assert!(
        l.max_iterations[0] > 0 && l.max_iterations[0] < 1000,
        "{l:?}"
    );
    assert!(l.max_iterations[1] > l.max_iterations[0], "{l:?}");
    assert!(report
        .human()
        .contains("none reached lavapipe's limit of 65535"));
    let probe = report.normals[0].loops.unwrap();
    assert_eq!(probe.limited_points, [0, 0]);
}

#[test]
fn the_cli_exits_3_for_unverified_and_says_so_in_json() {
    let o = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args([
            "verify",
            "--size",
            "96x54",
            "--time",
            "0",
            "--format",
            "json",
            "fixtures/verify/loop_limit.glsl",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "unverified");
    // Several files: the file's status is `unverified`, counted in the summary, exit 3.
    let d = tempfile::tempdir().unwrap();
    std::fs::copy("fixtures/verify/loop_limit.glsl", d.path().join("a.glsl")).unwrap();
    std::fs::copy("fixtures/check/tetrahedron.glsl", d.path().join("b.glsl")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args([
            "verify", "--size", "96x54", "--time", "0", "--format", "json",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["files"][0]["status"], "unverified");
    assert_eq!(v["files"][1]["status"], "within tolerance");
    assert_eq!(v["summary"]["unverified"], 1);
    assert_eq!(v["summary"]["different"], 0);
}

/// Processes (other than this one) whose environment holds `tag`.
fn processes_tagged(tag: &str) -> Vec<String> {
    let me = std::process::id().to_string();
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let pid = e.file_name().to_string_lossy().into_owned();
        if pid == me || !pid.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        if let Ok(env) = std::fs::read(e.path().join("environ")) {
            if env.split(|&b| b == 0).any(|kv| kv == tag.as_bytes()) {
                out.push(pid);
            }
        }
    }
    out
}

#[test]
fn a_render_past_the_timeout_is_unverified_and_leaves_no_worker_behind() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("slow.glsl");
    // Far more work per pixel than 2 seconds allow on a CPU rasteriser (the loop limit caps
    // the iterations, not the work in each).
    std::fs::write(
        &p,
        "void mainImage(out vec4 c, in vec2 f) {\n    float x = f.x;\n    for (int i = 0; i < 60000; i++) { x = sin(x*1.0001 + iTime) + cos(x*0.9999); x = sqrt(abs(x) + 1.0); }\n    c = vec4(x);\n}\n",
    )
    .unwrap();
    let tag = format!("SDF_NORMALS_TEST_TAG=verify-timeout-{}", std::process::id());
    let (key, value) = tag.split_once('=').unwrap();
    let start = std::time::Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .env(key, value)
        .args(["verify", "--timeout", "2", "--probe", "off"])
        .args([&p, &p])
        .output()
        .unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("verdict: unverified"), "{out}");
    // Which job, the limit, what was compared, and what to do about a heavy shader.
    assert!(
        out.contains("slow.glsl (3 frames) did not finish within --timeout 2 s"),
        "{out}"
    );
    assert!(out.contains("the images were not compared"), "{out}");
    assert!(out.contains("larger --timeout (default 60 s)"), "{out}");
    // The watchdog killed and reaped both workers: nothing with our tag is left.
    assert_eq!(processes_tagged(&tag), Vec::<String>::new());
}

/// A runner whose compute jobs never finish (as if the probe's evaluation hung), and whose
/// renders run on a real worker.
struct ComputeNeverFinishes(Worker);

impl GpuRunner for ComputeNeverFinishes {
    fn render(&self, job: &RenderJob) -> Result<RenderOutput, GpuError> {
        self.0.render(job)
    }

    fn compute(&self, _: &ComputeJob) -> Result<ComputeOutput, GpuError> {
        Err(GpuError::Timeout { seconds: 7.0 })
    }
}

#[test]
fn a_probe_past_the_timeout_keeps_the_compared_images_and_is_unverified() {
    let file = load("fixtures/check/tetrahedron.glsl");
    let report = verify_fix(
        &file,
        None,
        false,
        &small(),
        &ComputeNeverFinishes(worker()),
    )
    .unwrap();
    let human = report.human();
    // The images were compared and agree; the normals could not be.
    assert_eq!(report.frames.len(), 1);
    assert_eq!(
        report.frames[0].verdict,
        Verdict::WithinTolerance,
        "{human}"
    );
    assert_eq!(report.normals[0].verdict, "unverified", "{human}");
    assert_eq!(report.verdict, Verdict::Unverified, "{human}");
    let why = report.unverified.as_deref().unwrap();
    assert!(
        why.contains("at ") && why.contains("did not finish within --timeout 7 s"),
        "{why}"
    );
}
