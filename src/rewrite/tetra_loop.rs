//! The rewrite of an unrolled tetrahedron normal into the anti-inlining loop form.
//!
//! The plan copies the user's own pieces (the position parameter, the epsilon expression, the
//! coefficient, the SDF call's other arguments and accessor) into a loop that visits the
//! vertices in the source's order, and replaces only the statements that computed the sum.
//! [`super::verify`] then proves the result on the re-parsed output.

use std::collections::BTreeSet;
use std::ops::Range;

use glsl_lang::ast::{self, ExprData as E};

use super::syntax::{is_primary, product_factors, statement_names, sum_terms, StatementNames};
use crate::analysis::geometry::weight_poly;
use crate::analysis::poly::{approx_eq, Atom, Atoms, Poly};
use crate::analysis::program::range_of;
use crate::analysis::{Analysis, Estimator, NormalFunction};
use crate::diagnostic::Applicability;
use crate::glsl::float::literal as float_literal;
use crate::parse::visit::each_expr_in_statement;
use crate::source::collapse_whitespace as one_line;
use crate::source::identifiers;

pub use super::forms::CANONICAL_ORDER;
use super::forms::{masks, TetraLoop};

/// A planned rewrite of one function.
#[derive(Debug, Clone)]
pub struct TetraPlan {
    /// Bytes of the composed text that are replaced.
    pub region: Range<usize>,
    pub replacement: String,
    pub applicability: Applicability,
    /// Why the fix is unsafe, when it is.
    pub unsafe_reasons: Vec<String>,
}

/// What the loop is built from.
#[derive(Debug, Clone)]
struct Pieces {
    eps_text: String,
    eps_first: bool,
    coef_text: Option<String>,
    coef_value: f64,
    folded: bool,
    /// The loop's weights are the source's exactly: `coef_text` is the proven weight factor.
    exact: bool,
}

