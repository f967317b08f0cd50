//! The lint rules. Each rule is one file holding its code, its documentation (printed by
//! `sdf-normals explain CODE`) and its check; [`ALL`] is the registry.
//!
//! Rules read the [`Analysis`] only; none re-walks the syntax tree for a pattern the analysis
//! already recognised, so every rule sees the same facts.

mod ao_unnormalized_normal;
mod bump_not_renormalized;
mod central_asymmetric;
mod central_could_be_tetrahedron;
mod constant_loop_bound;
mod epsilon_too_large;
mod epsilon_too_small;
mod fixed_epsilon;
mod forward_mismatch;
mod forward_skips_centre;
mod fresnel_sign;
mod heightfield_sign;
mod inward_normal;
mod normalized_twice;
mod not_normalized;
mod redundant_sampling;
mod respell;
pub mod settings;
mod shadow_ray_start;
pub mod suppression;
mod tetrahedron_vertices;
mod triplanar_weights;
mod undefined_name;
mod unrolled_tetrahedron;
mod unused_suppression;
mod zero_macro_constant;

use std::collections::HashSet;
use std::ops::Range;

pub use crate::rewrite::zero::is_constant_body as is_constant_zero_body;
pub use settings::{EpsilonBounds, RuleSettings};
pub use unrolled_tetrahedron::{loop_form_pays, LOOP_PAYS_FROM_CALLS};

use crate::analysis::{Analysis, NormalFunction};
use crate::diagnostic::{Diagnostic, FileSpan, Fix, Severity};
use crate::source::{Origin, SourceFile};
use suppression::Suppressions;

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
    &forward_skips_centre::ForwardSkipsCentre,
    &heightfield_sign::HeightfieldSign,
    &epsilon_too_small::EpsilonTooSmall,
    &epsilon_too_large::EpsilonTooLarge,
    &fixed_epsilon::FixedEpsilon,
    &unrolled_tetrahedron::UnrolledTetrahedron,
    &constant_loop_bound::ConstantLoopBound,
    &zero_macro_constant::ZeroMacroConstant,
    &not_normalized::NotNormalized,
    &normalized_twice::NormalizedTwice,
    &central_could_be_tetrahedron::CentralCouldBeTetrahedron,
    &shadow_ray_start::ShadowRayStart,
    &ao_unnormalized_normal::AoUnnormalizedNormal,
    &bump_not_renormalized::BumpNotRenormalized,
    &triplanar_weights::TriplanarWeights,
    &fresnel_sign::FresnelSign,
    &redundant_sampling::RedundantSampling,
    &unused_suppression::UnusedSuppression,
    &undefined_name::UndefinedName,
];

/// The rule with this code (case-insensitive) or name.
pub fn find(code_or_name: &str) -> Option<&'static dyn Rule> {
    ALL.iter()
        .copied()
        .find(|r| r.code().eq_ignore_ascii_case(code_or_name) || r.name() == code_or_name)
}

/// A rule's `explain` text as Markdown, for a code or name: what the language server's hovers
/// and the playground page show.
pub fn explain(code_or_name: &str) -> Option<String> {
    let rule = find(code_or_name)?;
    Some(format!(
        "# {} ({})\n\n{}\n\nDefault severity: {}.\n\n{}",
        rule.code(),
        rule.name(),
        rule.summary(),
        rule.severity(),
        rule.explanation().trim_end()
    ))
}

/// What a rule may look at.
pub struct Context<'a> {
    pub analysis: &'a Analysis<'a>,
    pub file: &'a SourceFile,
    pub settings: &'a RuleSettings,
    /// The file's rewrites, planned on first use by a rule that offers a fix and handed on to
    /// `fix` with the findings, so each is built once per command.
    plans: std::cell::OnceCell<crate::rewrite::Plans>,
}

