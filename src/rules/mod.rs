//! The lint rules. Each rule is one file holding its code, its documentation (printed by
//! `sdf-normals explain CODE`) and its check; [`ALL`] is the registry.
//!
//! Rules read the [`Analysis`] only; none re-walks the syntax tree for a pattern the analysis
//! already recognised, so every rule sees the same facts.

mod central_asymmetric;
mod central_could_be_tetrahedron;
mod constant_loop_bound;
mod epsilon_too_large;
mod epsilon_too_small;
mod fixed_epsilon;
mod forward_mismatch;
mod inward_normal;
mod normalized_twice;
mod not_normalized;
mod tetrahedron_vertices;
mod unrolled_tetrahedron;
mod zero_macro_constant;

use std::ops::Range;

pub use zero_macro_constant::is_constant_body as is_constant_zero_body;

use crate::analysis::{Analysis, NormalFunction};
use crate::diagnostic::{Diagnostic, FileSpan, Severity};
use crate::source::{Origin, SourceFile};

/// A lint rule.
pub trait Rule: Sync {
    /// Stable code, e.g. `SN001`.
    fn code(&self) -> &'static str;
    /// Stable kebab-case name, e.g. `tetrahedron-vertices`.
    fn name(&self) -> &'static str;
    fn severity(&self) -> Severity;
    /// One line: what the rule finds.
    fn summary(&self) -> &'static str;
    /// What it detects, why it matters, an example and its fix (Markdown).
    fn explanation(&self) -> &'static str;
    /// Findings for one normal function.
    fn check(&self, ctx: &Context<'_>, normal: &NormalFunction) -> Vec<Diagnostic>;
}

/// Every rule, in code order.
pub static ALL: &[&dyn Rule] = &[
    &tetrahedron_vertices::TetrahedronVertices,
    &central_asymmetric::CentralAsymmetric,
    &forward_mismatch::ForwardMismatch,
    &inward_normal::InwardNormal,
    &epsilon_too_small::EpsilonTooSmall,
    &epsilon_too_large::EpsilonTooLarge,
    &fixed_epsilon::FixedEpsilon,
    &unrolled_tetrahedron::UnrolledTetrahedron,
    &constant_loop_bound::ConstantLoopBound,
    &zero_macro_constant::ZeroMacroConstant,
    &not_normalized::NotNormalized,
    &normalized_twice::NormalizedTwice,
    &central_could_be_tetrahedron::CentralCouldBeTetrahedron,
];

/// The rule with this code (case-insensitive) or name.
pub fn find(code_or_name: &str) -> Option<&'static dyn Rule> {
    ALL.iter()
        .copied()
        .find(|r| r.code().eq_ignore_ascii_case(code_or_name) || r.name() == code_or_name)
}

/// What a rule may look at.
pub struct Context<'a> {
    pub analysis: &'a Analysis<'a>,
    pub file: &'a SourceFile,
}

impl Context<'_> {
    /// A composed-text range as a span in the user's file; falls back to `fallback` (e.g. the
    /// function's name) when the range is not the user's bytes (a macro from the Common tab).
    pub fn span(&self, range: Range<usize>, fallback: &Range<usize>) -> FileSpan {
        let composed = &self.analysis.program.unit.composed;
        composed
            .user_range(range)
            .or_else(|| composed.user_range(fallback.clone()))
            .map(FileSpan::user)
            .unwrap_or_else(|| FileSpan {
                origin: Origin::User,
                range: 0..0,
            })
    }

    /// The span of a normal function's name.
    pub fn name_span(&self, n: &NormalFunction) -> FileSpan {
        self.span(n.name_range.clone(), &n.range)
    }

    /// The span of sample `i` (index into the interpretation) as the user reads it.
    pub fn sample_span(&self, n: &NormalFunction, i: usize) -> FileSpan {
        let s = &n.interpretation.samples[i];
        let range = s.read_range.clone().unwrap_or(s.call_range.clone());
        self.span(range, &n.name_range)
    }
}

/// Runs every rule over every normal function, dropping what the file's
/// `// sdf-normals: allow(CODE)` comments allow, sorted by position.
pub fn run(analysis: &Analysis<'_>, file: &SourceFile) -> Vec<Diagnostic> {
    let ctx = Context { analysis, file };
    let allows = Allows::scan(file.text());
    let mut out = Vec::new();
    for n in &analysis.normals {
        let fn_line = ctx.name_span(n).range.start;
        let fn_line = file.line_col(fn_line).0;
        for rule in ALL {
            for d in rule.check(&ctx, n) {
                let line = file.line_col(d.span.range.start).0;
                if !allows.allowed(rule.code(), line) && !allows.allowed(rule.code(), fn_line) {
                    out.push(d);
                }
            }
        }
    }
    out.sort_by_key(|d| (d.span.range.start, d.code));
    out
}

/// Suppression comments: `// sdf-normals: allow(SN201, SN103)` applies to its own line, the
/// next line and, on the line of (or above) a function's name, to the whole function;
/// `// sdf-normals: allow-file(SN201)` anywhere applies to the file.
struct Allows {
    lines: Vec<(usize, Vec<String>)>,
    file: Vec<String>,
}

impl Allows {
    fn scan(text: &str) -> Allows {
        let mut lines = Vec::new();
        let mut file = Vec::new();
        for (i, line) in text.lines().enumerate() {
            for (marker, whole_file) in [
                ("sdf-normals: allow-file(", true),
                ("sdf-normals: allow(", false),
            ] {
                if let Some(at) = line.find(marker) {
                    let rest = &line[at + marker.len()..];
                    let codes: Vec<String> = rest
                        .split(')')
                        .next()
                        .unwrap_or("")
                        .split(',')
                        .map(|c| c.trim().to_ascii_uppercase())
                        .filter(|c| !c.is_empty())
                        .collect();
                    if whole_file {
                        file.extend(codes);
                    } else {
                        lines.push((i + 1, codes));
                    }
                    break;
                }
            }
        }
        Allows { lines, file }
    }

    fn allowed(&self, code: &str, line: usize) -> bool {
        self.file.iter().any(|c| c == code)
            || self
                .lines
                .iter()
                .any(|(l, codes)| (*l == line || *l + 1 == line) && codes.iter().any(|c| c == code))
    }
}

/// `(+,-,-)` for a sign triple.
pub(crate) fn signs(v: [i8; 3]) -> String {
    let s: Vec<&str> = v.iter().map(|&x| if x > 0 { "+" } else { "-" }).collect();
    format!("({})", s.join(","))
}

/// `+x`, `-z` for an axis offset.
pub(crate) fn axis_name(axis: usize, sign: i8) -> String {
    format!(
        "{}{}",
        if sign > 0 { "+" } else { "-" },
        ["x", "y", "z"][axis]
    )
}

/// Formats an epsilon for a message: `0.001`, `1e-6`.
pub(crate) fn eps(v: f64) -> String {
    crate::analysis::poly::format_number(crate::analysis::normal::round_sig(v, 3))
}