/// Every rewrite of `n` the tool can build, best first: from the user's own pieces (their
/// `vec2` vertex vector, epsilon text and coefficient) when the function is spelled that way,
/// then from what the analysis proved about the samples (offsets, order, weights), with the
/// user's epsilon text where one of the offset's factors is it and the exact value otherwise.
/// The caller proves each on the re-parsed output and keeps the first that holds.
pub fn plans(
    analysis: &Analysis<'_>,
    n: &NormalFunction,
    zero: &str,
    newline: &str,
) -> Result<Vec<TetraPlan>, String> {
    if n.estimator != Estimator::Tetrahedron || !n.geometry.is_consistent() {
        return Err("it is not a well-formed unrolled tetrahedron".into());
    }
    if n.samples != 4 || n.bail.is_some() {
        return Err("the tool could not follow every step of the function".into());
    }
    // The loop is written around the position; one the body computes would be lost with the
    // body it is computed in.
    if let Some(why) = n.local_position_reason() {
        return Err(why);
    }
    let prog = &analysis.program;
    let f = prog
        .function_at(&n.name, &n.range)
        .ok_or("the function's definition was not found")?;
    let def = f.def.ok_or("the function has no body")?;
    // A function a macro writes (`NORMALFUNC(calcNormal, map, 0.001)` at file scope) has no
    // text of its own to rewrite: its name is not spelled where the tree says it is.
    let text = prog.unit.text();
    if text.get(f.name_range.clone()) != Some(f.name.as_str()) {
        return Err(format!(
            "`{}` is written by the macro `{}`; rewrite the macro's body by hand",
            f.name,
            one_line(text.get(f.name_range.clone()).unwrap_or("?"))
        ));
    }
    // A sample written through a function-like macro has no call of its own in the text:
    // the user's pieces cannot be read from it, only what the analysis proved.
    let mut via_macro = None;
    for &s in &n.sample_indices {
        let r = &n.interpretation.samples[s].call_range;
        match find_expr(&def.statement, r).map(|e| &e.content) {
            Some(E::FunCall(id, _))
                if id.as_ident().is_some_and(|i| i.0.as_str() == n.sdf.callee) => {}
            _ => {
                via_macro.get_or_insert_with(|| one_line(text.get(r.clone()).unwrap_or("?")));
            }
        }
    }
    let macro_err = |why: String| match &via_macro {
        Some(m) => format!("the samples are written through a macro (`{m}`) and {why}"),
        None => why,
    };
    let wrap = match &via_macro {
        Some(_) if n.sdf.wrapped => {
            return Err(macro_err(
                "the position reaches the SDF inside another value, which cannot be read from the macro's text".into(),
            ))
        }
        Some(_) => None,
        None => wrapper(n, def, text)?,
    };
    let targets = targets(n, f, def, prog).map_err(macro_err)?;
    let mut candidates: Vec<Pieces> = Vec::new();
    if via_macro.is_none() {
        if let Ok(p) = pieces(analysis, n, def) {
            candidates.push(p);
        }
    }
    // Through a macro, only the values: the factors of a macro's expansion are not the
    // user's text.
    let semantic = semantic_pieces(analysis, n, def, via_macro.is_none());
    if let Ok(list) = &semantic {
        for p in list {
            if !candidates
                .iter()
                .any(|c| c.eps_text == p.eps_text && c.coef_text == p.coef_text)
            {
                candidates.push(p.clone());
            }
        }
    }
    let mut out = Vec::new();
    let mut first_err = None;
    for target in &targets {
        for p in &candidates {
            match build(
                analysis,
                n,
                f,
                def,
                target,
                p.clone(),
                wrap.as_ref(),
                zero,
                newline,
            ) {
                Ok(plan) => out.push(plan),
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
    }
    if out.is_empty() {
        return Err(macro_err(
            first_err
                .or(semantic.err())
                .unwrap_or_else(|| "no rewrite could be built".into()),
        ));
    }
    Ok(out)
}

/// The text around the position inside the value that carries it to the SDF (`vec4(` and
/// `,iTime)` of `vec4(pos + e.xyy,iTime)`), which the loop (and measure's probes) write
/// around their own position.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Wrap {
    pub before: String,
    pub after: String,
}

impl Wrap {
    /// `pos` (GLSL text) inside the value.
    pub fn around(&self, pos: &str) -> String {
        format!("{}{pos}{}", self.before, self.after)
    }
}

/// The text around `n`'s position where it reaches the SDF inside another value, read from
/// its definition in `prog` ([`wrapper`]): `Ok(None)` where the position is the argument itself.
pub fn wrapper_of(
    prog: &crate::analysis::Program<'_>,
    n: &NormalFunction,
) -> Result<Option<Wrap>, String> {
    if !n.sdf.wrapped {
        return Ok(None);
    }
    let def = prog
        .function_at(&n.name, &n.range)
        .and_then(|f| f.def)
        .ok_or("the function's definition was not found")?;
    wrapper(n, def, prog.unit.text())
}

/// For a normal whose position reaches the SDF inside another value, that value's text around
/// the position, read from the four calls: they must build it alike, as one loop body does.
/// The proof ([`super::verify`]) compares what the rebuilt value holds with the original's.
fn wrapper(
    n: &NormalFunction,
    def: &ast::FunctionDefinition,
    text: &str,
) -> Result<Option<Wrap>, String> {
    if !n.sdf.wrapped {
        return Ok(None);
    }
    let mut first: Option<(Wrap, String)> = None;
    for &s in &n.sample_indices {
        let sample = &n.interpretation.samples[s];
        let arg = find_expr(&def.statement, &sample.call_range).and_then(|c| match &c.content {
            E::FunCall(_, args) => args.get(sample.arg_index),
            _ => None,
        });
        let Some(arg) = arg else {
            return Err("the sample call was not found".into());
        };
        let whole = one_line(&text[range_of(arg)]);
        let inner = written_position(arg, n).filter(|p| !std::ptr::eq(*p, arg));
        let Some(inner) = inner else {
            return Err(format!(
                "the position reaches `{}` inside `{whole}`, which is not built in the call from `{} + offset`; the loop form rebuilds only a constructor written there",
                n.sdf.callee, n.position_param
            ));
        };
        let (a, i) = (range_of(arg), range_of(inner));
        // The user's spacing (`Probe(0.25, q`), on one line as the loop's body is.
        let squash = |t: &str| {
            let mut out = String::with_capacity(t.len());
            for (k, part) in t.split(char::is_whitespace).enumerate() {
                if k > 0 && !out.ends_with(' ') {
                    out.push(' ');
                }
                out.push_str(part);
            }
            out
        };
        let wrap = Wrap {
            before: squash(&text[a.start..i.start]),
            after: squash(&text[i.end..a.end]),
        };
        match &first {
            None => first = Some((wrap, whole)),
            Some((w, first_text)) if w.before != wrap.before || w.after != wrap.after => {
                return Err(format!(
                    "the samples pass the position inside values built differently (`{first_text}` and `{whole}`); the loop builds one value for all four"
                ));
            }
            Some(_) => {}
        }
    }
    Ok(first.map(|(w, _)| w))
}

/// The expression a sample's argument writes the position as: the argument itself, or, where
/// the position reaches the SDF inside another value (`vec4(p + e.xyy, iTime)`,
/// `Ray(p + e.xyy, rd)`), the constructor's argument that is the position plus an offset.
fn written_position<'e>(arg: &'e ast::Expr, n: &NormalFunction) -> Option<&'e ast::Expr> {
    if !n.sdf.wrapped {
        return Some(arg);
    }
    let E::FunCall(_, inner) = &arg.content else {
        return None;
    };
    let is_pos =
        |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == n.position_param);
    inner.iter().find(|e| match &e.content {
        E::Binary(op, a, b) => match op.content {
            ast::BinaryOpData::Add => is_pos(a) || is_pos(b),
            ast::BinaryOpData::Sub => is_pos(a),
            _ => false,
        },
        _ => false,
    })
}

/// The statement that completes the sum, and the expression in it that is the sum.
struct Target {
    /// Index of the statement in the function body.
    index: usize,
    /// Range (composed text) of the sum expression; the statement around it is kept.
    expr: Range<usize>,
    /// The expression is the argument of `normalize`.
    normalized: bool,
    left_chain: bool,
    /// Names the expression reads.
    reads: BTreeSet<String>,
}

