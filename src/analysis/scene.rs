//! What the rest of the pass says about its normal functions: how callers use them, whether a
//! caller has the ray distance at hand, and how far the scene's rays travel.

use crate::source::compose::MappedText;
use std::collections::HashMap;
use std::ops::Range;

use crate::parse::visit::{children, each_statement, walk_statement, DeclKind, Visitor};
use glsl_lang::ast::{self, ExprData as E};

use super::normal::NormalFunction;
use super::program::Program;

/// One call of a normal function.
#[derive(Debug, Clone)]
pub struct NormalCall {
    pub caller: String,
    pub range: Range<usize>,
    pub normalized_by_caller: bool,
    /// The scalar the position argument is built from as `ro + rd*t` (directly or through a
    /// local assigned that way): the ray distance, which an adaptive epsilon would scale with.
    pub ray_distance: Option<String>,
    /// The caller uses the normal only in ways its sign does not change (`abs(n)`, `n*n`).
    pub sign_insensitive: bool,
    /// For a heightfield normal: the caller reads only its vertical component (`n.y`,
    /// `dot(n, vec3(0, 1, 0))`) or its sign-free forms, which a horizontal mirror leaves alone.
    pub up_only: bool,
    /// The caller negates the result before using it (`-nrm(p)`, `n = nrm(p); n = -n;`).
    pub negated: bool,
    /// The caller moves a point along the result by a positive constant (`p + n*0.01`, the
    /// start of a shadow, AO or reflection ray): with an inward normal the point lands inside.
    pub offsets_along: bool,
    /// The caller reorders the result's components at once (`nor(p).zyx`): component `r` of
    /// what it uses is component `reordered[r]` of the result.
    pub reordered: Option<[usize; 3]>,
    /// The call initialises a local that the caller only ever reads normalized
    /// (`normalize(g)`, `g / length(g)`), which `normalized_by_caller` does not see.
    pub normalized_later: bool,
    /// The raw value reaches a use that needs a unit vector: an argument of `dot`, `reflect`,
    /// `refract` or `faceforward`, directly or through a local defined once from the call.
    pub needs_unit: bool,
}

#[derive(Debug, Clone, Default)]
pub struct SceneInfo {
    /// Calls of each normal function, by function name.
    pub calls: HashMap<String, Vec<NormalCall>>,
    /// The largest distance the scene's march loops compare the ray distance with (`tmax`).
    pub far_distance: Option<f64>,
    /// The largest distance below which a loop counts a hit (`h < 0.001`, `h < 0.0005*t`).
    pub hit_threshold: Option<Threshold>,
}

/// A march loop's hit test: `value`, times the variable `per` when it scales (`0.0005*t`).
#[derive(Debug, Clone, PartialEq)]
pub struct Threshold {
    pub value: f64,
    pub per: Option<String>,
}

impl SceneInfo {
    pub fn new<'n>(
        prog: &Program<'_>,
        normals: impl IntoIterator<Item = &'n NormalFunction>,
    ) -> SceneInfo {
        let mut calls: HashMap<String, Vec<NormalCall>> = HashMap::new();
        for n in normals {
            for site in prog.calls.get(&n.name).into_iter().flatten() {
                let position = site.args.get(n.sdf_position_param_index(prog));
                let spelling = &prog.unit.composed;
                let ray_distance = position.and_then(|arg| {
                    ray_scalar(arg, spelling).or_else(|| {
                        let name = match &arg.content {
                            E::Variable(v) => v.0.as_str(),
                            _ => return None,
                        };
                        let caller = prog.functions.iter().find(|f| f.name == site.caller)?;
                        assigned_ray_scalar(caller.def?, name, spelling)
                    })
                });
                let caller_def = prog
                    .functions
                    .iter()
                    .find(|f| f.name == site.caller && f.def.is_some())
                    .and_then(|f| f.def);
                let sign_insensitive =
                    caller_def.is_some_and(|def| sign_insensitive_use(def, &site.range));
                let negated = caller_def.is_some_and(|def| negated_use(def, &site.range));
                let up_only = n.geometry.up.is_some_and(|up| {
                    caller_def.is_some_and(|def| up_only_use(def, &site.range, up))
                });
                let offsets_along = caller_def.is_some_and(|def| offsets_along(def, &site.range));
                let reordered = caller_def.and_then(|def| reordered_use(def, &site.range));
                let normalized_later =
                    caller_def.is_some_and(|def| normalized_later(def, &site.range));
                let needs_unit = caller_def.is_some_and(|def| needs_unit(def, &site.range));
                calls.entry(n.name.clone()).or_default().push(NormalCall {
                    sign_insensitive,
                    up_only,
                    negated,
                    offsets_along,
                    reordered,
                    normalized_later,
                    needs_unit,
                    caller: site.caller.clone(),
                    range: site.range.clone(),
                    normalized_by_caller: site.normalized_by_caller,
                    ray_distance,
                });
            }
        }
        SceneInfo {
            calls,
            far_distance: far_distance(prog),
            hit_threshold: hit_threshold(prog),
        }
    }
}

