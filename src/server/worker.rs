//! The checks, off the protocol loop: one thread runs `check` for each document version it is
//! handed, planning the fixes of its findings from the same parse, and a second proves those
//! fixes, so typing never waits on a parse and a proof never delays the next check. Each
//! change is parsed once; the proofs parse the rewritten texts, each once.
//!
//! Stale work is dropped at three points: work queued for the same document is collapsed to
//! the newest, a check or plan whose document changed (or closed) before it started is
//! skipped, and the protocol loop drops any result whose generation is no longer the
//! document's.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use crossbeam_channel::{Receiver, Sender};
use lsp_types::Url;

use crate::check::{CheckOptions, FileError, FileReport};
use crate::config::{Config, ConfigError, Resolver};
use crate::diagnostic::Applicability;
use crate::fix::{self, FixOutcome};
use crate::source::SourceFile;

/// Makes the configuration resolver for a run: called per job, so that an edited
/// `sdf-normals.toml` applies to the next keystroke without restarting the server.
pub type ResolverFactory = Box<dyn Fn() -> Result<Resolver, ConfigError> + Send>;

/// Documents' current generations, shared with the protocol loop (which writes them).
pub type Latest = Arc<Mutex<HashMap<Url, u64>>>;

/// Check one document version.
#[derive(Debug, Clone)]
pub struct Job {
    pub uri: Url,
    pub generation: u64,
    pub text: String,
}

/// What a job found.
#[derive(Debug)]
pub struct Outcome {
    pub uri: Url,
    pub generation: u64,
    pub result: Checked,
}

#[derive(Debug)]
pub enum Checked {
    /// The governing configuration excludes the file: nothing is reported.
    Excluded,
    /// The configuration that governs the file cannot be used.
    Config(ConfigError),
    /// The findings, published at once; [`Checked::Fixes`] follows for the same generation.
    Report(Box<FileReport>),
    /// The fixes planned on the text of a [`Checked::Report`] (sent only while that text is
    /// still current: planning them can take as long as the check).
    Fixes(Fixes),
}

