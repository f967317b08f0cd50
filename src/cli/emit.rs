//! `sdf-normals emit`: a Shadertoy pass (or a Vulkan GLSL shader) to SPIR-V or WGSL through
//! naga, with the harness and gap passes of [`sdf_normals::harness`].
//!
//! Exit codes, as for the other commands: 0 compiled (or `--harness` printed); 2 the shader does
//! not compile (diagnostics on stderr, naga panics included as internal errors) or a file could
//! not be read or written.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use sdf_normals::diagnostic::{Diagnostic, SourceSet};
use sdf_normals::emit;
use sdf_normals::glsl::shadertoy::ChannelKind;
use sdf_normals::harness::{self, HarnessOptions};
use sdf_normals::printer::human;
use sdf_normals::source::SourceFile;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    Spirv,
    Wgsl,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    Text,
    Json,
}

/// When to colour the diagnostics on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Color {
    #[default]
    Auto,
    Always,
    Never,
}

/// Exit code of a successful run.
pub const EXIT_OK: i32 = 0;
/// Exit code when the shader does not compile or a file cannot be read or written.
pub const EXIT_ERROR: i32 = 2;

/// Compile a Shadertoy pass to SPIR-V or WGSL with naga.
#[derive(Debug, Args)]
pub struct EmitArgs {
    /// The shaders: Shadertoy Image passes (`mainImage`) or Vulkan GLSL files with `main()`.
    /// With several, each is compiled on its own (the same `--common` and `--channel` for all)
    /// and `-o` names a directory.
    #[arg(required = true, num_args = 1.., value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// What to write.
    #[arg(long, value_enum, default_value_t = Target::Spirv)]
    pub target: Target,
    /// Output file (`-` for stdout), or a directory (existing, or with several files: created)
    /// that gets `NAME.spv` / `NAME.wgsl` per file. Default: SPIR-V next to each FILE as
    /// `.spv`; WGSL to stdout for one file, next to each FILE as `.wgsl` for several.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// The Shadertoy Common tab, prepended to the pass.
    #[arg(long, value_name = "FILE")]
    pub common: Option<PathBuf>,
    /// How channel N is sampled, overriding inference: `N=2d`, `N=cube` or `N=3d` (repeatable).
    #[arg(long = "channel", value_name = "N=KIND", value_parser = parse_channel)]
    pub channels: Vec<(u8, ChannelKind)>,
    /// Print the wrapped GLSL that naga compiles (after the gap passes) instead of compiling.
    #[arg(long)]
    pub harness: bool,
    /// Report the inputs the pass uses and the gap passes applied, on stderr.
    #[arg(short, long)]
    pub verbose: bool,
    /// Format of that report (implies it).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub report: Option<ReportFormat>,
    /// When to colour diagnostics.
    #[arg(long, value_enum, default_value_t = Color::Auto)]
    pub color: Color,
    /// The configuration that may bind a shader folder's channels (`[shaders]`).
    #[command(flatten)]
    pub config: super::paths::ConfigArgs,
}

fn parse_channel(s: &str) -> Result<(u8, ChannelKind), String> {
    let (n, kind) = s
        .split_once('=')
        .ok_or_else(|| format!("expected N=KIND (like 0=cube), got `{s}`"))?;
    let index: u8 = n
        .trim()
        .parse()
        .ok()
        .filter(|i| *i < harness::inputs::CHANNELS)
        .ok_or_else(|| format!("channel must be 0 to 3, got `{n}`"))?;
    let kind = ChannelKind::parse(kind.trim())
        .ok_or_else(|| format!("channel kind must be 2d, cube or 3d, got `{kind}`"))?;
    Ok((index, kind))
}

fn print_diagnostics(diags: &[Diagnostic], files: &SourceSet, color: Color) {
    let colored = match color {
        Color::Always => true,
        Color::Never => false,
        Color::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    };
    if colored {
        let mut out = termcolor::StandardStream::stderr(termcolor::ColorChoice::Always);
        for d in diags {
            if human::render_colored(d, files, &mut out).is_err() {
                eprint!("{}", human::render(d, files));
            }
        }
    } else {
        for d in diags {
            eprint!("{}", human::render(d, files));
        }
    }
}