impl Context<'_> {
    /// The rewrites `fix` would make in this file (unproved).
    pub fn plans(&self) -> &crate::rewrite::Plans {
        self.plans
            .get_or_init(|| crate::rewrite::plan_all(self.analysis, self.file))
    }

    /// The fix of `code` in `n`, planned once per file, or why `fix` leaves the finding alone.
    pub fn fix_for(&self, code: &str, n: &NormalFunction) -> Option<Result<&Fix, &str>> {
        let composed = &self.analysis.program.unit.composed;
        let anchor = composed.user_range(n.range.clone()).map_or(0, |r| r.start);
        self.plans().fix_for(code, &n.name, anchor)
    }

    /// How many calls `n`'s SDF makes once inlined (what a copy of it costs the compile).
    pub fn inline_size(&self, n: &NormalFunction) -> usize {
        crate::analysis::inline_size::InlineSizes::new(&self.analysis.program).of(&n.sdf.callee)
    }

    /// The calls of `n` the scene found (none when nothing calls it).
    pub fn calls(&self, n: &NormalFunction) -> &[crate::analysis::scene::NormalCall] {
        self.analysis
            .scene
            .calls
            .get(&n.name)
            .map_or(&[], Vec::as_slice)
    }

    /// A composed-text range as a span in the user's file; falls back to `fallback` (e.g. the
    /// function's name) when the range is not the user's bytes (a macro from the Common tab).
    pub fn span(&self, range: Range<usize>, fallback: &Range<usize>) -> FileSpan {
        let composed = &self.analysis.program.unit.composed;
        // A range wholly in the Common tab (a normal function defined there).
        let common = |r: &Range<usize>| {
            let (start, end) = (composed.location(r.start), composed.end_location(r.end));
            (start.origin == Origin::Common
                && end.origin == Origin::Common
                && start.offset <= end.offset)
                .then_some(FileSpan {
                    origin: Origin::Common,
                    range: start.offset..end.offset,
                })
        };
        composed
            .user_range(range.clone())
            .or_else(|| composed.user_range(fallback.clone()))
            .map(FileSpan::user)
            .or_else(|| common(&range))
            .or_else(|| common(fallback))
            .unwrap_or(FileSpan {
                origin: Origin::User,
                range: 0..0,
            })
    }

    /// Quotes in `d` (built from the parsed text) in the user's spelling: a name the front end
    /// renamed (`light_v` for a parameter `light` hiding `struct light`) is written as the user
    /// wrote it.
    pub fn spell_as_user(&self, d: &mut Diagnostic) {
        let composed = &self.analysis.program.unit.composed;
        let respell = |s: &mut String| {
            if let std::borrow::Cow::Owned(o) = composed.user_spelling(s) {
                *s = o;
            }
        };
        respell(&mut d.message);
        for s in d.label.iter_mut().chain(&mut d.help).chain(&mut d.note) {
            respell(s);
        }
        for (_, s) in &mut d.secondary {
            respell(s);
        }
    }

    /// The span of a normal function's name.
    pub fn name_span(&self, n: &NormalFunction) -> FileSpan {
        self.span(n.name_range.clone(), &n.range)
    }

    /// The span of sample `i` (index into the interpretation) as the user reads it.
    pub fn sample_span(&self, n: &NormalFunction, i: usize) -> FileSpan {
        self.span(n.interpretation.samples[i].as_read(), &n.name_range)
    }

    /// The text of sample `i` as the user reads it, on one line: `map(p + e.xyy)`.
    pub fn sample_text(&self, n: &NormalFunction, i: usize) -> String {
        let range = n.interpretation.samples[i].as_read();
        crate::source::collapse_whitespace(self.analysis.program.text(range))
    }
}

/// Runs the enabled rules over one file's normal functions and applies its suppression
/// comments and the severity overrides. `check` reports what [`Linter::run`] returns; `fix`
/// applies the fixes the findings of [`Linter::findings_by_function`] carry, so that it
/// rewrites exactly what `check` reports, from the same single run of the rules.
pub struct Linter<'a> {
    ctx: Context<'a>,
    suppressions: Suppressions,
}

impl<'a> Linter<'a> {
    pub fn new(
        analysis: &'a Analysis<'a>,
        file: &'a SourceFile,
        settings: &'a RuleSettings,
    ) -> Self {
        Linter {
            ctx: Context {
                analysis,
                file,
                settings,
                plans: std::cell::OnceCell::new(),
            },
            suppressions: Suppressions::scan(file.text()),
        }
    }

    /// The file's rewrites, planned once (see [`Context::plans`]): what `fix` needs besides
    /// the fixes the findings carry (the `ZERO` macro the loops start at, why a fix is left).
    pub fn into_plans(self) -> crate::rewrite::Plans {
        let Linter { ctx, .. } = self;
        let Context {
            analysis,
            file,
            plans,
            ..
        } = ctx;
        plans
            .into_inner()
            .unwrap_or_else(|| crate::rewrite::plan_all(analysis, file))
    }

