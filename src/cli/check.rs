//! `sdf-normals check`.

use std::io::IsTerminal;

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use termcolor::{StandardStream, WriteColor};

use super::paths::{self, Input, Target};
use super::{ColorChoice, EXIT_ERROR, EXIT_FINDINGS, EXIT_OK};
use sdf_normals::check::{self, CheckOptions, FileReport};
use sdf_normals::config::Config;
use sdf_normals::diagnostic::{Applicability, Diagnostic, Severity, SourceSet};
use sdf_normals::fix::{self, FixError};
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
    /// Shader files or directories (searched for *.glsl, *.frag, *.fs, *.fsh, *.shader); `-` reads
    /// standard input [default: `.`, or `-` with --stdin-filename].
    pub paths: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Lowest severity that makes the run fail (exit 1) [default: `fail-on` from the
    /// configuration, else warning].
    #[arg(long, value_enum)]
    pub fail_on: Option<FailOn>,
    /// Exit 0 even when findings are reported (a file that cannot be checked still exits 2).
    #[arg(long)]
    pub exit_zero: bool,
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
    /// Apply the fixes `sdf-normals fix` would (safe ones only, unless --unsafe-fixes), then
    /// report what remains.
    #[arg(long, conflicts_with = "add_noqa")]
    pub fix: bool,
    /// With --fix, also apply fixes that may change the result.
    #[arg(long, requires = "fix")]
    pub unsafe_fixes: bool,
    /// After the report, list the fixes applied (with --fix) or available.
    #[arg(long)]
    pub show_fixes: bool,
    /// Print how many findings each rule reported instead of the findings (human, concise or
    /// json format).
    #[arg(long, conflicts_with_all = ["fix", "add_noqa"])]
    pub statistics: bool,
    /// Add a `// sdf-normals: allow(CODE)` comment for every current finding, so an existing
    /// repository starts clean and only new findings are reported.
    #[arg(long)]
    pub add_noqa: bool,
    /// Write the report to FILE instead of standard output.
    #[arg(short = 'o', long, value_name = "FILE")]
    pub output_file: Option<PathBuf>,
    /// The path of the text piped to standard input (for editors): its configuration applies
    /// and messages name it. Without PATHS, standard input is read.
    #[arg(long, value_name = "PATH")]
    pub stdin_filename: Option<PathBuf>,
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

/// Fixes `--fix` wrote to one file: (rule code, function).
type Applied = Vec<(&'static str, String)>;

/// One input's result with the failure threshold that applies to it.
struct Checked {
    report: FileReport,
    fail_on: Severity,
    /// With `--fix`: the fixes written to the file, as (code, function).
    fixed: Applied,
}

pub fn run(mut args: CheckArgs) -> i32 {
    for (flag, list) in [("--select", &args.select), ("--ignore", &args.ignore)] {
        for s in list {
            if let Err(m) = sdf_normals::rules::settings::validate_selector(s) {
                eprintln!("error: {flag}: {m}");
                return EXIT_ERROR;
            }
        }
    }
    paths::or_default(&mut args.paths, args.stdin_filename.is_some());
    let reads_stdin = args.paths.iter().any(|p| p.as_os_str() == "-");
    if reads_stdin && args.fix {
        eprintln!(
            "error: check --fix writes files and cannot write standard input; \
             `sdf-normals fix -` prints the fixed text"
        );
        return EXIT_ERROR;
    }
    if reads_stdin && args.add_noqa {
        eprintln!("error: check --add-noqa writes files; name them instead of `-`");
        return EXIT_ERROR;
    }
    if (args.statistics || args.show_fixes) && matches!(args.format, Format::Sarif | Format::Github)
    {
        let flag = if args.statistics {
            "--statistics"
        } else {
            "--show-fixes"
        };
        eprintln!("error: {flag} prints --format human, concise or json only");
        return EXIT_ERROR;
    }
    // From here each target carries its Common tab (`--common`, else its configuration's).
    let Some((targets, path_errors)) = args.config.targets(
        &args.paths,
        args.common.as_deref(),
        args.stdin_filename.as_deref(),
    ) else {
        return EXIT_ERROR;
    };
    if args.add_noqa {
        return super::noqa::run(
            &targets,
            &path_errors,
            |t| settings_for(t, &args).0,
            args.quiet,
        );
    }
    let mut checked: Vec<Checked> = path_errors
        .iter()
        .map(|e| Checked {
            report: {
                let mut r = FileReport::from_load_error(
                    e.path.display().to_string(),
                    &sdf_normals::source::LoadError::Io {
                        path: e.path.clone(),
                        message: e.message.clone(),
                    },
                );
                if let Some(err) = &mut r.error {
                    err.position = e.position;
                }
                r
            },
            fail_on: Severity::Warning,
            fixed: Vec::new(),
        })
        .collect();
    checked.extend(check_all(&targets, &args));

    let errors = checked.iter().any(|c| c.report.error.is_some());
    let findings = checked
        .iter()
        .any(|c| c.report.worst().is_some_and(|s| s >= c.fail_on));
    let fixed: Vec<(String, Applied)> = checked
        .iter()
        .filter(|c| !c.fixed.is_empty())
        .map(|c| (c.report.path.clone(), c.fixed.clone()))
        .collect();
    let reports: Vec<FileReport> = checked.into_iter().map(|c| c.report).collect();

    let written = match &args.output_file {
        None => {
            let mut out = StandardStream::stdout(args.color.for_stdout());
            write_report(&reports, &fixed, None, &args, &mut out)
        }
        Some(path) => std::fs::File::create(path)
            .map(std::io::BufWriter::new)
            .map(termcolor::NoColor::new)
            .and_then(|mut out| {
                write_report(&reports, &fixed, None, &args, &mut out)?;
                out.into_inner()
                    .into_inner()
                    .map_err(|e| e.into_error())?
                    .sync_all()
            })
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))),
    };
    if let Err(e) = written {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("error: writing output: {e}");
        }
        return EXIT_ERROR;
    }
    if errors {
        EXIT_ERROR
    } else if findings && !args.exit_zero {
        EXIT_FINDINGS
    } else {
        EXIT_OK
    }
}