fn write_output(path: Option<&Path>, bytes: &[u8]) -> Result<(), String> {
    match path {
        None => std::io::stdout()
            .write_all(bytes)
            .map_err(|e| format!("stdout: {e}")),
        Some(p) if p == Path::new("-") => std::io::stdout()
            .write_all(bytes)
            .map_err(|e| format!("stdout: {e}")),
        Some(p) => {
            // `-o out/scene.spv` into a folder that does not exist yet creates it.
            if let Some(dir) = p
                .parent()
                .filter(|d| !d.as_os_str().is_empty() && !d.exists())
            {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            std::fs::write(p, bytes).map_err(|e| format!("{}: {e}", p.display()))
        }
    }
}

/// Writes `bytes` to `path` (standard output for `None` or `-`) and says on stderr where a
/// file went (`wrote scene.spv`), since the default place is beside the input; the exit code.
fn write_and_announce(path: Option<&Path>, bytes: &[u8]) -> i32 {
    match write_output(path, bytes) {
        Ok(()) => {
            if let Some(p) = path.filter(|p| *p != Path::new("-")) {
                eprintln!("wrote {}", p.display());
            }
            EXIT_OK
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_ERROR
        }
    }
}

/// `-o out/` (with a trailing separator) names a folder even before it exists.
fn names_a_folder(o: &Path) -> bool {
    o.as_os_str()
        .to_string_lossy()
        .ends_with(std::path::is_separator)
}

/// The extension of what `args` writes.
fn extension(args: &EmitArgs) -> &'static str {
    match (args.harness, args.target) {
        (true, _) => "harness.glsl",
        (false, Target::Spirv) => "spv",
        (false, Target::Wgsl) => "wgsl",
    }
}

/// Compiles one pass of a whole shader with its Common tab, each channel that reads a buffer
/// sampled as 2D (and those the binding table names a kind for, as it says): the module's
/// bytes and the harness's report, or the exit code.
fn compile_pass(
    args: &EmitArgs,
    user: &SourceFile,
    common: Option<&SourceFile>,
    channels: &[(u8, ChannelKind)],
) -> Result<(Vec<u8>, serde_json::Value), i32> {
    // Flags override the binding table, as they override inference.
    let mut all: Vec<(u8, ChannelKind)> = channels
        .iter()
        .filter(|(n, _)| !args.channels.iter().any(|(m, _)| m == n))
        .copied()
        .collect();
    all.extend(args.channels.iter().copied());
    match compile(args, user, common, &all)? {
        Compiled::Module(bytes, report) => Ok((bytes, report)),
        Compiled::Harness(_) => unreachable!("--harness is refused for a whole shader"),
    }
}

/// Where the output of `file` goes when `dir` is the output directory.
fn in_dir(dir: &Path, file: &Path, args: &EmitArgs) -> PathBuf {
    let stem = file
        .file_stem()
        .unwrap_or(file.as_os_str())
        .to_string_lossy();
    dir.join(format!("{stem}.{}", extension(args)))
}

/// Runs `emit` and returns the exit code: 0 when every file compiled (and was written), else 2.
pub fn run(args: EmitArgs) -> i32 {
    let several = args.files.len() > 1;
    let to_dir = match args.output.as_deref() {
        Some(o) if o != Path::new("-") && (o.is_dir() || several || names_a_folder(o)) => {
            Some(o.to_path_buf())
        }
        _ => None,
    };
    if several {
        let refuse = if args.harness {
            Some("--harness prints one file's harness: give one FILE".to_string())
        } else if args.output.as_deref() == Some(Path::new("-")) {
            Some("several files cannot all go to stdout: give -o DIR".to_string())
        } else {
            None
        };
        if let Some(message) = refuse {
            eprintln!("error: {message}");
            return EXIT_ERROR;
        }
        // Two inputs with one name would overwrite each other's output.
        let mut outs: Vec<PathBuf> = Vec::new();
        for f in &args.files {
            let out = match to_dir.as_deref() {
                Some(d) => in_dir(d, f, &args),
                None => in_dir(f.parent().unwrap_or(Path::new("")), f, &args),
            };
            if outs.contains(&out) {
                eprintln!(
                    "error: two inputs would both write {}: rename one or emit them separately",
                    out.display()
                );
                return EXIT_ERROR;
            }
            outs.push(out);
        }
    }
    if let Some(dir) = to_dir.as_deref().filter(|d| !d.is_dir()) {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("error: {}: {e}", dir.display());
            return EXIT_ERROR;
        }
    }
    let mut code = EXIT_OK;
    // A folder's channels may be bound in the `sdf-normals.toml` above it ([shaders]).
    let mut resolver = match args.config.resolver() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    for file in &args.files {
        match super::multipass::is_whole_shader(file, &mut resolver) {
            Ok(true) => {
                // For a whole shader `-o` always names a folder: it is several modules.
                let dir = to_dir.as_deref().or(args.output.as_deref());
                if emit_shader(&args, file, dir, &mut resolver) != EXIT_OK {
                    code = EXIT_ERROR;
                }
                continue;
            }
            Ok(false) => {}
            Err(e) => {
                super::multipass::print_error(&e);
                code = EXIT_ERROR;
                continue;
            }
        }
        let out = match (&to_dir, several) {
            (Some(d), _) => Some(in_dir(d, file, &args)),
            (None, true) => Some(in_dir(file.parent().unwrap_or(Path::new("")), file, &args)),
            (None, false) => args.output.clone(),
        };
        if run_one(&args, file, out) != EXIT_OK {
            code = EXIT_ERROR;
        }
    }
    code
}

