//! `check`: one report per shader file: its normal functions, the rules' findings, or why it
//! could not be checked.

use serde::Serialize;

use crate::analysis::{self, Epsilon, Estimator, LoopBound, NormalFunction};
use crate::diagnostic::{Diagnostic, FileSpan, Severity};
use crate::parse;
use crate::rules;
use crate::source::{compose::compose, LoadError, SourceFile};

/// What `check` found out about one normal function (the `normals` entries of the JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NormalSummary {
    pub function: String,
    pub line: usize,
    pub estimator: Estimator,
    pub samples: usize,
    /// The SDF function sampled.
    pub sdf: String,
    pub epsilon: Epsilon,
    pub normalized: bool,
    pub loop_bound: Option<LoopBound>,
    /// Accessor of the distance in the SDF's return (`x`, a field), if not a float.
    pub accessor: Option<String>,
    /// Other arguments of the SDF call.
    pub sdf_args: Vec<String>,
    /// Per sample in evaluation order, the offset in units of the epsilon.
    pub offsets: Vec<[f64; 3]>,
    /// Epsilon 0.01-0.05: the deliberate edge-rounding idiom.
    pub rounding: bool,
    /// The samples combine into a consistent gradient estimate (`Σw = 0`, `M = λI`, `λ > 0`).
    pub consistent: bool,
    /// Defined in the Common tab (`line` is then a line of the Common file); omitted when
    /// `false`.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub common: bool,
    /// When calls pass different constant epsilons: each call's line and epsilon; omitted
    /// when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub call_sites: Vec<CallSiteEpsilon>,
}

/// One call of a normal function whose epsilon is an argument.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CallSiteEpsilon {
    pub line: usize,
    pub epsilon: Epsilon,
}

impl NormalSummary {
    fn new(
        n: &NormalFunction,
        file: &SourceFile,
        common_file: Option<&SourceFile>,
        composed: &crate::source::Composed,
    ) -> NormalSummary {
        let at = composed.location(n.name_range.start);
        let common = at.origin == crate::source::Origin::Common;
        let line = match (common, common_file) {
            (true, Some(c)) => c.line_col(at.offset).0,
            _ => file.line_col(at.offset).0,
        };
        // Quotes of the parsed text, in the user's spelling (see `MappedText::user_spelling`).
        let respell = |s: &str| composed.user_spelling(s).into_owned();
        let respell_epsilon = |e: &crate::analysis::Epsilon| {
            let mut e = e.clone();
            e.expr = respell(&e.expr);
            e.written_expr = respell(&e.written_expr);
            e
        };
        NormalSummary {
            function: n.name.clone(),
            line,
            estimator: n.estimator,
            samples: n.samples,
            sdf: n.sdf.callee.clone(),
            epsilon: respell_epsilon(&n.epsilon),
            normalized: n.normalized,
            loop_bound: n.loop_bound,
            accessor: n.sdf.accessor.as_deref().map(respell),
            sdf_args: n.sdf.extra_args.iter().map(|a| respell(a)).collect(),
            offsets: n.offsets.clone(),
            rounding: n.rounding,
            consistent: n.geometry.is_consistent(),
            common,
            call_sites: n
                .call_sites
                .iter()
                .map(|(range, epsilon)| CallSiteEpsilon {
                    line: file.line_col(composed.location(range.start).offset).0,
                    epsilon: respell_epsilon(epsilon),
                })
                .collect(),
        }
    }
}

/// Why a file has no findings to report.
#[derive(Debug, Clone, PartialEq)]
pub struct FileError {
    pub message: String,
    /// Where, when the problem has a position (1-based line and column).
    pub position: Option<(usize, usize)>,
    /// The span, when the problem has one, for the human printer.
    pub span: Option<FileSpan>,
}

/// The result of checking one file.
#[derive(Debug, Clone)]
pub struct FileReport {
    pub path: String,
    pub source: Option<SourceFile>,
    pub normals: Vec<NormalSummary>,
    pub diagnostics: Vec<Diagnostic>,
    pub error: Option<FileError>,
    /// The Common tab the file was checked with, which spans of [`Origin::Common`] point into
    /// (each file of a repository may have its own).
    ///
    /// [`Origin::Common`]: crate::source::Origin::Common
    pub common: Option<SourceFile>,
    /// The pass of a whole shader the file is (a JSON export's or a shader folder's): its
    /// name and index go into the JSON and SARIF reports.
    pub pass: Option<crate::multipass::PassRef>,
}

