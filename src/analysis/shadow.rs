//! Where the pass starts its shadow rays: for each call of a shadow march (`softShadow(pos +
//! 0.01*nor, lig)`), how far the start point lies from the primary march's hit point along the
//! normal, where the shadow march takes its first sample, and the primary march's hit
//! threshold. Only what is certain is recorded: a call whose start point, normal, first step
//! or threshold cannot be read exactly is left out, so that the rule built on it stays silent.

use std::ops::Range;

use glsl_lang::ast::{self, BinaryOpData as B, ExprData as E};

use super::normal::NormalFunction;
use super::program::{range_of, CallSite, Function, ParamMode, Program};
use super::scene::{hit_tests, is_distance_name, ray_scalar, Threshold};
use crate::parse::visit::{each_expr_in_statement, walk_expr, walk_statement, DeclKind, Visitor};
use crate::source::compose::MappedText;

/// One call of a shadow march whose start point is the primary hit, offset or not.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowCall {
    /// The shadow function, e.g. `softShadow`.
    pub function: String,
    pub caller: String,
    /// The whole call, in the composed text.
    pub range: Range<usize>,
    /// The start-point argument as written.
    pub start_range: Range<usize>,
    pub start_text: String,
    /// The offset along the unit normal: `None` when the start is the hit point itself.
    pub offset: Option<Threshold>,
    /// The normal variable of the offset (`nor`), or one the caller has at hand.
    pub normal_var: Option<String>,
    /// The shadow march's first distance along the light (`float t = 0.02;` or its `tmin`
    /// argument), a constant.
    pub first_step: f64,
    /// The ray distance of the hit point (`t` in `pos = ro + rd*t`).
    pub hit_distance: String,
    /// The smallest hit threshold of the primary march that returned `hit_distance`.
    pub threshold: Threshold,
    /// The function that marched the primary ray.
    pub primary: String,
}

/// Every shadow call the analysis can read exactly.
pub fn shadow_calls(prog: &Program<'_>, normals: &[&NormalFunction]) -> Vec<ShadowCall> {
    let mut out = Vec::new();
    for f in &prog.functions {
        let Some(def) = f.def else { continue };
        if !f.name.to_ascii_lowercase().contains("shadow") || f.params.len() < 2 {
            continue;
        }
        let Some(march) = shadow_march(prog, f, def) else {
            continue;
        };
        for site in prog.calls.get(&f.name).into_iter().flatten() {
            if let Some(c) = read_call(prog, normals, f, &march, site) {
                out.push(c);
            }
        }
    }
    out.sort_by_key(|c| c.range.start);
    out
}

/// How a shadow function marches: which parameter is its origin and where its distance starts.
struct ShadowMarch {
    origin: usize,
    /// A constant first distance, or the index of the parameter it comes from.
    first: First,
}

enum First {
    Constant(f64),
    Param(usize),
}

/// The shadow function samples `something(ro + rd*t)` with `ro` its parameter and `t` a local
/// defined once, by a constant or a parameter; anything else is not read.
fn shadow_march(
    prog: &Program<'_>,
    f: &Function<'_>,
    def: &ast::FunctionDefinition,
) -> Option<ShadowMarch> {
    let mut found: Option<(usize, String)> = None;
    let mut ambiguous = false;
    for_each_expr(def, &mut |e| {
        let E::FunCall(_, args) = &e.content else {
            return;
        };
        for a in args {
            // `map(ro + rd*t)`, or `map(q)` with `vec3 q = ro + rd*t;` defined once.
            let through_local = || {
                let E::Variable(v) = &a.content else {
                    return None;
                };
                match definitions(prog, def, v.0.as_str()).as_slice() {
                    [Def::Init(Some(init)) | Def::Assign(init)] => {
                        ray_parts(init, &prog.unit.composed)
                    }
                    _ => None,
                }
            };
            let Some((base, t)) = ray_parts(a, &prog.unit.composed).or_else(through_local) else {
                continue;
            };
            let Some(i) = f.params.iter().position(|p| p.name == base) else {
                continue;
            };
            match &found {
                Some(prev) if *prev != (i, t.clone()) => ambiguous = true,
                _ => found = Some((i, t)),
            }
        }
    });
    let (origin, t) = found.filter(|_| !ambiguous)?;
    // The function moves its own start (`ro += n*0.0015`, `ro = ro + l*0.01`): the caller's
    // point is not where it marches from, and where it does is not read here.
    if !definitions(prog, def, &f.params[origin].name).is_empty() {
        return None;
    }
    if f.params.iter().any(|p| p.name == t) {
        // The distance is a parameter itself: its first value is the argument.
        let i = f.params.iter().position(|p| p.name == t)?;
        return Some(ShadowMarch {
            origin,
            first: First::Param(i),
        });
    }
    // One declaration gives the first distance; the march then steps it (`t += h`), but a
    // second declaration or a plain reassignment would make the first value uncertain.
    let defs = definitions(prog, def, &t);
    let mut inits = defs.iter().filter(|d| !matches!(d, Def::Other));
    let (Some(Def::Init(Some(init))), None) = (inits.next(), inits.next()) else {
        return None;
    };
    let first = match &init.content {
        E::Variable(v) => First::Param(f.params.iter().position(|p| p.name == v.0.as_str())?),
        _ => First::Constant(float_const(init)?),
    };
    Some(ShadowMarch { origin, first })
}