/// One file: compile it and write its output to `out` (or the default place).
fn run_one(args: &EmitArgs, file: &Path, out: Option<PathBuf>) -> i32 {
    let load = |p: &Path| SourceFile::load(p).map_err(|e| e.to_string());
    let user = match load(file) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let common = match args.common.as_deref().map(load).transpose() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let compiled = match compile(args, &user, common.as_ref(), &args.channels) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let (bytes, _) = match compiled {
        Compiled::Harness(h) => {
            return write_and_announce(out.as_deref(), h.text.text().as_bytes())
        }
        Compiled::Module(bytes, report) => (bytes, report),
    };
    let default_out = match args.target {
        Target::Spirv => Some(file.with_extension("spv")),
        Target::Wgsl => None,
    };
    write_and_announce(out.or(default_out).as_deref(), &bytes)
}

/// What [`compile`] made: the harness (`--harness`), or the module's bytes and the harness's
/// report (its inputs and bindings, as `--report json` prints it).
enum Compiled {
    Harness(Box<harness::Harness>),
    Module(Vec<u8>, serde_json::Value),
}

/// Wraps and compiles one pass, printing its diagnostics (and with `--verbose`/`--report` the
/// harness report) on stderr; `Err` is the exit code.
fn compile(
    args: &EmitArgs,
    user: &SourceFile,
    common: Option<&SourceFile>,
    channels: &[(u8, ChannelKind)],
) -> Result<Compiled, i32> {
    let files = SourceSet::new(user, common);
    let opts = HarnessOptions {
        channels: channels.to_vec(),
        ..HarnessOptions::default()
    };
    let mut h = match harness::build(user, common, &opts) {
        Ok(h) => h,
        Err(e) => {
            print_diagnostics(&[e.diagnostic()], &files, args.color);
            return Err(EXIT_ERROR);
        }
    };
    let report = args.report.or(args.verbose.then_some(ReportFormat::Text));
    let print_report = |h: &harness::Harness| match report {
        Some(ReportFormat::Text) => eprint!("{}", harness::report_text(h)),
        Some(ReportFormat::Json) => eprintln!("{}", harness::report_json(h)),
        None => {}
    };
    if args.harness {
        print_report(&h);
        return Ok(Compiled::Harness(Box::new(h)));
    }
    let compiled = emit::compile(&mut h);
    print_report(&h);
    let compiled = match compiled {
        Ok(c) => c,
        Err(e) => {
            print_diagnostics(&e.diagnostics, &files, args.color);
            return Err(EXIT_ERROR);
        }
    };
    let bytes = match args.target {
        Target::Spirv => emit::to_spirv(&compiled).map(|w| emit::spirv_bytes(&w)),
        Target::Wgsl => emit::to_wgsl(&compiled).map(String::into_bytes),
    };
    match bytes {
        Ok(b) => Ok(Compiled::Module(b, harness::report_json(&h))),
        Err(e) => {
            print_diagnostics(&e.diagnostics, &files, args.color);
            Err(EXIT_ERROR)
        }
    }
}

