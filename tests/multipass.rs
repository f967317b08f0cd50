//! Whole Shadertoy shaders through the binary: `check` and `fix` on a JSON export and on a
//! shader folder (fixtures/multipass), the rewritten export byte for byte, and the bad inputs
//! that must stop with a positioned error and write nothing.

use std::path::{Path, PathBuf};
use std::process::Output;

mod cli_support;
use cli_support::{bin, err, out};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/multipass");

/// A copy of fixtures/multipass in a temporary directory (which the commands run in).
fn copy() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    copy_dir(Path::new(FIXTURES), d.path());
    d
}

fn copy_dir(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            std::fs::create_dir(&dest).unwrap();
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// `check` or `fix` (with `--no-config`, so the repository's settings do not apply), or
/// another command as given, run in `dir`.
fn run(dir: &Path, args: &[&str]) -> Output {
    let mut cmd = bin();
    cmd.current_dir(dir).arg(args[0]);
    if matches!(args[0], "check" | "fix") {
        cmd.arg("--no-config");
    }
    cmd.args(&args[1..]).output().expect("runs")
}

fn read(p: PathBuf) -> String {
    std::fs::read_to_string(p).unwrap()
}

/// The code of pass `index` of the (first) shader of an export, decoded by serde_json.
fn pass_code(json: &str, index: usize) -> String {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let shader = v.get("Shader").unwrap_or(&v);
    shader["renderpass"][index]["code"]
        .as_str()
        .unwrap()
        .to_string()
}

#[test]
fn both_layouts_are_the_same_shaders() {
    for (json, dir, passes) in [
        (
            "two_pass.json",
            "two_pass",
            &[(0, "image"), (1, "buffer_a")][..],
        ),
        (
            "feedback.json",
            "feedback",
            &[(0, "image"), (1, "buffer_a"), (2, "common")][..],
        ),
    ] {
        let text = read(Path::new(FIXTURES).join(json));
        for (index, file) in passes {
            assert_eq!(
                pass_code(&text, *index),
                read(Path::new(FIXTURES).join(dir).join(format!("{file}.glsl"))),
                "{json} pass {index} is {dir}/{file}.glsl"
            );
        }
    }
}

#[test]
fn check_reports_findings_per_pass() {
    let d = copy();
    let o = run(
        d.path(),
        &[
            "check",
            "--format",
            "concise",
            "two_pass.json",
            "feedback.json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    insta::assert_snapshot!("check_concise", out(&o));
    // The Common pass is the Common tab, not a target: its `map` is what getNormal samples.
    assert!(!out(&o).contains("[Common]"));
    let o = run(d.path(), &["check", "--format", "json", "feedback.json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let files = doc["files"].as_array().unwrap();
    let passes: Vec<(&str, &str, u64)> = files
        .iter()
        .map(|f| {
            (
                f["path"].as_str().unwrap(),
                f["pass"]["name"].as_str().unwrap(),
                f["pass"]["index"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        passes,
        [
            ("feedback.json", "Image", 0),
            ("feedback.json", "Buffer A", 1)
        ]
    );
    // Lines are the pass's own: getNormal is on line 8 of buffer_a.glsl.
    assert_eq!(files[1]["normals"][0]["function"], "getNormal");
    assert_eq!(files[1]["normals"][0]["line"], 8);
    assert_eq!(files[1]["diagnostics"][0]["line"], 8);
    assert_eq!(files[1]["diagnostics"][0]["column"], 6);
    let o = run(d.path(), &["check", "--format", "sarif", "feedback.json"]);
    let log: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let result = &log["runs"][0]["results"][0];
    assert_eq!(
        result["locations"][0]["physicalLocation"]["artifactLocation"]["uri"],
        "feedback.json"
    );
    assert_eq!(result["properties"]["pass"]["name"], "Buffer A");
    assert_eq!(result["properties"]["pass"]["index"], 1);
}

#[test]
fn a_folder_is_one_shader_with_its_common_tab() {
    let d = copy();
    let o = run(d.path(), &["check", "--format", "json", "feedback"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let files: Vec<(String, String)> = doc["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["path"].as_str().unwrap().to_string(),
                f["pass"]["name"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    // common.glsl is the passes' Common tab, not a pass of its own.
    assert_eq!(
        files,
        [
            ("feedback/buffer_a.glsl".to_string(), "Buffer A".to_string()),
            ("feedback/image.glsl".to_string(), "Image".to_string()),
        ]
    );
    assert_eq!(doc["files"][0]["normals"][0]["sdf"], "map");
}

#[test]
fn fix_rewrites_only_the_code_string_it_changed() {
    let d = copy();
    for name in ["two_pass.json", "feedback.json"] {
        let before = read(d.path().join(name));
        let o = run(d.path(), &["fix", name]);
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
        assert!(
            err(&o).contains(&format!("fixed {name} [Buffer A]:")),
            "{}",
            err(&o)
        );
        let after = read(d.path().join(name));
        // The bytes before and after the Buffer A code string are the file's own.
        let start = before.find("Buffer A: ").unwrap();
        assert_eq!(after[..start], before[..start], "{name}: before the change");
        let tail = before.rfind("\"name\"").unwrap();
        assert!(after.ends_with(&before[tail..]), "{name}: after the change");
        // The pass decodes to what `fix` makes of the folder's file.
        let dir = name.trim_end_matches(".json");
        let o = run(d.path(), &["fix", &format!("{dir}/buffer_a.glsl")]);
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
        assert_eq!(
            pass_code(&after, 1),
            read(d.path().join(dir).join("buffer_a.glsl"))
        );
        assert_eq!(pass_code(&after, 0), pass_code(&before, 0));
        insta::assert_snapshot!(format!("fixed_{dir}"), after);
        // Idempotent: nothing is left to fix.
        let o = run(d.path(), &["fix", "--check", name]);
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    }
    // The API's style (compact, `\/`) is kept in the change too.
    let fixed = read(d.path().join("feedback.json"));
    assert!(fixed.contains("\"code\":\"\\/\\/ Buffer A"));
    assert!(!fixed.contains("\n\""), "still one line");
}

#[test]
fn fix_diff_and_check_write_nothing() {
    let d = copy();
    let before = read(d.path().join("two_pass.json"));
    let o = run(d.path(), &["fix", "--check", "two_pass.json"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(out(&o).contains("would fix two_pass.json [Buffer A]: `calcNormal` (SN201)"));
    let o = run(
        d.path(),
        &["fix", "--check", "--format", "json", "two_pass.json"],
    );
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let files = doc["files"].as_array().unwrap();
    assert_eq!(files[1]["path"], "two_pass.json");
    assert_eq!(
        files[1]["pass"],
        serde_json::json!({"name": "Buffer A", "index": 1})
    );
    assert_eq!(files[1]["fixes"][0]["function"], "calcNormal");
    assert_eq!(
        files[0]["changed"], false,
        "the Image pass has nothing to fix"
    );
    let o = run(d.path(), &["fix", "--diff", "two_pass.json"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        out(&o).contains("+    for( int i=ZERO; i<4; i++ )"),
        "{}",
        out(&o)
    );
    assert_eq!(read(d.path().join("two_pass.json")), before);
}

#[test]
fn check_fix_writes_into_the_export_too() {
    let d = copy();
    let o = run(
        d.path(),
        &["check", "--fix", "--format", "concise", "two_pass.json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(!out(&o).contains("SN201"), "{}", out(&o));
    assert!(pass_code(&read(d.path().join("two_pass.json")), 1).contains("i=ZERO"));
}

/// Passes of one export fixed one after the other (`fix`), or on several threads (`check
/// --fix -j 2`): each write sees the other's.
#[test]
fn two_passes_of_one_export_are_both_written() {
    let d = copy();
    let text = read(d.path().join("two_pass.json"));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let buffer = v["Shader"]["renderpass"][1]["code"].as_str().unwrap();
    // The Image pass becomes a copy of the raymarcher, so both passes have a fix.
    let image =
        serde_json::to_string(v["Shader"]["renderpass"][0]["code"].as_str().unwrap()).unwrap();
    let text = text.replace(&image, &serde_json::to_string(buffer).unwrap());
    for args in [
        &["fix", "two_pass.json"][..],
        &["check", "--fix", "-j", "2", "two_pass.json"],
    ] {
        std::fs::write(d.path().join("two_pass.json"), &text).unwrap();
        let o = run(d.path(), args);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{args:?}: {}",
            err(&o)
        );
        assert!(!err(&o).contains("error"), "{args:?}: {}", err(&o));
        let after = read(d.path().join("two_pass.json"));
        assert!(pass_code(&after, 0).contains("i=ZERO"), "{args:?}");
        assert!(pass_code(&after, 1).contains("i=ZERO"), "{args:?}");
    }
}

#[test]
fn a_list_of_shaders_names_each_by_its_place() {
    let d = copy();
    let list = format!(
        "[{}, {}]",
        read(d.path().join("two_pass.json")).trim(),
        read(d.path().join("feedback.json")).trim()
    );
    std::fs::write(d.path().join("list.json"), list).unwrap();
    let o = run(d.path(), &["check", "--format", "concise", "list.json"]);
    assert!(
        out(&o).contains("list.json [0: Buffer A]:16:6: hint[SN201]"),
        "{}",
        out(&o)
    );
    assert!(
        out(&o).contains("list.json [1: Buffer A]:8:6: hint[SN201]"),
        "{}",
        out(&o)
    );
    let o = run(d.path(), &["fix", "list.json"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let v: serde_json::Value = serde_json::from_str(&read(d.path().join("list.json"))).unwrap();
    assert!(v[0]["Shader"]["renderpass"][1]["code"]
        .as_str()
        .unwrap()
        .contains("i=ZERO"));
    assert!(v[1]["Shader"]["renderpass"][1]["code"]
        .as_str()
        .unwrap()
        .contains("i=ZERO"));
}

#[test]
fn sound_and_cube_passes_are_noted_not_modelled() {
    let d = copy();
    let text = read(d.path().join("two_pass.json")).replacen(
        "\"renderpass\": [",
        "\"renderpass\": [{\"type\": \"sound\", \"name\": \"Sound\", \"code\": \"vec2 mainSound(int s, float t) { return vec2(0); }\", \"inputs\": [], \"outputs\": []},",
        1,
    );
    std::fs::write(d.path().join("s.json"), text).unwrap();
    let o = run(d.path(), &["check", "--format", "concise", "s.json"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(err(&o).contains("note: s.json [Sound]: a Sound pass is not modelled (not checked)"));
    // Indices count it: Buffer A is pass 2 now.
    let o = run(d.path(), &["check", "--format", "json", "s.json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["files"][1]["pass"]["index"], 2);
}

/// Each bad input: one positioned error naming the pass (or the manifest's line), exit 2, and
/// not one byte written, even by `fix`.
#[test]
fn bad_input_is_a_positioned_error_and_nothing_is_written() {
    let cases: &[(&str, &str, String, &str)] = &[
        (
            "malformed JSON",
            "bad.json",
            read(Path::new(FIXTURES).join("two_pass.json")).replacen("\"type\": \"image\"", "\"type\": \"image\",,", 1),
            "error: bad.json:37:25: malformed JSON: expected a string key",
        ),
        (
            "unknown pass type",
            "bad.json",
            read(Path::new(FIXTURES).join("two_pass.json")).replacen("\"type\": \"buffer\"\n", "\"type\": \"bufer\"\n", 1),
            "error: bad.json:50:17: pass 1 (Buffer A): unknown pass type `bufer`: expected image, buffer, common, sound or cubemap",
        ),
        (
            "missing channel source",
            "bad.json",
            read(Path::new(FIXTURES).join("two_pass.json")).replacen("\"id\": \"4dXGR8\",\n            \"filepath\"", "\"id\": \"XsXGR8\",\n            \"filepath\"", 1),
            "error: bad.json:12:11: pass 0 (Image): iChannel0 reads buffer `XsXGR8`, which no pass of the shader writes",
        ),
        (
            "manifest names a missing pass",
            "two_pass/shadertoy.toml",
            "[image]\niChannel0 = \"buffer_b\"\n".into(),
            "error: two_pass/shadertoy.toml:2:13: Image: iChannel0 reads buffer_b, but there is no buffer_b.glsl",
        ),
        (
            "manifest is not TOML",
            "two_pass/shadertoy.toml",
            "[image\n".into(),
            "error: two_pass/shadertoy.toml:1:7: invalid table header",
        ),
    ];
    for (what, file, text, message) in cases {
        let d = copy();
        std::fs::write(d.path().join(file), text).unwrap();
        let target = if file.ends_with(".json") {
            file.to_string()
        } else {
            "two_pass".to_string()
        };
        for args in [
            vec!["check", target.as_str()],
            vec!["fix", target.as_str()],
            vec!["fix", "two_pass/buffer_a.glsl"],
        ] {
            if file.ends_with(".json") && args[1].ends_with(".glsl") {
                continue;
            }
            let snapshot = snapshot(d.path());
            let o = run(d.path(), &args);
            assert_eq!(o.status.code(), Some(2), "{what}: {args:?}: {}", err(&o));
            let all = format!("{}{}", out(&o), err(&o));
            assert!(all.contains(message), "{what}: {args:?}:\n{all}");
            assert_eq!(snapshot, self::snapshot(d.path()), "{what}: {args:?} wrote");
        }
    }
}

/// Every file under `dir` and its contents.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn a_cycle_between_buffers_is_not_an_error() {
    // Shadertoy renders A then B each frame: A reading B sees B's previous frame.
    let d = copy();
    let dir = d.path().join("two_pass");
    std::fs::write(dir.join("buffer_b.glsl"), read(dir.join("image.glsl"))).unwrap();
    std::fs::write(
        dir.join("shadertoy.toml"),
        "[image]\niChannel0 = \"buffer_b\"\n[buffer_a]\niChannel0 = \"buffer_b\"\n[buffer_b]\niChannel0 = \"buffer_a\"\n",
    )
    .unwrap();
    let o = run(d.path(), &["check", "--format", "concise", "two_pass"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(out(&o).contains("two_pass/buffer_a.glsl:16:6: hint[SN201]"));
}

/// `verify` of a whole shader verifies each pass's fix on its own (lavapipe): the Buffer A
/// rewrite by Buffer A's own image and normals, the Image pass with nothing to compare, a
/// folder's `common.glsl` as the Common tab and not as a pass.
#[test]
fn verify_checks_the_buffer_pass_rewrite_on_its_own() {
    for (target, function) in [("two_pass.json", "calcNormal"), ("feedback", "getNormal")] {
        let o = bin()
            .current_dir(FIXTURES)
            .args([
                "verify", "--size", "160x90", "--time", "0", "--format", "json", target,
            ])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{target}: {}", err(&o));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let entries = doc["files"].as_array().unwrap();
        let statuses: Vec<(&str, &str)> = entries
            .iter()
            .map(|e| (e["path"].as_str().unwrap(), e["status"].as_str().unwrap()))
            .collect();
        assert_eq!(statuses.len(), 3, "{target}: {statuses:?}");
        let buffer = entries
            .iter()
            .find(|e| e["path"].as_str().unwrap().contains("uffer"))
            .unwrap();
        // The whole shader, rendered together: Buffer A fixed, the Image pass as it is.
        let whole = entries.last().unwrap();
        assert_eq!(whole["path"], format!("{target} (whole shader)"));
        assert!(
            matches!(
                whole["status"].as_str(),
                Some("identical" | "within tolerance")
            ),
            "{target}: {statuses:?}"
        );
        assert_eq!(
            whole["report"]["passes"],
            serde_json::json!([["Buffer A", true], ["Image", false]])
        );
        assert_eq!(whole["report"]["frames_rendered"], 16);
        let frames: Vec<u64> = whole["report"]["frames"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["frame"].as_u64().unwrap())
            .collect();
        assert_eq!(frames, [0, 8, 15]);
        assert!(
            matches!(
                buffer["status"].as_str(),
                Some("identical" | "within tolerance")
            ),
            "{target}: {statuses:?}"
        );
        assert_eq!(buffer["report"]["normals"][0]["function"], function);
        assert_eq!(buffer["report"]["normals"][0]["verdict"], "same");
        let image = entries
            .iter()
            .find(|e| e["path"] != buffer["path"])
            .unwrap();
        assert_eq!(
            image["status"], "nothing compared",
            "{target}: {statuses:?}"
        );
    }
}

/// `emit` of a whole shader: a module per pass the Image pass needs, in frame order, and the
/// binding table that says what each channel reads and whether it is the previous frame.
#[test]
fn emit_writes_a_module_per_pass_and_the_binding_table() {
    let d = copy();
    let out = d.path().join("out");
    let o = run(d.path(), &["emit", "feedback.json", "-o", "out"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    for m in ["feedback.buffer_a.spv", "feedback.image.spv"] {
        let bytes = std::fs::read(out.join(m)).unwrap();
        assert_eq!(bytes[..4], 0x0723_0203u32.to_le_bytes(), "{m} is SPIR-V");
    }
    let table: serde_json::Value =
        serde_json::from_str(&read(out.join("feedback.passes.json"))).unwrap();
    assert_eq!(
        table["frame_order"],
        serde_json::json!(["buffer_a", "image"])
    );
    let buffer = &table["passes"][0];
    assert_eq!(buffer["module"], "feedback.buffer_a.spv");
    assert_eq!(buffer["channels"][0]["source"], "buffer_a");
    assert_eq!(
        buffer["channels"][0]["previous_frame"], true,
        "it reads itself"
    );
    assert_eq!(buffer["channels"][0]["texture_binding"], 1);
    // The Common pass's `map` was compiled in: the harness saw iFrame and the channel.
    assert_eq!(buffer["harness"]["channels"][0]["kind"], "2d");
    let image = &table["passes"][1];
    assert_eq!(image["channels"][0]["source"], "buffer_a");
    assert_eq!(
        image["channels"][0]["previous_frame"], false,
        "rendered earlier this frame"
    );

    // A folder, to WGSL; a buffer the Image pass does not read is not emitted, and says so.
    std::fs::write(d.path().join("two_pass/shadertoy.toml"), "").unwrap();
    let o = run(
        d.path(),
        &["emit", "--target", "wgsl", "two_pass", "-o", "wgsl"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert!(
        err(&o)
            .contains("note: two_pass/buffer_a.glsl: not emitted: the Image pass does not read it"),
        "{}",
        err(&o)
    );
    assert!(read(d.path().join("wgsl/image.wgsl")).contains("@fragment"));
    assert!(!d.path().join("wgsl/buffer_a.wgsl").exists());
    let table: serde_json::Value =
        serde_json::from_str(&read(d.path().join("wgsl/passes.json"))).unwrap();
    assert_eq!(table["frame_order"], serde_json::json!(["image"]));
    assert_eq!(table["not_emitted"][0]["pass"], "buffer_a");
}

/// The renderer of a whole shader, on lavapipe: a buffer that reads itself adds 1/16 to its
/// red each frame (exact in its half-float target), and the Image pass, rendered after it in
/// the same frame, shows this frame's value: 1/16 after frame 0, 4/16 after frame 3, 1 after
/// frame 15. A buffer without feedback, or an Image pass reading the previous frame, would
/// give 1/16 everywhere, or 0 at frame 0.
#[test]
fn buffers_feed_back_and_the_image_reads_this_frame() {
    use sdf_normals::glsl::shadertoy::{ChannelKind, FrameInputs};
    use sdf_normals::gpu::{ChannelInput, Gpu, GpuOptions, MultipassJob, PassJob};
    use sdf_normals::harness::{self, HarnessOptions};
    use sdf_normals::source::SourceFile;
    let pass = |code: &str| {
        let opts = HarnessOptions {
            channels: vec![(0, ChannelKind::Texture2D)],
            ..HarnessOptions::default()
        };
        let mut h = harness::build(&SourceFile::new("p.glsl", code), None, &opts).unwrap();
        let c = sdf_normals::emit::compile(&mut h).unwrap();
        (c.module, h.layout.clone())
    };
    let (a, la) = pass(
        "void mainImage(out vec4 c, in vec2 p) {\n\
         c = texelFetch(iChannel0, ivec2(p), 0) + vec4(1.0 / 16.0, 0.0, 0.0, 0.0);\n}\n",
    );
    let (image, li) = pass(
        "void mainImage(out vec4 c, in vec2 p) {\n\
         c = vec4(texelFetch(iChannel0, ivec2(p), 0).r, 0.0, 0.0, 1.0);\n}\n",
    );
    let (w, h) = (8, 4);
    let job = MultipassJob {
        passes: vec![
            PassJob {
                module: a,
                layout: la,
                channels: vec![(0, ChannelInput::Buffer(0))],
            },
            PassJob {
                module: image,
                layout: li,
                channels: vec![(0, ChannelInput::Buffer(0))],
            },
        ],
        width: w,
        height: h,
        frames: (0..16)
            .map(|k| FrameInputs::at(k as f32 / 60.0, k, w, h))
            .collect(),
        read: vec![0, 3, 15],
    };
    let out = Gpu::new(&GpuOptions::default())
        .unwrap()
        .render_multipass(&job)
        .unwrap();
    let reds: Vec<Vec<u8>> = out
        .images
        .iter()
        .map(|i| i.pixels.chunks_exact(4).map(|p| p[0]).collect())
        .collect();
    for (img, want) in reds.iter().zip([16u8, 64, 255]) {
        assert!(img.iter().all(|&r| r == want), "want {want}: {img:?}");
    }
    assert_eq!(out.frame_ms.len(), 16);
}

/// The whole-shader render runs without the watchdog, so a shader one of whose passes could
/// not be verified (here the Image pass does not parse) is not rendered whole.
#[test]
fn a_shader_with_a_pass_that_failed_is_not_rendered_whole() {
    let d = copy();
    let text = read(d.path().join("two_pass.json")).replacen(
        "fragColor = vec4(pow(col",
        "fragColor = vec4(pow(col +",
        1,
    );
    std::fs::write(d.path().join("two_pass.json"), text).unwrap();
    let o = run(
        d.path(),
        &[
            "verify",
            "--size",
            "64x36",
            "--time",
            "0",
            "--format",
            "json",
            "two_pass.json",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let entries = doc["files"].as_array().unwrap();
    assert_eq!(entries[0]["status"], "error", "{entries:?}");
    let whole = entries.last().unwrap();
    assert_eq!(whole["path"], "two_pass.json (whole shader)");
    assert_eq!(whole["status"], "error");
    assert!(whole["message"]
        .as_str()
        .unwrap()
        .contains("not rendered whole: a pass of it could not be verified"));
}

/// `measure`'s refusal of a shader folder: exit 2, and what to give it instead.
fn refuses_a_shader_folder(o: &Output) {
    assert_eq!(o.status.code(), Some(2), "{}", err(o));
    assert!(
        err(o).contains("measure takes one pass as GLSL, not a whole shader folder"),
        "{}",
        err(o)
    );
}

#[test]
fn measure_refuses_a_shader_folder_with_what_to_give_it() {
    let o = run(Path::new(FIXTURES), &["measure", "two_pass"]);
    refuses_a_shader_folder(&o);
}

/// `measure` on an export measures the pass with the normal function (Buffer A here, not the
/// Image pass, which has none), says which, and its printed `fix --estimator` command, run on
/// the export as printed, rewrites that pass alone, after which `check` finds nothing.
#[test]
fn measure_takes_the_pass_of_an_export_that_has_the_normal_function() {
    let d = copy();
    let o = run(
        d.path(),
        &[
            "measure",
            "two_pass.json",
            "--no-cost",
            "--no-extremes",
            "--points",
            "64",
            "--format",
            "json",
        ],
    );
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", err(&o));
    assert!(
        err(&o).contains("measuring the `Buffer A` pass of two_pass.json"),
        "{}",
        err(&o)
    );
    let j: serde_json::Value = serde_json::from_str(&out(&o)).unwrap();
    assert_eq!(j["scene"], "two_pass.json");
    assert_eq!(j["pass"]["name"], "Buffer A");
    assert_eq!(j["pass"]["index"], 1);
    assert_eq!(j["current"]["function"], "calcNormal");
    let apply = j["recommendation"]["apply"].as_str().unwrap();
    let mut words: Vec<String> = apply
        .split_whitespace()
        .skip(1)
        .map(|w| w.trim_matches('\'').to_string())
        .collect();
    words.push("two_pass.json".into());
    let before = read(d.path().join("two_pass.json"));
    let words: Vec<&str> = words.iter().map(String::as_str).collect();
    let o = run(d.path(), &words);
    assert_eq!(o.status.code(), Some(0), "{apply}: {}", err(&o));
    let after = read(d.path().join("two_pass.json"));
    assert_ne!(before, after);
    let o = run(d.path(), &["check", "two_pass.json"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", out(&o), err(&o));
    // A name no pass defines is an error, and nothing is written.
    let o = run(
        d.path(),
        &[
            "fix",
            "--estimator",
            "central",
            "--function",
            "nope",
            "two_pass.json",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("two_pass.json: no pass has a normal function named `nope`"),
        "{}",
        err(&o)
    );
    assert_eq!(read(d.path().join("two_pass.json")), after);
}

#[test]
fn github_annotations_of_an_export_go_on_the_file_with_the_pass_in_the_title() {
    let o = run(
        Path::new(FIXTURES),
        &["check", "--format", "github", "two_pass.json"],
    );
    assert!(
        out(&o).contains("::notice file=two_pass.json,title=SN201 (Buffer A 16%3A6)::"),
        "{}",
        out(&o)
    );
    // A folder's pass is its own file: annotated at its line.
    let o = run(
        Path::new(FIXTURES),
        &["check", "--format", "github", "two_pass"],
    );
    assert!(
        out(&o).contains("::notice file=two_pass/buffer_a.glsl,line=16,col=6,"),
        "{}",
        out(&o)
    );
}

/// The bindings of fixtures/multipass/feedback/shadertoy.toml, as an sdf-normals.toml entry.
const FEEDBACK_ENTRY: &str =
    "[shaders.\"feedback\"]\nimage.iChannel0 = \"buffer_a\"\nbuffer_a.iChannel0 = \"buffer_a\"\n";

/// A copy of the fixtures whose `feedback` folder has its channels bound by `config` (an
/// sdf-normals.toml at the copy's root) instead of its shadertoy.toml.
fn bound_in_config(config: &str) -> tempfile::TempDir {
    let d = copy();
    std::fs::remove_file(d.path().join("feedback/shadertoy.toml")).unwrap();
    std::fs::write(d.path().join("sdf-normals.toml"), config).unwrap();
    d
}

/// A command run in `dir` with the configuration found there (no `--no-config`).
fn run_configured(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().expect("runs")
}

/// A folder whose channels are bound in sdf-normals.toml reads as the same shader as with its
/// shadertoy.toml: `check` (of the folder and of a pass file alone) finds the same, `fix`
/// writes the same, and `emit` writes the same modules and binding table. Without the entry
/// the folder would still be a shader (image.glsl and buffer_a.glsl), with no channel bound:
/// the Image pass would not read Buffer A, and emit would leave it out.
#[test]
fn channels_bound_in_sdf_normals_toml_read_as_the_manifest_does() {
    let manifest = copy();
    let config = bound_in_config(FEEDBACK_ENTRY);
    let both = |args: &[&str]| -> [Output; 2] {
        [
            run_configured(manifest.path(), args),
            run_configured(config.path(), args),
        ]
    };
    for args in [
        &["check", "--format", "json", "feedback"][..],
        &["check", "--format", "json", "feedback/buffer_a.glsl"],
        &["fix", "--diff", "feedback"],
    ] {
        let [a, b] = both(args);
        assert_eq!(a.status.code(), b.status.code(), "{args:?}: {}", err(&b));
        assert_eq!(out(&a), out(&b), "{args:?}: {}", err(&b));
        assert_eq!(err(&a), err(&b), "{args:?}");
    }
    let [a, b] = both(&["fix", "feedback"]);
    assert_eq!(b.status.code(), Some(0), "{}", err(&b));
    assert_eq!(err(&a), err(&b));
    let fixed = |d: &tempfile::TempDir| read(d.path().join("feedback/buffer_a.glsl"));
    assert_eq!(fixed(&manifest), fixed(&config));
    assert_ne!(
        fixed(&config),
        read(Path::new(FIXTURES).join("feedback/buffer_a.glsl"))
    );
    let [a, b] = both(&["emit", "feedback", "-o", "out"]);
    assert_eq!(b.status.code(), Some(0), "{}", err(&b));
    assert_eq!(err(&a), err(&b));
    for file in ["passes.json", "buffer_a.spv", "image.spv"] {
        let f = |d: &tempfile::TempDir| std::fs::read(d.path().join("out").join(file)).unwrap();
        assert_eq!(f(&manifest), f(&config), "{file}");
    }
    let table: serde_json::Value =
        serde_json::from_str(&read(config.path().join("out/passes.json"))).unwrap();
    let channels: Vec<(&str, &serde_json::Value)> = table["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["pass"].as_str().unwrap(), &p["channels"][0]))
        .collect();
    assert_eq!(channels[0].0, "buffer_a");
    assert_eq!(channels[0].1["source"], "buffer_a");
    assert_eq!(channels[0].1["previous_frame"], true);
    assert_eq!(channels[1].0, "image");
    assert_eq!(channels[1].1["source"], "buffer_a");
    assert_eq!(channels[1].1["previous_frame"], false);
    // verify renders the passes the bindings make the Image pass read (lavapipe): Buffer A,
    // fixed, with it; unbound, the Image pass would read nothing and nothing be compared.
    let config = bound_in_config(FEEDBACK_ENTRY);
    verifies_buffer_a_with_the_image(config.path(), &[]);
}

/// `verify` (with `flags`) of the `feedback` folder in `dir` renders Buffer A, fixed, with
/// the Image pass, as its bindings make the Image pass read it (lavapipe).
fn verifies_buffer_a_with_the_image(dir: &Path, flags: &[&str]) {
    let mut args = vec!["verify"];
    args.extend_from_slice(flags);
    args.extend([
        "--size", "160x90", "--time", "0", "--format", "json", "feedback",
    ]);
    let o = run_configured(dir, &args);
    assert_eq!(o.status.code(), Some(0), "{flags:?}: {}", err(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let whole = doc["files"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(whole["path"], "feedback (whole shader)");
    assert_eq!(
        whole["report"]["passes"],
        serde_json::json!([["Buffer A", true], ["Image", false]])
    );
}

/// `emit` and `verify` take `--config` and `--no-config` as `check` does: bindings in a file
/// that is not found by itself apply with `--config`, and the sdf-normals.toml above the
/// folder is ignored with `--no-config` (the Image pass then reads no buffer, and emit leaves
/// Buffer A out). A `--config` that cannot be read is an error, exit 2.
#[test]
fn emit_and_verify_take_the_configuration_flags() {
    let d = bound_in_config(FEEDBACK_ENTRY);
    std::fs::rename(
        d.path().join("sdf-normals.toml"),
        d.path().join("bindings.toml"),
    )
    .unwrap();
    let passes = |dir: &str| -> Vec<String> {
        let table: serde_json::Value =
            serde_json::from_str(&read(d.path().join(dir).join("passes.json"))).unwrap();
        table["passes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["pass"].as_str().unwrap().to_string())
            .collect()
    };
    let o = run_configured(d.path(), &["emit", "feedback", "-o", "found"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert_eq!(passes("found"), ["image"]);
    let o = run_configured(
        d.path(),
        &[
            "emit",
            "--config",
            "bindings.toml",
            "feedback",
            "-o",
            "given",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert_eq!(passes("given"), ["buffer_a", "image"]);
    std::fs::copy(
        d.path().join("bindings.toml"),
        d.path().join("sdf-normals.toml"),
    )
    .unwrap();
    let o = run_configured(
        d.path(),
        &["emit", "--no-config", "feedback", "-o", "ignored"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert_eq!(passes("ignored"), ["image"]);
    for command in ["emit", "verify"] {
        let o = run_configured(d.path(), &[command, "--config", "missing.toml", "feedback"]);
        assert_eq!(o.status.code(), Some(2), "{command}: {}", err(&o));
        assert!(err(&o).contains("missing.toml"), "{command}: {}", err(&o));
    }
    std::fs::remove_file(d.path().join("sdf-normals.toml")).unwrap();
    verifies_buffer_a_with_the_image(d.path(), &["--config", "bindings.toml"]);
}

/// A folder that is a shader only because sdf-normals.toml names it (an Image pass alone, no
/// shadertoy.toml): its pass is checked as a pass of a shader, emitted with its binding, and
/// `measure` refuses the folder as it refuses any shader folder.
#[test]
fn a_folder_named_in_sdf_normals_toml_is_a_shader_folder() {
    let d = copy();
    std::fs::create_dir(d.path().join("solo")).unwrap();
    std::fs::copy(
        Path::new(FIXTURES).join("two_pass/buffer_a.glsl"),
        d.path().join("solo/image.glsl"),
    )
    .unwrap();
    std::fs::write(
        d.path().join("sdf-normals.toml"),
        "[shaders.solo]\nimage.iChannel1 = \"keyboard\"\n",
    )
    .unwrap();
    let o = run_configured(d.path(), &["check", "--format", "json", "solo"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["files"][0]["path"], "solo/image.glsl");
    assert_eq!(
        doc["files"][0]["pass"],
        serde_json::json!({"name": "Image", "index": 0})
    );
    let o = run_configured(d.path(), &["emit", "solo", "-o", "out"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let table: serde_json::Value =
        serde_json::from_str(&read(d.path().join("out/passes.json"))).unwrap();
    assert_eq!(table["passes"][0]["channels"][0]["channel"], 1);
    assert_eq!(
        table["passes"][0]["channels"][0]["source"],
        "input:keyboard"
    );
    let o = run_configured(d.path(), &["measure", "solo"]);
    refuses_a_shader_folder(&o);
}

/// Bindings in sdf-normals.toml that cannot be used: one error at its line and column there,
/// naming the pass in shadertoy.toml's words (or, for a folder bound in both files, naming
/// both), exit 2, and nothing written, by any command that reads the folder.
#[test]
fn bad_bindings_in_sdf_normals_toml_are_positioned_errors_and_nothing_is_written() {
    let cases: &[(&str, String, bool, &str)] = &[
        (
            "a buffer with no file",
            FEEDBACK_ENTRY.replace("image.iChannel0 = \"buffer_a\"", "image.iChannel0 = \"buffer_b\""),
            false,
            "error: sdf-normals.toml:2:19: Image: iChannel0 reads buffer_b, but there is no buffer_b.glsl",
        ),
        (
            "an unknown input",
            FEEDBACK_ENTRY.replace("buffer_a.iChannel0 = \"buffer_a\"", "buffer_a.iChannel0 = \"keybord\""),
            false,
            "error: sdf-normals.toml:3:22: Buffer A: iChannel0 = `keybord`: expected buffer_a to buffer_d or one of",
        ),
        (
            "an unknown channel",
            FEEDBACK_ENTRY.replace("image.iChannel0", "image.iChannel7"),
            false,
            "error: sdf-normals.toml:2:7: Image: `iChannel7` is not a channel: expected iChannel0 to iChannel3",
        ),
        (
            "bound in both files",
            FEEDBACK_ENTRY.into(),
            true,
            "error: sdf-normals.toml:1:10: the channels of feedback are bound both here and in feedback/shadertoy.toml: keep one of the two",
        ),
        (
            "a key that is not a folder",
            FEEDBACK_ENTRY.replace("\"feedback\"", "\"feedbak\""),
            false,
            "sdf-normals.toml:1:10: [shaders] key `feedbak` is not a folder",
        ),
    ];
    for (what, config, keep_manifest, message) in cases {
        let d = bound_in_config(config);
        if *keep_manifest {
            std::fs::copy(
                Path::new(FIXTURES).join("feedback/shadertoy.toml"),
                d.path().join("feedback/shadertoy.toml"),
            )
            .unwrap();
        }
        for args in [
            &["check", "feedback"][..],
            &["fix", "feedback"],
            &["fix", "feedback/buffer_a.glsl"],
            &["check", "--fix", "feedback/image.glsl"],
            &["emit", "feedback"],
            &["verify", "feedback"],
        ] {
            let before = snapshot(d.path());
            let o = run_configured(d.path(), args);
            assert_eq!(o.status.code(), Some(2), "{what}: {args:?}: {}", err(&o));
            let all = format!("{}{}", out(&o), err(&o));
            assert!(all.contains(message), "{what}: {args:?}:\n{all}");
            assert_eq!(before, snapshot(d.path()), "{what}: {args:?} wrote");
        }
    }
}
