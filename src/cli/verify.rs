//! `sdf-normals verify`.

use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, ValueEnum};

use super::{EXIT_ERROR, EXIT_FINDINGS, EXIT_OK, EXIT_UNVERIFIED};
use sdf_normals::diagnostic::SourceSet;
use sdf_normals::glsl::shadertoy::ChannelKind;
use sdf_normals::gpu::{GpuOptions, ShaderCache, Worker};
use sdf_normals::image::compare::Verdict;
use sdf_normals::source::SourceFile;
use sdf_normals::verify::{
    self, Backend, NormalLimits, ProbeMode, Shader, Sphere, VerifyError, VerifyOptions,
};

pub use super::HumanOrJson as Format;

#[derive(Debug, Clone, Copy, ValueEnum, Default, PartialEq, Eq)]
pub enum Probe {
    /// At the points where the scene's render evaluates its normal function.
    #[default]
    Camera,
    /// Along rays from a sphere of viewpoints around the origin.
    Sphere,
    Off,
}

#[derive(Debug, Clone, Copy, ValueEnum, Default, PartialEq, Eq)]
pub enum BackendArg {
    /// wgpu on Vulkan (lavapipe by default): the harness, naga, then the driver.
    #[default]
    Lavapipe,
    /// Headless Chromium's WebGL2, as Shadertoy runs: the pass unchanged, no naga.
    Webgl2,
    /// Headless Chromium's WebGPU: the WGSL `emit` writes, through Tint and SwiftShader.
    Webgpu,
    /// All three: one verdict each and one overall.
    All,
}

#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// The shader; with one file, verifies the fix `sdf-normals fix` would make. With two,
    /// compares them (original first). With a directory (searched as `check` does) or more
    /// than two files, verifies each file's fix (or, with `--against`, each file against its
    /// committed version) and ends with one summary.
    #[arg(required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    /// A Shadertoy Common tab, prepended to both shaders.
    #[arg(long, value_name = "FILE")]
    pub common: Option<PathBuf>,
    /// Frames a whole shader (a JSON export or a shader folder) is rendered over from a reset,
    /// all its passes together, when its Image output is compared (frames 0, N/2 and N-1).
    #[arg(long, value_name = "N", default_value_t = sdf_normals::verify::multipass::DEFAULT_FRAMES,
          value_parser = clap::value_parser!(u16).range(1..))]
    pub shader_frames: u16,
    /// Render size.
    #[arg(long, value_name = "WxH", default_value = "320x180", value_parser = parse_size)]
    pub size: (u32, u32),
    /// iTime of each compared frame (comma-separated); default 0,1.7,4.2.
    #[arg(long, value_delimiter = ',', value_name = "SECONDS")]
    pub time: Vec<f32>,
    /// iFrame of each compared frame; default iTime*60.
    #[arg(long, value_delimiter = ',', value_name = "N")]
    pub frame: Vec<i32>,
    /// `N=2d|cube|3d` to choose how channel N is sampled, or `N=path.png` to load an image.
    #[arg(long, value_name = "N=KIND|PATH")]
    pub channel: Vec<String>,
    /// Where the normal probe's points come from.
    #[arg(long, value_enum, default_value_t = Probe::Camera)]
    pub probe: Probe,
    /// Radius of the sphere of viewpoints (`--probe sphere`, and the fallback).
    #[arg(long, default_value_t = 4.0)]
    pub probe_radius: f32,
    /// Rays cast from the sphere of viewpoints.
    #[arg(long, default_value_t = 65_536)]
    pub probe_rays: u32,
    /// Largest channel difference (of 255) for two pixels to match.
    #[arg(long, default_value_t = 25)]
    pub tolerance_channel: u8,
    /// Radius in pixels of the neighbourhood searched for a match.
    #[arg(long, default_value_t = 4)]
    pub tolerance_radius: u32,
    /// Largest median angle between the two normal functions, in degrees.
    #[arg(long, default_value_t = 0.05)]
    pub max_p50: f64,
    /// Largest 99th-percentile angle between the two normal functions, in degrees.
    #[arg(long, default_value_t = 0.5)]
    pub max_p99: f64,
    /// Write original, rewritten and difference PNGs here (by default only when a frame differs).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Seconds each GPU job (one shader's frames, or one step of the normal probe; with a
    /// browser backend, each backend's run: both shaders, every frame, the probe) may take before it is
    /// killed; the verdict is then `unverified` (exit 3), naming the job and what was compared
    /// before.
    #[arg(long, default_value_t = 60, value_name = "SECS")]
    pub timeout: u64,
    /// Use the Vulkan adapter whose name contains this (default: the CPU adapter, lavapipe).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Where to render: lavapipe (the default), Chromium's WebGL2 or WebGPU, or all three.
    #[arg(long, value_enum, default_value_t = BackendArg::Lavapipe)]
    pub backend: BackendArg,
    /// The Chromium executable for `--backend webgl2|webgpu|all` (default:
    /// $SDF_NORMALS_CHROMIUM, else `chromium` on PATH).
    #[arg(long, value_name = "PATH")]
    pub chromium: Option<PathBuf>,
    /// Verify the fix including unsafe fixes.
    #[arg(long)]
    pub unsafe_fixes: bool,
    /// With one file: compare the file with its version at this git revision (default
    /// `HEAD`; a revision is given as `--against=REV`), e.g. after an in-place `fix`.
    #[arg(
        long,
        value_name = "REV",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "HEAD"
    )]
    pub against: Option<String>,
    /// The configuration that governs a directory's files and may bind a shader folder's
    /// channels (`[shaders]`), as for `check`.
    #[command(flatten)]
    pub config: super::paths::ConfigArgs,
}

