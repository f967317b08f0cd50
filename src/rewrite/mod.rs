//! The rewrites `fix` makes, planned from the analysis and proved on the re-parsed output:
//! unrolled tetrahedron normals into the anti-inlining loop form (SN201), literal loop starts
//! to `ZERO` (SN202), and a constant `#define ZERO 0` to a runtime zero (SN203).
//!
//! Every rewrite is planned from the analysis, applied as byte edits to the user's text, and
//! then proved on the re-parsed output: the rewritten function must sample the same SDF at the
//! same offsets in the same order, with weights equal to the source's (a safe fix) or a
//! positive multiple of them (safe only when the result is normalized). Nothing is returned
//! that has not passed that check.
//!
//! It sits below [`crate::rules`] (a rule attaches the fix planned here to its finding) and
//! below [`crate::fix`] (which proves and applies the fixes of the findings check reports).

pub mod forms;
pub(crate) mod syntax;
pub(crate) mod tetra_loop;
pub mod verify;
pub(crate) mod zero;

use std::collections::BTreeSet;
use std::fmt;
use std::ops::Range;

use serde::Serialize;

use crate::analysis::{self, Analysis, Estimator, LoopBound};
use crate::diagnostic::Applicability;
pub use crate::diagnostic::{Edit, Fix};
use crate::source::SourceFile;

pub use tetra_loop::CANONICAL_ORDER;
pub use zero::ZERO_BODY;

/// A fix that was not applied, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    pub code: &'static str,
    pub function: String,
    pub reason: String,
}

/// Why nothing could be produced.
#[derive(Debug, Clone, PartialEq)]
pub enum FixError {
    /// The input does not parse (nothing is rewritten in a file the tool cannot read).
    Parse {
        line: usize,
        column: usize,
        message: String,
    },
    /// The rewritten text failed its own checks; it is never returned.
    Rewrite { message: String },
}

