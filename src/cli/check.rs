//! `sdf-normals check`.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use termcolor::{StandardStream, WriteColor};

use super::paths::{self, Input, Target};
use super::{ColorChoice, EXIT_ERROR, EXIT_FINDINGS, EXIT_OK};
use sdf_normals::check::{self, CheckOptions, FileReport};
use sdf_normals::config::Config;
use sdf_normals::diagnostic::{Diagnostic, Severity, SourceSet};
use sdf_normals::parse;
use sdf_normals::printer;
use sdf_normals::rules::RuleSettings;
use sdf_normals::source::SourceFile;

#[derive(Debug, Clone, Copy, ValueEnum, Default, PartialEq, Eq)]
pub enum Format {
    /// rustc-style: the source line, the span underlined, help and notes.
    #[default]
    Human,
    /// One line per finding: `path:line:col: severity[CODE] message`.
    Concise,
    /// One JSON document with normals, findings and a summary.
    Json,
    /// SARIF 2.1.0, for code-scanning services.
    Sarif,
    /// GitHub Actions workflow commands (`::warning file=...`), annotating pull requests.
    Github,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum FailOn {
    Error,
    Warning,
    Hint,
}

impl FailOn {
    fn severity(self) -> Severity {
        match self {
            FailOn::Error => Severity::Error,
            FailOn::Warning => Severity::Warning,
            FailOn::Hint => Severity::Hint,
        }
    }
}

/// Runs with at least this many files show a progress bar (on a terminal, human formats).
const PROGRESS_MIN_FILES: usize = 100;

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Shader files or directories (searched for *.glsl, *.frag, *.fs, *.fsh, *.shader); `-` reads standard input.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Lowest severity that makes the run fail (exit 1) [default: `fail-on` from the
    /// configuration, else warning].
    #[arg(long, value_enum)]
    pub fail_on: Option<FailOn>,
    /// A Shadertoy Common tab, prepended to every file as Shadertoy does.
    #[arg(long, value_name = "FILE")]
    pub common: Option<PathBuf>,
    /// Rule codes, prefixes or names to run, replacing the configuration's `select`
    /// (comma-separated or repeated).
    #[arg(long, value_delimiter = ',', value_name = "CODE")]
    pub select: Vec<String>,
    /// Rule codes, prefixes or names not to report, added to the configuration's `ignore`.
    #[arg(long, value_delimiter = ',', value_name = "CODE")]
    pub ignore: Vec<String>,
    /// A file named on the command line with no normal function is not an error (for
    /// pre-commit, which names every staged shader, 2D ones included).
    #[arg(long)]
    pub allow_no_normals: bool,
    #[command(flatten)]
    pub config: paths::ConfigArgs,
    /// Worker threads [default: one per core].
    #[arg(short = 'j', long, value_name = "N")]
    pub threads: Option<usize>,
    /// Also list the normal functions found.
    #[arg(short, long, conflicts_with = "quiet")]
    pub verbose: bool,
    /// Print findings only: no summary line and no progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    #[arg(long, value_enum, default_value_t = ColorChoice::Auto)]
    pub color: ColorChoice,
}

/// One input's result with the failure threshold that applies to it.
struct Checked {
    report: FileReport,
    fail_on: Severity,
}

pub fn run(args: CheckArgs) -> i32 {
    for (flag, list) in [("--select", &args.select), ("--ignore", &args.ignore)] {
        for s in list {
            if let Err(m) = sdf_normals::rules::settings::validate_selector(s) {
                eprintln!("error: {flag}: {m}");
                return EXIT_ERROR;
            }
        }
    }
    let common = match paths::load_common(args.common.as_deref()) {
        Ok(c) => c,
        Err(line) => {
            eprintln!("{line}");
            return EXIT_ERROR;
        }
    };
    let (targets, path_errors) = match args.config.expand(&args.paths) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_ERROR;
        }
    };
    let mut checked: Vec<Checked> = path_errors
        .iter()
        .map(|e| Checked {
            report: FileReport::from_load_error(
                e.path.display().to_string(),
                &sdf_normals::source::LoadError::Io {
                    path: e.path.clone(),
                    message: e.message.clone(),
                },
            ),
            fail_on: Severity::Warning,
        })
        .collect();
    checked.extend(check_all(&targets, common.as_ref(), &args));

    let errors = checked.iter().any(|c| c.report.error.is_some());
    let findings = checked
        .iter()
        .any(|c| c.report.worst().is_some_and(|s| s >= c.fail_on));
    let reports: Vec<FileReport> = checked.into_iter().map(|c| c.report).collect();

    let common = common.as_ref();
    let text = match args.format {
        Format::Human => None,
        Format::Json => Some(printer::json::render(&reports, common)),
        Format::Sarif => Some(printer::sarif::render(&reports, common)),
        Format::Concise if args.quiet => Some(printer::concise::findings(&reports, common)),
        Format::Concise => Some(printer::concise::render(&reports, common)),
        Format::Github if args.quiet => Some(printer::github::findings(&reports, common)),
        Format::Github => Some(printer::github::render(&reports, common)),
    };
    let written = match text {
        Some(text) => {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes()).and_then(|()| out.flush())
        }
        None => print_human(&reports, common, &args),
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