    /// The findings of `rule` in `n` that survive suppressions and rule selection.
    pub fn reports(&self, rule: &dyn Rule, n: &NormalFunction) -> Vec<Diagnostic> {
        let file = self.ctx.file;
        let fn_line = file.line_col(self.ctx.name_span(n).range.start).0;
        let mut out = Vec::new();
        for mut d in rule.check(&self.ctx, n) {
            self.ctx.spell_as_user(&mut d);
            // An error is for what is certainly wrong on screen: a wrong normal that nothing
            // calls shows nothing (on the public shaders, 3 of 25 error findings were in such
            // functions), so it is a hint there, saying why.
            if d.severity == Severity::Error && self.ctx.calls(n).is_empty() {
                d.severity = Severity::Hint;
                d = d.with_note(format!(
                    "nothing calls `{}`, so this shows nothing on screen: a hint, not an error",
                    n.name
                ));
            }
            if d.span.origin == Origin::Common {
                // The user's suppression comments are about the user's lines; say where the
                // finding is, since some formats (JSON) carry no file per finding.
                if !self.ctx.settings.enabled(rule.code()) {
                    continue;
                }
                // `fix` rewrites the user's file only.
                d.fix = None;
                d = d.with_note(format!(
                    "`{}` is defined in the Common tab; `sdf-normals fix` edits the pass only",
                    n.name
                ));
                d.severity = self.ctx.settings.severity_for(rule, d.severity);
                out.push(d);
                continue;
            }
            let line = file.line_col(d.span.range.start).0;
            // Suppression is decided first, so that a comment for a rule switched off in the
            // configuration still counts as used.
            if self.suppressions.suppresses(rule.code(), &[line, fn_line])
                || !self.ctx.settings.enabled(rule.code())
            {
                continue;
            }
            d.severity = self.ctx.settings.severity_for(rule, d.severity);
            out.push(d);
        }
        out
    }

    /// Every finding in the file, sorted by position.
    pub fn run(self) -> Vec<Diagnostic> {
        self.findings()
    }

    /// Every finding in the file, sorted by position.
    pub fn findings(&self) -> Vec<Diagnostic> {
        self.findings_by_function().diagnostics
    }