impl NormalFunction {
    /// Argument position of the evaluation point in calls of this normal function.
    pub fn sdf_position_param_index(&self, prog: &Program<'_>) -> usize {
        prog.functions
            .iter()
            .find(|f| f.name == self.name && f.def.is_some())
            .and_then(|f| f.params.iter().position(|p| p.name == self.position_param))
            .unwrap_or(0)
    }
}

/// `t` in `ro + rd*t` / `ro + t*rd`. The name is judged as the user spelled it (`spelling`):
/// a repair may have renamed a `d` that hides `struct d`.
pub(crate) fn ray_scalar(e: &ast::Expr, spelling: &MappedText) -> Option<String> {
    let E::Binary(op, a, b) = &e.content else {
        return None;
    };
    if !matches!(op.content, ast::BinaryOpData::Add | ast::BinaryOpData::Sub) {
        return None;
    }
    [a, b].into_iter().find_map(|side| match &side.content {
        E::Binary(m, x, y) if matches!(m.content, ast::BinaryOpData::Mult) => {
            [x, y].into_iter().find_map(|f| match &f.content {
                E::Variable(v) if is_distance_name(&spelling.user_spelling(v.0.as_str())) => {
                    Some(v.0.to_string())
                }
                _ => None,
            })
        }
        _ => None,
    })
}

/// Names raymarchers give the distance along the ray; a direction vector is named otherwise.
pub fn is_distance_name(name: &str) -> bool {
    let n = name.to_ascii_lowercase();
    matches!(
        n.as_str(),
        "t" | "d" | "dist" | "distance" | "depth" | "tt" | "tm" | "totaldist" | "td" | "z"
    ) || n.starts_with("dist")
        || n.starts_with("t_")
        || n.ends_with("dist")
}

/// The ray scalar of the last `name = ro + rd*t` (or declaration) in `def`.
fn assigned_ray_scalar(
    def: &ast::FunctionDefinition,
    name: &str,
    spelling: &MappedText,
) -> Option<String> {
    let mut found = None;
    each_statement(&def.statement.statement_list, |s| match &s.content {
        ast::StatementData::Declaration(d) => {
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
                        if let Some(t) = ray_scalar(e, spelling) {
                            found = Some(t);
                        }
                    }
                }
            }
        }
        ast::StatementData::Expression(es) => {
            if let Some(e) = &es.0 {
                if let E::Assignment(lhs, _, rhs) = &e.content {
                    if matches!(&lhs.content, E::Variable(v) if v.0.as_str() == name) {
                        if let Some(t) = ray_scalar(rhs, spelling) {
                            found = Some(t);
                        }
                    }
                }
            }
        }
        _ => {}
    });
    found
}

/// The largest float constant a loop compares a variable against: the march's far limit.
fn far_distance(prog: &Program<'_>) -> Option<f64> {
    let mut best: Option<f64> = None;
    loop_conditions(prog, &mut |e| {
        comparisons(e, &mut |c| best = Some(best.map_or(c, |b: f64| b.max(c))))
    });
    best
}

/// The loosest hit test of the scene's loops: a variable (or its `abs`) compared with a
/// constant below 0.1, or with a constant times a variable.
fn hit_threshold(prog: &Program<'_>) -> Option<Threshold> {
    let mut best: Option<Threshold> = None;
    loop_conditions(prog, &mut |e| {
        hit_tests(e, &mut |t| {
            if best.as_ref().is_none_or(|b| t.value > b.value) {
                best = Some(t);
            }
        })
    });
    best
}