/// The rule settings for one input: its configuration's, with the command line's on top.
fn settings_for(config: &Config, args: &CheckArgs) -> (RuleSettings, Severity) {
    let mut rules = config.rules.clone();
    if !args.select.is_empty() {
        rules.select = args.select.clone();
    }
    rules.ignore.extend(args.ignore.iter().cloned());
    let fail_on = args
        .fail_on
        .map(FailOn::severity)
        .or(config.fail_on)
        .unwrap_or(Severity::Warning);
    (rules, fail_on)
}

/// Checks every input on a pool of workers; results come back in input order.
fn check_all(targets: &[Target], common: Option<&SourceFile>, args: &CheckArgs) -> Vec<Checked> {
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let stdin_text: Option<Result<SourceFile, sdf_normals::source::LoadError>> = targets
        .iter()
        .any(|t| t.input == Input::Stdin)
        .then(SourceFile::read_stdin);
    let progress = progress_bar(targets.len(), args);
    let results = parse::map_on_large_stacks(targets, threads, |target| {
        let (rules, fail_on) = settings_for(&target.config, args);
        let report = check_input(
            target,
            common,
            rules,
            args.allow_no_normals,
            stdin_text.as_ref(),
        );
        progress.inc(1);
        Checked { report, fail_on }
    });
    progress.finish_and_clear();
    results
}

fn progress_bar(files: usize, args: &CheckArgs) -> ProgressBar {
    let wanted = files >= PROGRESS_MIN_FILES
        && !args.quiet
        && matches!(args.format, Format::Human | Format::Concise)
        && std::io::stderr().is_terminal();
    if !wanted {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(files as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} files checked ({elapsed})")
            .expect("valid template"),
    );
    bar
}

fn check_input(
    target: &Target,
    common: Option<&SourceFile>,
    rules: RuleSettings,
    allow_no_normals: bool,
    stdin: Option<&Result<SourceFile, sdf_normals::source::LoadError>>,
) -> FileReport {
    let (file, explicit) = match &target.input {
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
        rules,
        allow_no_normals: allow_no_normals || !explicit,
    };
    let name = file.name().to_string();
    // One file's internal error must not take the others' results with it.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        check::check_on_this_thread(&file, common, &opts)
    }))
    .unwrap_or_else(|_| FileReport {
        path: name.clone(),
        source: None,
        normals: Vec::new(),
        diagnostics: Vec::new(),
        error: Some(sdf_normals::check::FileError {
            message: format!(
                "{name}: internal error while checking this file (please report it with the file)"
            ),
            position: None,
            span: None,
        }),
    })
}

fn print_human(
    reports: &[FileReport],
    common: Option<&SourceFile>,
    args: &CheckArgs,
) -> std::io::Result<()> {
    let mut out = StandardStream::stdout(args.color.for_stdout());
    for r in reports {
        if let Some(err) = &r.error {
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
                printer::human::render_colored(d, &set, &mut out)?;
            }
        }
    }
    if args.quiet {
        return out.flush();
    }
    writeln!(out, "{}", printer::summary(reports))?;
    out.flush()
}