    /// Every finding in the file, each with its fix, and which rules reported on which of the
    /// user's normal functions (the linter stays usable: `fix` then takes what else it needs
    /// from the planned rewrites, [`Linter::into_plans`]).
    pub fn findings_by_function(&self) -> Findings {
        let mut out = Vec::new();
        let mut reported_on = HashSet::new();
        let mut reported_in_common = Vec::new();
        let a = self.ctx.analysis;
        let normals = a.normals.iter().map(|n| (n, true));
        for (n, users) in normals.chain(a.common_normals.iter().map(|n| (n, false))) {
            for rule in ALL {
                let found = self.reports(*rule, n);
                if !found.is_empty() {
                    if users {
                        reported_on.insert((rule.code(), n.name.clone()));
                    } else {
                        reported_in_common.push((rule.code(), n.range.start));
                    }
                }
                out.extend(found);
            }
        }
        let undefined = &undefined_name::UndefinedName;
        if self.ctx.settings.enabled(undefined.code()) {
            for u in &self.ctx.analysis.undefined {
                let mut d = undefined_name::finding(&self.ctx, u);
                self.ctx.spell_as_user(&mut d);
                let line = self.ctx.file.line_col(d.span.range.start).0;
                if !self.suppressions.suppresses(undefined.code(), &[line]) {
                    // The finding's own severity (a hint where the pass defines the name and
                    // the tool could not follow it), unless the configuration sets one.
                    d.severity = self.ctx.settings.severity_for(undefined, d.severity);
                    out.push(d);
                }
            }
        }
        // Findings about how the pass uses its normals, not about a normal function.
        let shadow = &shadow_ray_start::ShadowRayStart;
        let usage = self
            .ctx
            .analysis
            .shadow_calls
            .iter()
            .filter_map(|c| shadow_ray_start::finding(&self.ctx, c))
            .map(|d| (shadow as &dyn Rule, d));
        let ao = &ao_unnormalized_normal::AoUnnormalizedNormal;
        let usage = usage.chain(self.ctx.analysis.ao_steps.iter().map(|s| {
            (
                ao as &dyn Rule,
                ao_unnormalized_normal::finding(&self.ctx, s),
            )
        }));
        let bump = &bump_not_renormalized::BumpNotRenormalized;
        let usage = usage.chain(self.ctx.analysis.bump_uses.iter().map(|b| {
            (
                bump as &dyn Rule,
                bump_not_renormalized::finding(&self.ctx, b),
            )
        }));
        let tri = &triplanar_weights::TriplanarWeights;
        let usage = usage.chain(
            self.ctx
                .analysis
                .triplanar_blends
                .iter()
                .map(|b| (tri as &dyn Rule, triplanar_weights::finding(&self.ctx, b))),
        );
        let fresnel = &fresnel_sign::FresnelSign;
        let usage = usage.chain(
            self.ctx
                .analysis
                .fresnel_terms
                .iter()
                .map(|t| (fresnel as &dyn Rule, fresnel_sign::finding(&self.ctx, t))),
        );
        let redundant = &redundant_sampling::RedundantSampling;
        let usage = usage.chain(self.ctx.analysis.redundant_sampling.iter().map(|r| {
            (
                redundant as &dyn Rule,
                redundant_sampling::finding(&self.ctx, r),
            )
        }));
        for (rule, mut d) in usage {
            // The user's suppressions are about the user's lines; a use in the Common tab
            // is that tab's own check.
            if d.span.origin == Origin::Common {
                continue;
            }
            let line = self.ctx.file.line_col(d.span.range.start).0;
            // Suppression first, so that a comment for a rule switched off still counts.
            if self.suppressions.suppresses(rule.code(), &[line])
                || !self.ctx.settings.enabled(rule.code())
            {
                continue;
            }
            d.severity = self.ctx.settings.severity_for(rule, d.severity);
            if crate::rewrite::USAGE_FIXES.contains(&rule.code()) {
                if let Some(fix) = self.ctx.plans().usage_fix(rule.code(), &d.span.range) {
                    d = d.with_fix(fix.clone());
                }
            }
            out.push(d);
        }
        let unused = &unused_suppression::UnusedSuppression;
        if self.ctx.settings.enabled(unused.code()) {
            for s in self.suppressions.iter() {
                let Some(mut d) = unused_suppression::finding(s) else {
                    continue;
                };
                let line = self.ctx.file.line_col(d.span.range.start).0;
                if !self.suppressions.suppresses(unused.code(), &[line]) {
                    d.severity = self.ctx.settings.severity_of(unused);
                    out.push(d);
                }
            }
        }
        out.sort_by_key(|d| (d.span.range.start, d.code));
        Findings {
            diagnostics: out,
            reported_on,
            reported_in_common,
        }
    }
}