pub(crate) fn hit_tests(e: &ast::Expr, f: &mut impl FnMut(Threshold)) {
    use ast::BinaryOpData as B;
    let E::Binary(op, a, b) = &e.content else {
        return;
    };
    let float = |e: &ast::Expr| match &e.content {
        E::FloatConst(c) => Some(*c as f64),
        _ => None,
    };
    let distance = |e: &ast::Expr| match &e.content {
        E::Variable(_) => true,
        E::FunCall(id, args) => {
            id.as_ident().is_some_and(|i| i.0.as_str() == "abs")
                && args.len() == 1
                && matches!(args[0].content, E::Variable(_))
        }
        _ => false,
    };
    let bound = |e: &ast::Expr| -> Option<Threshold> {
        if let Some(c) = float(e) {
            return Some(Threshold {
                value: c,
                per: None,
            });
        }
        let E::Binary(m, x, y) = &e.content else {
            return None;
        };
        if !matches!(m.content, B::Mult) {
            return None;
        }
        [(x, y), (y, x)]
            .into_iter()
            .find_map(|(c, v)| match (&c.content, &v.content) {
                (E::FloatConst(c), E::Variable(v)) => Some(Threshold {
                    value: *c as f64,
                    per: Some(v.0.to_string()),
                }),
                _ => None,
            })
    };
    match op.content {
        B::Lt | B::Lte | B::Gt | B::Gte => {
            // `h < 0.001` or `0.001 > h`.
            let (var, limit) = if matches!(op.content, B::Lt | B::Lte) {
                (a, b)
            } else {
                (b, a)
            };
            if let Some(t) =
                bound(limit).filter(|t| distance(var) && t.value > 0.0 && t.value < 0.1)
            {
                f(t);
            }
        }
        B::And | B::Or => {
            hit_tests(a, f);
            hit_tests(b, f);
        }
        _ => {}
    }
}

/// Calls `f` with the condition of every loop and of every `if` inside a loop.
fn loop_conditions(prog: &Program<'_>, f: &mut impl FnMut(&ast::Expr)) {
    for f_ in &prog.functions {
        let Some(def) = f_.def else { continue };
        each_statement(&def.statement.statement_list, |s| {
            let ast::StatementData::Iteration(it) = &s.content else {
                return;
            };
            let mut consider = |e: &ast::Expr| f(e);
            match &it.content {
                ast::IterationStatementData::For(_, rest, body) => {
                    if let Some(ast::ConditionData::Expr(e)) =
                        rest.condition.as_ref().map(|c| &c.content)
                    {
                        consider(e);
                    }
                    each_statement(std::slice::from_ref(&**body), |inner| {
                        if let ast::StatementData::Selection(sel) = &inner.content {
                            consider(&sel.cond);
                        }
                    });
                }
                ast::IterationStatementData::While(c, body) => {
                    if let ast::ConditionData::Expr(e) = &c.content {
                        consider(e);
                    }
                    each_statement(std::slice::from_ref(&**body), |inner| {
                        if let ast::StatementData::Selection(sel) = &inner.content {
                            consider(&sel.cond);
                        }
                    });
                }
                ast::IterationStatementData::DoWhile(..) => {}
            }
        });
    }
}

/// Calls `f` with every float constant (>= 1) compared against a variable in `e`.
fn comparisons(e: &ast::Expr, f: &mut impl FnMut(f64)) {
    use ast::BinaryOpData as B;
    if let E::Binary(op, a, b) = &e.content {
        match op.content {
            B::Lt | B::Gt | B::Lte | B::Gte => {
                for (x, y) in [(a, b), (b, a)] {
                    if let (E::Variable(_), E::FloatConst(c)) = (&x.content, &y.content) {
                        if *c >= 1.0 {
                            f(*c as f64);
                        }
                    }
                }
            }
            B::And | B::Or => {
                comparisons(a, f);
                comparisons(b, f);
            }
            _ => {}
        }
    }
}

/// Whether the value of the call at `call` inside `def` is only ever used in ways that do not
/// depend on its sign: `abs(n)` (a normal shown as a colour), `n*n`, `dot(n, n)`, directly
/// or through a local it initialises. Anything the walk does not model counts as a use that
/// depends on the sign, so that SN004 stays quiet only when it certainly changes nothing.
pub(crate) fn sign_insensitive_use(def: &ast::FunctionDefinition, call: &Range<usize>) -> bool {
    uses_only(def, call, &|value, parent| sign_free(value, parent))
}

