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
use crate::analysis::program::range_of;
use crate::analysis::{Analysis, Estimator, NormalFunction};
use crate::diagnostic::Applicability;
use crate::source::identifiers;

/// The vertex order the canonical bit formula produces, i = 0..3.
pub const CANONICAL_ORDER: [[i8; 3]; 4] = [[1, -1, -1], [-1, -1, 1], [-1, 1, -1], [1, 1, 1]];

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
struct Pieces {
    eps_text: String,
    eps_first: bool,
    coef_text: Option<String>,
    coef_value: f64,
    folded: bool,
}

/// Plans the rewrite of `n` using `zero` as the loop start macro.
pub fn plan(
    analysis: &Analysis<'_>,
    n: &NormalFunction,
    zero: &str,
    newline: &str,
) -> Result<TetraPlan, String> {
    if n.estimator != Estimator::Tetrahedron || !n.geometry.is_consistent() {
        return Err("it is not a well-formed unrolled tetrahedron".into());
    }
    if n.samples != 4 || n.bail.is_some() {
        return Err("the tool could not follow every step of the function".into());
    }
    let prog = &analysis.program;
    let unit = prog.unit;
    let text = unit.text();
    let f = prog
        .functions
        .iter()
        .find(|f| f.name == n.name && f.range == n.range)
        .ok_or("the function's definition was not found")?;
    let def = f.def.ok_or("the function has no body")?;
    let body = &def.statement.statement_list;
    let ret = body.last().ok_or("the function body is empty")?;
    let ast::StatementData::Jump(j) = &ret.content else {
        return Err("the function does not end with `return`".into());
    };
    let ast::JumpStatementData::Return(Some(ret_expr)) = &j.content else {
        return Err("the function does not end with `return`".into());
    };
    let (normalized, sum_expr) = match &ret_expr.content {
        E::FunCall(id, args)
            if id.as_ident().is_some_and(|i| i.0.as_str() == "normalize") && args.len() == 1 =>
        {
            (true, &args[0])
        }
        _ => (false, ret_expr.as_ref()),
    };
    if n.normalize_count != u8::from(normalized) {
        return Err("the result is transformed after `normalize`".into());
    }
    let mut unsafe_reasons = Vec::new();
    // Which top-level statements compute the sum.
    let names: Vec<StatementNames> = body.iter().map(statement_names).collect();
    let ret_index = body.len() - 1;
    let mut in_sum = vec![false; body.len()];
    in_sum[ret_index] = true;
    closure(
        &names,
        &mut in_sum,
        names[ret_index].reads.clone(),
        ret_index,
    );

    let pieces = pieces(analysis, n, def)?;
    let position = n.position_param.clone();
    let callee = n.sdf.callee.clone();
    let extra: Vec<String> = n.sdf.extra_args.clone();

    // Names the loop borrows must keep their definitions.
    let mut borrowed = BTreeSet::new();
    borrowed.extend(identifiers(&pieces.eps_text).map(str::to_string));
    for a in &extra {
        borrowed.extend(identifiers(a).map(str::to_string));
    }
    let mut kept = vec![false; body.len()];
    closure(&names, &mut kept, borrowed.clone(), ret_index);
    let removed: Vec<usize> = (0..body.len()).filter(|&i| in_sum[i] && !kept[i]).collect();
    let first = *removed.first().ok_or("nothing to replace")?;
    let region = range_of(&body[first]).start..range_of(ret).end;

    // Samples all come from removed statements.
    for &s in &n.sample_indices {
        let call = &n.interpretation.samples[s].call_range;
        if !removed.iter().any(|&i| contains(&range_of(&body[i]), call)) {
            return Err("a sample is computed outside the statements that form the sum".into());
        }
    }
    // Statements inside the region that stay are re-emitted before the loop; they must not be
    // ones whose effect could depend on running after a sample.
    let mut carried = Vec::new();
    for i in first..ret_index {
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
        if names[i]
            .reads
            .iter()
            .any(|r| declared_by_removed.contains(r))
        {
            return Err("a statement that stays reads a variable of the sum".into());
        }
        carried.push(text[range_of(&body[i])].to_string());
    }
    let region_text = &text[region.clone()];
    if region_text
        .lines()
        .skip(1)
        .any(|l| l.trim_start().starts_with('#'))
    {
        return Err("preprocessor directives sit between the statements to replace".into());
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
    let bits = if order == CANONICAL_ORDER {
        None
    } else {
        Some(masks(&order))
    };

    // Weights: exactly the loop's, or a positive multiple of them.
    let exact = !pieces.folded && weights_match(n, pieces.coef_value);
    if !exact && !normalized {
        unsafe_reasons.push(
            "the result is not normalized and the loop's terms differ from the source's by the epsilon factor".into(),
        );
    }
    let (_, left_chain) = sum_terms(sum_expr);
    if !left_chain {
        unsafe_reasons.push(
            "the source groups its sum differently; the loop adds the terms left to right".into(),
        );
    }
    if super::has_side_effects(prog, &callee) {
        unsafe_reasons.push(format!(
            "`{callee}` writes global state or has out parameters"
        ));
    }

    // Fresh names: nothing the function keeps or the loop borrows may be shadowed.
    let mut taken: BTreeSet<String> = borrowed;
    for (i, nm) in names.iter().enumerate() {
        if !removed.contains(&i) {
            taken.extend(nm.declares.iter().cloned());
            taken.extend(nm.reads.iter().cloned());
        }
    }
    taken.extend(f.params.iter().map(|p| p.name.clone()));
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
    let inner = format!("{indent}{unit_indent}");

    let offset = if pieces.eps_first {
        format!("{}*{dir}", pieces.eps_text)
    } else {
        format!("{dir}*{}", pieces.eps_text)
    };
    let mut args: Vec<String> = extra.clone();
    args.insert(
        n.sdf.position_arg.min(args.len()),
        format!("{position}+{offset}"),
    );
    let accessor = n
        .sdf
        .accessor
        .as_ref()
        .map(|a| format!(".{a}"))
        .unwrap_or_default();
    let call = format!("{callee}({}){accessor}", args.join(","));
    let vertex = match &bits {
        None => format!("(((({idx}+3)>>1)&1),(({idx}>>1)&1),({idx}&1))"),
        Some([x, y, z]) => format!("((({x}>>{idx})&1),(({y}>>{idx})&1),(({z}>>{idx})&1))"),
    };
    let vertex = format!("2.0*vec3{vertex}-1.0");
    let e_init = match &pieces.coef_text {
        Some(c) => format!("{c}*({vertex})"),
        None => vertex,
    };
    let result = if normalized {
        format!("normalize({acc})")
    } else {
        acc.clone()
    };

    let mut out = String::new();
    for c in &carried {
        out.push_str(c);
        out.push_str(newline);
        out.push_str(&indent);
    }
    out.push_str(&format!("vec3 {acc} = vec3(0.0);{newline}"));
    out.push_str(&format!(
        "{indent}for( int {idx}={zero}; {idx}<4; {idx}++ ){newline}"
    ));
    out.push_str(&format!("{indent}{{{newline}"));
    out.push_str(&format!("{inner}vec3 {dir} = {e_init};{newline}"));
    out.push_str(&format!("{inner}{acc} += {dir}*{call};{newline}"));
    out.push_str(&format!("{indent}}}{newline}"));
    out.push_str(&format!("{indent}return {result};"));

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
        E::FunCall(id, args) if is_vec2_constructor(id) => {
            let [a, b] = args.as_slice() else {
                return Err("the vertex vector is not `vec2(a, -a)`".into());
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

/// Bit masks reproducing `order`: component `c` of vertex `i` is `(mask_c >> i) & 1`.
fn masks(order: &[[i8; 3]]) -> [u32; 3] {
    let mut m = [0u32; 3];
    for (i, v) in order.iter().enumerate() {
        for c in 0..3 {
            if v[c] > 0 {
                m[c] |= 1 << i;
            }
        }
    }
    m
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

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The expression in `c` whose span is exactly `range`.
pub fn find_expr<'a>(c: &'a ast::CompoundStatement, range: &Range<usize>) -> Option<&'a ast::Expr> {
    let mut found = None;
    for s in &c.statement_list {
        visit_statement(s, &mut |e| {
            if found.is_none() && range_of(e) == *range {
                found = Some(e);
            }
        });
    }
    found
}

fn visit_statement<'a>(s: &'a ast::Statement, f: &mut impl FnMut(&'a ast::Expr)) {
    use ast::StatementData as S;
    match &s.content {
        S::Declaration(d) => {
            if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                if let Some(ast::InitializerData::Simple(e)) =
                    list.head.initializer.as_ref().map(|i| &i.content)
                {
                    visit_expr(e, f);
                }
                for t in &list.tail {
                    if let Some(ast::InitializerData::Simple(e)) =
                        t.initializer.as_ref().map(|i| &i.content)
                    {
                        visit_expr(e, f);
                    }
                }
            }
        }
        S::Expression(e) => {
            if let Some(e) = &e.0 {
                visit_expr(e, f);
            }
        }
        S::Jump(j) => {
            if let ast::JumpStatementData::Return(Some(e)) = &j.content {
                visit_expr(e, f);
            }
        }
        S::Compound(c) => {
            for s in &c.statement_list {
                visit_statement(s, f);
            }
        }
        S::Selection(sel) => {
            visit_expr(&sel.cond, f);
            match &sel.rest.content {
                ast::SelectionRestStatementData::Statement(a) => visit_statement(a, f),
                ast::SelectionRestStatementData::Else(a, b) => {
                    visit_statement(a, f);
                    visit_statement(b, f);
                }
            }
        }
        S::Iteration(it) => match &it.content {
            ast::IterationStatementData::For(_, rest, body) => {
                if let Some(ast::ConditionData::Expr(e)) =
                    rest.condition.as_ref().map(|c| &c.content)
                {
                    visit_expr(e, f);
                }
                if let Some(e) = &rest.post_expr {
                    visit_expr(e, f);
                }
                visit_statement(body, f);
            }
            ast::IterationStatementData::While(_, body) => visit_statement(body, f),
            ast::IterationStatementData::DoWhile(body, e) => {
                visit_statement(body, f);
                visit_expr(e, f);
            }
        },
        S::Switch(_) | S::CaseLabel(_) => {}
    }
}

fn visit_expr<'a>(e: &'a ast::Expr, f: &mut impl FnMut(&'a ast::Expr)) {
    f(e);
    match &e.content {
        E::Unary(_, x) | E::PostInc(x) | E::PostDec(x) | E::Dot(x, _) => visit_expr(x, f),
        E::Binary(_, a, b) | E::Bracket(a, b) | E::Comma(a, b) | E::Assignment(a, _, b) => {
            visit_expr(a, f);
            visit_expr(b, f);
        }
        E::Ternary(a, b, c) => {
            visit_expr(a, f);
            visit_expr(b, f);
            visit_expr(c, f);
        }
        E::FunCall(_, args) => {
            for a in args {
                visit_expr(a, f);
            }
        }
        _ => {}
    }
}
