//! `verify --backend webgl2|webgpu|all` in the real headless Chromium: the three backends agree
//! on a correct rewrite and on a wrong one, in the images and in the normal probe, render the
//! same picture of a textured scene, report a construct one compiler takes and another rejects
//! per backend, end a shader that never terminates and a lost WebGL context with `unverified`,
//! and leave no browser process or profile behind.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use sdf_normals::gpu::Worker;
use sdf_normals::image::compare::{self, Tolerance, Verdict};
use sdf_normals::image::RgbaImage;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::{
    verify_fix, verify_pair, Backend, BrowserFault, ProbeMode, Shader, VerifyOptions,
};

use crate::support::FIXTURES;

fn worker() -> Worker {
    Worker::new(env!("CARGO_BIN_EXE_sdf-normals")).with_timeout(Duration::from_secs(180))
}

fn options(chromium: &Path, backend: Backend) -> VerifyOptions {
    VerifyOptions {
        backend,
        chromium: Some(chromium.to_path_buf()),
        browser_timeout: Duration::from_secs(180),
        ..VerifyOptions::default()
    }
}

fn fixture(rel: &str) -> SourceFile {
    SourceFile::load(&Path::new(FIXTURES).join(rel)).unwrap()
}

fn shader(file: SourceFile) -> Shader {
    Shader { file, common: None }
}

/// Each backend's verdict under `--backend all`, in the report's order.
fn verdicts(report: &sdf_normals::verify::VerifyReport) -> Vec<(&'static str, String)> {
    report
        .backends
        .as_ref()
        .expect("--backend all lists the backends")
        .iter()
        .map(|b| (b.backend, b.verdict.clone()))
        .collect()
}

pub fn a_correct_rewrite_is_the_same_on_every_backend(chromium: &Path) {
    let file = fixture("check/tetrahedron.glsl");
    let report = verify_fix(
        &file,
        None,
        false,
        &options(chromium, Backend::All),
        &worker(),
    )
    .expect("verify runs");
    let human = report.human();
    let v = verdicts(&report);
    assert_eq!(
        v.iter().map(|(b, _)| *b).collect::<Vec<_>>(),
        ["lavapipe", "webgl2", "webgpu"],
        "{human}"
    );
    for (b, verdict) in &v {
        assert!(
            verdict == "within tolerance" || verdict == "identical",
            "{b}: {verdict}\n{human}"
        );
    }
    assert!(
        matches!(
            report.verdict,
            Verdict::WithinTolerance | Verdict::Identical
        ),
        "{human}"
    );
    assert_eq!(report.disagreement, None, "{human}");
    // lavapipe's report is the enclosing one, with its normal probe; the browsers' are nested,
    // every frame compared, and ran the probe too (WebGL2 in fragment shaders, WebGPU the
    // lavapipe probe's shaders as WGSL), at as many points as lavapipe (the same scene
    // captured at the same pixels), within the same limits.
    let lava = &report.normals[0];
    assert_eq!(lava.verdict, "same", "{human}");
    for b in &report.backends.as_ref().unwrap()[1..] {
        let r = b.report.as_ref().expect("a browser's own report");
        assert_eq!(r.frames.len(), 3, "{human}");
        assert!(r.frames.iter().all(|f| f.bad_pixels == [0, 0]), "{human}");
        assert_eq!(r.not_compared, None, "{human}");
        let n = &r.normals[0];
        assert_eq!(
            (n.function.as_str(), n.verdict),
            ("calcNormal", "same"),
            "{human}"
        );
        assert_eq!(n.source, Some("camera"));
        let (s, l) = (n.stats.as_ref().unwrap(), lava.stats.as_ref().unwrap());
        let near = s.points.abs_diff(l.points) * 100 <= l.points;
        assert!(
            s.compared > 10_000 && near,
            "{}: {} vs {} points: {human}",
            b.backend,
            s.points,
            l.points
        );
        assert!(s.max_deg < 1.0 && s.new_nonfinite == 0, "{human}");
        assert!(
            r.adapter.contains("SwiftShader") || r.adapter.contains("swiftshader"),
            "{}",
            r.adapter
        );
    }
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["backend"], "all");
    assert_eq!(json["backends"][1]["report"]["backend"], "webgl2");
    assert_eq!(json["backends"][2]["report"]["backend"], "webgpu");
}