/// `value` (the normal, or a local holding it) read in a way its sign does not change:
/// `abs(n)`, `n*n`, `dot(n, n)`.
fn sign_free(value: &ast::Expr, parent: Option<&ast::Expr>) -> bool {
    let same = |x: &ast::Expr| same_value(x, value);
    match parent.map(|p| &p.content) {
        Some(E::FunCall(id, args)) => {
            let name = id.as_ident().map(|i| i.0.as_str());
            (name == Some("abs") && args.len() == 1)
                || (name == Some("dot") && args.len() == 2 && args.iter().all(&same))
        }
        Some(E::Binary(op, a, b)) => {
            matches!(op.content, ast::BinaryOpData::Mult) && same(a) && same(b)
        }
        _ => false,
    }
}

/// Whether two expressions are the same variable, or one and the same node.
fn same_value(x: &ast::Expr, value: &ast::Expr) -> bool {
    std::ptr::eq(x, value)
        || matches!((&x.content, &value.content), (E::Variable(a), E::Variable(b)) if a.0 == b.0)
}

/// Whether the value of the call at `call` inside `def` is only ever read through its
/// component `up` (`n.y`, `dot(n, vec3(0, 1, 0))`) or in ways its sign does not change,
/// directly or through a local it initialises: a heightfield normal mirrored horizontally
/// shows the same there (steepness for grass and snow, `n.y` as light from above).
pub(crate) fn up_only_use(def: &ast::FunctionDefinition, call: &Range<usize>, up: usize) -> bool {
    let constant = |e: &ast::Expr| {
        matches!(e.content, E::FloatConst(_) | E::IntConst(_))
            || matches!(&e.content, E::Unary(_, x) if matches!(x.content, E::FloatConst(_) | E::IntConst(_)))
    };
    let zero = |e: &ast::Expr| {
        matches!(e.content, E::FloatConst(c) if c == 0.0) || matches!(e.content, E::IntConst(0))
    };
    // `vec3(0, k, 0)` with the one non-zero component at `up`.
    let vertical = |e: &ast::Expr| {
        let E::FunCall(id, args) = &e.content else {
            return false;
        };
        let is_vec3 = matches!(&id.content, ast::FunIdentifierData::TypeSpecifier(t)
            if matches!(t.ty.content, ast::TypeSpecifierNonArrayData::Vec3));
        is_vec3
            && args.len() == 3
            && args.iter().all(constant)
            && (0..3).all(|c| c == up || zero(&args[c]))
    };
    uses_only(def, call, &|value, parent| {
        if sign_free(value, parent) {
            return true;
        }
        match parent.map(|p| &p.content) {
            Some(E::Dot(_, field)) => crate::glsl::swizzle::component(field.0.as_str()) == Some(up),
            Some(E::FunCall(id, args)) => {
                id.as_ident().map(|i| i.0.as_str()) == Some("dot")
                    && args.len() == 2
                    && args.iter().any(|a| same_value(a, value))
                    && args.iter().any(&vertical)
            }
            _ => false,
        }
    })
}

/// Whether the value of the call at `call` inside `def` is only ever read where `fine(value,
/// parent)` says so, directly (through `normalize(...)` wrappers) or through a local it
/// initialises, and at least once. Anything the walk does not model counts as a use that is
/// not fine, so that a rule stays quiet only when the use certainly changes nothing.
fn uses_only(
    def: &ast::FunctionDefinition,
    call: &Range<usize>,
    fine: &dyn Fn(&ast::Expr, Option<&ast::Expr>) -> bool,
) -> bool {
    let mut tops: Vec<(&ast::Expr, Option<String>)> = Vec::new();
    let mut unmodelled = false;
    top_level_exprs(&def.statement.statement_list, &mut tops, &mut unmodelled);
    if unmodelled {
        return false;
    }
    // Where the call is: the chain of expressions above it, outermost first.
    let mut context = None;
    for (top, declares) in &tops {
        let mut chain = Vec::new();
        if find_chain(top, call, &mut chain) {
            context = Some((chain, declares.clone()));
            break;
        }
    }
    let Some((chain, declares)) = context else {
        return false;
    };
    // Climb past `normalize(...)` wrappers: they keep the sign.
    let mut i = chain.len() - 1;
    while i > 0 && is_call_of(chain[i - 1], "normalize") {
        i -= 1;
    }
    let var = match i.checked_sub(1).map(|j| chain[j]) {
        Some(parent) if fine(chain[i], Some(parent)) => return true,
        Some(parent) => match &parent.content {
            E::Assignment(lhs, op, _)
                if i == 1 && matches!(op.content, ast::AssignmentOpData::Equal) =>
            {
                match &lhs.content {
                    E::Variable(v) => v.0.to_string(),
                    _ => return false,
                }
            }
            _ => return false,
        },
        None => match declares {
            Some(v) => v,
            None => return false,
        },
    };
    // Every other use of the local must be fine, and nothing else may assign it.
    let mut ok = true;
    let mut uses = 0;
    for (top, declares) in &tops {
        if declares.as_deref() == Some(var.as_str()) && !contains(top, call) {
            return false;
        }
        check_uses(top, &var, call, None, fine, &mut ok, &mut uses);
    }
    ok && uses > 0
}

