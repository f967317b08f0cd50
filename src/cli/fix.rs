//! `sdf-normals fix`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::paths::{self, Input};
use super::{EXIT_ERROR, EXIT_FINDINGS, EXIT_OK};
use sdf_normals::analysis::Estimator;
use sdf_normals::diagnostic::Applicability;
use sdf_normals::fix::estimator_change::{parse_estimator, EpsilonRequest};
use sdf_normals::fix::{self, EstimatorChange, EstimatorRequest, FixError, FixOutcome};
use sdf_normals::source::SourceFile;

#[derive(Debug, Args)]
pub struct FixArgs {
    /// Shader files or directories; `-` reads standard input (and implies --stdout)
    /// [default: `.`, or `-` with --stdin-filename].
    pub paths: Vec<PathBuf>,
    /// Print a unified diff of the changes and write nothing.
    #[arg(long, conflicts_with_all = ["check", "stdout"])]
    pub diff: bool,
    /// Write nothing; exit 1 when a fix would apply (for CI).
    #[arg(long, conflicts_with = "stdout")]
    pub check: bool,
    /// Print the fixed text of a single file to standard output instead of writing it.
    #[arg(long)]
    pub stdout: bool,
    /// Also apply fixes that may change the result.
    #[arg(long)]
    pub unsafe_fixes: bool,
    /// A Shadertoy Common tab, prepended as Shadertoy does.
    #[arg(long, value_name = "FILE")]
    pub common: Option<PathBuf>,
    #[command(flatten)]
    pub config: paths::ConfigArgs,
    /// The path of the text piped to standard input (`-`, for editors): its configuration
    /// applies and notes name it. Without PATHS, standard input is read then.
    #[arg(long, value_name = "PATH")]
    pub stdin_filename: Option<PathBuf>,
    /// Output format: `human` notes on standard error, or one JSON document on standard
    /// output (with --diff, each file's diff is in it).
    #[arg(long, value_enum, default_value_t = Format::Human, conflicts_with = "stdout")]
    pub format: Format,
    /// Print errors only: no per-file notes and no summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// Before writing, render each rewrite against the original with `verify` (images and
    /// normal probe, default settings) and keep only files that verify as identical or
    /// within tolerance; the others are held back with the reason (exit 1).
    #[arg(long, conflicts_with = "stdout")]
    pub verify: bool,
    /// Rewrite each normal function (or the one --function names) to this estimator:
    /// forward, reverse_forward, central, tetrahedron or tetrahedron_loop, as `measure` names
    /// them. This changes the image on purpose (an unsafe fix the request itself allows); no
    /// other fix runs. With --verify the change is graded (pixels, PSNR, normal angles).
    #[arg(long, value_name = "NAME", value_parser = parse_estimator)]
    pub estimator: Option<Estimator>,
    /// With --estimator: the step, `1e-3`, or `1e-3*t` to scale with the float parameter
    /// `t` (the ray distance). Default: each function's own epsilon, kept.
    #[arg(long, value_name = "EPS", requires = "estimator", value_parser = EpsilonRequest::parse)]
    pub epsilon: Option<EpsilonRequest>,
    /// With --estimator: rewrite only this normal function.
    #[arg(long, value_name = "NAME", requires = "estimator")]
    pub function: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    #[default]
    Human,
    Json,
}

/// One file's entry in `--format json`.
#[derive(Default)]
struct FileResult {
    path: String,
    fixes: Vec<serde_json::Value>,
    skipped: Vec<serde_json::Value>,
    diff: Option<String>,
    error: Option<String>,
    /// Why `--verify` kept the file as it was.
    held_back: Option<String>,
    /// With --estimator: each function rewritten.
    estimator_changes: Vec<EstimatorChange>,
    /// With --estimator --verify: the graded change.
    grade: Option<serde_json::Value>,
    /// A pass of a whole shader: the file holding it and `{"name", "index"}`.
    pass: Option<sdf_normals::multipass::PassRef>,
}