pub fn a_flipped_vertex_is_different_on_every_backend(chromium: &Path) {
    let file = fixture("check/tetrahedron.glsl");
    let fixed = sdf_normals::fix::fix_file(&file, None, false).unwrap().text;
    let wrong = crate::support::flipped_vertex(&fixed);
    let out = tempfile::tempdir().unwrap();
    let opts = VerifyOptions {
        out_dir: Some(out.path().to_path_buf()),
        ..options(chromium, Backend::All)
    };
    let report = verify_pair(
        &shader(file),
        &shader(SourceFile::new("wrong.glsl", wrong)),
        None,
        &opts,
        &worker(),
    )
    .unwrap();
    let human = report.human();
    assert_eq!(report.verdict, Verdict::Different, "{human}");
    for (b, verdict) in verdicts(&report) {
        assert_eq!(verdict, "different", "{b}\n{human}");
    }
    assert_eq!(report.disagreement, None, "all three agree: {human}");
    // The browsers' probes see the wrong vertex in the normals themselves, as lavapipe's does.
    assert_eq!(report.normals[0].verdict, "different", "{human}");
    for b in &report.backends.as_ref().unwrap()[1..] {
        let r = b.report.as_ref().unwrap();
        let n = &r.normals[0];
        assert_eq!(n.verdict, "different", "{}: {human}", b.backend);
        assert!(n.stats.as_ref().unwrap().p50_deg > 1.0, "{human}");
        assert!(
            r.frames
                .iter()
                .all(|f| f.verdict == Verdict::Different && f.shading_bad > 1_000),
            "{human}"
        );
        // The browsers' images go to a folder of their own under --out.
        let images = r.images.as_ref().expect("images written");
        assert_eq!(images.len(), 9);
        assert!(
            images[0].contains(&format!("/{}/", b.backend)),
            "{}",
            images[0]
        );
    }
}

/// The first frame `backend` rendered of `file`, read back from the PNGs `--out` writes.
fn rendered(chromium: &Path, backend: Backend, file: &SourceFile, out: &Path) -> RgbaImage {
    let opts = VerifyOptions {
        out_dir: Some(out.to_path_buf()),
        frames: vec![(1.7, 102)],
        probe: ProbeMode::Off,
        ..options(chromium, backend)
    };
    let s = shader(file.clone());
    let report = verify_pair(&s, &s, None, &opts, &worker()).unwrap();
    assert_eq!(report.verdict, Verdict::Identical, "{}", report.human());
    let path = report.images.as_ref().unwrap()[0].clone();
    assert!(path.ends_with("frame0_original.png"), "{path}");
    RgbaImage::read_png(Path::new(&path)).unwrap()
}

/// Orientation, uniforms, channel textures (2D with mipmaps, a cube map) and the sampler: all
/// three backends draw the same picture. Not pixel for pixel: two drivers pick mip levels from
/// their own derivatives, so a textured scene moves by up to 107/255 in a few texels between
/// lavapipe and SwiftShader (`triplanar_textures`: 22,520 pixels differ, 0 / 3 bad against
/// WebGL2). An upside-down frame, a missing uniform or a wrong texture makes thousands of bad
/// pixels; 0.1 % of the frame is allowed.
pub fn the_backends_render_the_same_picture_of_textured_scenes(chromium: &Path) {
    for rel in [
        "scenes/cubemap_reflect.glsl",
        "scenes/triplanar_textures.glsl",
    ] {
        let file = fixture(rel);
        let out = tempfile::tempdir().unwrap();
        let lava = rendered(chromium, Backend::Lavapipe, &file, &out.path().join("l"));
        for backend in [Backend::WebGl2, Backend::WebGpu] {
            let img = rendered(chromium, backend, &file, &out.path().join(backend.name()));
            let c = compare::compare(&lava, &img, &Tolerance::default()).unwrap();
            let allowed = (lava.width * lava.height / 1000) as usize;
            assert!(
                c.bad_a_vs_b.max(c.bad_b_vs_a) <= allowed,
                "{rel}: lavapipe and {} draw different pictures: {} pixels differ, max {}/255, {} / {} bad (at most {allowed})",
                backend.name(),
                c.differing_pixels,
                c.max_channel_diff,
                c.bad_a_vs_b,
                c.bad_b_vs_a
            );
        }
    }
}