/// Where a call sits in its caller: the caller's top-level expressions (each with the local it
/// declares), the one holding the call, and the chain of expressions from it down to the call.
/// What the callers' rules (negated, stepped along, reordered) read the call's use from.
struct CallSite<'e> {
    tops: Vec<(&'e ast::Expr, Option<String>)>,
    at: usize,
    chain: Vec<&'e ast::Expr>,
}

impl<'e> CallSite<'e> {
    fn find(def: &'e ast::FunctionDefinition, call: &Range<usize>) -> Option<CallSite<'e>> {
        let mut tops: Vec<(&ast::Expr, Option<String>)> = Vec::new();
        let mut unmodelled = false;
        top_level_exprs(&def.statement.statement_list, &mut tops, &mut unmodelled);
        let (at, chain) = tops.iter().enumerate().find_map(|(k, (top, _))| {
            let mut chain = Vec::new();
            find_chain(top, call, &mut chain).then_some((k, chain))
        })?;
        Some(CallSite { tops, at, chain })
    }

    /// The index in the chain of the value the caller uses: the call, or the outermost
    /// `normalize(...)` around it.
    fn used(&self) -> usize {
        let mut i = self.chain.len() - 1;
        while i > 0 && is_call_of(self.chain[i - 1], "normalize") {
            i -= 1;
        }
        i
    }

    /// The local the value at chain index `i` initialises: the statement's own `n = value`, or
    /// the declaration `vec3 n = value;`.
    fn stored_local(&self, i: usize) -> Option<String> {
        match i.checked_sub(1).map(|j| self.chain[j]) {
            Some(parent) => match &parent.content {
                E::Assignment(lhs, op, _)
                    if i == 1 && matches!(op.content, ast::AssignmentOpData::Equal) =>
                {
                    match &lhs.content {
                        E::Variable(v) => Some(v.0.to_string()),
                        _ => None,
                    }
                }
                _ => None,
            },
            None => self.tops[self.at].1.clone(),
        }
    }
}

/// Whether the caller negates the value of the call at `call` before anything else reads it:
/// `-nrm(p)` (through `normalize(...)` wrappers), `nrm(p) * -1.0`, or a local it initialises
/// (`vec3 n = nrm(p);`) that a later statement negates in place (`n = -n;`, `n *= -1.0;`).
pub(crate) fn negated_use(def: &ast::FunctionDefinition, call: &Range<usize>) -> bool {
    let Some(site) = CallSite::find(def, call) else {
        return false;
    };
    let (tops, at, chain) = (&site.tops, site.at, &site.chain);
    let i = site.used();
    let negative = |e: &ast::Expr| match &e.content {
        E::FloatConst(c) => *c < 0.0,
        E::IntConst(c) => *c < 0,
        E::Unary(op, x) => {
            matches!(op.content, ast::UnaryOpData::Minus)
                && matches!(x.content, E::FloatConst(_) | E::IntConst(_))
        }
        _ => false,
    };
    if let Some(parent) = i.checked_sub(1).map(|j| chain[j]) {
        match &parent.content {
            E::Unary(op, _) if matches!(op.content, ast::UnaryOpData::Minus) => return true,
            E::Binary(op, a, b) if matches!(op.content, ast::BinaryOpData::Mult) => {
                let other = if std::ptr::eq(&**a, chain[i]) { b } else { a };
                return negative(other);
            }
            _ => {}
        }
    }
    let Some(var) = site.stored_local(i) else {
        return false;
    };
    let is_var = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == var);
    // The next statement that writes the local decides.
    for (top, _) in &tops[at + 1..] {
        if let E::Assignment(lhs, op, rhs) = &top.content {
            if !is_var(lhs) {
                continue;
            }
            return match op.content {
                ast::AssignmentOpData::Equal => matches!(&rhs.content,
                    E::Unary(m, x) if matches!(m.content, ast::UnaryOpData::Minus) && is_var(x)),
                ast::AssignmentOpData::Mult => negative(rhs),
                _ => false,
            };
        }
    }
    false
}

