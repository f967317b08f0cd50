//! `sdf-normals measure`.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, ValueEnum};

use super::paths;
use super::{EXIT_ERROR, EXIT_FINDINGS, EXIT_OK};
use sdf_normals::gpu::{GpuError, GpuOptions, ShaderCache, Worker};
use sdf_normals::measure::{
    self, plot, table, MeasureError, MeasureOptions, PointsSource, Progress, ReferenceChoice,
    Runners, SdfChoice,
};
use sdf_normals::source::SourceFile;

pub use super::HumanOrJson as Format;

#[derive(Debug, Clone, Copy, ValueEnum, Default, PartialEq, Eq)]
pub enum ReferenceArg {
    /// f64 on the CPU when the SDF allows, else an f32 fit on the GPU.
    #[default]
    Auto,
    Cpu,
    Gpu,
}

#[derive(Debug, Args)]
pub struct MeasureArgs {
    /// The shader (a Shadertoy image pass); `-` reads standard input.
    pub path: PathBuf,
    /// `[epsilon]` bounds come from the nearest `sdf-normals.toml`, as for `check`.
    #[command(flatten)]
    pub config: paths::ConfigArgs,
    /// The p99 angular error (degrees) the recommended estimator must meet.
    #[arg(long, value_name = "DEG", default_value_t = 0.5)]
    pub max_error: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Write error-vs-epsilon and error-vs-cost plots (SVG and PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Where to measure and how many points: `camera` (default: where the scene's own render
    /// calls its normal function), `sphere` (probe rays from a sphere of viewpoints), and/or a
    /// count (default 512). Repeat or comma-separate to give both: `--points sphere,256`.
    #[arg(long, value_name = "camera|sphere|N", value_delimiter = ',', value_parser = parse_points)]
    pub points: Vec<PointsArg>,
    /// A Shadertoy Common tab, prepended as Shadertoy does.
    #[arg(long, value_name = "FILE")]
    pub common: Option<PathBuf>,
    /// The normal function whose SDF call is measured (default: the first found).
    #[arg(long, value_name = "NAME")]
    pub function: Option<String>,
    /// Measure this SDF function (one vec3 argument) instead of the one the normal calls.
    #[arg(long, value_name = "NAME")]
    pub sdf: Option<String>,
    /// Fixed epsilons to sweep (comma-separated; default 13 values from 1e-7 to 1e-1).
    #[arg(long, value_delimiter = ',', value_name = "EPS")]
    pub epsilons: Vec<f64>,
    /// Coefficients k of adaptive epsilons k*t (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "K")]
    pub adaptive_k: Vec<f64>,
    /// iTime of the measured frame.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub time: f32,
    /// Distance from the origin of the probe rays' viewpoints.
    #[arg(long, value_name = "R", default_value_t = 6.0)]
    pub view_distance: f64,
    /// Cold-compile rounds per estimator for the cost columns (medians are reported).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub cost_rounds: usize,
    /// Skip the cost measurement.
    #[arg(long)]
    pub no_cost: bool,
    /// Cost every form, not only those whose cost can change the recommendation (the forms it
    /// weighs, yours and the tetrahedron in both spellings).
    #[arg(long)]
    pub cost_all: bool,
    /// Skip the extremes.
    #[arg(long)]
    pub no_extremes: bool,
    /// How the reference normal is computed.
    #[arg(long, value_enum, default_value_t = ReferenceArg::Auto)]
    pub reference: ReferenceArg,
    /// Also print the error of every estimator at every epsilon.
    #[arg(long)]
    pub sweep: bool,
    /// Seconds each GPU job may take before its worker is killed.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    pub timeout: f64,
    /// Vulkan adapter (case-insensitive substring of its name; default: prefer lavapipe).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// One value of `--points`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointsArg {
    Source(PointsSource),
    Count(usize),
}

fn parse_points(s: &str) -> Result<PointsArg, String> {
    match s.trim() {
        "camera" => Ok(PointsArg::Source(PointsSource::Camera)),
        "sphere" => Ok(PointsArg::Source(PointsSource::Sphere)),
        n => n.parse().map(PointsArg::Count).map_err(|_| {
            format!("`{n}` is neither a point count nor a source (`camera` or `sphere`)")
        }),
    }
}

/// The count and the source `--points` gives (the last of each wins).
fn points_of(args: &[PointsArg]) -> (usize, PointsSource) {
    let mut count = 512;
    let mut source = PointsSource::Camera;
    for a in args {
        match *a {
            PointsArg::Source(s) => source = s,
            PointsArg::Count(n) => count = n,
        }
    }
    (count, source)
}

fn load(path: &std::path::Path, config: &paths::ConfigArgs) -> Result<SourceFile, String> {
    if path.as_os_str() == "-" {
        return SourceFile::read_stdin().map_err(|e| e.to_string());
    }
    // A folder the configuration binds ([shaders]) is a shader folder too.
    let whole = config
        .resolver()
        .map_err(Into::into)
        .and_then(|mut r| super::multipass::is_whole_shader(path, &mut r))
        .map_err(|e| e.describe())?;
    if whole {
        return Err(format!(
            "{}: measure takes one pass as GLSL, not a whole shader folder: give a pass file of \
             it (`buffer_a.glsl`; its `common.glsl` is found beside it)",
            path.display()
        ));
    }
    SourceFile::load(path).map_err(|e| e.to_string())
}

/// The pass of a JSON export that `measure` takes: the first Image or Buffer pass (in the
/// export's order) with a normal function (named `function`, when given), its code under the
/// export's path (so that the printed `fix --estimator ... shader.json` applies to the
/// export), the shader's Common pass, and which pass it is.
fn export_pass(
    path: &std::path::Path,
    function: Option<&str>,
) -> Result<
    (
        SourceFile,
        Option<SourceFile>,
        sdf_normals::multipass::PassRef,
    ),
    String,
> {
    let targets = super::multipass::export_passes(path).map_err(|e| e.describe())?;
    for t in &targets {
        let Some(src) = &t.pass.source else {
            continue;
        };
        let common = t.common.as_deref();
        let report = sdf_normals::check::check_file(
            src,
            common,
            &sdf_normals::check::CheckOptions::default(),
        );
        if report
            .normals
            .iter()
            .any(|n| function.is_none_or(|f| n.function == f))
        {
            let file = SourceFile::new(path.display().to_string(), src.text());
            return Ok((file, common.cloned(), t.pass.pass.clone()));
        }
    }
    Err(format!(
        "{}: no Image or Buffer pass of the export has a normal function{}",
        path.display(),
        function.map_or(String::new(), |f| format!(" named `{f}`"))
    ))
}

pub fn run(args: MeasureArgs) -> i32 {
    if !(args.timeout.is_finite() && args.timeout > 0.0) {
        eprintln!("error: --timeout must be a positive number of seconds");
        return EXIT_ERROR;
    }
    // A JSON export: one of its passes, with the export's Common pass as its Common tab.
    let export = if sdf_normals::multipass::is_export(&args.path) {
        match export_pass(&args.path, args.function.as_deref()) {
            Ok(found) => Some(found),
            Err(e) => {
                eprintln!("error: {e}");
                return EXIT_ERROR;
            }
        }
    } else {
        None
    };
    let file = match &export {
        Some((file, _, pass)) => {
            eprintln!(
                "note: measuring the `{}` pass of {} (line numbers are the pass's)",
                pass.name,
                args.path.display()
            );
            file.clone()
        }
        None => match load(&args.path, &args.config) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("error: {e}");
                return EXIT_ERROR;
            }
        },
    };
    let common = match paths::load_common(args.common.as_deref()) {
        Ok(c) => c,
        Err(line) => {
            eprintln!("{line}");
            return EXIT_ERROR;
        }
    };
    // The recommendation respects the epsilon bounds `check` applies to this file.
    let stdin = args.path.as_os_str() == "-";
    let config_at = if stdin {
        std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
    } else {
        args.path.clone()
    };
    let config = match args
        .config
        .resolver()
        .and_then(|mut r| r.for_path(&config_at, stdin))
    {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let epsilon_bounds = config.rules.epsilon;
    // `--common` wins; else the Common tab `check` would use for this file.
    let common = match (common, stdin) {
        (Some(c), _) => Some(c),
        (None, _) if export.is_some() => export.as_ref().and_then(|(_, c, _)| c.clone()),
        (None, true) => None,
        (None, false) => match config
            .common_for(&args.path)
            .and_then(|t| t.map(|t| t.load()).transpose())
        {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return EXIT_ERROR;
            }
        },
    };
    let choice = SdfChoice {
        normal_function: args.function.clone(),
        sdf: args.sdf.clone(),
    };
    let scene = match measure::load_scene(&file, common.as_ref(), &choice) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let worker = match Worker::current_exe() {
        Ok(w) => w.with_timeout(Duration::from_secs_f64(args.timeout)),
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let eval = worker.clone().with_options(GpuOptions {
        adapter: args.adapter.clone(),
        shader_cache: ShaderCache::Default,
    });
    // Cost renders run one per core at once (MeasureOptions::cost_parallel): one rasterizer
    // thread each, so that two renders do not share a core and time each other's frames.
    let cold = worker
        .with_options(GpuOptions {
            adapter: args.adapter.clone(),
            shader_cache: ShaderCache::Fresh,
        })
        .with_env("LP_NUM_THREADS", "1");
    let defaults = MeasureOptions::default();
    let opts = MeasureOptions {
        points: points_of(&args.points).0,
        points_source: points_of(&args.points).1,
        epsilons: if args.epsilons.is_empty() {
            defaults.epsilons.clone()
        } else {
            args.epsilons.clone()
        },
        adaptive_k: if args.adaptive_k.is_empty() {
            defaults.adaptive_k.clone()
        } else {
            args.adaptive_k.clone()
        },
        max_error_deg: args.max_error,
        time: args.time,
        view_distance: args.view_distance,
        extremes: !args.no_extremes,
        cost: !args.no_cost,
        cost_rounds: args.cost_rounds.max(1),
        cost_all: args.cost_all,
        reference: match args.reference {
            ReferenceArg::Auto => ReferenceChoice::Auto,
            ReferenceArg::Cpu => ReferenceChoice::Cpu,
            ReferenceArg::Gpu => ReferenceChoice::Gpu,
        },
        epsilon_bounds,
        ..defaults
    };
    let progress = super::progress::Reporter::new("measure", args.quiet);
    let result = measure::measure(
        &scene,
        &opts,
        Runners {
            eval: &eval,
            cold: &cold,
        },
        &progress,
    );
    progress.finish();
    let mut report = match result {
        Ok(r) => r,
        Err(MeasureError::Gpu(GpuError::NoDevice)) => {
            eprintln!("error: {}", GpuError::NoDevice);
            return EXIT_ERROR;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    report.pass = export.map(|(_, _, pass)| pass);
    if let Some(dir) = &args.plot {
        if let Err(e) = plot::write_plots(&report, dir) {
            eprintln!("error: --plot: {e}");
            return EXIT_ERROR;
        }
    }
    let text = match args.format {
        Format::Json => report.to_json(),
        Format::Human => table::render(&report, args.sweep),
    };
    if let Err(e) = std::io::stdout().lock().write_all(text.as_bytes()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("error: writing output: {e}");
        }
        return EXIT_ERROR;
    }
    if report.recommendation.meets_bound {
        EXIT_OK
    } else {
        EXIT_FINDINGS
    }
}