/// One run of the rules over a file (see [`Linter::findings_by_function`]).
pub struct Findings {
    /// Every finding, sorted by position.
    pub diagnostics: Vec<Diagnostic>,
    /// `(code, function)` for each rule with a finding (kept after suppressions and rule
    /// selection) on a normal function of the user's file, the Common tab's aside: where
    /// `fix` reports why it left a reported finding's fix alone.
    pub reported_on: HashSet<(&'static str, String)>,
    /// `(code, start of the function in the composed text)` for each rule with a finding on
    /// a normal function of the Common tab: `fix` edits the pass only, and says where those
    /// are.
    pub reported_in_common: Vec<(&'static str, usize)>,
}

/// Every finding of the enabled rules in one file (see [`Linter`]).
pub fn run(analysis: &Analysis<'_>, file: &SourceFile, settings: &RuleSettings) -> Vec<Diagnostic> {
    Linter::new(analysis, file, settings).run()
}

/// Whether `n`'s components are reordered on purpose: the function swizzles its normalized
/// result (`normalize(n).zyx`), or every caller does (`nor(p).bgr`), and the normal used is then
/// a consistent estimator. Samples that only look mismatched before that are no error.
pub(crate) fn deliberately_reordered(ctx: &Context<'_>, n: &NormalFunction) -> bool {
    let g = &n.geometry;
    if n.interpretation.permuted && g.consistent_reordered() {
        return true;
    }
    let calls = ctx.analysis.scene.calls.get(&n.name);
    calls.is_some_and(|c| {
        !c.is_empty()
            && c.iter()
                .all(|c| c.reordered.is_some_and(|rows| g.consistent_with_rows(rows)))
    })
}

/// The start of `n`'s loop as written, and where, when the loop's bound is `bound`.
pub(crate) fn loop_start(
    n: &NormalFunction,
    bound: crate::analysis::LoopBound,
) -> Option<&(String, Range<usize>)> {
    n.loop_init.as_ref().filter(|_| n.loop_bound == Some(bound))
}

/// Whether `n` is an estimator of `family` whose vertices are worth a finding. A consistent
/// estimator (`S = 0`, `M = λI`, `λ > 0`) has nothing wrong with it, whatever its vertices:
/// eight cube corners, or a forward difference taken from a point shifted off the position.
/// Nor is one reordered on purpose, or one the interpreter could not follow to its end (its
/// samples are not all there).
pub(crate) fn misshapen(
    ctx: &Context<'_>,
    n: &NormalFunction,
    family: crate::analysis::geometry::Family,
) -> bool {
    let g = &n.geometry;
    g.family == family && n.bail.is_none() && !g.is_consistent() && !deliberately_reordered(ctx, n)
}

/// `rule`'s one finding, at its own severity: the message, where, the label there and the help.
pub(crate) fn finding(
    rule: &dyn Rule,
    message: String,
    span: FileSpan,
    label: &str,
    help: &str,
) -> Vec<Diagnostic> {
    vec![Diagnostic::new(rule.code(), rule.severity(), message, span)
        .with_label(label)
        .with_help(help)]
}

/// [`finding`] for SN002 and SN003, where every component may be a whole difference along one
/// axis, only swapped or flipped (`reframed`, [`Geometry::is_signed_permutation`]): the
/// normal in another frame. Over the public shaders most of those were deliberate (a flipped
/// z the lights share) or invisible (a normal used as a colour), so such a finding is a hint
/// that says so.
///
/// [`Geometry::is_signed_permutation`]: crate::analysis::geometry::Geometry::is_signed_permutation
pub(crate) fn axis_finding(
    rule: &dyn Rule,
    reframed: bool,
    message: String,
    span: FileSpan,
    label: &str,
    help: &str,
) -> Vec<Diagnostic> {
    let mut found = finding(rule, message, span, label, help);
    if reframed {
        for d in &mut found {
            d.severity = Severity::Hint;
            d.note = Some(
                "every component is a whole difference along one axis: the result is the \
                 normal with axes swapped or flipped, which is right only if the lighting \
                 uses the same frame"
                    .to_string(),
            );
        }
    }
    found
}

/// `d` with the fix `fix` planned for it, or a note saying why `fix` leaves it alone (`planned`
/// is the plan's answer: none when no rewrite covers the finding).
pub(crate) fn offered(mut d: Diagnostic, planned: Option<Result<&Fix, &str>>) -> Diagnostic {
    match planned {
        Some(Ok(fix)) => d = d.with_fix(fix.clone()),
        Some(Err(why)) => {
            d = d.with_note(format!("`sdf-normals fix` leaves this one alone: {why}"))
        }
        None => {}
    }
    d
}

/// Whether a comment inside `n` holds a call of its SDF: a sample the author took out (or the
/// form they replaced) on purpose, left beside the code.
pub(crate) fn commented_sample(ctx: &Context<'_>, n: &NormalFunction) -> bool {
    let text = ctx.analysis.program.text(n.range.clone());
    let call = format!("{}(", n.sdf.callee);
    text.lines()
        .any(|l| l.find("//").is_some_and(|at| l[at..].contains(&call)))
        || text
            .split("/*")
            .skip(1)
            .any(|c| c.split("*/").next().is_some_and(|c| c.contains(&call)))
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

/// The step of `n` as its author wrote it, for a message that then says how it compares:
/// `epsilon 0.2 is` or, when the samples lie farther than the written step (a tetrahedron
/// `k.xyy*0.04` reaches `0.0693`), `epsilon 0.04 puts the samples 0.0693 away, which is`.
pub(crate) fn step_is(n: &NormalFunction) -> String {
    let e = &n.epsilon;
    if e.written_expr == e.expr {
        format!("epsilon {} is", e.expr)
    } else {
        format!(
            "epsilon {} puts the samples {} away, which is",
            e.written_expr, e.expr
        )
    }
}
