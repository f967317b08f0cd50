//! `sdf-normals check`.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use clap::{Args, ValueEnum};
use termcolor::{StandardStream, WriteColor};

use super::paths::{self, Input};
use super::{ColorChoice, EXIT_ERROR, EXIT_FINDINGS, EXIT_OK};
use sdf_normals::check::{self, CheckOptions, FileReport};
use sdf_normals::diagnostic::{Diagnostic, Severity, SourceSet};
use sdf_normals::printer;
use sdf_normals::source::SourceFile;

#[derive(Debug, Clone, Copy, ValueEnum, Default, PartialEq, Eq)]
pub enum Format {
    #[default]
    Human,
    Json,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum FailOn {
    Error,
    Warning,
    Hint,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Shader files or directories (searched for *.glsl, *.frag, *.fs, *.fsh, *.shader); `-` reads standard input.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Lowest severity that makes the run fail (exit 1).
    #[arg(long, value_enum, default_value_t = FailOn::Warning)]
    pub fail_on: FailOn,
    /// A Shadertoy Common tab, prepended to every file as Shadertoy does.
    #[arg(long, value_name = "FILE")]
    pub common: Option<PathBuf>,
    /// Rule codes not to report (comma-separated or repeated).
    #[arg(long, value_delimiter = ',', value_name = "CODE")]
    pub ignore: Vec<String>,
    /// Also list the normal functions found.
    #[arg(short, long)]
    pub verbose: bool,
    #[arg(long, value_enum, default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,
}

pub fn run(args: CheckArgs) -> i32 {
    for code in &args.ignore {
        if sdf_normals::rules::find(code).is_none() {
            eprintln!("error: unknown rule code `{code}` in --ignore (see `sdf-normals rules`)");
            return EXIT_ERROR;
        }
    }
    let common = match &args.common {
        Some(p) => match SourceFile::load(p) {
            Ok(f) => Some(f),
            Err(e) => {
                eprintln!("error: --common {e}");
                return EXIT_ERROR;
            }
        },
        None => None,
    };
    let (inputs, path_errors) = paths::expand(&args.paths);
    let mut reports: Vec<FileReport> = path_errors
        .iter()
        .map(|e| {
            FileReport::from_load_error(
                e.path.display().to_string(),
                &sdf_normals::source::LoadError::Io {
                    path: e.path.clone(),
                    message: e.message.clone(),
                },
            )
        })
        .collect();
    reports.extend(check_all(&inputs, common.as_ref(), &args.ignore));

    let fail_on = match args.fail_on {
        FailOn::Error => Severity::Error,
        FailOn::Warning => Severity::Warning,
        FailOn::Hint => Severity::Hint,
    };
    let errors = reports.iter().any(|r| r.error.is_some());
    let findings = reports
        .iter()
        .any(|r| r.worst().is_some_and(|s| s >= fail_on));

    let written = match args.format {
        Format::Json => {
            let mut out = std::io::stdout().lock();
            out.write_all(printer::json::render(&reports, common.as_ref()).as_bytes())
        }
        Format::Human => print_human(&reports, common.as_ref(), &args),
    };
    if let Err(e) = written {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("error: writing output: {e}");
        }
        return EXIT_ERROR;
    }
    if errors {
        EXIT_ERROR
    } else if findings {
        EXIT_FINDINGS
    } else {
        EXIT_OK
    }
}

/// Checks every input, files in parallel (one worker per core), reports in input order.
fn check_all(inputs: &[Input], common: Option<&SourceFile>, ignore: &[String]) -> Vec<FileReport> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(inputs.len())
        .max(1);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<FileReport>>> = Mutex::new(vec![None; inputs.len()]);
    let stdin_text: Option<Result<SourceFile, sdf_normals::source::LoadError>> =
        inputs.contains(&Input::Stdin).then(SourceFile::read_stdin);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(input) = inputs.get(i) else { break };
                let report = check_input(input, common, ignore, stdin_text.as_ref());
                results.lock().expect("no worker panics holding the lock")[i] = Some(report);
            });
        }
    });
    results
        .into_inner()
        .expect("workers done")
        .into_iter()
        .flatten()
        .collect()
}