/// Finds the sum: the statements at or after the last sample whose expression (the argument
/// of `normalize` where there is one) depends on every sample and is a `vec3`, as the loop's
/// sum is, first to last (the proof of each plan decides). What comes after it (a second
/// `normalize`, a scale, a swizzle, `return nor;`) stays as the user wrote it. A statement
/// of another type that reads every sample (`vec4 s = vec4(map(p + e.xyy), ...)`, the
/// samples kept in a vector and combined later) is not the sum.
fn targets(
    n: &NormalFunction,
    f: &crate::analysis::program::Function<'_>,
    def: &ast::FunctionDefinition,
    prog: &crate::analysis::Program<'_>,
) -> Result<Vec<Target>, String> {
    let body = &def.statement.statement_list;
    let names: Vec<StatementNames> = body.iter().map(statement_names).collect();
    let calls: Vec<Range<usize>> = n
        .sample_indices
        .iter()
        .map(|&s| n.interpretation.samples[s].call_range.clone())
        .collect();
    let stmt_of = |r: &Range<usize>| body.iter().position(|s| contains(&range_of(s), r));
    let text = prog.unit.text();
    let sample_stmts: Vec<usize> = calls
        .iter()
        .map(|c| {
            stmt_of(c).ok_or_else(|| {
                format!(
                    "the sample `{}` is inside a nested block (an `if` or a loop)",
                    one_line(text.get(c.clone()).unwrap_or("?"))
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let last = *sample_stmts.iter().max().ok_or("no samples")?;
    let mut found = Vec::new();
    let mut not_vec3 = None;
    for t in last..body.len() {
        let Some(e) = statement_expr(&body[t]) else {
            continue;
        };
        let ty = statement_type(&body[t], f, def, prog);
        let (normalized, sum) = match &e.content {
            E::FunCall(id, args)
                if id.as_ident().is_some_and(|i| i.0.as_str() == "normalize")
                    && args.len() == 1 =>
            {
                (true, &args[0])
            }
            _ => (false, e),
        };
        let sum_range = range_of(sum);
        let mut reads = BTreeSet::new();
        super::syntax::expr_idents(sum, &mut reads);
        let mut marked = vec![false; body.len()];
        closure(&names, &mut marked, reads.clone(), t);
        let covered = sample_stmts.iter().zip(&calls).all(|(&s, c)| {
            if s == t {
                contains(&sum_range, c)
            } else {
                marked[s]
            }
        });
        if !covered {
            continue;
        }
        if ty.as_ref().is_some_and(|t| !t.is_vec3()) {
            not_vec3.get_or_insert_with(|| {
                format!(
                    "`{}` reads all four samples but is a {}, not their vec3 sum",
                    one_line(prog.text(range_of(&body[t]))),
                    ty.as_ref().and_then(|t| t.glsl()).unwrap_or_default()
                )
            });
            continue;
        }
        let (_, left_chain) = sum_terms(sum);
        found.push(Target {
            index: t,
            expr: sum_range,
            normalized,
            left_chain,
            reads,
        });
    }
    if found.is_empty() {
        return Err(
            not_vec3.unwrap_or_else(|| "no single expression adds up all four samples".into())
        );
    }
    Ok(found)
}

/// The type of the value a statement computes ([`statement_expr`]): a declaration's, the
/// variable's an assignment stores to (declared in the function, a parameter or a global),
/// the function's for a `return`; `None` when it cannot be told.
fn statement_type(
    s: &ast::Statement,
    f: &crate::analysis::program::Function<'_>,
    def: &ast::FunctionDefinition,
    prog: &crate::analysis::Program<'_>,
) -> Option<crate::analysis::value::Ty> {
    use crate::parse::ty::from_non_array;
    match &s.content {
        ast::StatementData::Jump(_) => Some(f.ret.clone()),
        ast::StatementData::Declaration(d) => match &d.content {
            ast::DeclarationData::InitDeclaratorList(list)
                if list.head.array_specifier.is_none() =>
            {
                let t = &list.head.ty.ty;
                t.array_specifier
                    .is_none()
                    .then(|| from_non_array(&t.ty))
                    .flatten()
            }
            _ => None,
        },
        ast::StatementData::Expression(e) => {
            let Some(E::Assignment(lhs, _, _)) = e.0.as_ref().map(|e| &e.content) else {
                return None;
            };
            let E::Variable(v) = &lhs.content else {
                return None;
            };
            let name = v.0.as_str();
            for st in &def.statement.statement_list {
                if let ast::StatementData::Declaration(d) = &st.content {
                    if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                        let declares = list
                            .head
                            .name
                            .as_ref()
                            .is_some_and(|n| n.0.as_str() == name)
                            || list.tail.iter().any(|t| t.ident.ident.0.as_str() == name);
                        if declares {
                            let t = &list.head.ty.ty;
                            return t
                                .array_specifier
                                .is_none()
                                .then(|| from_non_array(&t.ty))
                                .flatten();
                        }
                    }
                }
            }
            if let Some(p) = f.params.iter().find(|p| p.name == name) {
                return Some(p.ty.clone());
            }
            prog.globals.get(name).map(|g| g.ty.clone())
        }
        _ => None,
    }
}

/// The value a statement computes: a `return`'s expression, a single declaration's
/// initialiser, or the right side of a plain `=` assignment.
fn statement_expr(s: &ast::Statement) -> Option<&ast::Expr> {
    match &s.content {
        ast::StatementData::Jump(j) => match &j.content {
            ast::JumpStatementData::Return(Some(e)) => Some(e),
            _ => None,
        },
        ast::StatementData::Declaration(d) => match &d.content {
            ast::DeclarationData::InitDeclaratorList(list) if list.tail.is_empty() => {
                match list.head.initializer.as_ref().map(|i| &i.content) {
                    Some(ast::InitializerData::Simple(e)) => Some(e),
                    _ => None,
                }
            }
            _ => None,
        },
        ast::StatementData::Expression(e) => match e.0.as_ref().map(|e| &e.content) {
            Some(E::Assignment(_, op, rhs))
                if matches!(op.content, ast::AssignmentOpData::Equal) =>
            {
                Some(rhs)
            }
            _ => None,
        },
        _ => None,
    }
}

#[allow(clippy::too_many_arguments)]
fn build(
    analysis: &Analysis<'_>,
    n: &NormalFunction,
    f: &crate::analysis::program::Function<'_>,
    def: &ast::FunctionDefinition,
    target: &Target,
    pieces: Pieces,
    wrap: Option<&Wrap>,
    zero: &str,
    newline: &str,
) -> Result<TetraPlan, String> {
    let prog = &analysis.program;
    let unit = prog.unit;
    let text = unit.text();
    let body = &def.statement.statement_list;
    let t = target.index;
    let normalized = target.normalized;
    let mut unsafe_reasons = Vec::new();
    let names: Vec<StatementNames> = body.iter().map(statement_names).collect();
    let mut in_sum = vec![false; body.len()];
    closure(&names, &mut in_sum, target.reads.clone(), t);

    let position = n.position_param.clone();
    let callee = n.sdf.callee.clone();
    let extra: Vec<String> = n.sdf.extra_args.clone();

    // Names the loop borrows must keep their definitions, and so must the names the rest of
    // the function reads (the target statement outside the sum, and what follows it).
    let mut borrowed = BTreeSet::new();
    borrowed.extend(identifiers(&pieces.eps_text).map(str::to_string));
    if let Some(c) = &pieces.coef_text {
        borrowed.extend(identifiers(c).map(str::to_string));
    }
    for a in &extra {
        borrowed.extend(identifiers(a).map(str::to_string));
    }
    if let Some(w) = wrap {
        borrowed.extend(identifiers(&w.before).map(str::to_string));
        borrowed.extend(identifiers(&w.after).map(str::to_string));
    }
    let t_range = range_of(&body[t]);
    let mut rest = BTreeSet::new();
    rest.extend(identifiers(&text[t_range.start..target.expr.start]).map(str::to_string));
    rest.extend(identifiers(&text[target.expr.end..t_range.end]).map(str::to_string));
    for nm in &names[t + 1..] {
        rest.extend(nm.reads.iter().cloned());
        rest.extend(nm.writes.iter().cloned());
    }
    let mut kept = vec![false; body.len()];
    let mut wanted = borrowed.clone();
    wanted.extend(rest.iter().cloned());
    closure(&names, &mut kept, wanted, t);
    let removed: Vec<usize> = (0..t).filter(|&i| in_sum[i] && !kept[i]).collect();
    let first = removed.first().copied().unwrap_or(t);
    let region = range_of(&body[first]).start..target.expr.end;

    // Samples all come from removed statements or the sum expression itself.
    for &s in &n.sample_indices {
        let call = &n.interpretation.samples[s].call_range;
        let inside = contains(&target.expr, call)
            || removed.iter().any(|&i| contains(&range_of(&body[i]), call));
        if !inside {
            let used: Vec<&String> = removed
                .iter()
                .flat_map(|&r| names[r].declares.iter())
                .filter(|d| rest.contains(*d) || borrowed.contains(*d))
                .collect();
            return Err(match used.first() {
                Some(v) => format!("`{v}` holds part of the sum and is used after it"),
                None => format!(
                    "the sample `{}` is computed outside the statements that form the sum",
                    one_line(text.get(call.clone()).unwrap_or("?"))
                ),
            });
        }
    }
    // Statements inside the region that stay are re-emitted before the loop; they must not be
    // ones whose effect could depend on running after a sample.
    let mut carried = Vec::new();
    for i in first..t {
        if removed.contains(&i) {
            continue;
        }
        if names[i].calls.iter().any(|c| prog.is_user_function(c)) {
            return Err(format!(
                "the statement `{}` between the samples calls a function",
                one_line(&text[range_of(&body[i])])
            ));
        }
        let declared_by_removed: BTreeSet<&String> = removed
            .iter()
            .flat_map(|&r| names[r].declares.iter())
            .collect();
        if let Some(v) = names[i]
            .reads
            .iter()
            .find(|r| declared_by_removed.contains(r))
        {
            return Err(format!(
                "`{}` stays and reads `{v}`, which holds part of the sum",
                one_line(&text[range_of(&body[i])])
            ));
        }
        carried.push(text[range_of(&body[i])].to_string());
    }
    let region_text = &text[region.clone()];
    if region_text
        .lines()
        .skip(1)
        .any(|l| l.trim_start().starts_with('#'))
    {
        let directive = region_text
            .lines()
            .skip(1)
            .find(|l| l.trim_start().starts_with('#'))
            .map_or("", str::trim);
        return Err(format!(
            "the directive `{directive}` sits between the statements to replace"
        ));
    }
    if unit.composed.user_range(region.clone()).is_none() {
        return Err("the normal function comes from a macro or another file".into());
    }

    // Vertex order, as the source visits it.
    let order: Vec<[i8; 3]> = n
        .geometry
        .taps
        .iter()
        .map(|t| t.corner().ok_or("a sample is not at a tetrahedron vertex"))
        .collect::<Result<_, _>>()?;
    let bits = (order != CANONICAL_ORDER).then(|| masks(&order));

    // Weights: exactly the loop's, or a positive multiple of them.
    let exact = pieces.exact || (!pieces.folded && weights_match(n, pieces.coef_value));
    if !exact && !normalized {
        unsafe_reasons.push(
            "the result is not normalized and the loop's terms differ from the source's by the epsilon factor".into(),
        );
    }
    if !target.left_chain {
        unsafe_reasons.push(
            "the source groups its sum differently; the loop adds the terms left to right".into(),
        );
    }
    let removed_text: Vec<&str> = removed
        .iter()
        .map(|&i| &text[range_of(&body[i])])
        .chain(std::iter::once(&text[target.expr.clone()]))
        .collect();
    unsafe_reasons.extend(super::side_effect_reasons(
        prog,
        &callee,
        n.sdf.position_arg,
        &extra,
        &removed_text,
    ));

    // Fresh names: nothing the function keeps or the loop borrows may be shadowed, and no
    // file-level name (a global, a function, a macro) may be hidden.
    let mut taken: BTreeSet<String> = borrowed;
    for (i, nm) in names.iter().enumerate() {
        // The target statement's own reads are the sum's, which go; what it keeps is in
        // `rest`.
        if i == t {
            taken.extend(nm.declares.iter().cloned());
        } else if !removed.contains(&i) {
            taken.extend(nm.declares.iter().cloned());
            taken.extend(nm.reads.iter().cloned());
            taken.extend(nm.writes.iter().cloned());
        }
    }
    taken.extend(rest);
    taken.extend(f.params.iter().map(|p| p.name.clone()));
    taken.extend(prog.globals.keys().cloned());
    taken.extend(prog.functions.iter().map(|f| f.name.clone()));
    taken.extend(unit.macros.iter().map(|m| m.name.clone()));
    taken.insert(callee.clone());
    taken.insert(zero.to_string());
    let acc = fresh(&taken, &["n", "nor", "grad", "sn_n"]);
    taken.insert(acc.clone());
    let idx = fresh(&taken, &["i", "j", "k", "sn_i"]);
    taken.insert(idx.clone());
    let dir = fresh(&taken, &["e", "v", "k", "sn_e"]);

    // Indentation of the replaced statements, and one level deeper for the loop body.
    let indent = line_indent(text, region.start);
    let unit_indent = if indent.contains('\t') {
        "\t".to_string()
    } else {
        "    ".to_string()
    };

    let scale = |dir: &str| {
        if pieces.eps_text == "1.0" {
            dir.to_string()
        } else if pieces.eps_first {
            format!("{}*{dir}", pieces.eps_text)
        } else {
            format!("{dir}*{}", pieces.eps_text)
        }
    };
    let accessor = n
        .sdf
        .accessor
        .as_ref()
        .map(|a| format!(".{a}"))
        .unwrap_or_default();
    let sample = |dir: &str| {
        let mut args: Vec<String> = extra.clone();
        let at = format!("{position}+{}", scale(dir));
        let at = match wrap {
            Some(w) => w.around(&at),
            None => at,
        };
        args.insert(n.sdf.position_arg.min(args.len()), at);
        format!("{callee}({}){accessor}", args.join(","))
    };
    let lines = TetraLoop {
        acc: &acc,
        index: &idx,
        dir: &dir,
        zero,
        masks: bits,
        coef: pieces.coef_text.as_deref(),
        sample: &sample,
    }
    .lines();

    let mut out = String::new();
    for c in &carried {
        out.push_str(c);
        out.push_str(newline);
        out.push_str(&indent);
    }
    // The first line goes where the first replaced statement started (after its indent).
    for (i, (depth, line)) in lines.iter().enumerate() {
        if i > 0 {
            out.push_str(&indent);
        }
        out.push_str(&unit_indent.repeat(*depth));
        out.push_str(line);
        out.push_str(newline);
    }
    // The statement that held the sum, as the user wrote it, with the sum replaced.
    out.push_str(&indent);
    out.push_str(&text[t_range.start..target.expr.start]);
    out.push_str(&acc);

    let applicability = if unsafe_reasons.is_empty() {
        Applicability::Safe
    } else {
        Applicability::Unsafe
    };
    Ok(TetraPlan {
        region,
        replacement: out,
        applicability,
        unsafe_reasons,
    })
}

/// The pieces of a loop built from what the analysis proved: every sample is at `±ε` along
/// each axis for one expression `ε`, and weighted `±w` with the vertex's signs for one `w`.
/// `ε` is written as the user's own factor where one of the first offset's factors reads as
/// it (the re-proof decides), else as its exact value over the function's names.
fn semantic_pieces(
    analysis: &Analysis<'_>,
    n: &NormalFunction,
    def: &ast::FunctionDefinition,
    user_text: bool,
) -> Result<Vec<Pieces>, String> {
    let interp = &n.interpretation;
    let corners: Vec<[i8; 3]> = n
        .geometry
        .taps
        .iter()
        .map(|t| t.corner().ok_or("a sample is not at a tetrahedron vertex"))
        .collect::<Result<_, _>>()?;
    if corners.len() != n.sample_indices.len() {
        return Err("the samples and the vertices do not pair up".into());
    }
    let samples: Vec<&crate::analysis::eval::Sample> = n
        .sample_indices
        .iter()
        .map(|&s| &interp.samples[s])
        .collect();
    let eps = samples[0].offset[0].scale(f64::from(corners[0][0]));
    for (s, c) in samples.iter().zip(&corners) {
        for (off, &sign) in s.offset.iter().zip(c) {
            match off.ratio_to(&eps) {
                Some(r) if approx_eq(r, f64::from(sign)) => {}
                _ => return Err("the samples are not all at ±ε along every axis".into()),
            }
        }
    }
    let comps = interp
        .result
        .as_ref()
        .and_then(|v| v.comps())
        .ok_or("the result is not a vector")?;
    let w = weight_poly(interp, &comps[0], n.sample_indices[0]).scale(f64::from(corners[0][0]));
    for (&si, c) in n.sample_indices.iter().zip(&corners) {
        for (comp, &sign) in comps.iter().zip(c) {
            match weight_poly(interp, comp, si).ratio_to(&w) {
                Some(r) if approx_eq(r, f64::from(sign)) => {}
                _ => {
                    return Err(
                        "the samples are not weighted by their vertex times one factor".into(),
                    )
                }
            }
        }
    }
    let (coef_text, coef_value, folded) = match w.as_const() {
        Some(v) if approx_eq(v, 1.0) => (None, 1.0, false),
        Some(v) => (Some(float_literal(v)), v, false),
        None => (None, 1.0, true),
    };
    // A numeric weight factor is the loop's `e`'s own, so its terms are the source's.
    let exact = !folded;
    // The loop's `e` carries the weight factor, so its offset is `e * (ε / w)`.
    let exact_eps = glsl_poly(&eps.scale(1.0 / coef_value), &interp.atoms)?;
    // A weight factor over the function's names (`0.5773*eps`) can be the loop's `e`'s too:
    // then its offset is `e * (ε / w)` and its terms are the source's exactly, which a
    // result that is not normalized needs. Tried after the user's own spellings.
    let weighted = glsl_poly(&w, &interp.atoms).ok().and_then(|wt| {
        let per = eps.div(&w)?;
        let per_text = match per.as_const() {
            Some(c) if approx_eq(c, 1.0) => "1.0".to_string(),
            _ => glsl_poly(&per, &interp.atoms).ok()?,
        };
        Some(Pieces {
            eps_text: per_text,
            eps_first: false,
            coef_text: Some(if w.terms().len() > 1 {
                wt
            } else {
                format!("({wt})")
            }),
            coef_value: 1.0,
            folded: false,
            exact: true,
        })
    });
    let mut out = Vec::new();
    // The user's own text: a scalar-looking factor of the first offset.
    let text = analysis.program.unit.text();
    let sample = samples[0];
    if let Some(E::FunCall(_, args)) = find_expr(&def.statement, &sample.call_range)
        .filter(|_| user_text)
        .map(|c| &c.content)
    {
        if let Some(arg) = args
            .get(sample.arg_index)
            .and_then(|a| written_position(a, n))
        {
            if let E::Binary(op, a, b) = &arg.content {
                let is_pos = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == n.position_param);
                let off = match op.content {
                    ast::BinaryOpData::Add if is_pos(a) => Some(b.as_ref()),
                    ast::BinaryOpData::Add if is_pos(b) => Some(a.as_ref()),
                    _ => None,
                };
                if let Some(off) = off {
                    let factors = product_factors(off);
                    // The user's factor is `ε` itself, right only when `e` has no weight factor.
                    if factors.len() > 1 && coef_text.is_none() {
                        let scalars: Vec<&&ast::Expr> = factors
                            .iter()
                            .filter(|g| scalar_looking(g) && !is_vector_variable(analysis, def, g))
                            .collect();
                        // All of them together (`0.5773*0.001`, `h*t`), then each alone.
                        if scalars.len() > 1 {
                            let joint: Vec<String> = scalars
                                .iter()
                                .map(|g| {
                                    let t = text[range_of(g)].trim().to_string();
                                    if is_primary(g) {
                                        t
                                    } else {
                                        format!("({t})")
                                    }
                                })
                                .collect();
                            out.push(Pieces {
                                eps_text: joint.join("*"),
                                eps_first: false,
                                coef_text: None,
                                coef_value,
                                folded,
                                exact,
                            });
                        }
                        for g in scalars {
                            let t = text[range_of(g)].trim().to_string();
                            out.push(Pieces {
                                eps_text: if is_primary(g) { t } else { format!("({t})") },
                                eps_first: false,
                                coef_text: coef_text.clone(),
                                coef_value,
                                folded,
                                exact,
                            });
                        }
                    }
                }
            }
        }
    }
    out.push(Pieces {
        eps_text: exact_eps,
        eps_first: false,
        coef_text,
        coef_value,
        folded,
        exact,
    });
    if folded {
        out.extend(weighted);
    }
    Ok(out)
}

/// A variable declared (in the function or at file scope) with a vector type.
fn is_vector_variable(
    analysis: &Analysis<'_>,
    def: &ast::FunctionDefinition,
    e: &ast::Expr,
) -> bool {
    let E::Variable(v) = &e.content else {
        return false;
    };
    let name = v.0.as_str();
    for s in &def.statement.statement_list {
        if let ast::StatementData::Declaration(d) = &s.content {
            if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                let declares = list
                    .head
                    .name
                    .as_ref()
                    .is_some_and(|n| n.0.as_str() == name)
                    || list.tail.iter().any(|t| t.ident.ident.0.as_str() == name);
                if declares {
                    use ast::TypeSpecifierNonArrayData as T;
                    return matches!(
                        list.head.ty.ty.ty.content,
                        T::Vec2 | T::Vec3 | T::Vec4 | T::IVec2 | T::IVec3 | T::IVec4
                    );
                }
            }
        }
    }
    analysis
        .program
        .globals
        .get(name)
        .is_some_and(|g| matches!(g.ty, crate::analysis::value::Ty::Vector(..)))
}

/// A factor that may be the scalar epsilon: not a vector constructor, not a 2-4 letter
/// swizzle, not an array element.
fn scalar_looking(e: &ast::Expr) -> bool {
    match &e.content {
        E::FunCall(id, _) => !matches!(&id.content, ast::FunIdentifierData::TypeSpecifier(_)),
        E::Dot(_, field) => field.0.len() == 1,
        E::Bracket(..) => false,
        _ => true,
    }
}

/// A polynomial over the function's names as GLSL: constants as float literals that read
/// back as the same `f32`, parameters and globals by name, other values by their source text.
pub(crate) fn glsl_poly(p: &Poly, atoms: &Atoms) -> Result<String, String> {
    if p.is_zero() {
        return Err("the epsilon is zero".into());
    }
    let mut out = String::new();
    for (i, (m, c)) in p.terms().iter().enumerate() {
        let (neg, mag) = if *c < 0.0 { (true, -c) } else { (false, *c) };
        if neg {
            out.push('-');
        } else if i > 0 {
            out.push('+');
        }
        let mut factors: Vec<String> = Vec::new();
        if m.is_one() || !approx_eq(mag, 1.0) {
            factors.push(float_literal(mag));
        }
        let mut divisors: Vec<String> = Vec::new();
        for &(a, e) in &m.0 {
            let name = match atoms.get(a) {
                Atom::Param(n) | Atom::Global(n) => n.clone(),
                Atom::Opaque {
                    text,
                    uses_position: false,
                    uses_samples: false,
                } => format!("({text})"),
                _ => return Err("the epsilon depends on the position or a sample".into()),
            };
            let slot = if e > 0 { &mut factors } else { &mut divisors };
            for _ in 0..e.unsigned_abs().min(4) {
                slot.push(name.clone());
            }
            if e.unsigned_abs() > 4 {
                return Err("the epsilon has a high power".into());
            }
        }
        if factors.is_empty() {
            factors.push("1.0".into());
        }
        out.push_str(&factors.join("*"));
        for d in divisors {
            out.push('/');
            out.push_str(&d);
        }
    }
    Ok(if p.terms().len() > 1 {
        format!("({out})")
    } else {
        out
    })
}

/// Marks every statement before `limit` that declares or writes a name in `wanted`, and what
/// those statements read in turn.
fn closure(
    names: &[StatementNames],
    marked: &mut [bool],
    mut wanted: BTreeSet<String>,
    limit: usize,
) {
    let mut seen = BTreeSet::new();
    while let Some(name) = wanted.pop_first() {
        if !seen.insert(name.clone()) {
            continue;
        }
        for i in 0..limit {
            if names[i].declares.contains(&name) || names[i].writes.contains(&name) {
                if !marked[i] {
                    marked[i] = true;
                }
                wanted.extend(
                    names[i]
                        .reads
                        .iter()
                        .filter(|r| !seen.contains(*r))
                        .cloned(),
                );
            }
        }
    }
}

/// Finds the epsilon, coefficient and their order from the first sample's argument.
fn pieces(
    analysis: &Analysis<'_>,
    n: &NormalFunction,
    def: &ast::FunctionDefinition,
) -> Result<Pieces, String> {
    let prog = &analysis.program;
    let text = prog.unit.text();
    let sample = &n.interpretation.samples[n.sample_indices[0]];
    let call =
        find_expr(&def.statement, &sample.call_range).ok_or("the sample call was not found")?;
    let E::FunCall(_, args) = &call.content else {
        return Err("the sample is not a call".into());
    };
    let arg = args
        .get(sample.arg_index)
        .and_then(|a| written_position(a, n))
        .ok_or("the sample's argument was not found")?;
    let offset = match &arg.content {
        E::Binary(op, a, b)
            if matches!(op.content, ast::BinaryOpData::Add | ast::BinaryOpData::Sub) =>
        {
            let is_pos = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == n.position_param);
            if is_pos(a) {
                b.as_ref()
            } else if is_pos(b) && matches!(op.content, ast::BinaryOpData::Add) {
                a.as_ref()
            } else {
                return Err("the sample's position is not `p + offset`".into());
            }
        }
        _ => return Err("the sample's position is not `p + offset`".into()),
    };

    let mut eps: Vec<&ast::Expr> = Vec::new();
    let mut coef: Option<&ast::Expr> = None;
    let mut eps_first = false;
    let mut saw_vector = false;
    let mut folded = false;
    // An epsilon folded into the vertex vector reads first, as in `p + 0.001*t*e`.
    for factor in product_factors(offset) {
        if let Some(init) = vector_definition(prog, def, factor) {
            saw_vector = true;
            for g in product_factors(init) {
                classify(g, &mut eps, &mut coef, &mut folded, true)?;
            }
        } else {
            let before = eps.len();
            classify(factor, &mut eps, &mut coef, &mut folded, false)?;
            if eps.len() > before && !saw_vector {
                eps_first = true;
            }
        }
    }
    if !saw_vector {
        return Err("the offset vector is not a swizzle of a vec2 (`e.xyy`)".into());
    }
    if folded {
        eps_first = true;
    }
    let mut spans: Vec<Range<usize>> = eps.iter().map(|e| range_of(e)).collect();
    if let Some(c) = coef {
        spans.push(range_of(c));
    }
    spans.sort_by_key(|r| r.start);
    if spans.windows(2).any(|w| w[0].end > w[1].start) {
        return Err("the epsilon and the vertex vector come from one macro".into());
    }
    let eps_text = if eps.is_empty() {
        "1.0".to_string()
    } else {
        eps.iter()
            .map(|e| {
                let t = text[range_of(e)].trim().to_string();
                if is_primary(e) {
                    t
                } else {
                    format!("({t})")
                }
            })
            .collect::<Vec<_>>()
            .join("*")
    };
    let coef_text = coef.map(|c| text[range_of(c)].trim().to_string());
    let coef_value = match coef.map(|c| &c.content) {
        Some(E::FloatConst(v)) => *v as f64,
        _ => 1.0,
    };
    Ok(Pieces {
        eps_text,
        eps_first,
        coef_text,
        coef_value,
        folded,
        exact: false,
    })
}

/// Sorts one factor of the vertex vector's definition or of the offset into the epsilon, the
/// coefficient or the `vec2(a, -a)` sign vector.
fn classify<'e>(
    f: &'e ast::Expr,
    eps: &mut Vec<&'e ast::Expr>,
    coef: &mut Option<&'e ast::Expr>,
    folded: &mut bool,
    in_vector: bool,
) -> Result<(), String> {
    match &f.content {
        E::FloatConst(v) if ((*v as f64) - 1.0 / 3f64.sqrt()).abs() < 2e-3 && coef.is_none() => {
            *coef = Some(f);
        }
        // `vec3(a, -a, z)` read only through `x` and `y` swizzles is the same sign vector
        // (the vertex vector's definition is only followed for such swizzles).
        E::FunCall(id, args)
            if is_vec2_constructor(id) || (in_vector && is_vec3_constructor(id)) =>
        {
            let (a, b) = match args.as_slice() {
                [a, b] if is_vec2_constructor(id) => (a, b),
                [a, b, _] if !is_vec2_constructor(id) => (a, b),
                _ => return Err("the vertex vector is not `vec2(a, -a)`".into()),
            };
            let magnitude = sign_pair(a, b).ok_or("the vertex vector is not `vec2(a, -a)`")?;
            if let Some(m) = magnitude {
                eps.push(m);
                *folded = true;
            }
        }
        _ => {
            eps.push(f);
            if in_vector {
                *folded = true;
            }
        }
    }
    Ok(())
}