/// `emit` of a whole shader (a JSON export or a shader folder): one module per pass the Image
/// pass needs (the buffers it reads, transitively, and itself), in Shadertoy's frame order,
/// each compiled with the Common pass, and the binding table `passes.json` beside them. Exit 0
/// when every pass compiled and everything was written, else 2 (a pass that does not compile
/// is reported and the others still written; the table is written only when all compiled).
pub(super) fn emit_shader(
    args: &EmitArgs,
    path: &Path,
    to_dir: Option<&Path>,
    resolver: &mut sdf_normals::config::Resolver,
) -> i32 {
    use sdf_normals::glsl::shadertoy::{channel_sampler_binding, channel_texture_binding};
    use sdf_normals::multipass::{PassKind, Source};
    if args.harness {
        eprintln!("error: --harness prints one pass's harness: give the pass's file");
        return EXIT_ERROR;
    }
    if args.output.as_deref() == Some(Path::new("-")) {
        eprintln!("error: a whole shader is several modules: give -o DIR");
        return EXIT_ERROR;
    }
    let whole = match super::multipass::read_whole(path, resolver) {
        Ok(w) => w,
        Err(e) => {
            super::multipass::print_error(&e);
            return EXIT_ERROR;
        }
    };
    let shader = &whole.shader;
    let dir = to_dir.map_or(whole.dir.clone(), Path::to_path_buf);
    let common = shader.common().map(|c| &whole.sources[c.index]);
    let order = shader.frame_order();
    let required = shader.required();
    let mut code = EXIT_OK;
    let mut passes = Vec::new();
    let mut not_emitted = Vec::new();
    for p in &shader.passes {
        let reason = match p.kind {
            PassKind::Common => continue,
            PassKind::Sound | PassKind::Cubemap => "not modelled",
            _ if !required.contains(&p.index) => "the Image pass does not read it",
            _ => continue,
        };
        eprintln!(
            "note: {}: not emitted: {reason}",
            whole.sources[p.index].name()
        );
        not_emitted.push(serde_json::json!({"pass": p.slug(), "name": p.name, "index": p.index, "reason": reason}));
    }
    for &i in &required {
        let p = &shader.passes[i];
        // How each channel is sampled follows from what it reads: a buffer is a 2D texture.
        let kinds: Vec<(u8, ChannelKind)> = p
            .channels
            .iter()
            .map(|c| {
                let kind = match &c.source {
                    Source::Input(k) if k == "cubemap" => ChannelKind::Cube,
                    Source::Input(k) if k == "volume" => ChannelKind::Texture3D,
                    _ => ChannelKind::Texture2D,
                };
                (c.channel, kind)
            })
            .collect();
        let module = format!("{}{}.{}", whole.prefix, p.slug(), extension(args));
        let (bytes, report) = match compile_pass(args, &whole.sources[i], common, &kinds) {
            Ok(x) => x,
            Err(c) => {
                code = c;
                continue;
            }
        };
        if write_and_announce(Some(&dir.join(&module)), &bytes) != EXIT_OK {
            code = EXIT_ERROR;
            continue;
        }
        let position = |j: usize| order.iter().position(|&k| k == j);
        let channels: Vec<serde_json::Value> = p
            .channels
            .iter()
            .map(|c| {
                let (source, previous) = match &c.source {
                    // A buffer rendered later in the frame (or the pass itself) is read as the
                    // previous frame left it.
                    Source::Pass(j) => {
                        (shader.passes[*j].slug(), Some(position(*j) >= position(i)))
                    }
                    Source::Input(k) => (format!("input:{k}"), None),
                };
                serde_json::json!({
                    "channel": c.channel,
                    "source": source,
                    "previous_frame": previous,
                    "texture_binding": channel_texture_binding(c.channel),
                    "sampler_binding": channel_sampler_binding(c.channel),
                })
            })
            .collect();
        passes.push(serde_json::json!({
            "pass": p.slug(), "name": p.name, "index": p.index,
            "kind": p.kind, "module": module, "channels": channels, "harness": report,
        }));
    }
    if code != EXIT_OK {
        return code;
    }
    let table = serde_json::json!({
        "shader": path.display().to_string(),
        "frame_order": required.iter().map(|&i| shader.passes[i].slug()).collect::<Vec<_>>(),
        "passes": passes,
        "not_emitted": not_emitted,
    });
    let text = format!(
        "{}\n",
        serde_json::to_string_pretty(&table).expect("table serializes")
    );
    write_and_announce(
        Some(&dir.join(format!("{}passes.json", whole.prefix))),
        text.as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_channel_overrides() {
        assert_eq!(parse_channel("1=cube"), Ok((1, ChannelKind::Cube)));
        assert!(parse_channel("4=2d").is_err());
        assert!(parse_channel("0=volume")
            .unwrap_err()
            .contains("2d, cube or 3d"));
        assert!(parse_channel("cube").is_err());
    }
}