/// Whether the caller moves a point along the value of the call at `call` by a positive
/// constant: `pos + nrm(pos)*0.01`, or `pos + n*0.01` (`0.01*n`) with `n` a local the call
/// initialises (through `normalize(...)`) and nothing else assigns.
pub(crate) fn offsets_along(def: &ast::FunctionDefinition, call: &Range<usize>) -> bool {
    let Some(site) = CallSite::find(def, call) else {
        return false;
    };
    let (tops, chain) = (&site.tops, &site.chain);
    let i = site.used();
    let positive = |e: &ast::Expr| matches!(e.content, E::FloatConst(c) if c > 0.0);
    // `x + v*c`, `x + c*v`, with `is_v` telling `v`.
    let offset = |e: &ast::Expr, is_v: &dyn Fn(&ast::Expr) -> bool| {
        let E::Binary(op, a, b) = &e.content else {
            return false;
        };
        if !matches!(op.content, ast::BinaryOpData::Add) {
            return false;
        }
        [a, b].into_iter().any(|side| match &side.content {
            E::Binary(m, x, y) if matches!(m.content, ast::BinaryOpData::Mult) => {
                (is_v(x) && positive(y)) || (positive(x) && is_v(y))
            }
            _ => false,
        })
    };
    if i >= 2 && offset(chain[i - 2], &|x| std::ptr::eq(x, chain[i])) {
        return true;
    }
    let Some(var) = site.stored_local(i) else {
        return false;
    };
    let is_var = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == var);
    // Defined once: a second value would be another normal.
    let writes = tops
        .iter()
        .filter(|(top, declares)| {
            declares.as_deref() == Some(var.as_str())
                || matches!(&top.content, E::Assignment(lhs, _, _) if is_var(lhs))
        })
        .count();
    if writes != 1 {
        return false;
    }
    let mut found = false;
    for (top, _) in tops {
        crate::parse::visit::each_expr(top, |e| found |= offset(e, &is_var));
    }
    found
}

/// The component order of a swizzle the caller applies to the call at `call` at once
/// (`nor(p).bgr`), when it is a reordering of all three.
pub(crate) fn reordered_use(
    def: &ast::FunctionDefinition,
    call: &Range<usize>,
) -> Option<[usize; 3]> {
    let chain = CallSite::find(def, call)?.chain;
    let parent = chain.len().checked_sub(2).map(|i| chain[i])?;
    let E::Dot(_, field) = &parent.content else {
        return None;
    };
    let ix = super::value::swizzle_indices(field.0.as_str(), 3)?;
    let mut sorted = ix.clone();
    sorted.sort_unstable();
    (sorted == [0, 1, 2]).then(|| [ix[0], ix[1], ix[2]])
}

/// Whether the call at `call` initialises a local (defined once) that every read normalizes:
/// `normalize(g)`, `length(g)` as a divisor, `g / length(g)`.
pub(crate) fn normalized_later(def: &ast::FunctionDefinition, call: &Range<usize>) -> bool {
    let mut tops: Vec<(&ast::Expr, Option<String>)> = Vec::new();
    let mut unmodelled = false;
    top_level_exprs(&def.statement.statement_list, &mut tops, &mut unmodelled);
    if unmodelled {
        return false;
    }
    let Some((chain, declares)) = tops.iter().find_map(|(top, declares)| {
        let mut chain = Vec::new();
        find_chain(top, call, &mut chain).then(|| (chain, declares.clone()))
    }) else {
        return false;
    };
    let var = match (chain.len(), declares) {
        (1, Some(v)) => v,
        (2, _) => match &chain[0].content {
            E::Assignment(lhs, op, _) if matches!(op.content, ast::AssignmentOpData::Equal) => {
                match &lhs.content {
                    E::Variable(v) => v.0.to_string(),
                    _ => return false,
                }
            }
            _ => return false,
        },
        _ => return false,
    };
    let is_var = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == var);
    let mut ok = true;
    let mut reads = 0;
    for (top, declares) in &tops {
        if declares.as_deref() == Some(var.as_str()) && !contains(top, call) {
            return false;
        }
        normalized_reads(top, &is_var, None, &mut ok, &mut reads);
    }
    ok && reads > 0
}