impl FileReport {
    pub fn from_load_error(path: String, err: &LoadError) -> FileReport {
        let position = match err {
            LoadError::NotUtf8 { line, column, .. } | LoadError::Binary { line, column, .. } => {
                Some((*line, *column))
            }
            _ => None,
        };
        FileReport {
            pass: None,
            path,
            source: None,
            normals: Vec::new(),
            diagnostics: Vec::new(),
            error: Some(FileError {
                message: err.reason(),
                position,
                span: None,
            }),
            common: None,
        }
    }

    /// The most severe finding, if any.
    pub fn worst(&self) -> Option<Severity> {
        self.diagnostics.iter().map(|d| d.severity).max()
    }
}

/// What `check` should do besides the defaults.
#[derive(Debug, Clone, Default)]
pub struct CheckOptions {
    /// Which rules run, their severities and parameters.
    pub rules: rules::RuleSettings,
    /// A file with no normal function is not an error (set for files found in directories).
    pub allow_no_normals: bool,
}

/// Checks one file (parses on a thread of its own: deep expressions need a deep stack).
pub fn check_file(
    file: &SourceFile,
    common: Option<&SourceFile>,
    opts: &CheckOptions,
) -> FileReport {
    let (file, common, opts) = (file.clone(), common.cloned(), opts.clone());
    parse::with_large_stack(move || check_on_this_thread(&file, common.as_ref(), &opts))
}

/// [`check_file`] on the calling thread, which must have a large stack
/// ([`parse::with_large_stack`]).
pub fn check_on_this_thread(
    file: &SourceFile,
    common: Option<&SourceFile>,
    opts: &CheckOptions,
) -> FileReport {
    check_then(file, common, opts, |_, _, _| ()).0
}

/// [`check_on_this_thread`], handing the analysis, the rules' run and its findings to `then`
/// before they are dropped, so that what else needs them (the language server's fixes) comes
/// from the same parse; `None` from `then` where the file does not parse.
pub fn check_then<T>(
    file: &SourceFile,
    common: Option<&SourceFile>,
    opts: &CheckOptions,
    then: impl FnOnce(&analysis::Analysis<'_>, rules::Linter<'_>, &rules::Findings) -> T,
) -> (FileReport, Option<T>) {
    let path = file.name().to_string();
    let composed = compose(file, common);
    let unit = match parse::parse(composed.clone()) {
        Ok(u) => u,
        Err(f) => {
            let loc = composed.location(f.range.start);
            let end = composed.end_location(f.range.end);
            let (target, origin) = match (loc.origin, common) {
                (crate::source::Origin::Common, Some(c)) => (c, crate::source::Origin::Common),
                _ => (file, crate::source::Origin::User),
            };
            let (line, column) = target.line_col(loc.offset);
            let end = if end.origin == loc.origin {
                end.offset.max(loc.offset)
            } else {
                loc.offset
            };
            let where_ = if origin == crate::source::Origin::Common {
                format!("{}:{line}:{column}: ", target.name())
            } else {
                String::new()
            };
            let report = FileReport {
                pass: None,
                path,
                source: Some(file.clone()),
                normals: Vec::new(),
                diagnostics: Vec::new(),
                common: common.cloned(),
                error: Some(FileError {
                    message: format!("{where_}{}", f.message),
                    position: (origin == crate::source::Origin::User).then_some((line, column)),
                    span: Some(FileSpan {
                        origin,
                        range: loc.offset..end,
                    }),
                }),
            };
            return (report, None);
        }
    };
    let analysis = analysis::analyze(&unit);
    let normals: Vec<NormalSummary> = analysis
        .normals
        .iter()
        .chain(&analysis.common_normals)
        .map(|n| NormalSummary::new(n, file, common, &unit.composed))
        .collect();
    let linter = rules::Linter::new(&analysis, file, &opts.rules);
    let findings = linter.findings_by_function();
    let then = then(&analysis, linter, &findings);
    let diagnostics = findings.diagnostics;
    let error = (normals.is_empty() && !opts.allow_no_normals).then(|| FileError {
        message: "no normal function found: no function returning vec3 samples an SDF at three or more offset positions"
            .into(),
        position: None,
        span: None,
    });
    let report = FileReport {
        pass: None,
        path,
        source: Some(file.clone()),
        normals,
        diagnostics,
        error,
        common: common.cloned(),
    };
    (report, Some(then))
}