/// `(base, t)` for `base + dir*t` / `base + t*dir` with `base` and `t` plain variables.
fn ray_parts(e: &ast::Expr, spelling: &MappedText) -> Option<(String, String)> {
    let E::Binary(op, a, _) = &e.content else {
        return None;
    };
    if !matches!(op.content, B::Add) {
        return None;
    }
    let E::Variable(base) = &a.content else {
        return None;
    };
    let t = ray_scalar(e, spelling)?;
    Some((base.0.to_string(), t))
}

fn read_call(
    prog: &Program<'_>,
    normals: &[&NormalFunction],
    shadow: &Function<'_>,
    march: &ShadowMarch,
    site: &CallSite<'_>,
) -> Option<ShadowCall> {
    let caller = prog.functions.iter().find(|f| f.name == site.caller)?;
    let def = caller.def?;
    // A shadow nothing reads (`float s = softShadow(...); // col *= s;`) shows nothing.
    if unread_result(def, &site.range) {
        return None;
    }
    let arg = *site.args.get(march.origin)?;
    let first_step = match march.first {
        First::Constant(c) => c,
        First::Param(i) => float_const(site.args.get(i)?)?,
    };
    let (hit_distance, offset, normal_var) = start_point(prog, normals, def, arg)?;
    let (primary, threshold) = primary_threshold(prog, def, &hit_distance)?;
    let text = prog.unit.composed.text();
    let start_range = range_of(arg);
    let start_text = text.get(start_range.clone())?.to_string();
    let normal_var = normal_var.or_else(|| normal_in_scope(prog, normals, def));
    Some(ShadowCall {
        function: shadow.name.clone(),
        caller: caller.name.clone(),
        range: site.range.clone(),
        start_range,
        start_text,
        offset,
        normal_var,
        first_step,
        hit_distance,
        threshold,
        primary,
    })
}

/// The start argument as `(t, offset along the unit normal, normal variable)`: the hit point
/// `pos` (a local defined once as `ro + rd*t`, or that expression itself), alone or plus a
/// constant (or constant times `t`) multiple of a unit normal.
type Start = (String, Option<Threshold>, Option<String>);

fn start_point(
    prog: &Program<'_>,
    normals: &[&NormalFunction],
    def: &ast::FunctionDefinition,
    arg: &ast::Expr,
) -> Option<Start> {
    if let Some(t) = hit_point(prog, def, arg) {
        return Some((t, None, None));
    }
    let E::Binary(op, a, b) = &arg.content else {
        return None;
    };
    if !matches!(op.content, B::Add) {
        return None;
    }
    [(a, b), (b, a)].into_iter().find_map(|(p, off)| {
        let t = hit_point(prog, def, p)?;
        let (nor, offset) = normal_offset(off, &t)?;
        unit_normal(prog, normals, def, &nor).then_some((t, Some(offset), Some(nor)))
    })
}

/// Whether the call at `call` only initialises a local that nothing in `def` reads.
fn unread_result(def: &ast::FunctionDefinition, call: &Range<usize>) -> bool {
    let mut local = None;
    for_each_declaration(def, &mut |name, init| {
        if init.is_some_and(|e| range_of(e) == *call) {
            local = Some(name.to_string());
        }
    });
    let Some(local) = local else {
        return false;
    };
    let mut reads = 0;
    for_each_expr(def, &mut |e| {
        if matches!(&e.content, E::Variable(v) if v.0.as_str() == local) {
            reads += 1;
        }
    });
    reads == 0
}