/// The text of `path` at git revision `rev`, from the repository the file is in.
fn at_revision(path: &std::path::Path, rev: &str) -> Result<SourceFile, String> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let name = path
        .file_name()
        .ok_or("--against needs a file")?
        .to_string_lossy();
    let out = std::process::Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["show", &format!("{rev}:./{name}")])
        .output()
        .map_err(|e| format!("--against: could not run git: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "--against {rev}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8(out.stdout)
        .map_err(|_| format!("--against {rev}: the old file is not UTF-8"))?;
    Ok(SourceFile::new(
        format!("{} at {rev}", path.display()),
        text,
    ))
}

/// `verify FILE`: the fix `fix` would make, or with `--against` the file against `rev`.
fn verify_file(
    path: &std::path::Path,
    file: &SourceFile,
    common: Option<&SourceFile>,
    args: &VerifyArgs,
    opts: &VerifyOptions,
    worker: &Worker,
) -> Result<verify::VerifyReport, VerifyError> {
    let Some(rev) = &args.against else {
        return verify::verify_fix(file, common, args.unsafe_fixes, opts, worker);
    };
    let old = at_revision(path, rev).map_err(VerifyError::Io)?;
    if old.text() == file.text() {
        return Err(VerifyError::NothingToVerify(format!(
            "{}: nothing was compared: the file is the same as at {rev}",
            file.name()
        )));
    }
    verify::verify_pair(
        &Shader {
            file: old,
            common: common.cloned(),
        },
        &Shader {
            file: file.clone(),
            common: common.cloned(),
        },
        None,
        opts,
        worker,
    )
}

/// `verify DIR...` (or more than two files): each file on its own, then one summary. Exit 2
/// when any file could not be verified (an error), else 1 when any is different, else 3 when
/// any is unverified, else 0 (files with nothing to compare do not fail the run, as with one
/// file).
fn run_batch(
    args: &VerifyArgs,
    opts: &VerifyOptions,
    common: Option<&SourceFile>,
    worker: &Worker,
) -> i32 {
    let mut resolver = match args.config.resolver() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let (targets, path_errors) = match super::paths::expand(&args.files, &mut resolver) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let json = args.format == Format::Json;
    let mut entries = Vec::new();
    let (mut identical, mut within, mut different, mut nothing, mut errors) = (0, 0, 0, 0, 0);
    let mut unverified = 0;
    let mut human = String::new();
    for e in &path_errors {
        let message = e.describe();
        eprintln!("error: {message}");
        errors += 1;
        entries.push(serde_json::json!({
            "path": e.path.display().to_string(), "status": "error", "message": message,
        }));
    }
    // A shader folder's Common tab goes with its passes; it is not verified as a pass.
    let folder_commons: Vec<String> = targets
        .iter()
        .filter_map(|t| t.pass.as_ref()?.pass.common_file.clone())
        .collect();
    let mut failed: Vec<String> = Vec::new();
    for t in &targets {
        let path = match &t.input {
            super::paths::Input::File { path, .. } => path.clone(),
            super::paths::Input::Stdin => {
                eprintln!("error: verify reads files, not standard input");
                return EXIT_ERROR;
            }
        };
        if t.pass.is_none() && folder_commons.contains(&path.display().to_string()) {
            continue;
        }
        let pass = t.pass.as_deref();
        // A pass of a whole shader is verified on its own, with its shader's Common pass: an
        // export's (`t.common`), a folder's `common.glsl`, else `--common`.
        let own_common = match (&t.common, pass.and_then(|p| p.pass.common_file.as_deref())) {
            (Some(c), _) => Ok(Some((**c).clone())),
            (None, Some(f)) => SourceFile::load(std::path::Path::new(f))
                .map(Some)
                .map_err(|e| VerifyError::Io(e.to_string())),
            (None, None) => Ok(None),
        };
        let name = match pass.and_then(|p| p.source.as_ref()) {
            Some(src) => src.name().to_string(),
            None => path.display().to_string(),
        };
        let result = own_common.and_then(|own| {
            let common = own.as_ref().or(common);
            if pass.is_some_and(|p| p.source.is_some()) && args.against.is_some() {
                return Err(VerifyError::Io(
                    "--against reads a revision of a GLSL file, not of a JSON export".into(),
                ));
            }
            super::multipass::load(&path, pass)
                .map_err(VerifyError::Io)
                .and_then(|file| verify_file(&path, &file, common, args, opts, worker))
        });
        let entry = match result {
            Ok(report) => {
                match report.verdict {
                    Verdict::Identical => identical += 1,
                    Verdict::WithinTolerance => within += 1,
                    Verdict::Different => different += 1,
                    Verdict::Unverified => unverified += 1,
                }
                human.push_str(&report.human());
                serde_json::json!({
                    "path": name, "status": report.verdict.to_string(), "report": report,
                })
            }
            Err(VerifyError::NothingToVerify(m)) => {
                nothing += 1;
                human.push_str(&format!("{m}\n"));
                serde_json::json!({ "path": name, "status": "nothing compared", "message": m })
            }
            Err(e) => {
                errors += 1;
                failed.push(name.clone());
                let m = format!("{name}: {e}");
                if !json {
                    eprintln!("error: {m}");
                }
                serde_json::json!({ "path": name, "status": "error", "message": m })
            }
        };
        entries.push(entry);
    }
    // A whole shader is also rendered whole: its passes together over frames, the final
    // Image output compared (sdf_normals::verify::multipass).
    // With --against each pass is compared with its revision; there is no fix to render whole.
    let wholes = args.files.iter().filter(|_| args.against.is_none());
    for path in wholes {
        // A path that is not a whole shader has had its entries above; one whose
        // configuration cannot be read stopped the run in `expand`.
        if !super::multipass::is_whole_shader(path, &mut resolver).unwrap_or(false) {
            continue;
        }
        let shown = super::paths::tidy(path).display().to_string();
        let name = format!("{shown} (whole shader)");
        // This render has no watchdog: a pass the watched per-pass step could not verify (a
        // render that did not finish, a pass that does not compile) is not rendered again.
        let of_it = |f: &String| {
            f.strip_prefix(shown.as_str())
                .is_some_and(|rest| rest.starts_with('/') || rest.starts_with(" ["))
        };
        let result = if failed.iter().any(of_it) {
            Err("not rendered whole: a pass of it could not be verified (above)".to_string())
        } else {
            super::multipass::read_whole(path, &mut resolver)
                .map_err(|e| e.describe())
                .and_then(|w| {
                    sdf_normals::verify::multipass::verify_shader(
                        &w.shader,
                        &w.sources,
                        (opts.width, opts.height),
                        usize::from(args.shader_frames),
                        &opts.tolerance,
                        args.unsafe_fixes,
                    )
                })
        };
        let entry = match result {
            Ok(Some(report)) => {
                match report.verdict {
                    Verdict::Identical => identical += 1,
                    Verdict::WithinTolerance => within += 1,
                    Verdict::Different => different += 1,
                    Verdict::Unverified => unverified += 1,
                }
                human.push_str(&whole_shader_human(&name, &report));
                serde_json::json!({
                    "path": name, "status": report.verdict.to_string(), "report": report,
                })
            }
            Ok(None) => {
                nothing += 1;
                let m = format!(
                    "{name}: nothing was compared: `fix` changes no pass the Image pass needs"
                );
                human.push_str(&format!("{m}\n"));
                serde_json::json!({ "path": name, "status": "nothing compared", "message": m })
            }
            Err(e) => {
                errors += 1;
                let m = format!("{name}: {e}");
                if !json {
                    eprintln!("error: {m}");
                }
                serde_json::json!({ "path": name, "status": "error", "message": m })
            }
        };
        entries.push(entry);
    }
    opts.progress.0.finish();
    let files = entries.len();
    let summary = format!(
        "verified {files} file{}: {identical} identical, {within} within tolerance, {different} different, {unverified} unverified, {nothing} with nothing compared, {errors} not verified (errors)",
        if files == 1 { "" } else { "s" }
    );
    if json {
        let doc = serde_json::json!({
            "files": entries,
            "summary": {
                "files": files, "identical": identical, "within_tolerance": within,
                "different": different, "unverified": unverified,
                "nothing_compared": nothing, "errors": errors,
            },
        });
        super::output::print(&format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).expect("json")
        ));
    } else {
        super::output::print(&format!("{human}{summary}\n"));
    }
    if errors > 0 {
        EXIT_ERROR
    } else if different > 0 {
        EXIT_FINDINGS
    } else if unverified > 0 {
        EXIT_UNVERIFIED
    } else {
        EXIT_OK
    }
}

