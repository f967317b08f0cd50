//! The playground page (`sdf-normals playground`) in the real headless Chromium. There is no
//! DevTools protocol here (see src/browser/mod.rs), so the page drives itself: with
//! `?selftest=1` it types the quick-start fixture into the editor (timing each keystroke to the
//! findings on screen), reads the findings and the highlights from its own DOM, presses Fix,
//! renders both passes at iTime 1.7 and compares their pixels, types a pass with a parse error
//! and one WebGL2 rejects, splits the fixture between the Common and Image tabs, and posts what it saw to the server's `/done`; this test asserts on
//! that. A second run takes Chromium's own `--screenshot` of the page (after
//! `--virtual-time-budget`, so the module has loaded and the renders have drawn) and checks
//! that the renders are in it.
//!
//! The files are the ones `sdf-normals playground --out DIR` writes, served from DIR by the
//! library's server, so the test covers the static-host route; the WebAssembly module is the
//! one the CLI finds (`$SDF_NORMALS_WASM`, else this build's target directory), built by the
//! command docs/playground.md gives (`.ci/run` builds it before the tests).

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use sdf_normals::browser::{Chromium, Site};
use sdf_normals::image::RgbaImage;

/// Writes the page into `dir` with the CLI and serves that folder.
fn site(dir: &Path) -> Site {
    let out = Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
        .args(["playground", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "the playground's module is needed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let kind = match path.extension().and_then(|x| x.to_str()) {
            Some("html") => "text/html; charset=utf-8",
            Some("js") => "text/javascript; charset=utf-8",
            Some("wasm") => "application/wasm",
            _ => "text/plain; charset=utf-8",
        };
        let name = format!("/{}", path.file_name().unwrap().to_str().unwrap());
        files.push((name, kind, std::fs::read(&path).unwrap()));
    }
    Site::start(0, files).unwrap()
}

pub fn the_page_checks_fixes_and_renders_the_quick_start_fixture(chromium: &Path) {
    let dir = tempfile::tempdir().unwrap();
    let site = site(dir.path());
    let browser = Chromium::find(Some(chromium)).unwrap();
    let r = browser
        .open(&site, "/?selftest=1", &[], Duration::from_secs(180), || {
            None
        })
        .expect("the page posts its result");
    let shown = serde_json::to_string_pretty(&r).unwrap();
    assert!(r.get("error").is_none(), "{shown}");
    assert!(
        r["renderer"].as_str().unwrap().contains("SwiftShader"),
        "{shown}"
    );
    // Typed in, checked in WebAssembly: SN201 in the list, with its explain text, and the
    // function's name highlighted in the editor.
    let codes = |k: &str| -> Vec<String> {
        r[k].as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap().to_string())
            .collect()
    };
    assert!(codes("findings").contains(&"SN201".to_string()), "{shown}");
    assert!(
        r["explain"]
            .as_str()
            .unwrap()
            .starts_with("# SN201 (unrolled-tetrahedron)"),
        "{shown}"
    );
    assert!(
        codes("marks").contains(&"calcNormal".to_string()),
        "{shown}"
    );
    // Fixed: the loop form in the editor, the diff shown, SN201 gone.
    let fixed = r["fixed_text"].as_str().unwrap();
    assert!(fixed.contains("for( int i=ZERO; i<4; i++ )"), "{fixed}");
    assert!(r["diff"]
        .as_str()
        .unwrap()
        .contains("+#define ZERO (min(iFrame,0))"));
    assert!(
        !codes("findings_after_fix").contains(&"SN201".to_string()),
        "{shown}"
    );
    // Both compiled and drew the scene (not one flat colour), and the same picture: the loop
    // and the unrolled form differ by rounding only (1/255 at a few pixels on SwiftShader).
    assert_eq!(r["left_error"], "", "{shown}");
    assert_eq!(r["right_error"], "", "{shown}");
    let d = &r["difference"];
    assert!(d["distinct"].as_u64().unwrap() > 8, "{shown}");
    assert!(d["distinct_fixed"].as_u64().unwrap() > 8, "{shown}");
    assert!(d["max"].as_u64().unwrap() <= 2, "{shown}");
    let pixels = d["pixels"].as_u64().unwrap();
    assert!(d["differing"].as_u64().unwrap() < pixels / 100, "{shown}");
    // Bad input: the parse error at its line, highlighted; WebGL2's own log for a pass it
    // rejects, in the pass's lines.
    let parse = r["parse_error"].as_str().unwrap();
    assert!(parse.starts_with("parse error at 3:"), "{parse}");
    assert_eq!(r["parse_error_marks"], 1, "{shown}");
    let compile = r["compile_error"].as_str().unwrap();
    assert!(
        compile.starts_with("WebGL2 rejects the shader:")
            && compile.contains("ERROR: Image:3: 'sample'"),
        "{compile}"
    );
    // The Common tab: its findings say so, at the Common tab's own line, and the pass renders
    // with it prepended.
    let positions: Vec<&str> = r["common_positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    assert!(positions.contains(&"Common 15:6"), "{shown}");
    assert_eq!(r["common_left_error"], "", "{shown}");
    assert!(
        r["common_difference"]["distinct"].as_u64().unwrap() > 8,
        "{shown}"
    );
    eprintln!(
        "playground: keystroke to findings {} (median, max, handler median; ms)",
        r["keystroke_to_findings_ms"]
    );

    // Chromium's screenshot of the page as a person opens it (time stopped at 1.7 s).
    let shot = dir.path().join("shot.png");
    let flags = [
        format!("--screenshot={}", shot.display()),
        "--window-size=1280,860".to_string(),
        "--virtual-time-budget=15000".to_string(),
    ];
    browser
        .open(
            &site,
            "/?time=1.7",
            &flags,
            Duration::from_secs(180),
            || {
                // Chromium writes the file and exits; the PNG is whole once its last chunk is there.
                let bytes = std::fs::read(&shot).unwrap_or_default();
                (bytes.len() > 12 && &bytes[bytes.len() - 8..bytes.len() - 4] == b"IEND")
                    .then(|| serde_json::json!({}))
            },
        )
        .expect("a screenshot");
    let img = RgbaImage::read_png(&shot).unwrap();
    assert_eq!((img.width, img.height), (1280, 860));
    // The page is dark; the renders' lit floor and objects are light grey. In the right half
    // (the renders' column: no editor, no scrollbars) only a few lines of text are light
    // otherwise: 51,649 such pixels with the renders there, 2,186 with both canvases black
    // (measured with a module that does not load).
    let bright = img
        .pixels
        .chunks_exact(4)
        .enumerate()
        .filter(|(i, p)| (i % 1280) >= 640 && p[0].min(p[1]).min(p[2]) > 150)
        .count();
    eprintln!("playground: {bright} bright pixels in the screenshot");
    assert!(
        bright > 30_000,
        "{bright} bright pixels: the renders are missing"
    );
}