pub fn run(mut args: FixArgs) -> i32 {
    paths::or_default(&mut args.paths, args.stdin_filename.is_some());
    let Some((targets, path_errors)) = args.config.targets(
        &args.paths,
        args.common.as_deref(),
        args.stdin_filename.as_deref(),
    ) else {
        return EXIT_ERROR;
    };
    let json = args.format == Format::Json;
    // JSON keeps standard error for what went wrong only; per-file notes are in the document.
    let quiet = args.quiet || json;
    let mut results: Vec<FileResult> = Vec::new();
    let mut status = EXIT_OK;
    for e in &path_errors {
        let message = e.describe();
        eprintln!("error: {message}");
        results.push(FileResult {
            path: e.path.display().to_string(),
            error: Some(message),
            held_back: None,
            ..FileResult::default()
        });
        status = EXIT_ERROR;
    }
    let to_stdout = args.stdout || targets.iter().any(|t| t.input == Input::Stdin);
    if to_stdout && targets.len() != 1 {
        eprintln!("error: --stdout (and `-`) take exactly one file");
        return EXIT_ERROR;
    }
    if to_stdout && json {
        eprintln!("error: `-` prints the fixed text; --format json reports on files it writes");
        return EXIT_ERROR;
    }
    let (mut changed_files, mut edits_total, mut unsafe_skipped) = (0, 0, 0);
    let mut held_back = 0;
    let worker = if args.verify {
        match sdf_normals::gpu::Worker::current_exe() {
            Ok(w) => Some(w.with_timeout(std::time::Duration::from_secs(60))),
            Err(e) => {
                eprintln!("error: --verify: {e}");
                return EXIT_ERROR;
            }
        }
    } else {
        None
    };
    // With --estimator --function on a JSON export: per export, its passes and those without
    // the function. A pass without it is left alone (the function lives in one pass); an
    // export none of whose passes has it is an error, as a file without it is.
    let mut function_passes: std::collections::BTreeMap<String, (usize, usize)> =
        Default::default();
    for target in &targets {
        let pass = target.pass.as_deref();
        let (file, path) = match load(&target.input, pass, args.stdin_filename.as_deref()) {
            Ok(x) => x,
            Err(msg) => {
                eprintln!("error: {msg}");
                results.push(FileResult {
                    path: input_name(&target.input),
                    error: Some(msg),
                    held_back: None,
                    ..FileResult::default()
                });
                status = EXIT_ERROR;
                continue;
            }
        };
        let mut result = FileResult {
            path: file.name().to_string(),
            pass: pass.map(|p| p.pass.clone()),
            ..FileResult::default()
        };
        let rules = match (&path, &args.stdin_filename) {
            (Some(p), _) | (None, Some(p)) => target.config.rules_for(p),
            (None, None) => target.config.rules.clone(),
        };
        let common = target.common.as_deref();
        let request = args.estimator.map(|estimator| EstimatorRequest {
            estimator,
            epsilon: args.epsilon.clone(),
            function: args.function.clone(),
        });
        let fixed = match &request {
            Some(r) => fix::change_estimator(&file, common, r, &rules).map(|o| {
                for f in &o.findings {
                    if !quiet {
                        eprintln!("note: {}: check will report {f}", file.name());
                    }
                }
                result.estimator_changes = o.changes;
                o.fix
            }),
            None => fix::fix_file_with(&file, common, args.unsafe_fixes, &rules),
        };
        let export_pass = pass
            .filter(|p| p.source.is_some() && args.function.is_some())
            .map(|p| p.pass.file.clone());
        if let Some(export) = &export_pass {
            let counts = function_passes.entry(export.clone()).or_default();
            counts.0 += 1;
            if matches!(&fixed, Err(FixError::Rewrite { message }) if message.starts_with("no normal function named"))
            {
                counts.1 += 1;
                results.push(result);
                continue;
            }
        }
        let outcome = match fixed {
            Ok(o) => o,
            Err(e) => {
                let message = match e {
                    FixError::Parse {
                        line,
                        column,
                        message,
                    } => format!(
                        "{}:{line}:{column}: {message} (file not changed)",
                        file.name()
                    ),
                    e => format!("{}: {e}", file.name()),
                };
                eprintln!("error: {message}");
                result.error = Some(message);
                results.push(result);
                status = EXIT_ERROR;
                continue;
            }
        };
        report_skipped(&file, &outcome, &mut unsafe_skipped, quiet);
        result.skipped = outcome
            .skipped
            .iter()
            .map(
                |s| serde_json::json!({"code": s.code, "function": s.function, "reason": s.reason}),
            )
            .collect();
        if to_stdout {
            let mut out = std::io::stdout().lock();
            let _ = out
                .write_all(outcome.text.as_bytes())
                .and_then(|()| out.flush());
            continue;
        }
        if !outcome.changed() {
            results.push(result);
            continue;
        }
        // With --verify: an estimator change is graded, any other rewrite must verify; either
        // holds the file back with the reason when it fails.
        let checked = match &worker {
            Some(w) if request.is_some() => super::fix_grade::graded(&file, common, &outcome, w)
                .map(|(human, grade)| Some((human, grade))),
            Some(w) => verified(&file, common, &outcome, w).map(|()| None),
            None => Ok(None),
        };
        match checked {
            Ok(Some((human, grade))) => {
                if !quiet {
                    eprint!("graded {}:\n{human}", file.name());
                }
                result.grade = Some(grade);
            }
            Ok(None) => {}
            Err(why) => {
                if !json {
                    eprintln!("held back {}: {why}", file.name());
                }
                result.held_back = Some(why);
                results.push(result);
                held_back += 1;
                continue;
            }
        }
        let edits = findings_fixed(&outcome).count();
        result.fixes = findings_fixed(&outcome)
            .map(|e| {
                serde_json::json!({
                    "code": e.code,
                    "function": e.function,
                    "applicability": match e.applicability {
                        Applicability::Safe => "safe",
                        Applicability::Unsafe => "unsafe",
                    },
                })
            })
            .collect();
        if args.diff {
            let diff = sdf_normals::printer::diff::unified(
                &diff_name(file.name()),
                file.text(),
                &outcome.text,
            );
            if json {
                result.diff = Some(diff);
            } else {
                super::output::print(&diff);
            }
        } else if args.check {
            if !json {
                super::output::print(&format!(
                    "would fix {}: {}\n",
                    file.name(),
                    describe(&outcome, &result.estimator_changes)
                ));
            }
        } else if let Some(path) = path {
            if let Err(e) = super::multipass::write(&path, pass, file.text(), &outcome.text) {
                let message = format!("{}: could not write: {e} (file not changed)", file.name());
                eprintln!("error: {message}");
                result.error = Some(message);
                result.fixes.clear();
                results.push(result);
                status = EXIT_ERROR;
                continue;
            }
            if !quiet {
                eprintln!(
                    "fixed {}: {}",
                    file.name(),
                    describe(&outcome, &result.estimator_changes)
                );
            }
        }
        // Counted once the file is written (or, for --diff and --check, would be).
        changed_files += 1;
        edits_total += edits;
        results.push(result);
    }
    let dry_run = args.diff || args.check;
    if json {
        let files: Vec<serde_json::Value> = results
            .iter()
            .map(|r| {
                let mut entry = serde_json::json!({
                    "path": r.path,
                    "changed": !r.fixes.is_empty(),
                    "fixes": r.fixes,
                    "skipped": r.skipped,
                    "diff": r.diff,
                    "error": r.error,
                    "held_back": r.held_back,
                });
                if args.estimator.is_some() {
                    entry["estimator_changes"] = serde_json::json!(r.estimator_changes);
                    entry["grade"] = serde_json::json!(r.grade);
                }
                // As in check's JSON: the file holding the pass, and which pass it is.
                if let Some(p) = &r.pass {
                    entry["path"] = serde_json::json!(p.file);
                    entry["pass"] = serde_json::json!(p);
                }
                entry
            })
            .collect();
        let doc = serde_json::json!({
            "files": files,
            "summary": {
                "files": results.len(),
                "changed_files": changed_files,
                "fixes": edits_total,
                "unsafe_skipped": unsafe_skipped,
                "failed_files": results.iter().filter(|r| r.error.is_some()).count(),
                "written": !dry_run,
            },
        });
        super::output::print(&format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).expect("fix report serializes")
        ));
    } else if !to_stdout && !quiet {
        eprintln!(
            "{}",
            fix_summary(
                edits_total,
                changed_files,
                targets.len(),
                dry_run,
                args.estimator.is_some()
            )
        );
        if unsafe_skipped > 0 && !args.unsafe_fixes {
            eprintln!("{unsafe_skipped} more with --unsafe-fixes.");
        }
        if held_back > 0 {
            eprintln!(
                "{held_back} file{} held back by --verify.",
                if held_back == 1 { "" } else { "s" }
            );
        }
    }
    for (export, (passes, without)) in &function_passes {
        if passes == without {
            eprintln!(
                "error: {export}: no pass has a normal function named `{}`",
                args.function.as_deref().unwrap_or_default()
            );
            status = EXIT_ERROR;
        }
    }
    if status == EXIT_OK && (dry_run && changed_files > 0 || held_back > 0) {
        return EXIT_FINDINGS;
    }
    status
}

