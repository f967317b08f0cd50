//! `fix`: rewrites unrolled tetrahedron normals into the anti-inlining loop form, and makes
//! loop-form normals start at a real `ZERO`.
//!
//! Every rewrite is planned from the analysis, applied as byte edits to the user's text, and
//! then proved on the re-parsed output: the rewritten function must sample the same SDF at the
//! same offsets in the same order, with weights equal to the source's (a safe fix) or a
//! positive multiple of them (safe only when the result is normalized). Nothing is returned
//! that has not passed that check.

pub mod estimator;
pub mod estimator_change;
pub mod write;

use crate::analysis;
use crate::diagnostic::{Applicability, Fix};
use crate::parse::{self, ParseFailure};
use crate::rules::{Linter, RuleSettings};
use crate::source::{compose::compose, SourceFile};

use crate::rewrite::verify;
pub use crate::rewrite::{
    apply, has_side_effects, Edit, FixError, Skipped, CANONICAL_ORDER, ZERO_BODY,
};
pub use estimator_change::{change_estimator, EstimatorChange, EstimatorOutcome, EstimatorRequest};

/// What `fix` may do.
#[derive(Debug, Clone, Default)]
pub struct FixOptions {
    /// Also apply fixes that can change the result (`--unsafe-fixes`).
    pub unsafe_fixes: bool,
    /// The Shadertoy Common tab, prepended as Shadertoy does.
    pub common: Option<String>,
    /// Rule selection: a fix applies only where its rule reports (enabled, not suppressed).
    pub rules: RuleSettings,
}

/// The result of fixing one text.
#[derive(Debug, Clone, PartialEq)]
pub struct FixOutcome {
    /// The rewritten text (equal to the input when nothing applied).
    pub text: String,
    /// The edits applied, in file order.
    pub edits: Vec<Edit>,
    pub skipped: Vec<Skipped>,
}

impl FixOutcome {
    pub fn changed(&self) -> bool {
        !self.edits.is_empty()
    }
}

/// Fixes a shader given as text (the library entry point; `name` appears in errors only).
///
/// ```
/// let src = "float map(vec3 p){ return length(p)-1.0; }
/// vec3 calcNormal(vec3 p){
///     vec2 e = vec2(1.0,-1.0)*0.5773*0.0005;
///     return normalize(e.xyy*map(p+e.xyy) + e.yyx*map(p+e.yyx) + e.yxy*map(p+e.yxy) + e.xxx*map(p+e.xxx));
/// }
/// ";
/// let out = sdf_normals::fix::fix(src, &sdf_normals::fix::FixOptions::default()).unwrap();
/// assert!(out.text.contains("for( int i=ZERO; i<4; i++ )"));
/// ```
pub fn fix(source: &str, opts: &FixOptions) -> Result<FixOutcome, FixError> {
    let file = SourceFile::new("<input>", source);
    let common = opts
        .common
        .as_ref()
        .map(|c| SourceFile::new("<common>", c.as_str()));
    fix_file_with(&file, common.as_ref(), opts.unsafe_fixes, &opts.rules)
}

/// Fixes one file with every rule enabled.
pub fn fix_file(
    file: &SourceFile,
    common: Option<&SourceFile>,
    unsafe_fixes: bool,
) -> Result<FixOutcome, FixError> {
    fix_file_with(file, common, unsafe_fixes, &RuleSettings::default())
}

/// Fixes one file, applying only the fixes of findings `check` would report with `rules`:
/// a rule switched off, or a finding suppressed by a comment, is left as it is.
pub fn fix_file_with(
    file: &SourceFile,
    common: Option<&SourceFile>,
    unsafe_fixes: bool,
    rules: &RuleSettings,
) -> Result<FixOutcome, FixError> {
    let (file, common, rules) = (file.clone(), common.cloned(), rules.clone());
    parse::with_large_stack(move || {
        fix_on_this_thread(&file, common.as_ref(), unsafe_fixes, &rules)
    })
}

fn parse_failure(
    file: &SourceFile,
    unit_text: &crate::source::Composed,
    f: ParseFailure,
) -> FixError {
    let loc = unit_text.location(f.range.start);
    let (line, column) = file.line_col(loc.offset);
    FixError::Parse {
        line,
        column,
        message: f.message,
    }
}