/// `t` when `e` is the hit point `ro + rd*t`, directly or as a local defined only that way.
fn hit_point(prog: &Program<'_>, def: &ast::FunctionDefinition, e: &ast::Expr) -> Option<String> {
    if let Some(t) = ray_scalar(e, &prog.unit.composed) {
        return Some(t);
    }
    let E::Variable(v) = &e.content else {
        return None;
    };
    match definitions(prog, def, v.0.as_str()).as_slice() {
        [Def::Init(Some(init)) | Def::Assign(init)] => ray_scalar(init, &prog.unit.composed),
        _ => None,
    }
}

/// `nor*0.01`, `0.01*nor`, `nor*0.0005*t`: the normal variable and the offset.
fn normal_offset(e: &ast::Expr, t: &str) -> Option<(String, Threshold)> {
    let mut factors = Vec::new();
    product_factors(e, &mut factors)?;
    let mut value = 1.0;
    let (mut nor, mut per) = (None, None);
    for f in factors {
        if let Some(c) = float_const(f) {
            value *= c;
            continue;
        }
        let E::Variable(v) = &f.content else {
            return None;
        };
        if v.0.as_str() == t && per.is_none() {
            per = Some(t.to_string());
        } else if nor.is_none() {
            nor = Some(v.0.to_string());
        } else {
            return None;
        }
    }
    Some((nor?, Threshold { value, per }))
}

/// The factors of a product of at most eight (offsets, steps, weights are short products);
/// `None` for a longer one, without walking it.
pub(super) fn product_factors<'e>(e: &'e ast::Expr, out: &mut Vec<&'e ast::Expr>) -> Option<()> {
    product_factors_within(e, out, 0)
}

fn product_factors_within<'e>(
    e: &'e ast::Expr,
    out: &mut Vec<&'e ast::Expr>,
    depth: usize,
) -> Option<()> {
    match &e.content {
        E::Binary(op, a, b) if matches!(op.content, B::Mult) => {
            if depth >= 8 || out.len() >= 8 {
                return None;
            }
            product_factors_within(a, out, depth + 1)?;
            product_factors_within(b, out, depth + 1)
        }
        _ => {
            out.push(e);
            Some(())
        }
    }
}

/// `nor` is defined once, as a call of a normal function that returns a unit vector, or as
/// `normalize(...)` of such a call.
pub(super) fn unit_normal(
    prog: &Program<'_>,
    normals: &[&NormalFunction],
    def: &ast::FunctionDefinition,
    nor: &str,
) -> bool {
    let defs = definitions(prog, def, nor);
    let [Def::Init(Some(init)) | Def::Assign(init)] = defs.as_slice() else {
        return false;
    };
    let (e, normalized) = match &init.content {
        E::FunCall(id, args)
            if id.as_ident().is_some_and(|i| i.0.as_str() == "normalize") && args.len() == 1 =>
        {
            (&args[0], true)
        }
        _ => (*init, false),
    };
    let E::FunCall(id, _) = &e.content else {
        return false;
    };
    let Some(name) = id.as_ident().map(|i| i.0.as_str()) else {
        return false;
    };
    normals
        .iter()
        .any(|n| n.name == name && (normalized || n.normalized))
}

/// A unit-normal local of the caller (for the help line), if exactly one is certain.
fn normal_in_scope(
    prog: &Program<'_>,
    normals: &[&NormalFunction],
    def: &ast::FunctionDefinition,
) -> Option<String> {
    let mut names = Vec::new();
    for_each_declared(def, &mut |name| {
        if unit_normal(prog, normals, def, name) && !names.iter().any(|n| n == name) {
            names.push(name.to_string());
        }
    });
    (names.len() == 1).then(|| names.remove(0))
}