/// For `vec2(a, -a)` (or `vec2(-a, a)`): `Some(None)` when `a` is 1, `Some(Some(a))` otherwise.
fn sign_pair<'e>(a: &'e ast::Expr, b: &'e ast::Expr) -> Option<Option<&'e ast::Expr>> {
    let lit = |e: &ast::Expr| match &e.content {
        E::FloatConst(v) => Some(*v as f64),
        E::IntConst(v) => Some(*v as f64),
        E::Unary(op, x) if matches!(op.content, ast::UnaryOpData::Minus) => match &x.content {
            E::FloatConst(v) => Some(-(*v as f64)),
            E::IntConst(v) => Some(-(*v as f64)),
            _ => None,
        },
        _ => None,
    };
    if let (Some(x), Some(y)) = (lit(a), lit(b)) {
        if x == -y && x != 0.0 {
            if x.abs() == 1.0 {
                return Some(None);
            }
            return Some(Some(if x > 0.0 { a } else { b }));
        }
        return None;
    }
    let neg = |e: &'e ast::Expr| match &e.content {
        E::Unary(op, x) if matches!(op.content, ast::UnaryOpData::Minus) => Some(x.as_ref()),
        _ => None,
    };
    let same = |x: &ast::Expr, y: &ast::Expr| x.content == y.content;
    if let Some(nb) = neg(b) {
        if same(a, nb) {
            return Some(Some(a));
        }
    }
    if let Some(na) = neg(a) {
        if same(na, b) {
            return Some(Some(b));
        }
    }
    None
}