/// Writes the whole report in the chosen format.
fn write_report(
    reports: &[FileReport],
    fixed: &[(String, Applied)],
    common: Option<&SourceFile>,
    args: &CheckArgs,
    out: &mut dyn WriteColor,
) -> std::io::Result<()> {
    let fixed_count: usize = fixed.iter().map(|(_, f)| f.len()).sum();
    let fixed_line = (args.fix && !args.quiet).then(|| {
        format!(
            "Fixed {} in {}.",
            plural(fixed_count, "finding"),
            plural(fixed.len(), "file")
        )
    });
    if args.statistics {
        if args.format == Format::Json {
            out.write_all(statistics_json(reports).as_bytes())?;
        } else {
            out.write_all(statistics_table(reports).as_bytes())?;
            // The counts say how many files were not checked; these lines say which, as the
            // other formats do.
            out.write_all(printer::concise::file_errors(reports, common).as_bytes())?;
            if !args.quiet {
                writeln!(out, "{}", printer::summary(reports))?;
            }
        }
        return out.flush();
    }
    let text = match args.format {
        Format::Human => None,
        Format::Json => Some(printer::json::render(reports, common)),
        Format::Sarif => Some(printer::sarif::render(reports, common)),
        Format::Concise if args.quiet => Some(printer::concise::findings(reports, common)),
        // The summary stays the last line, after the --show-fixes list.
        Format::Concise if args.show_fixes => Some(format!(
            "{}{}{}\n",
            printer::concise::findings(reports, common),
            show_fixes(reports, fixed, common, args.fix),
            printer::summary(reports)
        )),
        Format::Concise => Some(printer::concise::render(reports, common)),
        Format::Github if args.quiet => Some(printer::github::findings(reports, common)),
        Format::Github => Some(printer::github::render(reports, common)),
    };
    match text {
        Some(text) => {
            out.write_all(text.as_bytes())?;
            // Machine formats keep their documents as they are: the extra lines go to stderr.
            if let Some(line) = &fixed_line {
                eprintln!("{line}");
            }
            match args.format {
                Format::Json if args.show_fixes => {
                    eprint!("{}", show_fixes(reports, fixed, common, args.fix))
                }
                // Quiet concise output has no summary to keep last.
                Format::Concise if args.show_fixes && args.quiet => {
                    out.write_all(show_fixes(reports, fixed, common, args.fix).as_bytes())?
                }
                _ => {}
            }
        }
        None => {
            print_human(reports, common, args, out)?;
            if args.show_fixes {
                out.write_all(show_fixes(reports, fixed, common, args.fix).as_bytes())?;
            }
            if !args.quiet {
                if let Some(line) = &fixed_line {
                    writeln!(out, "{line}")?;
                }
                writeln!(out, "{}", printer::summary(reports))?;
                if let Some(line) = printer::fixable(reports) {
                    writeln!(out, "{line}")?;
                }
            }
        }
    }
    out.flush()
}

fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