fn check_input(
    input: &Input,
    common: Option<&SourceFile>,
    ignore: &[String],
    stdin: Option<&Result<SourceFile, sdf_normals::source::LoadError>>,
) -> FileReport {
    let (file, explicit) = match input {
        Input::Stdin => match stdin {
            Some(Ok(f)) => (f.clone(), true),
            Some(Err(e)) => return FileReport::from_load_error("<stdin>".into(), e),
            None => unreachable!("stdin is read when it is an input"),
        },
        Input::File { path, explicit } => match SourceFile::load(path) {
            Ok(f) => (f, *explicit),
            Err(e) => return FileReport::from_load_error(path.display().to_string(), &e),
        },
    };
    let opts = CheckOptions {
        ignore: ignore.to_vec(),
        allow_no_normals: !explicit,
    };
    check::check_file(&file, common, &opts)
}

fn print_human(
    reports: &[FileReport],
    common: Option<&SourceFile>,
    args: &CheckArgs,
) -> std::io::Result<()> {
    let mut out = StandardStream::stdout(args.color.for_stdout());
    let (mut errors, mut warnings, mut hints, mut failed) = (0, 0, 0, 0);
    for r in reports {
        if let Some(err) = &r.error {
            failed += 1;
            match (&r.source, &err.span) {
                (Some(src), Some(span)) => {
                    let d = Diagnostic::new(
                        "parse",
                        Severity::Error,
                        err.message.clone(),
                        span.clone(),
                    )
                    .with_label("here");
                    printer::human::render_colored(&d, &SourceSet::new(src, common), &mut out)?;
                }
                _ => {
                    out.set_color(
                        termcolor::ColorSpec::new()
                            .set_fg(Some(termcolor::Color::Red))
                            .set_bold(true),
                    )?;
                    write!(out, "error")?;
                    out.reset()?;
                    match err.position {
                        Some((l, c)) => writeln!(out, ": {}:{l}:{c}: {}", r.path, err.message)?,
                        None if err.message.starts_with(&r.path) => {
                            writeln!(out, ": {}", err.message)?
                        }
                        None => writeln!(out, ": {}: {}", r.path, err.message)?,
                    }
                }
            }
        }
        if args.verbose {
            for n in &r.normals {
                writeln!(
                    out,
                    "{}:{}: `{}`: {}, {} samples of `{}`, epsilon {}{}{}",
                    r.path,
                    n.line,
                    n.function,
                    n.estimator.as_str(),
                    n.samples,
                    n.sdf,
                    n.epsilon.expr,
                    if n.epsilon.adaptive {
                        " (adaptive)"
                    } else {
                        ""
                    },
                    if n.normalized { ", normalized" } else { "" }
                )?;
            }
        }
        if let Some(src) = &r.source {
            let set = SourceSet::new(src, common);
            for d in &r.diagnostics {
                match d.severity {
                    Severity::Error => errors += 1,
                    Severity::Warning => warnings += 1,
                    Severity::Hint => hints += 1,
                }
                printer::human::render_colored(d, &set, &mut out)?;
            }
        }
    }
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    let files = reports.len();
    if errors + warnings + hints == 0 && failed == 0 {
        writeln!(out, "All checks passed ({}).", plural(files, "file"))?;
    } else {
        let mut parts = vec![
            plural(errors, "error"),
            plural(warnings, "warning"),
            plural(hints, "hint"),
        ];
        if failed > 0 {
            parts.push(format!("{} not checked", plural(failed, "file")));
        }
        writeln!(
            out,
            "Found {} in {}.",
            parts.join(", "),
            plural(files, "file")
        )?;
    }
    out.flush()
}
