//! The graded result of `verify` on lavapipe for real: a deliberate estimator change
//! (central -> forward) is named and graded, small but not zero; rewriting a function into its
//! own form grades about zero; `fix --estimator --verify` writes the change and reports the
//! grade instead of holding it back.

use std::process::{Command, Output};
use std::time::Duration;

use sdf_normals::analysis::Estimator;
use sdf_normals::fix::{change_estimator, EstimatorRequest};
use sdf_normals::gpu::Worker;
use sdf_normals::image::compare::Verdict;
use sdf_normals::rules::RuleSettings;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::{verify_pair, Shader, VerifyOptions, VerifyReport};

const SCENE: &str = "fixtures/check/central.glsl";

fn worker() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(120))
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(args)
        .output()
        .unwrap()
}

/// `SCENE` against its `getNormal` rewritten to `to` at its own epsilon.
fn graded(to: Estimator) -> VerifyReport {
    let file = SourceFile::load(std::path::Path::new(SCENE)).unwrap();
    let request = EstimatorRequest {
        estimator: to,
        epsilon: None,
        function: None,
    };
    let out = change_estimator(&file, None, &request, &RuleSettings::default()).unwrap();
    assert_eq!(out.changes.len(), 1, "{:?}", out.fix.skipped);
    let a = Shader {
        file: file.clone(),
        common: None,
    };
    let b = Shader {
        file: SourceFile::new("rewritten.glsl", out.fix.text),
        common: None,
    };
    verify_pair(&a, &b, None, &VerifyOptions::default(), &worker()).expect("verify runs")
}

#[test]
fn central_to_forward_is_named_and_graded_small_but_not_zero() {
    let r = graded(Estimator::Forward);
    let g = &r.grade;
    let human = r.human();
    assert_eq!(g.estimator_changes.len(), 1, "{human}");
    let d = &g.estimator_changes[0];
    assert_eq!(
        (
            d.function.as_str(),
            d.original.estimator,
            d.rewritten.estimator
        ),
        ("getNormal", "central", "forward")
    );
    assert_eq!(
        d.original.epsilon, d.rewritten.epsilon,
        "the epsilon is kept"
    );
    // Seen: 3,960 of 172,800 pixels (2.3 %), max 8/255, PSNR 64 dB; normals mean 0.022°,
    // p99 0.75°, max 1.4° at 76,959 points. A first-order estimator moves the normals by a
    // fraction of a degree and the picture by a few levels, no more.
    let i = &g.image;
    assert_eq!(i.pixels, 3 * 320 * 180);
    assert!(i.pixels_changed > 0 && i.changed_share < 0.1, "{human}");
    assert!(
        i.max_channel_diff > 0 && i.max_channel_diff <= 40,
        "{human}"
    );
    assert!(
        i.mean_channel_diff > 0.0 && i.mean_channel_diff < 1.0,
        "{human}"
    );
    let psnr = i.psnr_db.expect("the images differ");
    assert!(psnr > 40.0 && psnr < 120.0, "{human}");
    let n = &g.normals[0];
    assert!(n.points > 10_000, "{human}");
    assert!(n.mean_deg > 1e-4 && n.mean_deg < 0.5, "{human}");
    assert!(n.p99_deg > n.mean_deg && n.p99_deg < 3.0, "{human}");
    assert!(n.max_deg >= n.p99_deg && n.max_deg < 10.0, "{human}");
    // Read as a graded change, not a broken rewrite.
    assert!(
        human.contains("estimator change: `getNormal` central (epsilon 0.0005*t) -> forward (epsilon 0.0005*t)"),
        "{human}"
    );
    assert!(human.contains("PSNR"), "{human}");
    assert!(
        human.contains("(an intended estimator change: see the graded change above)"),
        "{human}"
    );
    assert!(!human.contains(": different;"), "{human}");
}

#[test]
fn rewriting_into_the_same_form_grades_about_zero() {
    let r = graded(Estimator::Central);
    let g = &r.grade;
    let human = r.human();
    assert!(g.estimator_changes.is_empty(), "{human}");
    assert_ne!(r.verdict, Verdict::Different, "{human}");
    assert!(g.image.changed_share < 0.01, "{human}");
    assert!(g.image.psnr_db.is_none_or(|p| p > 60.0), "{human}");
    let n = &g.normals[0];
    assert!(
        n.points > 10_000 && n.mean_deg < 1e-3 && n.p99_deg < 0.01,
        "{human}"
    );
    // Not an estimator change: the plain report, without the grade's lines.
    assert!(!human.contains("estimator change"), "{human}");
}

#[test]
fn fix_estimator_verify_writes_the_change_and_reports_the_grade() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("scene.glsl");
    std::fs::copy(SCENE, &p).unwrap();
    let o = run(&[
        "fix",
        "--estimator",
        "forward",
        "--verify",
        "--format",
        "json",
        p.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = &v["files"][0];
    assert_eq!(f["held_back"], serde_json::Value::Null);
    assert_eq!(f["changed"], true);
    let g = &f["grade"];
    assert_eq!(
        g["estimator_changes"][0]["rewritten"]["estimator"],
        "forward"
    );
    assert!(g["image"]["pixels_changed"].as_u64().unwrap() > 0, "{g}");
    assert!(g["normals"][0]["p99_deg"].as_f64().unwrap() > 0.0, "{g}");
    assert!(std::fs::read_to_string(&p)
        .unwrap()
        .contains("vec3 n = vec3(map(p + vec3(h, 0.0, 0.0))"));

    // `verify ORIGINAL REWRITTEN` shows the same grade in its JSON; the verdict and its exit
    // code keep their meaning (the normals moved past the equivalence limits: different).
    let o = run(&["verify", "--format", "json", SCENE, p.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["grade"]["estimator_changes"][0]["original"]["estimator"],
        "central"
    );
    assert!(v["frames"][0]["psnr_db"].as_f64().is_some(), "{v}");
    let code = if v["verdict"] == "different" { 1 } else { 0 };
    assert_eq!(o.status.code(), Some(code));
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
fn verify_against_after_an_in_place_estimator_change_shows_the_grade() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("scene.glsl");
    std::fs::copy(SCENE, &p).unwrap();
    git(d.path(), &["init", "-q"]);
    git(d.path(), &["add", "."]);
    git(d.path(), &["commit", "-qm", "x"]);
    let o = run(&["fix", "--estimator", "forward", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let o = run(&["verify", "--against", "--time", "0", p.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("estimator change: `getNormal` central (epsilon 0.0005*t) -> forward"),
        "{out}"
    );
    assert!(out.contains("image change: "), "{out}");
    assert!(out.contains("verdict: "), "{out}");
    assert!(
        out.contains("(an intended estimator change: see the graded change above)"),
        "{out}"
    );
}