fn is_vec3_constructor(id: &ast::FunIdentifier) -> bool {
    matches!(&id.content, ast::FunIdentifierData::TypeSpecifier(t)
        if matches!(t.ty.content, ast::TypeSpecifierNonArrayData::Vec3) && t.array_specifier.is_none())
}

fn is_vec2_constructor(id: &ast::FunIdentifier) -> bool {
    matches!(&id.content, ast::FunIdentifierData::TypeSpecifier(t)
        if matches!(t.ty.content, ast::TypeSpecifierNonArrayData::Vec2) && t.array_specifier.is_none())
}

/// For a factor `e.xyy` where `e` is a `vec2` declared in the function or globally, its
/// initialiser.
fn vector_definition<'a>(
    prog: &crate::analysis::Program<'a>,
    def: &'a ast::FunctionDefinition,
    factor: &ast::Expr,
) -> Option<&'a ast::Expr> {
    let E::Dot(base, field) = &factor.content else {
        return None;
    };
    let E::Variable(v) = &base.content else {
        return None;
    };
    if field.0.len() != 3 || !field.0.chars().all(|c| c == 'x' || c == 'y') {
        return None;
    }
    let name = v.0.as_str();
    for s in &def.statement.statement_list {
        if let ast::StatementData::Declaration(d) = &s.content {
            if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                if list
                    .head
                    .name
                    .as_ref()
                    .is_some_and(|n| n.0.as_str() == name)
                {
                    if let Some(ast::InitializerData::Simple(e)) =
                        list.head.initializer.as_ref().map(|i| &i.content)
                    {
                        return Some(e);
                    }
                }
            }
        }
    }
    prog.globals.get(name).and_then(|g| g.init)
}