impl fmt::Display for FixError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FixError::Parse {
                line,
                column,
                message,
            } => write!(f, "{line}:{column}: {message}"),
            FixError::Rewrite { message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for FixError {}

/// Applies non-overlapping edits, through the front end's one edit type
/// ([`crate::source::edit`]).
pub fn apply(text: &str, edits: &[Edit]) -> String {
    let mut all = crate::source::edit::Edits::new();
    for e in edits {
        all.replace(e.range.clone(), e.replacement.as_str());
    }
    all.apply_to_str(text)
}

/// Every rewrite of a file, planned once per command: the rules attach each fix to the finding
/// it removes, and `fix` takes what the reported findings carry.
pub struct Plans {
    pub(crate) fixes: Vec<Fix>,
    pub(crate) skipped: Vec<Skipped>,
    pub(crate) zero: zero::ZeroChoice,
    /// `(macro, function, anchor)`: each loop-start macro's one SN203 fix (or why there is
    /// none) is planned with the first normal function whose loop starts at it.
    zero_macro_owners: Vec<(String, String, usize)>,
}

impl Plans {
    /// The fix of `code` in `function`, which starts at `anchor` in the user's file (one of
    /// several overloads of the name), or why `fix` leaves the finding alone.
    pub fn fix_for(&self, code: &str, function: &str, anchor: usize) -> Option<Result<&Fix, &str>> {
        if let Some(p) = self
            .fixes
            .iter()
            .find(|p| p.edit.code == code && p.edit.function == function && p.anchor == anchor)
        {
            return Some(Ok(p));
        }
        self.skipped
            .iter()
            .find(|s| s.code == code && s.function == function)
            .map(|s| Err(s.reason.as_str()))
    }

    /// The SN203 fix of the loop-start macro `name`, which every loop starting at it reports,
    /// or why `fix` leaves it alone.
    pub fn zero_macro_fix(&self, name: &str) -> Option<Result<&Fix, &str>> {
        let (_, function, anchor) = self.zero_macro_owners.iter().find(|(m, ..)| m == name)?;
        self.fix_for("SN203", function, *anchor)
    }

    /// The SN203 edits of the constant macro rewritten loops start at: needed by every fix
    /// that starts a loop at it, whether or not an existing loop does.
    pub(crate) fn zero_fixes(&self) -> impl Iterator<Item = &Fix> {
        self.fixes.iter().filter(|p| p.fixes_zero)
    }
}

/// An SN201 fix that holds: the candidate chosen and the whole text it was proved in (the
/// file with the edit and the `#define` it needs).
#[derive(Debug, Clone)]
pub(crate) struct Proved {
    pub edit: Edit,
    pub unsafe_reasons: Vec<String>,
    pub text: String,
}

/// Proves one SN201 fix on its own: the first of its candidates that holds and is safe, else
/// the first that holds (a later spelling whose terms are exactly the source's is safe where
/// an earlier multiple is not); `Err` with the first candidate's reason when none holds.
pub(crate) fn prove_one(
    p: &Fix,
    zero: &zero::ZeroChoice,
    original: &verify::Original,
    file: &SourceFile,
    common: Option<&SourceFile>,
) -> Result<Proved, String> {
    let mut first_error = None;
    let mut unsafe_fallback = None;
    let candidates = std::iter::once((&p.edit, &p.unsafe_reasons))
        .chain(p.alternatives.iter().map(|(e, r)| (e, r)));
    for (edit, reasons) in candidates {
        match prove_alone(original, file, common, edit, zero, p.anchor) {
            Ok(text) => {
                let proved = Proved {
                    edit: edit.clone(),
                    unsafe_reasons: reasons.clone(),
                    text,
                };
                if edit.applicability == Applicability::Safe {
                    return Ok(proved);
                }
                unsafe_fallback.get_or_insert(proved);
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    unsafe_fallback.ok_or_else(|| first_error.unwrap_or_else(|| "no rewrite could be built".into()))
}

/// Start of the first function a fix will make start a loop at `ZERO` (composed text).
pub(crate) fn first_zero_user(analysis: &Analysis<'_>) -> usize {
    analysis
        .normals
        .iter()
        .filter(|n| {
            (n.estimator == Estimator::Tetrahedron && n.geometry.is_consistent())
                || n.loop_bound == Some(LoopBound::Literal)
        })
        .map(|n| n.range.start)
        .min()
        .unwrap_or(usize::MAX)
}

/// Proves one SN201 edit on its own (with the `#define` it needs), so that a candidate the
/// proof rejects gives way to the next instead of failing the whole file; the proved text.
fn prove_alone(
    original: &verify::Original,
    file: &SourceFile,
    common: Option<&SourceFile>,
    edit: &Edit,
    zero: &zero::ZeroChoice,
    anchor: usize,
) -> Result<String, String> {
    let mut edits = vec![edit.clone()];
    if let Some(insert) = zero.insertion(file, anchor, edit.code) {
        edits.push(insert);
    }
    edits.sort_by_key(|e| (e.range.start, e.range.end));
    if edits.windows(2).any(|w| w[0].range.end > w[1].range.start) {
        return Err("the `#define` of the loop start would land inside the rewrite".into());
    }
    let text = apply(file.text(), &edits);
    verify::rewritten(original, &edits, &text, common).map_err(|e| e.to_string())?;
    Ok(text)
}

/// Plans every rewrite of the file from the analysis, unproved: the fixes the rules attach to
/// their findings (or why there is none), which `fix` proves and applies. Built once per file
/// and command.
pub fn plan_all(analysis: &Analysis<'_>, file: &SourceFile) -> Plans {
    let zero = zero::choose(analysis, first_zero_user(analysis));
    let mut edits = Vec::new();
    let mut skipped = Vec::new();
    let mut fixed_macros = BTreeSet::new();
    let mut zero_macro_owners = Vec::new();
    let newline = file.line_ending();
    let composed = &analysis.program.unit.composed;
    for n in &analysis.normals {
        let anchor = composed.user_range(n.range.clone()).map_or(0, |r| r.start);
        let zero_name = match &zero {
            Ok(z) => z.name.clone(),
            Err(why) => {
                if n.estimator == Estimator::Tetrahedron || n.loop_bound == Some(LoopBound::Literal)
                {
                    skipped.push(Skipped {
                        code: if n.estimator == Estimator::Tetrahedron {
                            "SN201"
                        } else {
                            "SN202"
                        },
                        function: n.name.clone(),
                        reason: why.clone(),
                    });
                }
                // A constant loop-start macro would be redefined from the same missing input.
                if let (Some(LoopBound::ZeroMacro), Some((name, _))) = (n.loop_bound, &n.loop_init)
                {
                    if fixed_macros.insert(name.clone()) {
                        zero_macro_owners.push((name.clone(), n.name.clone(), anchor));
                        skipped.push(Skipped {
                            code: "SN203",
                            function: n.name.clone(),
                            reason: why.clone(),
                        });
                    }
                }
                continue;
            }
        };
        if n.estimator == Estimator::Tetrahedron && n.geometry.is_consistent() {
            match tetra_loop::plans(analysis, n, &zero_name, newline) {
                Ok(candidates) => {
                    let mut why: Option<String> = None;
                    let mut built = Vec::new();
                    for plan in candidates {
                        let Some(range) = composed.user_range(plan.region.clone()) else {
                            why.get_or_insert("the function is not in this file".into());
                            continue;
                        };
                        let replacement = match user_spelling(composed, file, &plan.replacement) {
                            Ok(r) => r,
                            Err(e) => {
                                why.get_or_insert(e);
                                continue;
                            }
                        };
                        let edit = Edit {
                            code: "SN201",
                            function: n.name.clone(),
                            range,
                            replacement,
                            applicability: plan.applicability,
                        };
                        built.push((edit, plan.unsafe_reasons));
                    }
                    let mut built = built.into_iter();
                    match built.next() {
                        Some((edit, unsafe_reasons)) => edits.push(Fix {
                            edit,
                            alternatives: built.collect(),
                            unsafe_reasons,
                            uses_zero: true,
                            fixes_zero: false,
                            anchor,
                        }),
                        None => skipped.push(Skipped {
                            code: "SN201",
                            function: n.name.clone(),
                            reason: why.unwrap_or_else(|| "no rewrite could be built".into()),
                        }),
                    }
                }
                Err(reason) => skipped.push(Skipped {
                    code: "SN201",
                    function: n.name.clone(),
                    reason,
                }),
            }
        }
        if n.loop_bound == Some(LoopBound::Literal) {
            match zero::loop_bound_edit(analysis, n, &zero_name) {
                Ok(edit) => edits.push(Fix {
                    edit,
                    alternatives: Vec::new(),
                    unsafe_reasons: Vec::new(),
                    uses_zero: true,
                    fixes_zero: false,
                    anchor,
                }),
                Err(reason) => skipped.push(Skipped {
                    code: "SN202",
                    function: n.name.clone(),
                    reason,
                }),
            }
        }
        if n.loop_bound == Some(LoopBound::ZeroMacro) {
            if let Some((name, _)) = &n.loop_init {
                if fixed_macros.insert(name.clone()) {
                    zero_macro_owners.push((name.clone(), n.name.clone(), anchor));
                    match zero::zero_macro_edit(analysis, file, name) {
                        Ok(Some((edit, reasons))) => edits.push(Fix {
                            edit: Edit {
                                function: n.name.clone(),
                                ..edit
                            },
                            alternatives: Vec::new(),
                            unsafe_reasons: reasons,
                            uses_zero: false,
                            fixes_zero: zero.as_ref().is_ok_and(|z| z.constant && &z.name == name),
                            anchor,
                        }),
                        Ok(None) => {}
                        Err(reason) => skipped.push(Skipped {
                            code: "SN203",
                            function: n.name.clone(),
                            reason,
                        }),
                    }
                }
            }
        }
    }
    // Rewritten loops that start at a constant `#define ZERO 0` need its SN203 edit even
    // when no existing loop starts at it.
    if let (Ok(z), Some(first)) = (&zero, edits.iter().find(|p| p.uses_zero)) {
        if z.constant && !fixed_macros.contains(&z.name) {
            let (function, anchor) = (first.edit.function.clone(), first.anchor);
            match zero::zero_macro_edit(analysis, file, &z.name) {
                Ok(Some((edit, reasons))) => edits.push(Fix {
                    edit: Edit {
                        function: function.clone(),
                        ..edit
                    },
                    alternatives: Vec::new(),
                    unsafe_reasons: reasons,
                    uses_zero: false,
                    fixes_zero: true,
                    anchor,
                }),
                Ok(None) => {}
                Err(reason) => skipped.push(Skipped {
                    code: "SN203",
                    function,
                    reason,
                }),
            }
        }
    }
    usage_edits(analysis, file, &mut edits);
    // Every replacement is written in the user's spelling (SN201's already is, before its
    // proof); one that cannot be is not written at all.
    let mut kept = Vec::with_capacity(edits.len());
    for mut p in edits {
        match user_spelling(composed, file, &p.edit.replacement) {
            Ok(r) => {
                p.edit.replacement = r;
                kept.push(p);
            }
            Err(reason) => skipped.push(Skipped {
                code: p.edit.code,
                function: p.edit.function.clone(),
                reason,
            }),
        }
    }
    Plans {
        fixes: kept,
        skipped,
        zero: zero.unwrap_or_default(),
        zero_macro_owners,
    }
}

/// The rules about how the pass uses its normals whose finding has an obvious edit: wrap the
/// raw normal an AO loop steps along in `normalize` (SN502), wrap a bumped normal in
/// `normalize` (SN503), turn `1.0 - dot(nor, rd)` into `1.0 + dot(nor, rd)` (SN505). Each
/// changes the image (that is the point), so each is unsafe.
pub const USAGE_FIXES: [&str; 3] = ["SN502", "SN503", "SN505"];

fn usage_edits(analysis: &Analysis<'_>, file: &SourceFile, edits: &mut Vec<Fix>) {
    let normalize = |t: &str| Some(format!("normalize({t})"));
    let mut add = |code: &'static str,
                   function: &str,
                   range: &Range<usize>,
                   replace: &dyn Fn(&str) -> Option<String>,
                   reason: &str| {
        let composed = &analysis.program.unit.composed;
        let Some(user) = composed.user_range(range.clone()) else {
            return;
        };
        if edits
            .iter()
            .any(|p| p.edit.code == code && p.edit.range == user)
        {
            return;
        }
        let Some(replacement) = replace(file.slice(user.clone())) else {
            return;
        };
        edits.push(Fix {
            edit: Edit {
                code,
                function: function.to_string(),
                range: user.clone(),
                replacement,
                applicability: Applicability::Unsafe,
            },
            alternatives: Vec::new(),
            unsafe_reasons: vec![reason.to_string()],
            uses_zero: false,
            fixes_zero: false,
            anchor: user.start,
        });
    };
    for s in &analysis.ao_steps {
        add(
            "SN502",
            &s.function,
            &s.source_range,
            &normalize,
            "the AO taps move to where a unit normal puts them, which changes the image",
        );
    }
    for b in &analysis.bump_uses {
        add(
            "SN503",
            &b.function,
            &b.bump_range,
            &normalize,
            "the lighting gets a unit normal, which changes the image",
        );
    }
    for t in &analysis.fresnel_terms {
        add(
            "SN505",
            &t.function,
            &t.term_range,
            &fresnel_towards_eye,
            "the fresnel rim moves to the silhouette, which changes the image",
        );
    }
}

/// `1.0 - dot(nor, rd)` as `1.0 + dot(nor, rd)`: the `-` before the `dot` becomes `+`.
fn fresnel_towards_eye(term: &str) -> Option<String> {
    let dot = term.find("dot")?;
    let minus = term[..dot].rfind('-')?;
    term[minus + 1..dot]
        .chars()
        .all(|c| c.is_whitespace() || c == '(')
        .then(|| format!("{}+{}", &term[..minus], &term[minus + 1..]))
}

impl Plans {
    /// The usage fix (see [`USAGE_FIXES`]) of `code` at `range` of the user's file, where its
    /// finding is reported.
    pub fn usage_fix(&self, code: &str, range: &Range<usize>) -> Option<&Fix> {
        self.fixes
            .iter()
            .find(|p| p.edit.code == code && p.edit.range == *range)
    }
}

/// `replacement` (built from the parsed text) with every name a front-end repair made up put
/// back as the user wrote it. The `struct_shadow` repair renames a local that hides a struct
/// (`light` -> `light_v`) and its fresh names occur nowhere in the user's text, so each one in
/// a replacement stands for the user's name at the same place; the rewrite is then proved on
/// the re-parsed file as any other. A made-up name for a name in the Common tab cannot be
/// spelled in this file: `Err`, and nothing is written.
pub(crate) fn user_spelling(
    composed: &crate::source::Composed,
    file: &SourceFile,
    replacement: &str,
) -> Result<String, String> {
    // One fresh name serves every scope hiding the same struct, in either file; it can be
    // written here when one of those scopes is in this file (the spelling is the same name).
    let mut originals: Vec<(&str, Option<&str>)> = Vec::new();
    for (out, origin, src) in composed.renamed() {
        let fresh = &composed.text()[out];
        let original = (origin == crate::source::Origin::User).then(|| file.slice(src));
        match originals.iter_mut().find(|(f, _)| *f == fresh) {
            Some((_, known)) => *known = known.or(original),
            None => originals.push((fresh, original)),
        }
    }
    if originals.is_empty() {
        return Ok(replacement.to_string());
    }
    let mut out = String::with_capacity(replacement.len());
    let mut copied = 0;
    for tok in crate::source::lex::tokenize(replacement) {
        if tok.kind != crate::source::lex::TokKind::Ident {
            continue;
        }
        let Some((fresh, original)) = originals.iter().find(|(f, _)| *f == tok.text(replacement))
        else {
            continue;
        };
        let Some(original) = original else {
            return Err(format!(
                "the rewrite would need `{fresh}`, a name the tool gives a local that hides a struct of the Common tab"
            ));
        };
        out.push_str(&replacement[copied..tok.start]);
        out.push_str(original);
        copied = tok.end;
    }
    out.push_str(&replacement[copied..]);
    Ok(out)
}

/// `true` when `function` (or anything it calls) writes a global or has out parameters: the
/// order and number of its calls are then observable.
pub fn has_side_effects(prog: &analysis::Program<'_>, function: &str) -> bool {
    let e = effects(prog, function, None);
    !e.globals.is_empty() || !e.out_params.is_empty()
}

/// What calling a function can change outside itself.
#[derive(Debug, Default)]
struct Effects {
    /// Globals it (or anything it calls) writes.
    globals: BTreeSet<String>,
    /// `(parameter index, name)` of its own `out`/`inout` parameters.
    out_params: Vec<(usize, String)>,
}

/// What calling `function` with `arity` arguments can change: the overloads of that many
/// parameters (every overload when `arity` is `None`, or when none has that many).
fn effects(prog: &analysis::Program<'_>, function: &str, arity: Option<usize>) -> Effects {
    let mut e = Effects::default();
    let overloads = called_overloads(prog, function, arity);
    for f in &overloads {
        for (i, p) in f.params.iter().enumerate() {
            if p.mode != analysis::program::ParamMode::In && !e.out_params.iter().any(|x| x.0 == i)
            {
                e.out_params.push((i, p.name.clone()));
            }
        }
    }
    let mut seen = BTreeSet::new();
    seen.insert(function.to_string());
    for f in overloads {
        globals_written_by(prog, f, &mut seen, &mut e.globals);
    }
    e
}

/// The overloads of `function` a call with `arity` arguments can be.
fn called_overloads<'p, 'a>(
    prog: &'p analysis::Program<'a>,
    function: &str,
    arity: Option<usize>,
) -> Vec<&'p analysis::program::Function<'a>> {
    let all: Vec<_> = prog
        .functions
        .iter()
        .filter(|f| f.name == function)
        .collect();
    let Some(n) = arity else { return all };
    let matching: Vec<_> = all
        .iter()
        .copied()
        .filter(|f| f.params.len() == n)
        .collect();
    if matching.is_empty() {
        all
    } else {
        matching
    }
}

fn globals_written(
    prog: &analysis::Program<'_>,
    function: &str,
    seen: &mut BTreeSet<String>,
    out: &mut BTreeSet<String>,
) {
    if !seen.insert(function.to_string()) {
        return;
    }
    for f in prog.functions_named(function) {
        globals_written_by(prog, f, seen, out);
    }
}

/// [`globals_written`] for one overload.
fn globals_written_by(
    prog: &analysis::Program<'_>,
    f: &analysis::program::Function<'_>,
    seen: &mut BTreeSet<String>,
    out: &mut BTreeSet<String>,
) {
    {
        let Some(def) = f.def else { return };
        let names: Vec<_> = def
            .statement
            .statement_list
            .iter()
            .map(syntax::statement_names)
            .collect();
        let mut locals: BTreeSet<String> = f.params.iter().map(|p| p.name.clone()).collect();
        locals.extend(names.iter().flat_map(|n| n.declares.iter().cloned()));
        for n in &names {
            out.extend(
                n.writes
                    .iter()
                    .filter(|w| !locals.contains(*w) && prog.globals.contains_key(*w))
                    .cloned(),
            );
            for c in &n.calls {
                if prog.is_user_function(c) {
                    globals_written(prog, c, seen, out);
                }
            }
        }
        // A global passed to an `out`/`inout` parameter of a callee is written too.
        for st in &def.statement.statement_list {
            crate::parse::visit::each_expr_in_statement(st, |e| {
                let glsl_lang::ast::ExprData::FunCall(id, args) = &e.content else {
                    return;
                };
                let Some(name) = id.as_ident() else { return };
                for g in prog.functions_named(name.0.as_str()) {
                    for (i, p) in g.params.iter().enumerate() {
                        if p.mode == analysis::program::ParamMode::In {
                            continue;
                        }
                        if let Some(base) = args
                            .get(i)
                            .and_then(|a| analysis::program::base_variable(a))
                        {
                            if !locals.contains(base) && prog.globals.contains_key(base) {
                                out.insert(base.to_string());
                            }
                        }
                    }
                }
            });
        }
    }
}

/// Why the loop could compute something else than the unrolled sum because of what `callee`
/// changes, naming the variable. The loop calls the SDF with the same arguments, as many
/// times, in the same order, so the state it leaves (a material id, a glow accumulator) is
/// the same; what can differ is a value the sum itself reads between the calls, where GLSL
/// does not fix the order in which the terms of `a + b` are evaluated.
/// `sum_text` is the source of the statements the loop replaces.
pub(crate) fn side_effect_reasons(
    prog: &analysis::Program<'_>,
    callee: &str,
    position_arg: usize,
    extra: &[String],
    sum_text: &[&str],
) -> Vec<String> {
    let e = effects(prog, callee, Some(extra.len() + 1));
    let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
    for t in sum_text {
        for id in crate::source::identifiers(t) {
            *counts.entry(id).or_default() += 1;
        }
    }
    let mut reasons = Vec::new();
    for g in &e.globals {
        if counts.contains_key(g.as_str()) {
            reasons.push(format!(
                "`{callee}` writes the global `{g}`, which the sum reads between the calls"
            ));
        }
    }
    for (i, name) in &e.out_params {
        if *i == position_arg {
            reasons.push(format!(
                "`{callee}` writes its position parameter `{name}` (`out`/`inout`)"
            ));
            continue;
        }
        let k = if *i < position_arg { *i } else { i - 1 };
        let Some(arg) = extra.get(k) else {
            reasons.push(format!(
                "`{callee}` has an `out`/`inout` parameter `{name}`"
            ));
            continue;
        };
        // Each of the four calls names the argument once; any other mention reads it.
        for id in crate::source::identifiers(arg) {
            let per_call = crate::source::identifiers(arg).filter(|x| *x == id).count();
            if counts.get(id).copied().unwrap_or(0) > 4 * per_call {
                reasons.push(format!(
                    "`{callee}` writes `{id}` through its `out`/`inout` parameter `{name}`, and the sum reads it between the calls"
                ));
                break;
            }
        }
    }
    reasons
}