/// Whether the value of the call at `call` reaches an argument of `dot`, `reflect`, `refract`
/// or `faceforward` as it is: the call itself, or a local defined once from it (by its
/// declaration or one `=`) read there. Negating keeps it raw; a normalize, a division or any
/// other arithmetic on the way does not count.
pub(crate) fn needs_unit(def: &ast::FunctionDefinition, call: &Range<usize>) -> bool {
    let mut tops: Vec<(&ast::Expr, Option<String>)> = Vec::new();
    let mut unmodelled = false;
    top_level_exprs(&def.statement.statement_list, &mut tops, &mut unmodelled);
    let Some((chain, declares)) = tops.iter().find_map(|(top, declares)| {
        let mut chain = Vec::new();
        find_chain(top, call, &mut chain).then(|| (chain, declares.clone()))
    }) else {
        return false;
    };
    let unit_arg = |parent: &ast::Expr| {
        matches!(&parent.content, E::FunCall(id, _)
            if id.as_ident().is_some_and(|i| matches!(i.0.as_str(), "dot" | "reflect" | "refract" | "faceforward")))
    };
    // Climb past negations.
    let mut i = chain.len() - 1;
    while i > 0
        && matches!(&chain[i - 1].content, E::Unary(op, _) if matches!(op.content, ast::UnaryOpData::Minus))
    {
        i -= 1;
    }
    if i > 0 && unit_arg(chain[i - 1]) {
        return true;
    }
    let var = match (i, declares) {
        (0, Some(v)) => v,
        (1, _) => match &chain[0].content {
            E::Assignment(lhs, op, _) if matches!(op.content, ast::AssignmentOpData::Equal) => {
                match &lhs.content {
                    E::Variable(v) => v.0.to_string(),
                    _ => return false,
                }
            }
            _ => return false,
        },
        _ => return false,
    };
    let is_var = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == var);
    let writes = tops
        .iter()
        .filter(|(top, declares)| {
            (declares.as_deref() == Some(var.as_str()) && contains(top, call))
                || matches!(&top.content, E::Assignment(lhs, _, _) if is_var(lhs))
        })
        .count();
    let redeclared = tops
        .iter()
        .any(|(top, declares)| declares.as_deref() == Some(var.as_str()) && !contains(top, call));
    if writes != 1 || redeclared {
        return false;
    }
    let mut found = false;
    for (top, _) in &tops {
        fn walk(
            e: &ast::Expr,
            is_var: &dyn Fn(&ast::Expr) -> bool,
            found: &mut bool,
            unit: &dyn Fn(&ast::Expr) -> bool,
        ) {
            if unit(e) {
                if let E::FunCall(_, args) = &e.content {
                    let raw = |a: &ast::Expr| {
                        is_var(a)
                            || matches!(&a.content, E::Unary(op, x) if matches!(op.content, ast::UnaryOpData::Minus) && is_var(x))
                    };
                    if args.iter().any(raw) {
                        *found = true;
                    }
                }
            }
            for c in children(e) {
                walk(c, is_var, found, unit);
            }
        }
        walk(top, &is_var, &mut found, &unit_arg);
    }
    found
}

/// Walks `e` for reads of the local `is_var` tells; `ok` turns false at one that is not
/// normalized. A write other than the call's own makes it another value.
fn normalized_reads(
    e: &ast::Expr,
    is_var: &dyn Fn(&ast::Expr) -> bool,
    parent: Option<&ast::Expr>,
    ok: &mut bool,
    reads: &mut usize,
) {
    if is_var(e) {
        *reads += 1;
        let fine = match parent.map(|p| &p.content) {
            Some(E::FunCall(id, args)) => {
                let name = id.as_ident().map(|i| i.0.as_str());
                args.len() == 1 && matches!(name, Some("normalize" | "length"))
            }
            Some(E::Binary(op, a, b)) => {
                matches!(op.content, ast::BinaryOpData::Div)
                    && is_var(a)
                    && matches!(&b.content, E::FunCall(id, xs)
                        if id.as_ident().is_some_and(|i| i.0.as_str() == "length")
                            && xs.len() == 1 && is_var(&xs[0]))
            }
            _ => false,
        };
        *ok &= fine;
        return;
    }
    if let E::Assignment(lhs, _, rhs) = &e.content {
        if is_var(lhs) {
            *ok = false;
        }
        normalized_reads(rhs, is_var, Some(e), ok, reads);
        return;
    }
    for c in children(e) {
        normalized_reads(c, is_var, Some(e), ok, reads);
    }
}