/// The march that produced `t` in `def` (`float t = trace(ro, rd);`, defined once) and its
/// smallest hit threshold. Silent (None) when the march's thresholds disagree in kind.
fn primary_threshold(
    prog: &Program<'_>,
    def: &ast::FunctionDefinition,
    t: &str,
) -> Option<(String, Threshold)> {
    let defs = definitions(prog, def, t);
    let [Def::Init(Some(init)) | Def::Assign(init)] = defs.as_slice() else {
        return None;
    };
    let E::FunCall(id, _) = &init.content else {
        return None;
    };
    let name = id.as_ident()?.0.as_str();
    let march = prog
        .functions
        .iter()
        .find(|f| f.name == name && f.def.is_some())?;
    let mut tests = Vec::new();
    for_each_loop_condition(march.def?, &mut |e| hit_tests(e, &mut |t| tests.push(t)));
    let first = tests.first()?.clone();
    let same_kind = tests.iter().all(|t| {
        t.per.is_none() == first.per.is_none() && t.per.as_deref().is_none_or(is_distance_name)
    });
    if !same_kind {
        return None;
    }
    let min = tests
        .into_iter()
        .min_by(|a, b| a.value.total_cmp(&b.value))?;
    Some((march.name.clone(), min))
}

pub(super) fn float_const(e: &ast::Expr) -> Option<f64> {
    match &e.content {
        E::FloatConst(c) => Some(*c as f64),
        E::IntConst(c) => Some(*c as f64),
        E::Unary(op, x) if matches!(op.content, ast::UnaryOpData::Minus) => {
            float_const(x).map(|v| -v)
        }
        _ => None,
    }
}

/// How a variable gets a value somewhere in a function.
pub(super) enum Def<'a> {
    /// A declaration, with its initialiser if any.
    Init(Option<&'a ast::Expr>),
    /// `name = e`.
    Assign(&'a ast::Expr),
    /// `name += e`, `name++`, passed as an `out` argument, a component written: a value
    /// this analysis does not follow.
    Other,
}

/// Every place `name` is declared or written in `def`. Shadowing declarations in nested
/// scopes count as separate definitions, so that a name defined twice is never read.
pub(super) fn definitions<'a>(
    prog: &Program<'_>,
    def: &'a ast::FunctionDefinition,
    name: &str,
) -> Vec<Def<'a>> {
    let mut out = Vec::new();
    let is = |e: &ast::Expr| match &e.content {
        E::Variable(v) => v.0.as_str() == name,
        E::Dot(x, _) | E::Bracket(x, _) => {
            matches!(&x.content, E::Variable(v) if v.0.as_str() == name)
        }
        _ => false,
    };
    for_each_declaration(def, &mut |n, init| {
        if n == name {
            out.push(Def::Init(init));
        }
    });
    for_each_expr(def, &mut |e| match &e.content {
        E::Assignment(lhs, op, rhs) if is(lhs) => {
            let whole = matches!(&lhs.content, E::Variable(_));
            if whole && matches!(op.content, ast::AssignmentOpData::Equal) {
                out.push(Def::Assign(rhs));
            } else {
                out.push(Def::Other);
            }
        }
        E::PostInc(x) | E::PostDec(x) if is(x) => out.push(Def::Other),
        E::Unary(op, x)
            if is(x) && matches!(op.content, ast::UnaryOpData::Inc | ast::UnaryOpData::Dec) =>
        {
            out.push(Def::Other)
        }
        // A user function may write it through an `out` or `inout` parameter; an unknown
        // function (a prototype, a Common-tab one) is assumed to.
        E::FunCall(id, args) => {
            for (i, a) in args.iter().enumerate() {
                if !matches!(&a.content, E::Variable(v) if v.0.as_str() == name) {
                    continue;
                }
                let Some(callee) = id.as_ident().map(|i| i.0.as_str()) else {
                    out.push(Def::Other);
                    continue;
                };
                let writes = match prog.functions.iter().find(|f| f.name == callee) {
                    Some(f) => f.params.get(i).is_none_or(|p| p.mode != ParamMode::In),
                    None => !super::builtins::is_glsl_function(callee) || callee == "modf",
                };
                if writes {
                    out.push(Def::Other);
                }
            }
        }
        _ => {}
    });
    out
}

// Walkers over one function's statements: small visitors (see `crate::parse::visit`).

pub(super) fn for_each_expr<'a>(
    def: &'a ast::FunctionDefinition,
    f: &mut impl FnMut(&'a ast::Expr),
) {
    for s in &def.statement.statement_list {
        each_expr_in_statement(s, &mut *f);
    }
}