/// The fixes planned for a report, so code actions are answered without re-running anything.
#[derive(Debug, Default)]
pub struct Fixes {
    /// Per fixable code, the fix with only that rule selected, unsafe edits included.
    pub by_code: Vec<(&'static str, FixOutcome)>,
    /// Every safe fix the configuration allows (`source.fixAll`).
    pub all_safe: Option<FixOutcome>,
}

/// Fix planning for one checked text, handed from the check thread to the planner: the
/// report's fixes, planned from the check's parse.
struct Plan {
    uri: Url,
    generation: u64,
    report: FileReport,
    planned: Option<fix::Planned>,
}

trait Versioned {
    fn key(&self) -> (&Url, u64);
}

impl Versioned for Job {
    fn key(&self) -> (&Url, u64) {
        (&self.uri, self.generation)
    }
}

impl Versioned for Plan {
    fn key(&self) -> (&Url, u64) {
        (&self.uri, self.generation)
    }
}

/// Blocks for the next item, then takes everything queued behind it, keeping only the newest
/// per document; `None` once the channel is disconnected.
fn newest<T: Versioned>(rx: &Receiver<T>) -> Option<Vec<T>> {
    let first = rx.recv().ok()?;
    let mut out: Vec<T> = Vec::new();
    for item in std::iter::once(first).chain(rx.try_iter()) {
        match out.iter_mut().find(|o| o.key().0 == item.key().0) {
            Some(o) if o.key().1 < item.key().1 => *o = item,
            Some(_) => {}
            None => out.push(item),
        }
    }
    Some(out)
}

fn current(latest: &Latest, (uri, generation): (&Url, u64)) -> bool {
    latest
        .lock()
        .expect("generation map")
        .get(uri)
        .is_some_and(|&g| g == generation)
}

/// Starts the check thread and the fix-planning thread; both end when `jobs` is
/// disconnected. Planning runs on its own thread so that it never delays the next check:
/// the fixes of a text take about as long as its check, and the next keystroke's findings
/// matter more.
pub fn spawn(
    jobs: Receiver<Job>,
    results: Sender<Outcome>,
    latest: Latest,
    resolver: ResolverFactory,
    common: Option<Arc<SourceFile>>,
) -> std::thread::JoinHandle<()> {
    let (plans, plan_rx) = crossbeam_channel::unbounded::<Plan>();
    let planner = {
        let (latest, results) = (latest.clone(), results.clone());
        std::thread::Builder::new()
            .name("sdf-normals-server-fix".into())
            .spawn(move || {
                while let Some(batch) = newest(&plan_rx) {
                    for plan in batch {
                        if !current(&latest, plan.key()) {
                            continue;
                        }
                        let fixes = plan_fixes(&plan.report, plan.planned);
                        let outcome = Outcome {
                            uri: plan.uri,
                            generation: plan.generation,
                            result: Checked::Fixes(fixes),
                        };
                        if results.send(outcome).is_err() {
                            return;
                        }
                    }
                }
            })
            .expect("spawn the fix thread")
    };
    std::thread::Builder::new()
        .name("sdf-normals-server-check".into())
        .spawn(move || {
            while let Some(batch) = newest(&jobs) {
                for job in batch {
                    if !current(&latest, job.key()) {
                        continue;
                    }
                    let send = |result| {
                        results
                            .send(Outcome {
                                uri: job.uri.clone(),
                                generation: job.generation,
                                result,
                            })
                            .is_ok()
                    };
                    let config = match config_for(&job.uri, &resolver) {
                        Ok(Some(c)) => c,
                        other => {
                            let result = match other {
                                Ok(_) => Checked::Excluded,
                                Err(e) => Checked::Config(e),
                            };
                            if !send(result) {
                                return;
                            }
                            continue;
                        }
                    };
                    let tab = match common_for(&job.uri, &config, common.as_ref()) {
                        Ok(t) => t,
                        Err(e) => {
                            if !send(Checked::Config(e)) {
                                return;
                            }
                            continue;
                        }
                    };
                    let (report, planned) = check(&job, &config, tab.as_deref());
                    if !send(Checked::Report(Box::new(report.clone()))) {
                        return;
                    }
                    let plan = Plan {
                        uri: job.uri,
                        generation: job.generation,
                        report,
                        planned,
                    };
                    if plans.send(plan).is_err() {
                        return;
                    }
                }
            }
            drop(plans);
            let _ = planner.join();
        })
        .expect("spawn the check thread")
}

/// The file path a URI names, if it is a local file.
pub fn uri_path(uri: &Url) -> Option<PathBuf> {
    (uri.scheme() == "file")
        .then(|| uri.to_file_path().ok())
        .flatten()
}

fn config_for(uri: &Url, resolver: &ResolverFactory) -> Result<Option<Arc<Config>>, ConfigError> {
    let mut resolver = resolver()?;
    match uri_path(uri) {
        Some(path) => {
            let config = resolver.for_path(&path, false)?;
            Ok((!config.excludes(&path, false)).then_some(config))
        }
        // An unsaved, untitled buffer: the configuration of the directory the server runs in.
        None => {
            let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
            resolver.for_path(&cwd, true).map(Some)
        }
    }
}

/// The Common tab a document is checked with: the server's `--common` when given, else the
/// one its configuration resolves, as `check` would for the file. It is read from disk at each
/// check, so a saved edit of the Common tab shows at the next check of its passes.
fn common_for(
    uri: &Url,
    config: &Config,
    cli: Option<&Arc<SourceFile>>,
) -> Result<Option<Arc<SourceFile>>, ConfigError> {
    if let Some(c) = cli {
        return Ok(Some(c.clone()));
    }
    let Some(path) = uri_path(uri) else {
        return Ok(None);
    };
    Ok(config
        .common_for(&path)?
        .map(|t| t.load())
        .transpose()?
        .map(Arc::new))
}

/// Checks one job's text as `check` would the file, and plans the fixes of its findings from
/// the same parse.
pub fn check(
    job: &Job,
    config: &Config,
    common: Option<&SourceFile>,
) -> (FileReport, Option<fix::Planned>) {
    let name = uri_path(&job.uri).map_or_else(|| job.uri.to_string(), |p| display(&p));
    let file = SourceFile::new(name.clone(), job.text.as_str());
    let opts = CheckOptions {
        rules: config.rules.clone(),
        // An editor opens every shader, 2D ones included: no normal function is no error.
        allow_no_normals: true,
    };
    // An internal error in one document must not take the server down.
    let checked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        fix::check_and_plan(&file, common, &opts)
    }));
    checked.unwrap_or_else(|_| {
        let report = FileReport {
            pass: None,
            common: None,
            path: name,
            source: Some(file.clone()),
            normals: Vec::new(),
            diagnostics: Vec::new(),
            error: Some(FileError {
                message: "internal error while checking this file (please report it with the file)"
                    .into(),
                position: None,
                span: None,
            }),
        };
        (report, None)
    })
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

/// The fixes a report's code actions offer, from the fixes its findings carry: per fixable
/// code that code's alone (unsafe ones included), and every safe one. Each is proved once
/// ([`fix::Planned`]): the quick fix and "fix all" of a file with one rewrite share one proof.
fn plan_fixes(report: &FileReport, planned: Option<fix::Planned>) -> Fixes {
    let Some(mut planned) = planned else {
        return Fixes::default();
    };
    if report.diagnostics.iter().all(|d| d.fix.is_none()) {
        return Fixes::default();
    }
    let mut codes: Vec<&'static str> = report
        .diagnostics
        .iter()
        .filter(|d| d.fix.is_some())
        .map(|d| d.code)
        .collect();
    codes.sort_unstable();
    codes.dedup();
    // An internal error in a proof must not take the server down. The proofs parse and
    // analyse the rewritten text: a large stack, as for every parse.
    let outcome = move |mut planned: fix::Planned, code: Option<&'static str>, unsafe_fixes| {
        crate::parse::with_large_stack(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                planned.outcome(&|c| code.is_none_or(|code| c == code), unsafe_fixes)
            }))
            .ok()
            .and_then(Result::ok)
            .filter(FixOutcome::changed);
            (planned, r)
        })
    };
    let mut by_code = Vec::new();
    for code in codes {
        let (p, r) = outcome(planned, Some(code), true);
        planned = p;
        by_code.extend(r.map(|f| (code, f)));
    }
    let any_safe = report
        .diagnostics
        .iter()
        .any(|d| d.applicability() == Some(Applicability::Safe));
    Fixes {
        by_code,
        all_safe: any_safe.then(|| outcome(planned, None, false).1).flatten(),
    }
}
