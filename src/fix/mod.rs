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
pub mod ray_distance;
#[cfg(feature = "native")]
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
    let mut planned = Planned::new(&analysis, linter, &findings, rules, file, common);
    planned.outcome(&|_| true, unsafe_fixes)
}

/// Checks a file as `check` does and plans the fixes of its findings from the same parse: the
/// language server's one parse per change. `None` where the file does not parse. Runs on a
/// thread with a large stack.
pub fn check_and_plan(
    file: &SourceFile,
    common: Option<&SourceFile>,
    opts: &crate::check::CheckOptions,
) -> (crate::check::FileReport, Option<Planned>) {
    let (file, common, opts) = (file.clone(), common.cloned(), opts.clone());
    parse::with_large_stack(move || {
        crate::check::check_then(
            &file,
            common.as_ref(),
            &opts,
            |analysis, linter, findings| {
                Planned::new(
                    analysis,
                    linter,
                    findings,
                    &opts.rules,
                    &file,
                    common.as_ref(),
                )
            },
        )
    })
}

/// The fixes of one text, as the findings check reported carry them, planned from one parse.
/// Each outcome asked for ([`Planned::outcome`]) applies the fixes of the codes it selects;
/// every fix is proved once, when it is first asked for, and a text already proved whole is
/// not proved again (so `fix` proves a file with one rewrite once, and the server's quick
/// fixes and "fix all" share their proofs).
pub struct Planned {
    file: SourceFile,
    common: Option<SourceFile>,
    original: verify::Original,
    /// The findings' fixes, one per edit.
    fixes: Vec<Fix>,
    /// The SN203 edits of the constant macro rewritten loops start at (see
    /// [`crate::rewrite::Plans::zero_fixes`]), when SN203 is enabled.
    zero_fixes: Vec<Fix>,
    zero: crate::rewrite::zero::ZeroChoice,
    /// Why `fix` leaves a finding check reports alone, by the planned rewrites.
    skipped: Vec<Skipped>,
    /// Each SN201 fix's proof, by the fix's first candidate.
    proofs: Vec<(Edit, Result<crate::rewrite::Proved, String>)>,
    /// Whole texts a proof has accepted.
    proved_texts: Vec<String>,
}

impl Planned {
    fn new(
        analysis: &analysis::Analysis<'_>,
        linter: Linter<'_>,
        findings: &crate::rules::Findings,
        rules: &RuleSettings,
        file: &SourceFile,
        common: Option<&SourceFile>,
    ) -> Planned {
        let plans = linter.into_plans();
        let mut fixes: Vec<Fix> = Vec::new();
        for fix in findings.diagnostics.iter().filter_map(|d| d.fix.as_ref()) {
            // Two findings may carry one edit (two loops starting at one constant macro).
            if !fixes.iter().any(|f| f.edit == fix.edit) {
                fixes.push(fix.clone());
            }
        }
        // A loop a fix starts at a constant `#define ZERO 0` needs the macro's SN203 edit,
        // found on such a loop or not, unless SN203 is switched off (then those fixes are
        // skipped, see `zero_fixed` in `outcome`).
        let zero_fixes = if rules.enabled("SN203") {
            plans.zero_fixes().cloned().collect()
        } else {
            Vec::new()
        };
        let mut skipped: Vec<Skipped> = plans
            .skipped
            .iter()
            .filter(|s| findings.reported_on.contains(&(s.code, s.function.clone())))
            .cloned()
            .collect();
        skipped.extend(common_tab_skips(
            analysis,
            &findings.reported_in_common,
            common,
        ));
        Planned {
            file: file.clone(),
            common: common.cloned(),
            original: verify::Original::of(analysis),
            fixes,
            zero_fixes,
            zero: plans.zero.clone(),
            skipped,
            proofs: Vec::new(),
            proved_texts: Vec::new(),
        }
    }

    /// Applies the fixes of the codes `select` keeps (unsafe ones with `unsafe_fixes`),
    /// proved.
    pub fn outcome(
        &mut self,
        select: &dyn Fn(&str) -> bool,
        unsafe_fixes: bool,
    ) -> Result<FixOutcome, FixError> {
        let file = self.file.clone();
        let mut fixes: Vec<Fix> = self
            .fixes
            .iter()
            .filter(|f| select(f.edit.code))
            .cloned()
            .collect();
        if select("SN203") && fixes.iter().any(|f| f.uses_zero) {
            for zero in &self.zero_fixes {
                if !fixes.iter().any(|f| f.edit == zero.edit) {
                    fixes.push(zero.clone());
                }
            }
        }
        let mut skipped: Vec<Skipped> = self
            .skipped
            .iter()
            .filter(|s| select(s.code))
            .cloned()
            .collect();
        // Each SN201 fix proved on its own, once: its candidate that holds, or why none does.
        let mut kept = Vec::with_capacity(fixes.len());
        for mut p in fixes {
            if p.edit.code != "SN201" {
                kept.push(p);
                continue;
            }
            match self.proof(&p) {
                Ok(proved) => {
                    p.edit = proved.edit;
                    p.unsafe_reasons = proved.unsafe_reasons;
                    p.alternatives.clear();
                    kept.push(p);
                }
                Err(reason) => skipped.push(Skipped {
                    code: p.edit.code,
                    function: p.edit.function.clone(),
                    reason,
                }),
            }
        }
        let fixes = kept;
        let zero = &self.zero;

        let mut edits = Vec::new();
        let mut first_use: Option<(usize, &'static str)> = None;
        // A loop started at a constant `#define ZERO 0` is unrolled anyway unless the same
        // run redefines the macro.
        let zero_fixed = !zero.constant
            || fixes.iter().any(|p| {
                p.fixes_zero && (unsafe_fixes || p.edit.applicability == Applicability::Safe)
            });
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
            if let Some(insert) = zero.insertion(&file, at, code) {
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
        // One rewrite and its `#define` is the text its own proof accepted: not again.
        if !self.proved_texts.contains(&text) {
            verify::rewritten(&self.original, &edits, &text, self.common.as_ref())?;
            self.proved_texts.push(text.clone());
        }
        Ok(FixOutcome {
            text,
            edits,
            skipped,
        })
    }

    /// The proof of one SN201 fix, proved the first time it is asked for.
    fn proof(&mut self, p: &Fix) -> Result<crate::rewrite::Proved, String> {
        if let Some((_, r)) = self.proofs.iter().find(|(e, _)| *e == p.edit) {
            return r.clone();
        }
        let r = crate::rewrite::prove_one(
            p,
            &self.zero,
            &self.original,
            &self.file,
            self.common.as_ref(),
        );
        if let Ok(proved) = &r {
            self.proved_texts.push(proved.text.clone());
        }
        self.proofs.push((p.edit.clone(), r.clone()));
        r
    }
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
                    // A function a macro writes is no text `fix` can rewrite there either.
                    let written = composed.text().get(n.name_range.clone());
                    let how = if written == Some(n.name.as_str()) {
                        format!("fix it there: `sdf-normals fix {}`", common.name())
                    } else {
                        format!(
                            "there the macro `{}` writes it; rewrite the macro's body by hand",
                            crate::source::collapse_whitespace(written.unwrap_or("?"))
                        )
                    };
                    Skipped {
                        code,
                        function: n.name.clone(),
                        reason: format!(
                            "it is defined in the Common tab, {}:{line}, and fix edits this file only; {how}",
                            common.name(),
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