/// Findings per rule, most frequent first: (code, count, any with a safe fix).
fn statistics(reports: &[FileReport]) -> Vec<(&'static str, usize, bool)> {
    let mut counts: std::collections::BTreeMap<&'static str, (usize, bool)> = Default::default();
    for d in reports.iter().flat_map(|r| &r.diagnostics) {
        let e = counts.entry(d.code).or_default();
        e.0 += 1;
        e.1 |= d.applicability() == Some(Applicability::Safe);
    }
    let mut list: Vec<_> = counts.into_iter().map(|(c, (n, f))| (c, n, f)).collect();
    list.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    list
}

fn rule_name(code: &str) -> &'static str {
    sdf_normals::rules::find(code).map_or("", |r| r.name())
}

/// `--statistics`: `COUNT  CODE  [*] NAME` per rule, `[*]` where `fix` rewrites it.
fn statistics_table(reports: &[FileReport]) -> String {
    let mut out = String::new();
    for (code, n, fixable) in statistics(reports) {
        let marker = if fixable { "[*]" } else { "   " };
        out.push_str(&format!("{n:>5}  {code:<6} {marker} {}\n", rule_name(code)));
    }
    out
}

/// `--statistics --format json`: `{code, name, count, fixable}` per rule, then, when files could
/// not be checked, one entry for them (`"code": null, "name": "not-checked"`) listing each as
/// the check document does (`path`, `error`, `error_position`), as ruff counts syntax errors
/// among its statistics.
fn statistics_json(reports: &[FileReport]) -> String {
    let mut list: Vec<serde_json::Value> = statistics(reports)
        .into_iter()
        .map(|(code, count, fixable)| {
            serde_json::json!({"code": code, "name": rule_name(code), "count": count, "fixable": fixable})
        })
        .collect();
    let failed: Vec<serde_json::Value> = reports
        .iter()
        .filter_map(|r| {
            let err = r.error.as_ref()?;
            let (error, position) = match err.position {
                Some((line, column)) => (
                    format!("{line}:{column}: {}", err.message),
                    serde_json::json!({"line": line, "column": column}),
                ),
                None => (err.message.clone(), serde_json::Value::Null),
            };
            Some(serde_json::json!({"path": r.path, "error": error, "error_position": position}))
        })
        .collect();
    if !failed.is_empty() {
        list.push(serde_json::json!({
            "code": null, "name": "not-checked", "count": failed.len(), "fixable": false,
            "files": failed,
        }));
    }
    format!(
        "{}\n",
        serde_json::to_string_pretty(&list).expect("statistics serialize")
    )
}

/// `--show-fixes`: with `--fix` the fixes written; without, the findings `fix` would rewrite.
fn show_fixes(
    reports: &[FileReport],
    fixed: &[(String, Applied)],
    common: Option<&SourceFile>,
    applied: bool,
) -> String {
    let mut out = String::new();
    if applied {
        if fixed.is_empty() {
            return "No fixes applied.\n".into();
        }
        out.push_str("Fixed:\n");
        for (path, fixes) in fixed {
            for (code, function) in fixes {
                out.push_str(&format!("  {path}: `{function}` ({code})\n"));
            }
        }
        return out;
    }
    for r in reports {
        let Some(src) = &r.source else { continue };
        let common = r.common.as_ref().or(common);
        for d in r.diagnostics.iter().filter(|d| d.fix.is_some()) {
            if out.is_empty() {
                out.push_str("Fixable with `sdf-normals fix`:\n");
            }
            let p = SourceSet::new(src, common).position(&d.span);
            let (line, column) = (p.line, p.column);
            let flag = match d.applicability() {
                Some(Applicability::Unsafe) => " (needs --unsafe-fixes)",
                _ => "",
            };
            out.push_str(&format!(
                "  {}:{line}:{column}: {} {}{flag}\n",
                r.path, d.code, d.message
            ));
        }
    }
    if out.is_empty() {
        out.push_str("No fixes available.\n");
    }
    out
}