/// The human lines of a whole shader's verification.
fn whole_shader_human(name: &str, r: &sdf_normals::verify::multipass::ShaderReport) -> String {
    let passes: Vec<String> = r
        .passes
        .iter()
        .map(|(p, changed)| format!("{p}{}", if *changed { " (fixed)" } else { "" }))
        .collect();
    let mut out = format!(
        "verify {name}: {} rendered together over {} frames from a reset, the Image output compared\n",
        passes.join(", "),
        r.frames_rendered
    );
    for f in &r.frames {
        out.push_str(&format!(
            "  frame {:>4}: {:<17} {:>6} pixels differ, max {}/255, {} / {} bad\n",
            f.frame,
            f.verdict.to_string(),
            f.differing_pixels,
            f.max_channel_diff,
            f.bad_pixels[0],
            f.bad_pixels[1]
        ));
    }
    out.push_str(&format!(
        "  time: {:.0} ms for both renders\nverdict: {}\n",
        r.render_ms, r.verdict
    ));
    out
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 320x180")?;
    let w: u32 = w.parse().map_err(|_| "bad width")?;
    let h: u32 = h.parse().map_err(|_| "bad height")?;
    if w == 0 || h == 0 || w > 4096 || h > 4096 {
        return Err("width and height must be 1..=4096".into());
    }
    Ok((w, h))
}