/// The closing line: `Fixed 4 findings in 3 files.`, `Would fix ...` for --diff and --check,
/// `Nothing to fix (N files).`; with --estimator, `Rewrote 2 functions in 1 file.`
fn fix_summary(fixes: usize, changed: usize, files: usize, dry_run: bool, rewrite: bool) -> String {
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    let (verb, done, noun) = if rewrite {
        ("rewrite", "Rewrote", "function")
    } else {
        ("fix", "Fixed", "finding")
    };
    if fixes == 0 && changed == 0 {
        return format!("Nothing to {verb} ({}).", plural(files, "file"));
    }
    format!(
        "{} {} in {}.",
        if dry_run {
            format!("Would {verb}")
        } else {
            done.to_string()
        },
        plural(fixes, noun),
        plural(changed, "file")
    )
}

/// The edits that fix a finding: all but the `#define ZERO` line a loop rewrite inserts.
pub(super) fn findings_fixed(
    outcome: &FixOutcome,
) -> impl Iterator<Item = &sdf_normals::fix::Edit> {
    outcome
        .edits
        .iter()
        .filter(|e| !(e.function.is_empty() && e.range.is_empty()))
}

/// The file's name in a diff header: relative to the working directory when it is under it,
/// so `git apply` (which rejects absolute paths and `.` components) takes the diff.
fn diff_name(name: &str) -> String {
    let path = std::path::Path::new(name);
    let relative = if path.is_absolute() {
        std::env::current_dir().ok().and_then(|cwd| {
            path.strip_prefix(cwd)
                .ok()
                .map(std::path::Path::to_path_buf)
        })
    } else {
        None
    };
    paths::tidy(relative.as_deref().unwrap_or(path))
        .display()
        .to_string()
}