/// Every local declaration of `def` in source order: the name and its initializer when it is
/// a single expression.
fn for_each_declaration<'a>(
    def: &'a ast::FunctionDefinition,
    f: &mut impl FnMut(&str, Option<&'a ast::Expr>),
) {
    struct Declarations<F>(F);
    impl<'a, F: FnMut(&'a ast::Declaration)> Visitor<'a> for Declarations<F> {
        fn visit_declaration(&mut self, d: &'a ast::Declaration, _kind: DeclKind) {
            (self.0)(d);
        }
        fn visit_expr(&mut self, _e: &'a ast::Expr) {}
    }
    let mut v = Declarations(|d| declarators(d, &mut *f));
    for s in &def.statement.statement_list {
        v.visit_statement(s);
    }
}

fn for_each_declared(def: &ast::FunctionDefinition, f: &mut impl FnMut(&str)) {
    for_each_declaration(def, &mut |n, _| f(n));
}

fn declarators<'a>(d: &'a ast::Declaration, f: &mut impl FnMut(&str, Option<&'a ast::Expr>)) {
    let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
        return;
    };
    let simple = |i: Option<&'a ast::Initializer>| match i.map(|i| &i.content) {
        Some(ast::InitializerData::Simple(e)) => Some(&**e),
        _ => None,
    };
    if let Some(n) = &list.head.name {
        f(n.0.as_str(), simple(list.head.initializer.as_ref()));
    }
    for t in &list.tail {
        f(t.ident.ident.0.as_str(), simple(t.initializer.as_ref()));
    }
}

/// Loop conditions and the conditions of `if`s inside loops (where marches test for a hit).
pub(super) fn for_each_loop_condition<'a>(
    def: &'a ast::FunctionDefinition,
    f: &mut impl FnMut(&'a ast::Expr),
) {
    struct LoopConditions<F> {
        f: F,
        in_loop: bool,
    }
    impl<'a, F: FnMut(&'a ast::Expr)> Visitor<'a> for LoopConditions<F> {
        fn visit_statement(&mut self, s: &'a ast::Statement) {
            use ast::StatementData as S;
            match &s.content {
                S::Selection(sel) if self.in_loop => (self.f)(&sel.cond),
                S::Iteration(it) => {
                    let cond = match &it.content {
                        ast::IterationStatementData::For(_, rest, _) => {
                            match rest.condition.as_ref().map(|c| &c.content) {
                                Some(ast::ConditionData::Expr(e)) => Some(e),
                                _ => None,
                            }
                        }
                        ast::IterationStatementData::While(c, _) => match &c.content {
                            ast::ConditionData::Expr(e) => Some(e),
                            ast::ConditionData::Assignment(..) => None,
                        },
                        ast::IterationStatementData::DoWhile(_, e) => Some(&**e),
                    };
                    if let Some(e) = cond {
                        (self.f)(e);
                    }
                    let outer = std::mem::replace(&mut self.in_loop, true);
                    walk_statement(self, s);
                    self.in_loop = outer;
                    return;
                }
                _ => {}
            }
            walk_statement(self, s);
        }
        fn visit_expr(&mut self, _e: &'a ast::Expr) {}
    }
    let mut v = LoopConditions { f, in_loop: false };
    for s in &def.statement.statement_list {
        v.visit_statement(s);
    }
}