/// `sample` as a name: the harness and naga compile it (WebGPU renders it), WebGL2 rejects it as
/// Shadertoy does, with the browser's log in the pass's line numbers; the run says so per
/// backend, names the disagreement and exits 3 (not verified), not 0.
pub fn a_name_webgl2_reserves_is_reported_per_backend(chromium: &Path) {
    let file = Path::new(FIXTURES).join("errors/reserved_name.glsl");
    let out = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .arg("verify")
        .args([&file, &file])
        .args([
            "--backend",
            "all",
            "--format",
            "json",
            "--time",
            "1.7",
            "--chromium",
        ])
        .arg(chromium)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let b = &json["backends"];
    assert_eq!(b[1]["backend"], "webgl2");
    assert_eq!(b[1]["verdict"], "error");
    let log = b[1]["error"].as_str().unwrap();
    assert!(
        log.contains("reserved_name.glsl:3:") && log.contains("'sample'"),
        "the browser's log, at the pass's line 3: {log}"
    );
    assert_eq!(b[2]["backend"], "webgpu");
    assert_eq!(b[2]["verdict"], "identical", "{stdout}");
    assert_eq!(json["verdict"], "unverified");
    let d = json["disagreement"].as_str().unwrap();
    assert!(
        d.contains("webgl2 error") && d.contains("webgpu identical"),
        "{d}"
    );
}

/// A loop that never ends: the browser is killed at the limit, the verdict is `unverified` with
/// the reason (exit 3), and nothing of the browser is left (no process with its private
/// profile, nothing in the temporary folder: neither the profile nor Chromium's own
/// `org.chromium.Chromium.*` folders, which a killed Chromium does not remove). Run as the CLI in a process of its own: the profiles are
/// named by the verifying process's id, and the other browser tests of this harness run their
/// Chromium in this process at the same time.
pub fn a_shader_that_never_ends_is_unverified_and_leaves_no_browser(chromium: &Path) {
    let text = "void mainImage(out vec4 o, in vec2 u) {\n    float c = 0.0;\n    for (int i = 0; i >= 0; i += int(iTime >= 0.0)) { c += 1e-9; if (iTime < -1.0) break; }\n    o = vec4(c, 0.0, 0.0, 1.0);\n}\n";
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("forever.glsl");
    std::fs::write(&file, text).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let child = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .env("TMPDIR", tmp.path())
        .arg("verify")
        .args([&file, &file])
        .args(["--backend", "webgl2", "--timeout", "15", "--format", "json"])
        .arg("--chromium")
        .arg(chromium)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let out = child.wait_with_output().unwrap();
    assert!(t.elapsed() < Duration::from_secs(40), "{:?}", t.elapsed());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(3), "{stdout}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["verdict"], "unverified", "{stdout}");
    let why = json["unverified"].as_str().unwrap_or_default();
    assert!(
        why.contains("webgl2") && why.contains("--timeout 15 s"),
        "{why}"
    );
    assert!(
        json["frames"].as_array().is_none_or(|f| f.is_empty()),
        "{stdout}"
    );
    let prefix = format!("sdf-normals-chromium-{pid}-");
    let mut left = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let cmdline = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        if String::from_utf8_lossy(&cmdline).contains(&prefix) {
            left.push(e.file_name());
        }
    }
    assert!(left.is_empty(), "browser processes left: {left:?}");
    let left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert!(left.is_empty(), "left in the temporary folder: {left:?}");
}