/// `true` when every sample's weight is exactly `coef × vertex` (the loop's `e`).
fn weights_match(n: &NormalFunction, coef: f64) -> bool {
    let interp = &n.interpretation;
    let Some(comps) = interp.result.as_ref().and_then(|v| v.comps()) else {
        return false;
    };
    for t in &n.geometry.taps {
        let Some(corner) = t.corner() else {
            return false;
        };
        for (c, comp) in comps.iter().enumerate() {
            let w = crate::analysis::geometry::weight_poly(interp, comp, t.sample);
            let expected = coef * corner[c] as f64;
            match w.as_const() {
                Some(v) if (v - expected).abs() <= 1e-9 * expected.abs() => {}
                _ => return false,
            }
        }
    }
    true
}

fn fresh(taken: &BTreeSet<String>, candidates: &[&str]) -> String {
    for c in candidates {
        if !taken.contains(*c) {
            return c.to_string();
        }
    }
    (0..)
        .map(|i| format!("sn_tmp{i}"))
        .find(|c| !taken.contains(c))
        .expect("unbounded")
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end
}

fn line_indent(text: &str, at: usize) -> String {
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    text[line_start..at]
        .chars()
        .take_while(|c| *c == ' ' || *c == '\t')
        .collect()
}

/// The expression in `c` whose span is exactly `range`.
pub fn find_expr<'a>(c: &'a ast::CompoundStatement, range: &Range<usize>) -> Option<&'a ast::Expr> {
    let mut found = None;
    for s in &c.statement_list {
        each_expr_in_statement(s, |e| {
            if found.is_none() && range_of(e) == *range {
                found = Some(e);
            }
        });
    }
    found
}