/// Calls `on_stmt` for every statement (nested ones included) and `on_decl` for the
/// declarations of `for` initialisers.
pub(super) fn walk_statements<'a>(
    list: &'a [ast::Statement],
    on_stmt: &mut impl FnMut(&'a ast::Statement),
    on_decl: &mut impl FnMut(&'a ast::Declaration),
) {
    struct Statements<'f, S, D> {
        on_stmt: &'f mut S,
        on_decl: &'f mut D,
    }
    impl<'a, S: FnMut(&'a ast::Statement), D: FnMut(&'a ast::Declaration)> Visitor<'a>
        for Statements<'_, S, D>
    {
        fn visit_statement(&mut self, s: &'a ast::Statement) {
            (self.on_stmt)(s);
            // A declaration statement was reported whole; only `for` initialisers reach
            // `visit_declaration` below.
            if !matches!(s.content, ast::StatementData::Declaration(_)) {
                walk_statement(self, s);
            }
        }
        fn visit_declaration(&mut self, d: &'a ast::Declaration, _kind: DeclKind) {
            (self.on_decl)(d);
        }
        fn visit_expr(&mut self, _e: &'a ast::Expr) {}
    }
    let mut v = Statements { on_stmt, on_decl };
    for s in list {
        v.visit_statement(s);
    }
}

/// The expressions a statement holds itself (not those of nested statements).
pub(super) fn statement_exprs<'a>(s: &'a ast::Statement, f: &mut impl FnMut(&'a ast::Expr)) {
    struct OwnExprs<'f, F> {
        f: &'f mut F,
        top: bool,
    }
    impl<'a, F: FnMut(&'a ast::Expr)> Visitor<'a> for OwnExprs<'_, F> {
        fn visit_statement(&mut self, s: &'a ast::Statement) {
            if std::mem::replace(&mut self.top, false) {
                walk_statement(self, s);
            }
        }
        fn visit_expr(&mut self, e: &'a ast::Expr) {
            (self.f)(e);
            walk_expr(self, e);
        }
    }
    OwnExprs { f, top: true }.visit_statement(s);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::analyze;
    use crate::parse::{parse, with_large_stack};
    use crate::source::{compose::compose, SourceFile};

    /// `(function, offset, first step, threshold)` of every shadow call read in `path`.
    fn read(path: &str) -> Vec<(String, Option<Threshold>, f64, Threshold)> {
        let file = SourceFile::load(std::path::Path::new(path)).expect("fixture loads");
        let common_path = path.replace(".glsl", ".common.glsl");
        let common = std::path::Path::new(&common_path)
            .exists()
            .then(|| SourceFile::load(std::path::Path::new(&common_path)).unwrap());
        with_large_stack(move || {
            let unit = parse(compose(&file, common.as_ref())).expect("parses");
            analyze(&unit)
                .shadow_calls
                .into_iter()
                .map(|c| (c.function, c.offset, c.first_step, c.threshold))
                .collect()
        })
    }

    /// Rounds the f32 constants the parser keeps to what the shader wrote.
    fn rounded(v: Vec<(String, Option<Threshold>, f64, Threshold)>) -> Vec<String> {
        let r = |x: f64| crate::analysis::normal::round_sig(x, 3);
        let t = |t: &Threshold| match &t.per {
            Some(p) => format!("{}*{p}", r(t.value)),
            None => format!("{}", r(t.value)),
        };
        v.iter()
            .map(|(f, off, first, th)| {
                let off = off.as_ref().map_or("none".to_string(), t);
                format!("{f} offset={off} first={} threshold={}", r(*first), t(th))
            })
            .collect()
    }

    #[test]
    fn real_scenes_are_read_with_their_numbers() {
        // Offsets along the normal well above the primary threshold: SN501 stays silent on
        // these because the numbers say so, not because the calls went unread.
        assert_eq!(
            rounded(read("fixtures/scenes/forward_spheres.glsl")),
            ["hardShadow offset=0.002 first=0.02 threshold=0.001"]
        );
        assert_eq!(
            rounded(read("fixtures/scenes/rounded_boxes.glsl")),
            ["shadow offset=0.01 first=0.03 threshold=0.0005"]
        );
        assert_eq!(
            rounded(read("fixtures/scenes/macro_heavy.glsl")),
            ["shadow offset=0.01 first=0.02 threshold=0.0004"]
        );
        // A constant offset against a threshold that scales with t: not comparable.
        assert_eq!(
            rounded(read("fixtures/scenes/reverse_offset_torus.glsl")),
            ["softShadow offset=0.01 first=0.02 threshold=0.0005*t"]
        );
    }

    #[test]
    fn fixtures_are_read_exactly() {
        assert_eq!(
            rounded(read("fixtures/check/sn501_no_offset.glsl")),
            ["softShadow offset=none first=0 threshold=0.001"]
        );
        assert_eq!(
            rounded(read("fixtures/check/sn501_small_offset.glsl")),
            [
                "hardShadow offset=0.0001 first=0 threshold=0.001",
                "hardShadow offset=0.0001*d first=0 threshold=0.0005*t"
            ]
        );
        // The offset along the light and the start point written component-wise are not
        // read at all; the other two are read and are clean by their numbers.
        assert_eq!(
            rounded(read("fixtures/check/sn501_clean.glsl")),
            [
                "softShadow offset=0.002 first=0 threshold=0.001",
                "softShadow offset=none first=0.02 threshold=0.001"
            ]
        );
    }
}