fn options(args: &VerifyArgs) -> Result<VerifyOptions, String> {
    let mut opts = VerifyOptions {
        width: args.size.0,
        height: args.size.1,
        ..VerifyOptions::default()
    };
    opts.frames = match (args.time.is_empty(), args.frame.is_empty()) {
        (true, true) => verify::default_frames(),
        (false, true) => args
            .time
            .iter()
            .map(|&t| (t, (t * 60.0).round() as i32))
            .collect(),
        (true, false) => args.frame.iter().map(|&f| (f as f32 / 60.0, f)).collect(),
        (false, false) if args.time.len() == args.frame.len() => args
            .time
            .iter()
            .copied()
            .zip(args.frame.iter().copied())
            .collect(),
        _ => return Err("--time and --frame need the same number of values".into()),
    };
    for c in &args.channel {
        let (n, what) = c.split_once('=').ok_or(format!(
            "--channel {c}: expected N=2d|cube|3d or N=path.png"
        ))?;
        let n: u8 = n
            .trim()
            .parse()
            .ok()
            .filter(|n| *n < 4)
            .ok_or(format!("--channel {c}: channel must be 0..3"))?;
        match ChannelKind::parse(what) {
            Some(kind) => opts.channel_kinds.push((n, kind)),
            None => opts.channel_files.push((n, PathBuf::from(what))),
        }
    }
    opts.tolerance.channel = args.tolerance_channel;
    opts.tolerance.radius = args.tolerance_radius;
    opts.limits = NormalLimits {
        p50_deg: args.max_p50,
        p99_deg: args.max_p99,
    };
    opts.probe = match args.probe {
        Probe::Camera => ProbeMode::Camera,
        Probe::Sphere => ProbeMode::Sphere(Sphere {
            radius: args.probe_radius,
            rays: args.probe_rays,
        }),
        Probe::Off => ProbeMode::Off,
    };
    opts.out_dir = args.out.clone();
    opts.backend = match args.backend {
        BackendArg::Lavapipe => Backend::Lavapipe,
        BackendArg::Webgl2 => Backend::WebGl2,
        BackendArg::Webgpu => Backend::WebGpu,
        BackendArg::All => Backend::All,
    };
    opts.chromium = args.chromium.clone();
    opts.browser_timeout = Duration::from_secs(args.timeout);
    Ok(opts)
}