/// `fix --verify`: `Ok` when the rewrite renders identical or within tolerance and its
/// normals are not different; `Err` says why it is held back.
fn verified(
    file: &SourceFile,
    common: Option<&SourceFile>,
    outcome: &FixOutcome,
    worker: &sdf_normals::gpu::Worker,
) -> Result<(), String> {
    let report = super::fix_grade::verify_rewrite(file, common, outcome, "fixed", worker)?;
    use sdf_normals::image::compare::Verdict;
    match report.verdict {
        Verdict::Identical | Verdict::WithinTolerance => return Ok(()),
        // Not shown equivalent: held back, with what could not be compared.
        Verdict::Unverified => {
            return Err(format!(
                "verify says unverified: {}",
                report.unverified.as_deref().unwrap_or("not compared")
            ))
        }
        Verdict::Different => {}
    }
    let mut why = vec![format!("verify says {}", report.verdict)];
    for f in &report.frames {
        if f.verdict == sdf_normals::image::compare::Verdict::Different {
            why.push(format!(
                "frame {}: {} pixels differ, {} / {} bad ({} silhouette flips, {} shading)",
                f.frame,
                f.differing_pixels,
                f.bad_pixels[0],
                f.bad_pixels[1],
                f.silhouette_flips,
                f.shading_bad
            ));
        }
    }
    for p in report.normals.iter().filter(|p| p.verdict == "different") {
        why.push(format!("normals of `{}` differ", p.function));
    }
    Err(why.join("; "))
}

fn input_name(input: &Input) -> String {
    match input {
        Input::Stdin => "<stdin>".into(),
        Input::File { path, .. } => path.display().to_string(),
    }
}

fn load(
    input: &Input,
    pass: Option<&super::multipass::PassTarget>,
    stdin_name: Option<&std::path::Path>,
) -> Result<(SourceFile, Option<PathBuf>), String> {
    match input {
        Input::Stdin => SourceFile::read_stdin()
            .map(|f| match stdin_name {
                Some(name) => (
                    SourceFile::new(paths::tidy(name).display().to_string(), f.text()),
                    None,
                ),
                None => (f, None),
            })
            .map_err(|e| e.to_string()),
        Input::File { path, .. } => {
            super::multipass::load(path, pass).map(|f| (f, Some(path.clone())))
        }
    }
}

fn describe(outcome: &FixOutcome, changes: &[EstimatorChange]) -> String {
    let parts: Vec<String> = findings_fixed(outcome)
        .map(|e| {
            let change = changes.iter().find(|c| c.function == e.function);
            match (e.function.as_str(), change) {
                ("", _) => format!("`#define` ({})", e.code),
                (f, Some(c)) => format!(
                    "`{f}` ({} -> {}, epsilon {}{})",
                    c.from.as_str(),
                    c.to.as_str(),
                    c.epsilon,
                    if c.epsilon_kept { ", kept" } else { "" }
                ),
                (f, None) => format!("`{f}` ({})", e.code),
            }
        })
        .collect();
    parts.join(", ")
}

fn report_skipped(
    file: &SourceFile,
    outcome: &FixOutcome,
    unsafe_skipped: &mut usize,
    quiet: bool,
) {
    for s in &outcome.skipped {
        if s.reason.starts_with("unsafe") {
            *unsafe_skipped += 1;
        }
        if quiet {
            continue;
        }
        eprintln!(
            "note: {}: `{}` ({}) left alone: {}",
            file.name(),
            s.function,
            s.code,
            s.reason
        );
    }
}