fn fix_on_this_thread(
    file: &SourceFile,
    common: Option<&SourceFile>,
    unsafe_fixes: bool,
    rules: &RuleSettings,
) -> Result<FixOutcome, FixError> {
    let composed = compose(file, common);
    let unit = parse::parse(composed.clone()).map_err(|f| parse_failure(file, &composed, f))?;
    let analysis = analysis::analyze(&unit);
    // What is fixed is what check reports: one run of the rules, and the fix each reported
    // finding carries. A Common-tab finding carries none (fix edits the user's file only).
    let linter = Linter::new(&analysis, file, rules);
    let findings = linter.findings_by_function();
    let plans = linter.into_plans();
    let mut fixes: Vec<Fix> = Vec::new();
    for fix in findings.diagnostics.into_iter().filter_map(|d| d.fix) {
        // Two findings may carry one edit (two loops starting at one constant macro).
        if !fixes.iter().any(|f| f.edit == fix.edit) {
            fixes.push(fix);
        }
    }
    // A loop a fix starts at a constant `#define ZERO 0` needs the macro's SN203 edit, found
    // on such a loop or not, unless SN203 is switched off (then those fixes are skipped, see
    // `zero_fixed` below).
    if rules.enabled("SN203") && fixes.iter().any(|f| f.uses_zero) {
        for zero in plans.zero_fixes() {
            if !fixes.iter().any(|f| f.edit == zero.edit) {
                fixes.push(zero.clone());
            }
        }
    }
    let (fixes, unproved) = crate::rewrite::prove(fixes, &plans.zero, &analysis, file, common);
    // Why a finding check reports is left alone.
    let mut skipped: Vec<Skipped> = plans
        .skipped
        .into_iter()
        .filter(|s| findings.reported_on.contains(&(s.code, s.function.clone())))
        .collect();
    skipped.extend(unproved);
    skipped.extend(common_tab_skips(
        &analysis,
        &findings.reported_in_common,
        common,
    ));
    let zero = plans.zero;

    let mut edits = Vec::new();
    let mut first_use: Option<(usize, &'static str)> = None;
    // A loop started at a constant `#define ZERO 0` is unrolled anyway unless the same run
    // redefines the macro.
    let zero_fixed = !zero.constant
        || fixes
            .iter()
            .any(|p| p.fixes_zero && (unsafe_fixes || p.edit.applicability == Applicability::Safe));
    for p in fixes {
        if p.uses_zero && !zero_fixed {
            skipped.push(Skipped {
                code: p.edit.code,
                function: p.edit.function.clone(),
                reason: format!(
                    "the loop would start at `{}`, a constant until SN203 redefines it",
                    zero.name
                ),
            });
            continue;
        }
        if p.edit.applicability == Applicability::Unsafe && !unsafe_fixes {
            skipped.push(Skipped {
                code: p.edit.code,
                function: p.edit.function.clone(),
                reason: format!(
                    "unsafe ({}); use --unsafe-fixes to apply",
                    p.unsafe_reasons.join("; ")
                ),
            });
            continue;
        }
        if p.uses_zero && first_use.is_none_or(|(a, _)| p.anchor < a) {
            first_use = Some((p.anchor, p.edit.code));
        }
        edits.push(p.edit);
    }
    if edits.is_empty() {
        return Ok(FixOutcome {
            text: file.text().to_string(),
            edits,
            skipped,
        });
    }
    if let Some((at, code)) = first_use {
        if let Some(insert) = zero.insertion(file, at, code) {
            edits.push(insert);
        }
    }
    edits.sort_by_key(|e| (e.range.start, e.range.end));
    if edits.windows(2).any(|w| w[0].range.end > w[1].range.start) {
        return Err(FixError::Rewrite {
            message: "two fixes overlap; run `fix` once per rule".into(),
        });
    }
    let text = apply(file.text(), &edits);
    verify::rewritten(&analysis, &edits, &text, common)?;
    Ok(FixOutcome {
        text,
        edits,
        skipped,
    })
}

/// The fixes check reports on normal functions of the Common tab, which `fix` does not
/// edit (it writes the pass only): where each function is, and how to fix it there.
fn common_tab_skips(
    analysis: &analysis::Analysis<'_>,
    reported: &[(&'static str, usize)],
    common: Option<&SourceFile>,
) -> Vec<Skipped> {
    let Some(common) = common else {
        return Vec::new();
    };
    let composed = &analysis.program.unit.composed;
    analysis
        .common_normals
        .iter()
        .flat_map(|n| {
            reported
                .iter()
                .filter(move |(code, at)| *at == n.range.start && FIXED_IN_PLACE.contains(code))
                .map(move |(code, _)| {
                    let (line, _) = common.line_col(composed.location(n.range.start).offset);
                    Skipped {
                        code,
                        function: n.name.clone(),
                        reason: format!(
                            "it is defined in the Common tab, {}:{line}, and fix edits this file only; fix it there: `sdf-normals fix {}`",
                            common.name(),
                            common.name()
                        ),
                    }
                })
        })
        .collect()
}

/// The codes whose fix rewrites the normal function itself.
const FIXED_IN_PLACE: [&str; 2] = ["SN201", "SN202"];

#[cfg(test)]
mod tests;