pub fn run(args: VerifyArgs) -> i32 {
    let mut opts = match options(&args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    opts.progress = verify::ProgressSink(std::sync::Arc::new(super::progress::Reporter::new(
        "verify", false,
    )));
    let code = run_with(&args, &opts);
    opts.progress.0.finish();
    code
}

fn run_with(args: &VerifyArgs, opts: &VerifyOptions) -> i32 {
    let load = |p: &PathBuf| SourceFile::load(p).map_err(|e| e.to_string());
    let common = match args.common.as_ref().map(load).transpose() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: --common {e}");
            return EXIT_ERROR;
        }
    };
    let worker = match Worker::current_exe() {
        Ok(w) => w
            .with_timeout(Duration::from_secs(args.timeout))
            .with_options(GpuOptions {
                adapter: args.adapter.clone(),
                shader_cache: ShaderCache::Default,
            }),
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    // A directory, more than two files, or two files each against a revision: one at a time.
    let batch = args.files.len() > 2
        || args
            .files
            .iter()
            .any(|p| p.is_dir() || sdf_normals::multipass::is_export(p))
        || (args.files.len() == 2 && args.against.is_some());
    if batch {
        return run_batch(args, opts, common.as_ref(), &worker);
    }
    let files: Result<Vec<SourceFile>, String> = args.files.iter().map(load).collect();
    let files = match files {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let result = match files.as_slice() {
        [one] => verify_file(&args.files[0], one, common.as_ref(), args, opts, &worker),
        [a, b] => verify::verify_pair(
            &Shader {
                file: a.clone(),
                common: common.clone(),
            },
            &Shader {
                file: b.clone(),
                common: common.clone(),
            },
            None,
            opts,
            &worker,
        ),
        _ => unreachable!("clap takes one or two files"),
    };
    opts.progress.0.finish();
    match result {
        Ok(report) => {
            match args.format {
                Format::Human => super::output::print(&report.human()),
                Format::Json => super::output::print(&format!(
                    "{}\n",
                    serde_json::to_string_pretty(&report).expect("json")
                )),
            }
            match report.verdict {
                Verdict::Different => EXIT_FINDINGS,
                Verdict::Unverified => EXIT_UNVERIFIED,
                Verdict::Identical | Verdict::WithinTolerance => EXIT_OK,
            }
        }
        Err(VerifyError::NothingToVerify(m)) => {
            super::output::print(&format!("{m}\n"));
            EXIT_OK
        }
        Err(VerifyError::Emit { file, diagnostics }) => {
            let source = files
                .iter()
                .find(|f| file.starts_with(f.name()))
                .cloned()
                .unwrap_or_else(|| files[0].clone());
            let set = SourceSet::new(&source, common.as_ref());
            for d in &diagnostics {
                super::output::print(&sdf_normals::printer::human::render(d, &set));
            }
            eprintln!("error: {file} does not compile");
            EXIT_ERROR
        }
        Err(VerifyError::BrowserCompile { backend, file, log }) => {
            super::output::print(&format!("{log}\n"));
            eprintln!("error: {file} does not compile in {backend} (the browser's log above)");
            EXIT_ERROR
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_ERROR
        }
    }
}