/// `fixtures/verify/bumpy_rim.glsl` and its fix: the browsers, like lavapipe, see only rim
/// pixels flip between surface and background. Each runs the normal probe itself and excuses
/// its flips on its own evidence (the normals the same), alone as beside the others. Before
/// they ran a probe, they said `different` alone and needed lavapipe's.
pub fn the_browsers_flips_are_excused_on_their_own_normal_probe(chromium: &Path) {
    let file = fixture("verify/bumpy_rim.glsl");
    let fixed = sdf_normals::fix::fix_file(&file, None, false).unwrap().text;
    let a = shader(file);
    let b = shader(SourceFile::new("fixed.glsl", fixed));
    let run = |backend| {
        let opts = VerifyOptions {
            frames: vec![(0.0, 0)],
            ..options(chromium, backend)
        };
        verify_pair(&a, &b, None, &opts, &worker()).unwrap()
    };
    let report = run(Backend::All);
    let human = report.human();
    assert_eq!(report.normals[0].verdict, "same", "{human}");
    assert_eq!(report.verdict, Verdict::WithinTolerance, "{human}");
    assert_eq!(report.disagreement, None, "{human}");
    let nested = report.backends.as_ref().unwrap()[1..]
        .iter()
        .map(|b| (b.backend, b.report.as_deref().unwrap().clone()));
    let alone = [Backend::WebGl2, Backend::WebGpu].map(|b| (b.name(), run(b)));
    for (backend, r) in nested.chain(alone) {
        let human = r.human();
        let f = &r.frames[0];
        assert!(
            f.silhouette_flips > 0 && f.shading_bad == 0 && f.flips_excused,
            "{backend}: {human}"
        );
        assert_eq!(r.normals[0].verdict, "same", "{backend}: {human}");
        assert_eq!(r.verdict, Verdict::WithinTolerance, "{backend}: {human}");
        let note = r.note.as_deref().unwrap();
        assert!(note.contains("while the normals are the same"), "{note}");
    }
}

/// A page whose WebGL context is lost (`WEBGL_lose_context`, after the original's frames,
/// before the rewrite compiles): WebGL2 is `unverified` with the reason, soon, not an error
/// (the rewrite "does not compile", with no log) or a hang; and
/// WebGPU, on the same page in the same browser after it, still gives its verdict.
pub fn a_lost_webgl_context_is_unverified_with_the_reason(chromium: &Path) {
    let file = fixture("check/tetrahedron.glsl");
    let s = shader(file);
    let opts = VerifyOptions {
        frames: vec![(1.7, 102)],
        browser_fault: Some(BrowserFault::LoseContext),
        ..options(chromium, Backend::All)
    };
    let t = std::time::Instant::now();
    let report = verify_pair(&s, &s, None, &opts, &worker()).unwrap();
    let human = report.human();
    assert!(t.elapsed() < Duration::from_secs(60), "{:?}", t.elapsed());
    assert_eq!(
        verdicts(&report),
        [
            ("lavapipe", "identical".to_string()),
            ("webgl2", "unverified".to_string()),
            ("webgpu", "identical".to_string())
        ],
        "{human}"
    );
    let webgl2 = report.backends.as_ref().unwrap()[1]
        .report
        .as_ref()
        .unwrap();
    let why = webgl2.unverified.as_deref().unwrap();
    assert!(
        why.starts_with("webgl2: the WebGL context was lost") && why.contains("not compared"),
        "{why}"
    );
    assert!(
        webgl2.frames.is_empty() && webgl2.normals.is_empty(),
        "{human}"
    );
    assert_eq!(report.verdict, Verdict::Unverified, "{human}");
    assert!(
        report
            .unverified
            .as_deref()
            .unwrap()
            .contains("webgl2: webgl2: the WebGL context was lost"),
        "{human}"
    );
    assert!(
        report
            .disagreement
            .as_deref()
            .unwrap()
            .contains("webgl2 unverified"),
        "{human}"
    );
}
