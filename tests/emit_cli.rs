//! `sdf-normals emit` as the command line runs it: argument parsing, `--harness`, outputs and
//! exit codes. The command's module is compiled in here directly, so these tests do not depend
//! on how the binary wires its subcommands.

// emit reads whole shaders (JSON exports, shader folders) through the CLI's multipass module.
#[path = "../src/cli/emit.rs"]
#[allow(dead_code)]
mod emit_cli;
#[allow(dead_code)]
#[path = "../src/cli/multipass.rs"]
mod multipass;
// Its configuration flags (`--config`, `--no-config`) are the CLI's shared ones.
#[allow(dead_code)]
#[path = "../src/cli/paths.rs"]
mod paths;

mod support;

use std::path::{Path, PathBuf};

use clap::Parser;
use emit_cli::{run, EmitArgs};
use support::*;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: EmitArgs,
}

fn args(list: &[&str]) -> EmitArgs {
    Cli::try_parse_from(std::iter::once("emit").chain(list.iter().copied()))
        .unwrap_or_else(|e| panic!("{e}"))
        .args
}

fn scene(name: &str) -> String {
    format!("{SCENES}/{name}")
}

#[test]
fn harness_flag_writes_the_wrapped_glsl() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h.glsl");
    let code = run(args(&[
        &scene("triplanar_textures.glsl"),
        "--harness",
        "-o",
        out.to_str().unwrap(),
    ]));
    assert_eq!(code, 0);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("#version 450\n"), "{text}");
    assert!(text.contains("uniform texture2D iChannel1_tex;"), "{text}");
    assert!(text.contains("vec3 triplanar(texture2D tex_tex, sampler tex_smp, vec3 p, vec3 nor)"));
    assert_eq!(
        text,
        build(Path::new(&scene("triplanar_textures.glsl")))
            .text
            .text()
    );
}

#[test]
fn spirv_goes_next_to_the_input_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("spheres.glsl");
    std::fs::copy(scene("forward_spheres.glsl"), &input).unwrap();
    assert_eq!(run(args(&[input.to_str().unwrap()])), 0);
    let spv = std::fs::read(dir.path().join("spheres.spv")).unwrap();
    assert_eq!(
        &spv[..4],
        &0x0723_0203u32.to_le_bytes(),
        "SPIR-V magic number"
    );
    let words: Vec<u32> = spv
        .chunks(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    spirv_val(&words, "emit's default output");
}

#[test]
fn the_binary_says_where_it_wrote_and_creates_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        scene("forward_spheres.glsl"),
        dir.path().join("spheres.glsl"),
    )
    .unwrap();
    let emit = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_sdf-normals"))
            .current_dir(dir.path())
            .arg("emit")
            .args(args)
            .output()
            .unwrap()
    };
    // One file, default place: beside the input, and the path is on stderr.
    let o = emit(&["spheres.glsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "wrote spheres.spv\n");
    assert!(dir.path().join("spheres.spv").is_file());
    // `-o` into folders that do not exist yet: a file path, and a folder named with a `/`.
    let o = emit(&["spheres.glsl", "-o", "out/deep/s.spv"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&o.stderr), "wrote out/deep/s.spv\n");
    assert!(dir.path().join("out/deep/s.spv").is_file());
    let o = emit(&["spheres.glsl", "--target", "wgsl", "-o", "wgsl/"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(dir.path().join("wgsl/spheres.wgsl").is_file());
    assert!(String::from_utf8_lossy(&o.stderr).contains("spheres.wgsl"));
    // Standard output is not announced: the text is the output.
    let o = emit(&["spheres.glsl", "--target", "wgsl"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("fn main"));
}

#[test]
fn wgsl_to_a_file_with_common_and_channel_override() {
    let dir = tempfile::tempdir().unwrap();
    let out: PathBuf = dir.path().join("scene.wgsl");
    let code = run(args(&[
        &scene("common_library.glsl"),
        "--common",
        &scene("common_library.common.glsl"),
        "--target",
        "wgsl",
        "-o",
        out.to_str().unwrap(),
        "-v",
        "--color",
        "always",
    ]));
    assert_eq!(code, 0);
    wgsl_roundtrip(
        &std::fs::read_to_string(&out).unwrap(),
        "emit --target wgsl",
    );

    let out = dir.path().join("cube.spv");
    let code = run(args(&[
        &scene("cubemap_reflect.glsl"),
        "--channel",
        "0=cube",
        "-o",
        out.to_str().unwrap(),
        "--report",
        "json",
    ]));
    assert_eq!(code, 0);
}

#[test]
fn exit_code_two_when_the_shader_does_not_compile() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.spv");
    let bad = format!("{FIXTURES}/errors/type_error.glsl");
    assert_eq!(run(args(&[&bad, "-o", out.to_str().unwrap()])), 2);
    assert!(
        !out.exists(),
        "nothing is written for a shader that does not compile"
    );
    let panics = format!("{FIXTURES}/errors/naga_panic.glsl");
    assert_eq!(run(args(&[&panics, "-o", out.to_str().unwrap()])), 2);
    let none = format!("{FIXTURES}/errors/no_entry.glsl");
    assert_eq!(run(args(&[&none, "-o", out.to_str().unwrap()])), 2);
}

#[test]
fn exit_code_two_for_unreadable_files_and_bad_arguments() {
    assert_eq!(run(args(&["/nonexistent/scene.glsl"])), 2);
    assert!(Cli::try_parse_from(["emit", "a.glsl", "--channel", "7=cube"]).is_err());
    assert!(Cli::try_parse_from(["emit", "a.glsl", "--target", "hlsl"]).is_err());
}

#[test]
fn several_files_go_to_a_directory_one_output_each() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shaders");
    let bad = format!("{FIXTURES}/errors/type_error.glsl");
    let code = run(args(&[
        &scene("forward_spheres.glsl"),
        &bad,
        &scene("triplanar_textures.glsl"),
        "--target",
        "wgsl",
        "-o",
        out.to_str().unwrap(),
    ]));
    // One file does not compile: exit 2, and the others are still written.
    assert_eq!(code, 2);
    for name in ["forward_spheres", "triplanar_textures"] {
        let wgsl = std::fs::read_to_string(out.join(format!("{name}.wgsl")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        wgsl_roundtrip(&wgsl, name);
    }
    assert!(!out.join("type_error.wgsl").exists());

    // SPIR-V into an existing directory, also for a single file.
    let code = run(args(&[
        &scene("forward_spheres.glsl"),
        "-o",
        dir.path().to_str().unwrap(),
    ]));
    assert_eq!(code, 0);
    assert!(dir.path().join("forward_spheres.spv").is_file());
}

#[test]
fn several_files_refuse_stdout_harness_and_name_clashes() {
    let a = scene("forward_spheres.glsl");
    let b = scene("metaballs_smin.glsl");
    assert_eq!(run(args(&[&a, &b, "-o", "-"])), 2);
    assert_eq!(run(args(&[&a, &b, "--harness"])), 2);
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("sub");
    std::fs::create_dir(&other).unwrap();
    std::fs::copy(&a, other.join("forward_spheres.glsl")).unwrap();
    let out = dir.path().join("out");
    let clash = other.join("forward_spheres.glsl");
    assert_eq!(
        run(args(&[
            &a,
            clash.to_str().unwrap(),
            "-o",
            out.to_str().unwrap()
        ])),
        2
    );
    assert!(
        !out.join("forward_spheres.spv").exists(),
        "nothing is written when two outputs would clash"
    );
}