fn is_call_of(e: &ast::Expr, name: &str) -> bool {
    matches!(&e.content, E::FunCall(id, args)
        if id.as_ident().is_some_and(|i| i.0.as_str() == name) && args.len() == 1)
}

fn contains(e: &ast::Expr, range: &Range<usize>) -> bool {
    let mut chain = Vec::new();
    find_chain(e, range, &mut chain)
}

fn find_chain<'e>(e: &'e ast::Expr, range: &Range<usize>, chain: &mut Vec<&'e ast::Expr>) -> bool {
    chain.push(e);
    if super::program::range_of(e) == *range && matches!(e.content, E::FunCall(..)) {
        return true;
    }
    for c in children(e) {
        if find_chain(c, range, chain) {
            return true;
        }
    }
    chain.pop();
    false
}

/// Walks `e` for uses of `var`; `ok` turns false at a use that may depend on the sign.
fn check_uses(
    e: &ast::Expr,
    var: &str,
    call: &Range<usize>,
    parent: Option<&ast::Expr>,
    fine: &dyn Fn(&ast::Expr, Option<&ast::Expr>) -> bool,
    ok: &mut bool,
    uses: &mut usize,
) {
    let is_var = |x: &ast::Expr| matches!(&x.content, E::Variable(v) if v.0.as_str() == var);
    match &e.content {
        E::Variable(v) if v.0.as_str() == var => {
            *uses += 1;
            *ok &= fine(e, parent);
        }
        E::Assignment(lhs, _, rhs) if is_var(lhs) => {
            // The defining assignment is fine; any other write makes it another value.
            if !contains(rhs, call) {
                *ok = false;
            }
            check_uses(rhs, var, call, Some(e), fine, ok, uses);
        }
        _ => {
            for c in children(e) {
                check_uses(c, var, call, Some(e), fine, ok, uses);
            }
        }
    }
}

/// Every top-level expression of `list` and the statements inside it, each with the variable
/// it initialises (a declaration); `unmodelled` is set by initialiser lists, declaring
/// conditions and `switch`.
fn top_level_exprs<'e>(
    list: &'e [ast::Statement],
    out: &mut Vec<(&'e ast::Expr, Option<String>)>,
    unmodelled: &mut bool,
) {
    let mut v = TopLevelExprs { out, unmodelled };
    for s in list {
        v.visit_statement(s);
    }
}

struct TopLevelExprs<'o, 'e> {
    out: &'o mut Vec<(&'e ast::Expr, Option<String>)>,
    unmodelled: &'o mut bool,
}

impl<'e> Visitor<'e> for TopLevelExprs<'_, 'e> {
    fn visit_statement(&mut self, s: &'e ast::Statement) {
        match &s.content {
            ast::StatementData::Switch(_) | ast::StatementData::CaseLabel(_) => {
                *self.unmodelled = true
            }
            _ => walk_statement(self, s),
        }
    }

    fn visit_declaration(&mut self, d: &'e ast::Declaration, _kind: DeclKind) {
        let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
            return;
        };
        let mut one =
            |name: String, init: Option<&'e ast::Initializer>| match init.map(|i| &i.content) {
                Some(ast::InitializerData::Simple(e)) => self.out.push((e, Some(name))),
                Some(ast::InitializerData::List(_)) => *self.unmodelled = true,
                None => {}
            };
        if let Some(n) = &list.head.name {
            one(n.0.to_string(), list.head.initializer.as_ref());
        }
        for t in &list.tail {
            one(t.ident.ident.0.to_string(), t.initializer.as_ref());
        }
    }

    /// Reached only from a condition that declares (`while (bool b = ...)`).
    fn visit_initializer(&mut self, _i: &'e ast::Initializer) {
        *self.unmodelled = true;
    }

    /// Top level only: the expression, not what is inside it.
    fn visit_expr(&mut self, e: &'e ast::Expr) {
        self.out.push((e, None));
    }
}