/// The rule settings for one input: its configuration's (with the `[per-file-ignores]` that
/// match it), with the command line's on top.
fn settings_for(target: &Target, args: &CheckArgs) -> (RuleSettings, Severity) {
    let config: &Config = &target.config;
    let mut rules = match (&target.input, &args.stdin_filename) {
        (Input::File { path, .. }, _) => config.rules_for(path),
        (Input::Stdin, Some(name)) => config.rules_for(name),
        (Input::Stdin, None) => config.rules.clone(),
    };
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

/// `--fix`: rewrites the file as `sdf-normals fix` would and returns the new text with the
/// fixes applied. A file `fix` cannot handle (a parse error, a rewrite it could not prove) is
/// left as it is and checked as it is, so the report says what is wrong with it; `Err` only
/// when writing failed.
fn apply_fixes(
    file: &SourceFile,
    path: &std::path::Path,
    pass: Option<&super::multipass::PassTarget>,
    common: Option<&SourceFile>,
    rules: &RuleSettings,
    args: &CheckArgs,
) -> Result<(String, Applied), String> {
    let unchanged = || Ok((file.text().to_string(), Vec::new()));
    let outcome = match fix::fix_file_with(file, common, args.unsafe_fixes, rules) {
        Ok(o) if o.changed() => o,
        Ok(_) | Err(FixError::Parse { .. }) => return unchanged(),
        Err(e) => {
            eprintln!("note: {}: not fixed: {e}", file.name());
            return unchanged();
        }
    };
    super::multipass::write(path, pass, file.text(), &outcome.text).map_err(|e| {
        format!(
            "{}: could not write the fixes: {e} (file not changed)",
            file.name()
        )
    })?;
    let edits = super::fix::findings_fixed(&outcome)
        .map(|e| (e.code, e.function.clone()))
        .collect();
    Ok((outcome.text, edits))
}

/// Checks every input on a pool of workers; results come back in input order.
fn check_all(targets: &[Target], args: &CheckArgs) -> Vec<Checked> {
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let stdin_text: Option<Result<SourceFile, sdf_normals::source::LoadError>> = targets
        .iter()
        .any(|t| t.input == Input::Stdin)
        .then(SourceFile::read_stdin);
    let progress = progress_bar(targets.len(), args);
    let results = parse::map_on_large_stacks(targets, threads, |target| {
        let (rules, fail_on) = settings_for(target, args);
        let mut fixed = Vec::new();
        let report = check_input(target, rules, args, stdin_text.as_ref(), &mut fixed);
        progress.inc(1);
        Checked {
            report,
            fail_on,
            fixed,
        }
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
    rules: RuleSettings,
    args: &CheckArgs,
    stdin: Option<&Result<SourceFile, sdf_normals::source::LoadError>>,
    fixed: &mut Applied,
) -> FileReport {
    let common = target.common.as_deref();
    let stdin_name = args
        .stdin_filename
        .as_ref()
        .map(|p| paths::tidy(p).display().to_string());
    let (file, explicit) = match &target.input {
        Input::Stdin => match (stdin, stdin_name) {
            (Some(Ok(f)), Some(name)) => (SourceFile::new(name, f.text()), true),
            (Some(Ok(f)), None) => (f.clone(), true),
            (Some(Err(e)), name) => {
                return FileReport::from_load_error(name.unwrap_or("<stdin>".into()), e)
            }
            (None, _) => unreachable!("stdin is read when it is an input"),
        },
        Input::File { path, explicit } => match &target.pass {
            Some(p) if p.source.is_some() => (
                super::multipass::load(path, Some(p)).expect("in memory"),
                *explicit,
            ),
            _ => match SourceFile::load(path) {
                Ok(f) => (f, *explicit),
                Err(e) => return FileReport::from_load_error(path.display().to_string(), &e),
            },
        },
    };
    let file = match (&target.input, args.fix) {
        (Input::File { path, .. }, true) => {
            match apply_fixes(&file, path, target.pass.as_deref(), common, &rules, args) {
                Ok((text, edits)) => {
                    *fixed = edits;
                    SourceFile::new(file.name(), text)
                }
                Err(message) => {
                    return FileReport {
                        pass: None,
                        common: None,
                        path: file.name().to_string(),
                        source: None,
                        normals: Vec::new(),
                        diagnostics: Vec::new(),
                        error: Some(sdf_normals::check::FileError {
                            message,
                            position: None,
                            span: None,
                        }),
                    }
                }
            }
        }
        _ => file,
    };
    let allow_no_normals = args.allow_no_normals;
    let opts = CheckOptions {
        rules,
        allow_no_normals: allow_no_normals || !explicit,
    };
    let name = file.name().to_string();
    // One file's internal error must not take the others' results with it.
    let pass = target.pass.as_ref().map(|p| p.pass.clone());
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut report = check::check_on_this_thread(&file, common, &opts);
        report.pass = pass.clone();
        report
    }))
    .unwrap_or_else(|_| FileReport {
        pass: None,
        common: None,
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
    out: &mut dyn WriteColor,
) -> std::io::Result<()> {
    for r in reports {
        let common = r.common.as_ref().or(common);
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
                    printer::human::render_colored(&d, &SourceSet::new(src, common), out)?;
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
                printer::human::render_colored(d, &set, out)?;
            }
        }
    }
    Ok(())
}
