//! The symbolic interpreter: runs one function body over polynomials, unrolling constant loops,
//! and records every call whose argument is one of the function's vector parameters plus an
//! offset (a candidate SDF sample).

use std::collections::HashMap;
use std::ops::Range;

use glsl_lang::ast::{self, ExprData as E};

use super::builtins;
use super::poly::{Atom, AtomId, Atoms, Poly};
use super::program::{
    constructor_shape, range_of, shadertoy_uniform_type, Function, GlobalKind, ParamMode, Program,
};
use super::value::{self, BinOp, Scalar, Ty, Value};

/// Loops in normal functions run 3 to 7 times; a bound far beyond that is some other algorithm.
const MAX_LOOP_ITERATIONS: usize = 64;
/// Expression evaluations per function before the interpreter gives up.
const FUEL: u64 = 200_000;

/// One call that evaluates a function at a parameter plus an offset.
#[derive(Debug, Clone)]
pub struct Sample {
    pub callee: String,
    /// Index of the vector parameter the position is offset from.
    pub position_param: usize,
    /// Which argument holds the position.
    pub arg_index: usize,
    /// The offset from the parameter, per component.
    pub offset: [Poly; 3],
    pub call_range: Range<usize>,
    pub arg_ranges: Vec<Range<usize>>,
    /// How the distance was read from a non-float return (`x`, `w`, `d`).
    pub accessor: Option<String>,
    /// The expression that reads the distance (`map(p+e).x`, or the call itself).
    pub read_range: Option<Range<usize>>,
    /// Innermost recorded loop the call ran in.
    pub loop_index: Option<usize>,
    /// The position is passed inside another value (`m4(vec4(p + e, 0.0))`, a struct field:
    /// `sceneR(Ray(p + e, rd))`), not as the argument itself: what else that value holds.
    pub wrapper: Option<Wrapper>,
    /// The position passed as two float coordinates (`hf(p.x - e, p.z)`, a heightfield's
    /// height of x and z): the argument with the second; `arg_index` holds the first.
    pub second_coordinate: Option<usize>,
    /// The two components of the parameter a heightfield's position is made of: of the two
    /// float arguments with [`Sample::second_coordinate`] (`[0, 2]` for `hf(p.x - e, p.z)`),
    /// or of a `vec2` argument (`h(p.xz + e.xy)`), so that a message can respell them.
    pub coordinate_axes: Option<[usize; 2]>,
}

impl Sample {
    /// Whether argument `j` of the call carries the position (or one of its coordinates);
    /// the others are the SDF's extra arguments.
    /// The range the user reads as this sample: the read of a component where there is one
    /// (`map(q).x`), else the call.
    pub fn as_read(&self) -> std::ops::Range<usize> {
        self.read_range.clone().unwrap_or(self.call_range.clone())
    }

    pub fn is_position_arg(&self, j: usize) -> bool {
        j == self.arg_index || Some(j) == self.second_coordinate
    }

    /// The text of the call's other arguments, the SDF's extra arguments (`map(p + e, id)`:
    /// `id`), in order.
    pub fn extra_args(&self, prog: &Program<'_>) -> Vec<String> {
        self.arg_ranges
            .iter()
            .enumerate()
            .filter(|(j, _)| !self.is_position_arg(*j))
            .map(|(_, r)| prog.text(r.clone()).trim().to_string())
            .collect()
    }
}

/// Two float arguments that carry a position (see [`Interp::coordinate_pair`]): the first's
/// and the second's index, the vector parameter, the offset, and the two components.
type CoordinatePair = (usize, usize, usize, [Poly; 3], [usize; 2]);

/// What surrounds a position passed inside another value. The loop rewrite rebuilds it, and
/// its proof compares this with the original's, so a rebuild that changed the rest (another
/// fourth component, another field) is refused.
#[derive(Debug, Clone)]
pub struct Wrapper {
    /// `vec4`, or the struct's name.
    pub ty: String,
    /// The struct field that holds the position (0 for a `vec4`'s first three components).
    pub slot: usize,
    /// Everything else, in order: the `vec4`'s fourth component, or the struct's other fields.
    pub rest: Vec<Value>,
}

/// A loop the interpreter unrolled.
#[derive(Debug, Clone)]
pub struct LoopRecord {
    pub range: Range<usize>,
    pub var: Option<String>,
    /// The loop variable's initial value expression (`ZERO` in `int i = ZERO`).
    pub init_range: Option<Range<usize>>,
    pub iterations: usize,
}

/// Why interpretation stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Bail {
    pub reason: String,
    pub range: Range<usize>,
}

/// Everything one run of a function produced.
#[derive(Debug, Clone)]
pub struct Interpretation {
    pub atoms: Atoms,
    pub samples: Vec<Sample>,
    pub loops: Vec<LoopRecord>,
    /// The returned value, when the function returned normally.
    pub result: Option<Value>,
    pub bail: Option<Bail>,
    pub writes_globals: bool,
    /// Names of the vector parameters, by parameter index.
    pub params: Vec<String>,
    /// Variables and functions the function uses that nothing in the pass defines, with the
    /// first use of each (a `ZERO` or a `map` from a Common tab the pass was checked without).
    pub undefined: Vec<(String, Range<usize>)>,
    /// A normalized vector had its components reordered (`normalize(n).zyx`): the result may
    /// be a normal written in another frame on purpose.
    pub permuted: bool,
    /// Opaque components that stand for a step which keeps a vector's direction: the
    /// fallback of a guard (`dot(n, n) < 1e-7 ? vec3(0, 1, 0) : normalize(n)`), a sign
    /// (`(inside ? -1. : 1.) * n`), a clamp to constants, a user's normalizer
    /// (`safeNormalize(n)`). See [`Interpretation::estimate`].
    pub directions: HashMap<AtomId, Direction>,
    /// What the first guard returned (`if (which == 0) return ...;`), for a function whose
    /// every path returns from a guard, so that it never reaches a last `return`.
    pub guard_return: Option<Value>,
    /// Sampled vectors whose components a swizzle reordered before any normalize
    /// (`cross(along, across).xzy`): the order, and the components before it.
    pub reframings: Vec<(Vec<usize>, Vec<Poly>)>,
}

/// One component of a vector-valued step that keeps the direction of its input.
#[derive(Debug, Clone, PartialEq)]
pub struct Direction {
    /// The vector the step was applied to.
    pub of: Value,
    /// Which component of the step's result this atom is.
    pub comp: usize,
    /// The step normalizes its input (a user's `safeNormalize`).
    pub normalizes: bool,
}

impl Interpretation {
    /// The value the function returns, seen through the steps that keep a vector's direction
    /// ([`Interpretation::directions`]): a normal guarded against a zero gradient, flipped for
    /// the inside, or normalized by a helper of the user's is judged on the estimate inside.
    /// A function whose every path returns from a guard is judged on the first guard's value.
    pub fn estimate(&self) -> Option<Value> {
        let mut v = self.result.clone().or_else(|| self.guard_return.clone())?;
        // Each step peels one wrapper; wrappers nest only a few deep in real code.
        for _ in 0..4 {
            let Some((inner, normalizes)) = self.peel(&v) else {
                break;
            };
            v = match (inner, normalizes) {
                (
                    Value::Num {
                        scalar,
                        comps,
                        normalized,
                    },
                    true,
                ) => Value::Num {
                    scalar,
                    comps,
                    normalized: normalized.max(1),
                },
                (inner, _) => inner,
            };
        }
        Some(v)
    }

    /// `v` as it was before a swizzle reordered the whole sampled estimate into another frame
    /// (`normalize(cross(along, across).xzy)`, a heightfield made z-up), when one did.
    pub fn before_reframing(&self, v: &Value) -> Option<Value> {
        let Value::Num {
            scalar,
            comps,
            normalized,
        } = v
        else {
            return None;
        };
        let (_, base) = self
            .reframings
            .iter()
            .find(|(ix, base)| comps.len() == 3 && (0..3).all(|i| comps[i] == base[ix[i]]))?;
        Some(Value::Num {
            scalar: *scalar,
            comps: base.clone(),
            normalized: *normalized,
        })
    }

    fn peel(&self, v: &Value) -> Option<(Value, bool)> {
        let Value::Num { comps, .. } = v else {
            return None;
        };
        if comps.len() != 3 {
            return None;
        }
        let mut found: Option<&Direction> = None;
        for (c, poly) in comps.iter().enumerate() {
            let atom = poly.single_atom()?;
            let d = self.directions.get(&atom)?;
            if d.comp != c || found.is_some_and(|f| f.of != d.of || f.normalizes != d.normalizes) {
                return None;
            }
            found = Some(d);
        }
        found.map(|d| (d.of.clone(), d.normalizes))
    }
}

enum Flow {
    Next,
    Break,
    Continue,
    Return(Option<Value>),
}

struct Interp<'p, 'a> {
    prog: &'p Program<'a>,
    atoms: Atoms,
    scopes: Vec<HashMap<String, Value>>,
    globals_written: HashMap<String, Value>,
    const_cache: HashMap<String, Value>,
    samples: Vec<Sample>,
    loops: Vec<LoopRecord>,
    loop_stack: Vec<usize>,
    fuel: u64,
    writes_globals: bool,
    vec3_params: Vec<usize>,
    evaluating_globals: Vec<String>,
    undefined: Vec<(String, Range<usize>)>,
    directions: HashMap<AtomId, Direction>,
    guard_return: Option<Value>,
    /// Opaque scalars that are the length of a vector (`float l = length(n)`), so that
    /// `n / l` normalizes `n`.
    lengths: HashMap<AtomId, Value>,
    reframings: Vec<(Vec<usize>, Vec<Poly>)>,
    /// How many atoms existed when the first sample away from the position was taken: atoms
    /// before it depend on centre samples only.
    centre_atoms: Option<usize>,
    permuted: bool,
    /// For a function without a `vec3` parameter that takes a struct (`M(Ray r, float t)`):
    /// the index a point computed in its body from its parameters (`vec3 p = r.o + t*r.d`)
    /// takes as the position, and that local's name once it is declared. Samples are offset
    /// from it as from a parameter.
    local_position: Option<(usize, Option<String>)>,
}

/// Interprets `f`'s body with its parameters as atoms.
pub fn interpret(prog: &Program<'_>, f: &Function<'_>) -> Interpretation {
    interpret_with(prog, f, &HashMap::new())
}

fn new_interp<'p, 'a>(prog: &'p Program<'a>) -> Interp<'p, 'a> {
    Interp {
        prog,
        atoms: Atoms::default(),
        scopes: vec![HashMap::new()],
        globals_written: HashMap::new(),
        const_cache: HashMap::new(),
        samples: Vec::new(),
        loops: Vec::new(),
        loop_stack: Vec::new(),
        fuel: FUEL,
        writes_globals: false,
        vec3_params: Vec::new(),
        evaluating_globals: Vec::new(),
        undefined: Vec::new(),
        centre_atoms: None,
        permuted: false,
        directions: HashMap::new(),
        guard_return: None,
        lengths: HashMap::new(),
        reframings: Vec::new(),
        local_position: None,
    }
}

/// The value of `e` when it folds to constants outside any function (a call site's literal
/// argument such as `vec2(0.001, 0)`, or an expression of `const` globals).
pub fn constant(prog: &Program<'_>, e: &ast::Expr) -> Option<Value> {
    let mut it = new_interp(prog);
    let v = it.expr(e).ok()?;
    match &v {
        Value::Num { comps, .. } if comps.iter().all(|c| c.as_const().is_some()) => Some(v),
        _ => None,
    }
}

/// [`interpret`] with some parameters (by index) bound to values: the constant every call
/// site passes for an epsilon vector.
pub fn interpret_with(
    prog: &Program<'_>,
    f: &Function<'_>,
    bound: &HashMap<usize, Value>,
) -> Interpretation {
    let mut it = new_interp(prog);
    let mut params = Vec::new();
    for (i, p) in f.params.iter().enumerate() {
        params.push(p.name.clone());
        let v = match (p.mode, &p.ty) {
            _ if bound.contains_key(&i) => bound[&i].clone(),
            (ParamMode::Out, ty) => Value::zero(ty),
            (_, ty) if ty.is_vec3() => it.position(i),
            (_, ty) => it.symbol_value(&p.name, ty, false),
        };
        it.scopes[0].insert(p.name.clone(), v);
    }
    // A point built in the body from struct parameters stands for the position where no
    // parameter can (recall: `vec3 p = r.o + t*r.d` inside `M(Ray r, float t)`).
    if it.vec3_params.is_empty() && f.params.iter().any(|p| matches!(p.ty, Ty::Struct(_))) {
        it.local_position = Some((f.params.len(), None));
    }
    let mut result = None;
    let mut bail = None;
    if let Some(def) = f.def {
        match it.compound(&def.statement) {
            Ok(Flow::Return(v)) => result = v,
            Ok(_) => {}
            Err(b) => bail = Some(b),
        }
    }
    if let Some((_, Some(name))) = &it.local_position {
        params.push(name.clone());
    }
    Interpretation {
        atoms: it.atoms,
        samples: it.samples,
        loops: it.loops,
        result,
        bail,
        writes_globals: it.writes_globals,
        params,
        undefined: it.undefined,
        permuted: it.permuted,
        directions: it.directions,
        guard_return: it.guard_return,
        reframings: it.reframings,
    }
}

fn bail<T>(reason: impl Into<String>, range: Range<usize>) -> Result<T, Bail> {
    Err(Bail {
        reason: reason.into(),
        range,
    })
}

impl Interp<'_, '_> {
    /// A value made of fresh atoms: a parameter (`t`, `v.x`) or a global (`iTime`).
    fn symbol_value(&mut self, name: &str, ty: &Ty, global: bool) -> Value {
        let make = |n: String| {
            if global {
                Atom::Global(n)
            } else {
                Atom::Param(n)
            }
        };
        match ty.components() {
            Some((scalar, 1)) => Value::num(
                scalar,
                vec![Poly::atom(self.atoms.intern(make(name.to_string())))],
            ),
            Some((scalar, n)) => {
                let comps = (0..n)
                    .map(|c| {
                        Poly::atom(
                            self.atoms
                                .intern(make(format!("{name}.{}", ["x", "y", "z", "w"][c]))),
                        )
                    })
                    .collect();
                Value::num(scalar, comps)
            }
            None => Value::Opaque(ty.clone()),
        }
    }

    /// An opaque value standing for `e`, remembering whether it depends on the position or on
    /// samples.
    fn opaque(&mut self, e: &ast::Expr, ty: Ty, deps: &[&Value]) -> Value {
        let (mut uses_position, mut uses_samples) = (false, false);
        for d in deps {
            self.dependencies(d, &mut uses_position, &mut uses_samples);
        }
        let text: String = self
            .prog
            .text(range_of(e))
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        let text: String = if text.len() > 60 {
            format!(
                "{}…",
                &text[..text.char_indices().nth(57).map_or(text.len(), |c| c.0)]
            )
        } else {
            text
        };
        match ty.components() {
            Some((scalar, n)) => {
                let comps = (0..n)
                    .map(|c| {
                        let t = if n == 1 {
                            text.clone()
                        } else {
                            format!("{text}.{}", ["x", "y", "z", "w"][c])
                        };
                        Poly::atom(self.atoms.intern(Atom::Opaque {
                            text: t,
                            uses_position,
                            uses_samples,
                        }))
                    })
                    .collect();
                Value::num(scalar, comps)
            }
            None => Value::Opaque(ty),
        }
    }

    /// `va op vb` (the operands already evaluated, the normalizations of `E::Binary` aside):
    /// the value where `value::binary` can compute it, else an opaque standing for `e`.
    fn combine(&mut self, e: &ast::Expr, op: BinOp, va: &Value, vb: &Value) -> Value {
        if let Some(v) = value::binary(op, va, vb) {
            return v;
        }
        let ty = match op {
            BinOp::Lt
            | BinOp::Gt
            | BinOp::Le
            | BinOp::Ge
            | BinOp::Eq
            | BinOp::Ne
            | BinOp::And
            | BinOp::Or
            | BinOp::Xor => Ty::Scalar(Scalar::Bool),
            _ => binary_type(&va.ty(), &vb.ty()),
        };
        let v = self.opaque(e, ty, &[va, vb]);
        // A factor that depends on no sample (`(inside ? -1. : 1.) * n`) scales the estimate
        // and keeps its direction (or flips it, which SN004 judges from the callers).
        if op == BinOp::Mul {
            for (s, x) in [(va, vb), (vb, va)] {
                let scalar = matches!(s, Value::Num { comps, .. } if comps.len() == 1);
                if scalar && !self.uses_samples(s) && self.is_sampled_vector(x) {
                    self.record_direction(&v, x, false);
                }
            }
        }
        v
    }

    /// Whether `v` depends on samples.
    fn uses_samples(&self, v: &Value) -> bool {
        let (mut pos, mut samples) = (false, false);
        self.dependencies(v, &mut pos, &mut samples);
        samples
    }

    /// Whether `v` is a vector of constants (a guard's fallback, `vec3(0, 1, 0)`).
    fn is_constant_vector(v: &Value) -> bool {
        matches!(v, Value::Num { comps, .. } if comps.len() == 3 && comps.iter().all(|c| c.as_const().is_some()))
    }

    /// `v` is a vec3 sample estimate (3 components that use samples).
    fn is_sampled_vector(&self, v: &Value) -> bool {
        matches!(v, Value::Num { comps, .. } if comps.len() == 3) && self.uses_samples(v)
    }

    /// Records that the opaque vector `step` keeps the direction of `of`.
    fn record_direction(&mut self, step: &Value, of: &Value, normalizes: bool) {
        let Value::Num { comps, .. } = step else {
            return;
        };
        if comps.len() != 3 {
            return;
        }
        for (comp, poly) in comps.iter().enumerate() {
            if let Some(atom) = poly.single_atom() {
                self.directions.insert(
                    atom,
                    Direction {
                        of: of.clone(),
                        comp,
                        normalizes,
                    },
                );
            }
        }
    }

    /// Of two values a runtime choice picks between, the sampled vector when the other is a
    /// constant fallback (a guard against a zero gradient).
    fn guarded<'v>(&self, a: &'v Value, b: &'v Value) -> Option<&'v Value> {
        match (Self::is_constant_vector(a), Self::is_constant_vector(b)) {
            (true, false) if self.is_sampled_vector(b) => Some(b),
            (false, true) if self.is_sampled_vector(a) => Some(a),
            _ => None,
        }
    }

    fn note_undefined(&mut self, name: &str, e: &ast::Expr) {
        if !self.undefined.iter().any(|(n, _)| n == name) {
            self.undefined.push((name.to_string(), range_of(e)));
        }
    }

    fn dependencies(&self, v: &Value, pos: &mut bool, samples: &mut bool) {
        match v {
            Value::Num { comps, .. } => {
                for p in comps {
                    for a in p.atoms() {
                        *pos |= self.atoms.uses_position(a);
                        *samples |= self.atoms.uses_samples(a);
                    }
                }
            }
            Value::Sdf { .. } => *samples = true,
            Value::Array(items) | Value::Struct { fields: items, .. } => {
                for i in items {
                    self.dependencies(i, pos, samples);
                }
            }
            Value::Opaque(_) => {}
        }
    }

    fn tick(&mut self, range: &Range<usize>) -> Result<(), Bail> {
        if self.fuel == 0 {
            return bail("function too large to follow", range.clone());
        }
        self.fuel -= 1;
        Ok(())
    }

    // ---- statements ----

    fn compound(&mut self, c: &ast::CompoundStatement) -> Result<Flow, Bail> {
        self.scopes.push(HashMap::new());
        let mut flow = Flow::Next;
        for s in &c.statement_list {
            flow = self.statement(s)?;
            if !matches!(flow, Flow::Next) {
                break;
            }
        }
        self.scopes.pop();
        Ok(flow)
    }

    fn statement(&mut self, s: &ast::Statement) -> Result<Flow, Bail> {
        use ast::StatementData as S;
        match &s.content {
            S::Declaration(d) => {
                self.declaration(d)?;
                Ok(Flow::Next)
            }
            S::Expression(e) => {
                if let Some(e) = &e.0 {
                    self.expr(e)?;
                }
                Ok(Flow::Next)
            }
            S::Compound(c) => self.compound(c),
            S::Selection(sel) => self.selection(sel),
            S::Iteration(it) => self.iteration(it, range_of(s)),
            S::Jump(j) => match &j.content {
                ast::JumpStatementData::Return(e) => {
                    let v = match e {
                        Some(e) => Some(self.expr(e)?),
                        None => None,
                    };
                    Ok(Flow::Return(v))
                }
                ast::JumpStatementData::Break => Ok(Flow::Break),
                ast::JumpStatementData::Continue => Ok(Flow::Continue),
                ast::JumpStatementData::Discard => bail("`discard` in the function", range_of(s)),
            },
            S::Switch(_) | S::CaseLabel(_) => bail("`switch` is not followed", range_of(s)),
        }
    }

    fn declaration(&mut self, d: &ast::Declaration) -> Result<(), Bail> {
        let ast::DeclarationData::InitDeclaratorList(list) = &d.content else {
            return Ok(());
        };
        let base = self.prog.local_ty(&list.head.ty.ty);
        if let Some(name) = &list.head.name {
            let ty = match &list.head.array_specifier {
                Some(_) => Ty::Array(Box::new(base.clone()), None),
                None => base.clone(),
            };
            self.declare(name.0.as_str(), &ty, list.head.initializer.as_ref())?;
        }
        for t in &list.tail {
            let ty = match &t.ident.array_spec {
                Some(_) => Ty::Array(Box::new(base.clone()), None),
                None => base.clone(),
            };
            self.declare(t.ident.ident.0.as_str(), &ty, t.initializer.as_ref())?;
        }
        Ok(())
    }

    fn declare(
        &mut self,
        name: &str,
        ty: &Ty,
        init: Option<&ast::Initializer>,
    ) -> Result<(), Bail> {
        let v = match init.map(|i| &i.content) {
            Some(ast::InitializerData::Simple(e)) => {
                let v = self.expr(e)?;
                coerce(v, ty)
            }
            Some(ast::InitializerData::List(_)) => Value::Opaque(ty.clone()),
            None => Value::zero(ty),
        };
        let v = self.local_position(name, ty, v);
        self.scopes
            .last_mut()
            .expect("scope")
            .insert(name.to_string(), v);
        Ok(())
    }

    /// `v`, or, for the first `vec3` local of a function that may take its position from one
    /// (see `local_position`), the position itself when `v` is computed from the parameters
    /// before any sample: not a constant, and no sample in it.
    fn local_position(&mut self, name: &str, ty: &Ty, v: Value) -> Value {
        let Some((index, None)) = self.local_position else {
            return v;
        };
        let computed = match &v {
            Value::Num { comps, .. } if comps.len() == 3 && ty.is_vec3() => {
                comps.iter().any(|c| c.as_const().is_none())
                    && !comps
                        .iter()
                        .any(|c| c.any_atom(|a| self.atoms.uses_samples(a)))
            }
            _ => false,
        };
        if !computed || !self.samples.is_empty() {
            return v;
        }
        self.local_position = Some((index, Some(name.to_string())));
        self.position(index)
    }

    /// The symbolic position numbered `index` (a `vec3` parameter, or the local that stands
    /// for one): three position atoms, recorded as a position the samples may be taken at.
    fn position(&mut self, index: usize) -> Value {
        self.vec3_params.push(index);
        let comps = (0..3)
            .map(|c| {
                Poly::atom(self.atoms.intern(Atom::Position {
                    param: index,
                    comp: c as u8,
                }))
            })
            .collect();
        Value::num(Scalar::Float, comps)
    }

    fn selection(&mut self, sel: &ast::SelectionStatement) -> Result<Flow, Bail> {
        let cond = self.expr(&sel.cond)?;
        let (then, otherwise) = match &sel.rest.content {
            ast::SelectionRestStatementData::Statement(a) => (a.as_ref(), None),
            ast::SelectionRestStatementData::Else(a, b) => (a.as_ref(), Some(b.as_ref())),
        };
        if let Some(c) = cond.as_const_bool() {
            return match (c, otherwise) {
                (true, _) => self.statement(then),
                (false, Some(b)) => self.statement(b),
                (false, None) => Ok(Flow::Next),
            };
        }
        // A runtime condition: run both branches and forget what they disagree on.
        let saved = (self.scopes.clone(), self.globals_written.clone());
        let flow_a = self.statement(then)?;
        let after_a = (
            std::mem::replace(&mut self.scopes, saved.0.clone()),
            std::mem::replace(&mut self.globals_written, saved.1),
        );
        let flow_b = match otherwise {
            Some(b) => self.statement(b)?,
            None => Flow::Next,
        };
        match (&flow_a, &flow_b) {
            (Flow::Next, Flow::Next) => {}
            // A guard (`if (p.y < 0.001) return vec3(0, 1, 0);`): the estimator is what the
            // function computes when the guard does not fire, so follow the other branch. So
            // is a `break` on a runtime condition in a loop (`if (n.x > 1e4) break;`, which
            // keeps the compiler from unrolling a normal loop and never fires).
            (Flow::Return(v), Flow::Next) => {
                if self.guard_return.is_none() {
                    self.guard_return = v.clone();
                }
                return Ok(Flow::Next);
            }
            (Flow::Break, Flow::Next) if !self.loop_stack.is_empty() => return Ok(Flow::Next),
            (Flow::Next, Flow::Return(_)) => {
                self.scopes = after_a.0;
                self.globals_written = after_a.1;
                return Ok(Flow::Next);
            }
            _ => {
                return bail(
                    "control flow depends on a runtime value",
                    range_of(&sel.cond),
                )
            }
        }
        let mut kept = Vec::new();
        for (scope_a, scope_b) in after_a.0.iter().zip(self.scopes.iter_mut()) {
            for (name, vb) in scope_b.iter_mut() {
                if scope_a.get(name) != Some(vb) {
                    let ty = vb.ty();
                    let old = std::mem::replace(vb, merge_unknown(&mut self.atoms, name, ty));
                    if let Some(va) = scope_a.get(name) {
                        kept.push((vb.clone(), va.clone(), old));
                    }
                }
            }
        }
        // `if (dot(n, n) < 1e-7) n = vec3(0, 1, 0); else n = normalize(n);`: the merged
        // value keeps the direction of the estimate the fallback stands in for.
        for (merged, va, vb) in kept {
            if let Some(k) = self.guarded(&va, &vb).cloned() {
                self.record_direction(&merged, &k, false);
            }
        }
        for (name, va) in after_a.1 {
            let differs = self.globals_written.get(&name) != Some(&va);
            if differs {
                let ty = va.ty();
                self.globals_written
                    .insert(name.clone(), merge_unknown(&mut self.atoms, &name, ty));
            }
        }
        Ok(Flow::Next)
    }

    fn iteration(
        &mut self,
        it: &ast::IterationStatement,
        range: Range<usize>,
    ) -> Result<Flow, Bail> {
        self.scopes.push(HashMap::new());
        let (cond, post, body, var, init_range) = match &it.content {
            ast::IterationStatementData::For(init, rest, body) => {
                let (mut var, mut init_range) = (None, None);
                match &init.content {
                    ast::ForInitStatementData::Declaration(d) => {
                        if let ast::DeclarationData::InitDeclaratorList(list) = &d.content {
                            var = list.head.name.as_ref().map(|n| n.0.to_string());
                            if let Some(ast::InitializerData::Simple(e)) =
                                list.head.initializer.as_ref().map(|i| &i.content)
                            {
                                init_range = Some(range_of(e));
                            }
                        }
                        self.declaration(d)?;
                    }
                    ast::ForInitStatementData::Expression(Some(e)) => {
                        if let E::Assignment(lhs, _, rhs) = &e.content {
                            var = super::program::base_variable(lhs).map(str::to_string);
                            init_range = Some(range_of(rhs));
                        }
                        self.expr(e)?;
                    }
                    ast::ForInitStatementData::Expression(None) => {}
                }
                let cond = match rest.condition.as_ref().map(|c| &c.content) {
                    Some(ast::ConditionData::Expr(e)) => Some(e),
                    Some(ast::ConditionData::Assignment(..)) => {
                        self.scopes.pop();
                        return bail("declaration in a `for` condition", range);
                    }
                    None => None,
                };
                (
                    cond,
                    rest.post_expr.as_deref(),
                    body.as_ref(),
                    var,
                    init_range,
                )
            }
            ast::IterationStatementData::While(c, body) => {
                let ast::ConditionData::Expr(e) = &c.content else {
                    self.scopes.pop();
                    return bail("declaration in a `while` condition", range);
                };
                (Some(e), None, body.as_ref(), None, None)
            }
            ast::IterationStatementData::DoWhile(body, e) => {
                (Some(e.as_ref()), None, body.as_ref(), None, None)
            }
        };
        let do_while = matches!(it.content, ast::IterationStatementData::DoWhile(..));
        let index = self.loops.len();
        self.loops.push(LoopRecord {
            range: range.clone(),
            var,
            init_range,
            iterations: 0,
        });
        self.loop_stack.push(index);
        let mut flow = Flow::Next;
        let mut n = 0;
        loop {
            if !(do_while && n == 0) {
                if let Some(c) = cond {
                    let v = self.expr(c)?;
                    match v.as_const_bool() {
                        Some(true) => {}
                        Some(false) => break,
                        None => {
                            self.loop_stack.pop();
                            self.scopes.pop();
                            return bail("loop condition depends on a runtime value", range_of(c));
                        }
                    }
                }
            }
            n += 1;
            if n > MAX_LOOP_ITERATIONS {
                self.loop_stack.pop();
                self.scopes.pop();
                return bail(
                    format!("loop runs more than {MAX_LOOP_ITERATIONS} times"),
                    range,
                );
            }
            match self.statement(body)? {
                Flow::Break => break,
                Flow::Return(v) => {
                    flow = Flow::Return(v);
                    break;
                }
                Flow::Next | Flow::Continue => {}
            }
            if let Some(p) = post {
                self.expr(p)?;
            }
        }
        self.loops[index].iterations = n;
        self.loop_stack.pop();
        self.scopes.pop();
        Ok(flow)
    }

    // ---- expressions ----

    fn expr(&mut self, e: &ast::Expr) -> Result<Value, Bail> {
        let range = range_of(e);
        self.tick(&range)?;
        Ok(match &e.content {
            E::Variable(id) => self.variable(id.0.as_str(), e)?,
            E::IntConst(i) => Value::int(*i as i64),
            E::UIntConst(u) => Value::num(Scalar::Uint, vec![Poly::constant(*u as f64)]),
            E::BoolConst(b) => Value::boolean(*b),
            E::FloatConst(f) => Value::float(*f as f64),
            E::DoubleConst(f) => Value::float(*f),
            E::Unary(op, x) => {
                use ast::UnaryOpData as U;
                match &op.content {
                    U::Add => self.expr(x)?,
                    U::Minus => {
                        let v = self.expr(x)?;
                        match value::negate(&v) {
                            Some(r) => r,
                            None => self.opaque(e, v.ty(), &[&v]),
                        }
                    }
                    U::Not => {
                        let v = self.expr(x)?;
                        match v.as_const_bool() {
                            Some(b) => Value::boolean(!b),
                            None => self.opaque(e, Ty::Scalar(Scalar::Bool), &[&v]),
                        }
                    }
                    U::Complement => {
                        let v = self.expr(x)?;
                        match v.as_const_scalar() {
                            Some(c) => Value::int(!(c as i64)),
                            None => self.opaque(e, v.ty(), &[&v]),
                        }
                    }
                    U::Inc | U::Dec => self.step(e, x, matches!(op.content, U::Inc))?.1,
                }
            }
            E::PostInc(x) | E::PostDec(x) => self.step(e, x, matches!(e.content, E::PostInc(_)))?.0,
            E::Binary(op, a, b) => {
                let (va, vb) = (self.expr(a)?, self.expr(b)?);
                let op = bin_op(&op.content);
                if let Some(v) = self.normalization(op, &va, b)? {
                    return Ok(v);
                }
                self.combine(e, op, &va, &vb)
            }
            E::Ternary(c, a, b) => {
                let vc = self.expr(c)?;
                match vc.as_const_bool() {
                    Some(true) => self.expr(a)?,
                    Some(false) => self.expr(b)?,
                    None => {
                        let (va, vb) = (self.expr(a)?, self.expr(b)?);
                        if va == vb {
                            va
                        } else {
                            let v = self.opaque(e, va.ty(), &[&vc, &va, &vb]);
                            if let Some(kept) = self.guarded(&va, &vb).cloned() {
                                self.record_direction(&v, &kept, false);
                            }
                            v
                        }
                    }
                }
            }
            E::Assignment(lhs, op, rhs) => {
                let v = self.expr(rhs)?;
                let new = match compound_op(&op.content) {
                    None => v,
                    Some(bop) => {
                        let old = self.expr(lhs)?;
                        match self.normalization(bop, &old, rhs)? {
                            Some(n) => n,
                            None => match value::binary(bop, &old, &v) {
                                Some(r) => coerce(r, &old.ty()),
                                None => self.opaque(e, old.ty(), &[&old, &v]),
                            },
                        }
                    }
                };
                self.assign(lhs, new.clone())?;
                new
            }
            E::Bracket(base, idx) => {
                let (vb, vi) = (self.expr(base)?, self.expr(idx)?);
                let i = vi.as_const_scalar().map(|c| c as i64);
                match (&vb, i) {
                    (Value::Array(items), Some(i)) if i >= 0 && (i as usize) < items.len() => {
                        items[i as usize].clone()
                    }
                    // `map(p + e)[0]` reads the distance as `.x` does.
                    (
                        Value::Sdf {
                            ty: Ty::Vector(_, n),
                            ..
                        },
                        Some(i),
                    ) if i >= 0 && (i as u8) < *n => {
                        let letter = ["x", "y", "z", "w"][i as usize];
                        self.dot(e, vb.clone(), letter)?
                    }
                    (
                        Value::Num {
                            scalar,
                            comps,
                            normalized: 0,
                        },
                        Some(i),
                    ) if i >= 0 && (i as usize) < comps.len() => {
                        Value::num(*scalar, vec![comps[i as usize].clone()])
                    }
                    _ => {
                        let ty = match vb.ty() {
                            Ty::Array(elem, _) => *elem,
                            Ty::Vector(s, _) => Ty::Scalar(s),
                            Ty::Matrix(_, rows) => Ty::Vector(Scalar::Float, rows),
                            other => other,
                        };
                        self.opaque(e, ty, &[&vb, &vi])
                    }
                }
            }
            E::FunCall(id, args) => self.call(e, id, args)?,
            E::Dot(base, field) => {
                // `(map(p + e) - map(p - e)).x` reads the distance of each sample: the same
                // as `map(p + e).x - map(p - e).x`.
                if let E::Binary(op, a, b) = &base.content {
                    let op = bin_op(&op.content);
                    if matches!(op, BinOp::Add | BinOp::Sub) {
                        let (va, vb) = (self.expr(a)?, self.expr(b)?);
                        let f = field.0.as_str();
                        if matches!(va, Value::Sdf { .. }) && matches!(vb, Value::Sdf { .. }) {
                            let (xa, xb) = (self.dot(a, va, f)?, self.dot(b, vb, f)?);
                            return Ok(self.combine(e, op, &xa, &xb));
                        }
                        // Otherwise the sum as `E::Binary` makes it (each operand is evaluated
                        // once: a second evaluation would take its samples again).
                        let sum = self.combine(base, op, &va, &vb);
                        return self.dot(e, sum, f);
                    }
                }
                let vb = self.expr(base)?;
                self.dot(e, vb, field.0.as_str())?
            }
            E::Comma(a, b) => {
                self.expr(a)?;
                self.expr(b)?
            }
        })
    }

    /// `v / length(v)` and `v * inversesqrt(dot(v, v))` (also as `/=`, `*=`): `v` normalized,
    /// like `normalize(v)`. `None` for any other operation.
    fn normalization(
        &mut self,
        op: BinOp,
        v: &Value,
        by: &ast::Expr,
    ) -> Result<Option<Value>, Bail> {
        let Value::Num {
            comps, normalized, ..
        } = v
        else {
            return Ok(None);
        };
        if comps.len() < 2 {
            return Ok(None);
        }
        // `float len = length(n); ... n / len`: the length kept in a local.
        if let (BinOp::Div, E::Variable(_)) = (op, &by.content) {
            let d = self.expr(by)?;
            let of = match &d {
                Value::Num { comps: c, .. } if c.len() == 1 => {
                    c[0].single_atom().and_then(|a| self.lengths.get(&a))
                }
                _ => None,
            };
            return Ok(match of {
                Some(Value::Num { comps: c2, .. }) if c2 == comps => Some(Value::Num {
                    scalar: Scalar::Float,
                    comps: comps.clone(),
                    normalized: normalized.saturating_add(1),
                }),
                _ => None,
            });
        }
        let E::FunCall(id, args) = &by.content else {
            return Ok(None);
        };
        let name = id.as_ident().map(|i| i.0.as_str());
        let of = match (op, name, args.as_slice()) {
            (BinOp::Div, Some("length"), [x]) => x,
            (BinOp::Mul, Some("inversesqrt"), [d]) => match &d.content {
                E::FunCall(id, xs)
                    if id.as_ident().is_some_and(|i| i.0.as_str() == "dot")
                        && xs.len() == 2
                        && self.prog.text(range_of(&xs[0])).trim()
                            == self.prog.text(range_of(&xs[1])).trim() =>
                {
                    &xs[0]
                }
                _ => return Ok(None),
            },
            _ => return Ok(None),
        };
        // The argument is evaluated again (it was, as part of `by`): pure expressions only,
        // which a plain variable or swizzle is.
        if !matches!(of.content, E::Variable(_) | E::Dot(..)) {
            return Ok(None);
        }
        let w = self.expr(of)?;
        Ok(match w {
            Value::Num { comps: c2, .. } if c2 == *comps => Some(Value::Num {
                scalar: Scalar::Float,
                comps: comps.clone(),
                normalized: normalized.saturating_add(1),
            }),
            _ => None,
        })
    }

    fn variable(&mut self, name: &str, e: &ast::Expr) -> Result<Value, Bail> {
        for scope in self.scopes.iter().rev() {
            if let Some(v) = scope.get(name) {
                return Ok(v.clone());
            }
        }
        if let Some(v) = self.globals_written.get(name) {
            return Ok(v.clone());
        }
        if let Some(v) = self.const_cache.get(name) {
            return Ok(v.clone());
        }
        if let Some(g) = self.prog.globals.get(name) {
            let folds = match g.kind {
                GlobalKind::Const => true,
                GlobalKind::Variable => !self.prog.assigned_globals.contains(name),
                GlobalKind::Uniform => false,
            };
            if let (true, Some(init)) = (folds, g.init) {
                if !self.evaluating_globals.iter().any(|n| n == name) {
                    // Global initialisers only see other globals.
                    self.evaluating_globals.push(name.to_string());
                    let saved = std::mem::replace(&mut self.scopes, vec![HashMap::new()]);
                    let v = self.expr(init);
                    self.scopes = saved;
                    self.evaluating_globals.pop();
                    let v = coerce(v?, &g.ty);
                    self.const_cache.insert(name.to_string(), v.clone());
                    return Ok(v);
                }
            }
            let ty = g.ty.clone();
            let v = self.symbol_value(name, &ty, true);
            self.const_cache.insert(name.to_string(), v.clone());
            return Ok(v);
        }
        if let Some(ty) = shadertoy_uniform_type(name) {
            let v = match &ty {
                Ty::Array(elem, Some(n)) => {
                    let elem = (**elem).clone();
                    Value::Array(
                        (0..*n)
                            .map(|i| self.symbol_value(&format!("{name}[{i}]"), &elem, true))
                            .collect(),
                    )
                }
                _ => self.symbol_value(name, &ty, true),
            };
            return Ok(v);
        }
        // GLSL's own variables are defined by the language.
        if !name.starts_with("gl_") {
            self.note_undefined(name, e);
        }
        Ok(self.opaque(e, Ty::Other(format!("unknown `{name}`")), &[]))
    }

    fn dot(&mut self, e: &ast::Expr, base: Value, field: &str) -> Result<Value, Bail> {
        Ok(match &base {
            Value::Sdf { sample, ty } => {
                let sample = *sample;
                let field_ty = match ty {
                    Ty::Struct(s) => self
                        .prog
                        .structs
                        .get(s)
                        .and_then(|fields| fields.iter().find(|(n, _)| n == field))
                        .map(|(_, t)| t.clone()),
                    Ty::Vector(s, n) => value::swizzle_indices(field, *n as usize)
                        .map(|ix| Ty::numeric(*s, ix.len())),
                    _ => None,
                };
                let rec = &mut self.samples[sample];
                let first_read = rec.accessor.is_none();
                let same = rec.accessor.as_deref() == Some(field);
                if field_ty == Some(Ty::Scalar(Scalar::Float)) && (first_read || same) {
                    rec.accessor = Some(field.to_string());
                    rec.read_range = Some(range_of(e));
                    Value::num(
                        Scalar::Float,
                        vec![Poly::atom(self.atoms.intern(Atom::Sample(sample)))],
                    )
                } else {
                    let ty = field_ty.unwrap_or(Ty::Other("field".into()));
                    self.opaque(e, ty, &[&base])
                }
            }
            Value::Num {
                scalar,
                comps,
                normalized,
            } => match value::swizzle_indices(field, comps.len()) {
                Some(ix) => {
                    // A permutation of a normalized vector (`normalize(v).xzy`, a heightfield
                    // written in another frame) is the normalization of the permuted vector.
                    let permutation = ix.len() == comps.len() && {
                        let mut seen = ix.clone();
                        seen.sort_unstable();
                        seen.iter().enumerate().all(|(i, &j)| i == j)
                    };
                    if *normalized > 0 && !permutation {
                        self.opaque(e, Ty::numeric(*scalar, ix.len()), &[&base])
                    } else {
                        // So is reordering the whole sampled vector before normalizing it
                        // (`normalize(cross(v, h).xzy)`, a heightfield made z-up).
                        let reorders = ix.iter().enumerate().any(|(i, &j)| i != j);
                        let sampled = permutation && comps.len() == 3 && self.uses_samples(&base);
                        if reorders && (*normalized > 0 || sampled) {
                            self.permuted = true;
                        }
                        if reorders && sampled && *normalized == 0 {
                            self.reframings.push((ix.clone(), comps.clone()));
                        }
                        Value::Num {
                            scalar: *scalar,
                            comps: ix.iter().map(|&i| comps[i].clone()).collect(),
                            normalized: *normalized,
                        }
                    }
                }
                None => self.opaque(e, Ty::Other(format!(".{field}")), &[&base]),
            },
            Value::Struct { name, fields } => {
                let at = self
                    .prog
                    .structs
                    .get(name)
                    .and_then(|fs| fs.iter().position(|(n, _)| n == field));
                match at.and_then(|i| fields.get(i)) {
                    Some(v) => v.clone(),
                    None => self.opaque(e, Ty::Other(field.to_string()), &[&base]),
                }
            }
            Value::Opaque(Ty::Struct(s)) => {
                let ty = self
                    .prog
                    .structs
                    .get(s)
                    .and_then(|fields| fields.iter().find(|(n, _)| n == field))
                    .map(|(_, t)| t.clone())
                    .unwrap_or(Ty::Other(field.to_string()));
                self.opaque(e, ty, &[])
            }
            _ => self.opaque(e, Ty::Other(field.to_string()), &[&base]),
        })
    }

    fn call(
        &mut self,
        e: &ast::Expr,
        id: &ast::FunIdentifier,
        args: &[ast::Expr],
    ) -> Result<Value, Bail> {
        let mut vals = Vec::with_capacity(args.len());
        for a in args {
            vals.push(self.expr(a)?);
        }
        let name = match &id.content {
            ast::FunIdentifierData::TypeSpecifier(spec) => {
                if spec.array_specifier.is_some() {
                    return Ok(Value::Array(vals));
                }
                if let Some((scalar, n)) = constructor_shape(&spec.ty.content) {
                    return Ok(match value::construct(scalar, n, &vals) {
                        Some(v) => v,
                        None => {
                            let refs: Vec<&Value> = vals.iter().collect();
                            self.opaque(e, Ty::numeric(scalar, n), &refs)
                        }
                    });
                }
                let ty = self.prog.local_ty(spec);
                if let Ty::Matrix(cols, rows) = ty {
                    if let Some(m) = matrix_of(cols as usize, rows as usize, &vals) {
                        return Ok(m);
                    }
                }
                if let Ty::Struct(name) = &ty {
                    return Ok(self.construct_struct(name, vals));
                }
                return Ok(Value::Opaque(ty));
            }
            ast::FunIdentifierData::Expr(x) => match &x.content {
                E::Variable(v) => v.0.to_string(),
                // `arr.length()` and other method-style calls.
                _ => return Ok(self.opaque(e, Ty::Scalar(Scalar::Int), &[])),
            },
        };
        if self.prog.structs.contains_key(&name) {
            return Ok(self.construct_struct(&name, vals));
        }
        if self.prog.is_user_function(&name) {
            return self.user_call(e, &name, args, vals);
        }
        if let Some(v) = builtins::call(&name, &vals, &self.atoms) {
            return Ok(v);
        }
        if !builtins::is_glsl_function(&name) {
            self.note_undefined(&name, e);
        }
        let tys: Vec<Ty> = vals.iter().map(Value::ty).collect();
        let ty = builtins::result_type(&name, &tys);
        let refs: Vec<&Value> = vals.iter().collect();
        let v = self.opaque(e, ty, &refs);
        if let (Some(atom), "length", [of]) = (single_atom(&v), name.as_str(), vals.as_slice()) {
            self.lengths.insert(atom, of.clone());
        }
        // `clamp(normalize(n), -1.0, 1.0)` guards the range and keeps the direction.
        if name == "clamp" && vals[1..].iter().all(|b| b.as_const_scalar().is_some()) {
            if let Some(of) = self.only_sampled_vector(&vals[..1]) {
                self.record_direction(&v, &of, false);
            }
        }
        Ok(v)
    }

    /// A struct constructor with one argument per field: the struct, field by field.
    fn construct_struct(&self, name: &str, vals: Vec<Value>) -> Value {
        match self.prog.structs.get(name) {
            Some(fields) if fields.len() == vals.len() && !fields.is_empty() => Value::Struct {
                name: name.to_string(),
                fields: fields
                    .iter()
                    .zip(vals)
                    .map(|((_, ty), v)| coerce(v, ty))
                    .collect(),
            },
            _ => Value::Opaque(Ty::Struct(name.to_string())),
        }
    }

    fn user_call(
        &mut self,
        e: &ast::Expr,
        name: &str,
        args: &[ast::Expr],
        vals: Vec<Value>,
    ) -> Result<Value, Bail> {
        let f = self.prog.function(name, args.len());
        let ret = f
            .map(|f| f.ret.clone())
            .unwrap_or(Ty::Other(name.to_string()));
        // Out arguments become unknown after the call.
        if let Some(f) = f {
            for (p, a) in f.params.iter().zip(args) {
                if p.mode != ParamMode::In {
                    let v = self.opaque(a, p.ty.clone(), &[]);
                    self.assign(a, v)?;
                }
            }
        }
        let sample = vals
            .iter()
            .enumerate()
            .find_map(|(j, v)| {
                self.position_offset(v)
                    .map(|(param, off)| (j, param, off, None, None))
                    .or_else(|| {
                        self.wrapped_position(v)
                            .map(|(param, off, w)| (j, param, off, Some(w), None))
                    })
            })
            .or_else(|| {
                self.coordinate_pair(&vals)
                    .map(|(j, k, param, off, axes)| (j, param, off, None, Some((k, axes))))
            });
        if let Some((arg_index, position_param, offset, wrapper, coordinates)) = sample {
            let (second_coordinate, coordinate_axes) = match coordinates {
                Some((k, axes)) => (Some(k), Some(axes)),
                // A `vec2` of two of the parameter's components (`h(p.xz + e.xy)`): which two.
                None => (
                    None,
                    match &vals[arg_index] {
                        Value::Num { comps, .. } if comps.len() == 2 && wrapper.is_none() => {
                            self.planar_offset(comps).map(|(_, _, axes)| axes)
                        }
                        _ => None,
                    },
                ),
            };
            let index = self.samples.len();
            if self.centre_atoms.is_none() && !offset.iter().all(Poly::is_zero) {
                self.centre_atoms = Some(self.atoms.len());
            }
            self.samples.push(Sample {
                callee: name.to_string(),
                position_param,
                arg_index,
                offset,
                call_range: range_of(e),
                arg_ranges: args.iter().map(range_of).collect(),
                accessor: None,
                read_range: None,
                loop_index: self.loop_stack.last().copied(),
                wrapper,
                second_coordinate,
                coordinate_axes,
            });
            return Ok(match &ret {
                Ty::Scalar(Scalar::Float) => {
                    self.samples[index].read_range = Some(range_of(e));
                    Value::num(
                        Scalar::Float,
                        vec![Poly::atom(self.atoms.intern(Atom::Sample(index)))],
                    )
                }
                Ty::Vector(..) | Ty::Struct(_) => Value::Sdf {
                    sample: index,
                    ty: ret,
                },
                other => Value::Opaque(other.clone()),
            });
        }
        let refs: Vec<&Value> = vals.iter().collect();
        let v = self.opaque(e, ret, &refs);
        // A helper of the user's that normalizes its one sampled argument
        // (`safeNormalize(n)`, `nr(n)`) keeps its direction and normalizes it.
        if let (Some(f), Some(of)) = (f, self.only_sampled_vector(&vals)) {
            if f.ret.is_vec3() && normalizes_text(self.prog.text(f.range.clone())) {
                self.record_direction(&v, &of, true);
            }
        }
        Ok(v)
    }

    /// The one argument that is a sampled vector, when no other argument uses samples.
    fn only_sampled_vector(&self, vals: &[Value]) -> Option<Value> {
        let mut sampled = vals.iter().filter(|v| self.uses_samples(v));
        match (sampled.next(), sampled.next()) {
            (Some(v), None) if self.is_sampled_vector(v) => Some(v.clone()),
            _ => None,
        }
    }

    /// When `v` is a vector parameter plus an offset that depends on neither the position nor
    /// a sample, which parameter and the offset.
    fn position_offset(&self, v: &Value) -> Option<(usize, [Poly; 3])> {
        let Value::Num {
            scalar: Scalar::Float,
            comps,
            normalized: 0,
        } = v
        else {
            return None;
        };
        if comps.len() == 2 {
            return self
                .planar_offset(comps)
                .map(|(param, off, _)| (param, off));
        }
        if comps.len() != 3 {
            return None;
        }
        // A step computed from the centre sample (`vec2(epsOf(d), 0)` after `d = map(p)`) is
        // still a step: a value made before the first sample away from the point can depend
        // on centre samples only.
        let from_centre = |a: AtomId| (a.0 as usize) < self.centre_atoms.unwrap_or(usize::MAX);
        'params: for &param in &self.vec3_params {
            let mut off: [Poly; 3] = Default::default();
            for (c, comp) in comps.iter().enumerate() {
                let pos = Poly::atom(self.atoms_lookup(param, c)?);
                let d = comp.sub(&pos)?;
                if d.any_atom(|a| {
                    self.atoms.uses_position(a) || (self.atoms.uses_samples(a) && !from_centre(a))
                }) {
                    continue 'params;
                }
                off[c] = d;
            }
            return Some((param, off));
        }
        None
    }

    /// A position passed inside another value: the first three components of a `vec4`
    /// (`vec4(p + e, 0.0)`, the fourth free of the position), or one field of a struct built
    /// by its constructor (`Ray(p + e, rd)`, the other fields free of it).
    fn wrapped_position(&self, v: &Value) -> Option<(usize, [Poly; 3], Wrapper)> {
        let free = |v: &Value| {
            let (mut pos, mut samples) = (false, false);
            self.dependencies(v, &mut pos, &mut samples);
            !pos && !samples
        };
        match v {
            Value::Num {
                scalar: Scalar::Float,
                comps,
                normalized: 0,
            } if comps.len() == 4 => {
                let w = Value::num(Scalar::Float, vec![comps[3].clone()]);
                if !free(&w) {
                    return None;
                }
                let (param, off) =
                    self.position_offset(&Value::num(Scalar::Float, comps[..3].to_vec()))?;
                let wrapper = Wrapper {
                    ty: "vec4".into(),
                    slot: 0,
                    rest: vec![w],
                };
                Some((param, off, wrapper))
            }
            Value::Struct { name, fields } => {
                let mut found = None;
                let mut rest = Vec::new();
                for (i, f) in fields.iter().enumerate() {
                    match self.position_offset(f) {
                        Some((param, off)) if found.is_none() => found = Some((param, off, i)),
                        _ if free(f) => rest.push(f.clone()),
                        // A direction beside the position (`Ray(p + e, rd)` with `rd` a
                        // parameter) is fine when it is not offset itself.
                        _ if matches!(f, Value::Num { comps, .. } if comps.len() == 3) => {
                            rest.push(f.clone())
                        }
                        _ => return None,
                    }
                }
                let (param, off, slot) = found?;
                let wrapper = Wrapper {
                    ty: name.clone(),
                    slot,
                    rest,
                };
                Some((param, off, wrapper))
            }
            _ => None,
        }
    }

    /// Two float arguments that are two components of a vector parameter plus an offset
    /// (`hf(p.x - e, p.z)`): the first's and the second's index, and the offset as
    /// [`Self::planar_offset`] gives it for the `vec2` of the two, with the two components.
    fn coordinate_pair(&self, vals: &[Value]) -> Option<CoordinatePair> {
        let float = |v: &Value| match v {
            Value::Num {
                scalar: Scalar::Float,
                comps,
                normalized: 0,
            } if comps.len() == 1 => Some(comps[0].clone()),
            _ => None,
        };
        let floats: Vec<(usize, Poly)> = vals
            .iter()
            .enumerate()
            .filter_map(|(j, v)| float(v).map(|c| (j, c)))
            .collect();
        for (a, (j, cj)) in floats.iter().enumerate() {
            for (k, ck) in &floats[a + 1..] {
                if let Some((param, off, axes)) = self.planar_offset(&[cj.clone(), ck.clone()]) {
                    return Some((*j, *k, param, off, axes));
                }
            }
        }
        None
    }

    /// A `vec2` argument made of two components of a vector parameter plus an offset
    /// (`h(p.xz + vec2(e, 0))`, a heightfield's height): the offset in the parameter's space,
    /// zero along the component left out.
    fn planar_offset(&self, comps: &[Poly]) -> Option<(usize, [Poly; 3], [usize; 2])> {
        for &param in &self.vec3_params {
            for i in 0..3 {
                for j in (0..3).filter(|&j| j != i) {
                    let (Some(pi), Some(pj)) =
                        (self.atoms_lookup(param, i), self.atoms_lookup(param, j))
                    else {
                        continue;
                    };
                    let (Some(di), Some(dj)) =
                        (comps[0].sub(&Poly::atom(pi)), comps[1].sub(&Poly::atom(pj)))
                    else {
                        continue;
                    };
                    let free = |d: &Poly| {
                        !d.any_atom(|a| self.atoms.uses_position(a) || self.atoms.uses_samples(a))
                    };
                    if free(&di) && free(&dj) {
                        let mut off: [Poly; 3] = Default::default();
                        off[i] = di;
                        off[j] = dj;
                        return Some((param, off, [i, j]));
                    }
                }
            }
        }
        None
    }

    fn atoms_lookup(&self, param: usize, comp: usize) -> Option<AtomId> {
        self.atoms.find(&Atom::Position {
            param,
            comp: comp as u8,
        })
    }

    /// `++x` or `--x` (`up`: `++`) in `e`, stored back into `x`: its value before and after.
    fn step(&mut self, e: &ast::Expr, x: &ast::Expr, up: bool) -> Result<(Value, Value), Bail> {
        let old = self.expr(x)?;
        let op = if up { BinOp::Add } else { BinOp::Sub };
        let new = match value::binary(op, &old, &Value::int(1)) {
            Some(v) => v.convert(scalar_of(&old)),
            None => self.opaque(e, old.ty(), &[&old]),
        };
        self.assign(x, new.clone())?;
        Ok((old, new))
    }

    fn assign(&mut self, lhs: &ast::Expr, v: Value) -> Result<(), Bail> {
        let mut path = Vec::new();
        let mut cur = lhs;
        loop {
            match &cur.content {
                E::Variable(id) => {
                    let name = id.0.to_string();
                    return self.assign_path(&name, &path, v);
                }
                E::Dot(base, field) => {
                    path.push(PathStep::Field(field.0.to_string()));
                    cur = base;
                }
                E::Bracket(base, idx) => {
                    let i = self.expr(idx)?.as_const_scalar().map(|c| c as i64);
                    path.push(PathStep::Index(i));
                    cur = base;
                }
                _ => return Ok(()),
            }
        }
    }

    fn assign_path(&mut self, name: &str, path: &[PathStep], v: Value) -> Result<(), Bail> {
        let slot = self.scopes.iter_mut().rev().find_map(|s| s.get_mut(name));
        let slot = match slot {
            Some(s) => s,
            None => {
                self.writes_globals = true;
                if !self.globals_written.contains_key(name) {
                    let current = match self.prog.globals.get(name) {
                        Some(g) => {
                            let ty = g.ty.clone();
                            self.symbol_value(name, &ty, true)
                        }
                        None => Value::Opaque(Ty::Other(name.to_string())),
                    };
                    self.globals_written.insert(name.to_string(), current);
                }
                self.globals_written.get_mut(name).expect("inserted")
            }
        };
        let mut steps: Vec<&PathStep> = path.iter().rev().collect();
        if !write_path(slot, &mut steps, v) {
            let ty = slot.ty();
            *slot = Value::Opaque(ty);
        }
        Ok(())
    }
}

enum PathStep {
    Field(String),
    Index(Option<i64>),
}

/// Writes `v` at `steps` inside `slot`; `false` when the path is not modelled.
fn write_path(slot: &mut Value, steps: &mut Vec<&PathStep>, v: Value) -> bool {
    let Some(step) = steps.first() else {
        let ty = slot.ty();
        *slot = coerce(v, &ty);
        return true;
    };
    let step = *step;
    steps.remove(0);
    match (slot, step) {
        (Value::Array(items), PathStep::Index(Some(i)))
            if *i >= 0 && (*i as usize) < items.len() =>
        {
            write_path(&mut items[*i as usize], steps, v)
        }
        (
            Value::Num {
                comps,
                normalized,
                scalar,
            },
            PathStep::Index(Some(i)),
        ) if steps.is_empty() && (*i as usize) < comps.len() => {
            let Value::Num { comps: src, .. } = v.convert(*scalar) else {
                return false;
            };
            if src.len() != 1 {
                return false;
            }
            comps[*i as usize] = src[0].clone();
            *normalized = 0;
            true
        }
        (
            Value::Num {
                comps,
                normalized,
                scalar,
            },
            PathStep::Field(f),
        ) if steps.is_empty() => {
            let Some(ix) = value::swizzle_indices(f, comps.len()) else {
                return false;
            };
            let Value::Num {
                comps: src,
                normalized: 0,
                ..
            } = v.convert(*scalar)
            else {
                return false;
            };
            for (k, &i) in ix.iter().enumerate() {
                let s = if src.len() == 1 {
                    &src[0]
                } else if k < src.len() {
                    &src[k]
                } else {
                    return false;
                };
                comps[i] = s.clone();
            }
            *normalized = 0;
            true
        }
        _ => false,
    }
}

/// The atom a scalar value is, when it is exactly one.
fn single_atom(v: &Value) -> Option<AtomId> {
    match v {
        Value::Num { comps, .. } if comps.len() == 1 => comps[0].single_atom(),
        _ => None,
    }
}

/// Whether a function's text normalizes a vector: it names `normalize`, `length` or
/// `inversesqrt` as a word.
fn normalizes_text(text: &str) -> bool {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .any(|w| matches!(w, "normalize" | "length" | "inversesqrt"))
}

fn merge_unknown(atoms: &mut Atoms, name: &str, ty: Ty) -> Value {
    match ty.components() {
        Some((scalar, n)) => Value::num(
            scalar,
            (0..n)
                .map(|c| {
                    Poly::atom(atoms.intern(Atom::Opaque {
                        text: format!("{name}#{c}"),
                        uses_position: true,
                        uses_samples: true,
                    }))
                })
                .collect(),
        ),
        None => Value::Opaque(ty),
    }
}

fn coerce(v: Value, ty: &Ty) -> Value {
    match (ty.components(), &v) {
        (Some((scalar, n)), Value::Num { comps, .. }) if comps.len() == n => v.convert(scalar),
        _ => v,
    }
}

fn scalar_of(v: &Value) -> Scalar {
    match v {
        Value::Num { scalar, .. } => *scalar,
        _ => Scalar::Float,
    }
}

fn binary_type(a: &Ty, b: &Ty) -> Ty {
    match (a.components(), b.components()) {
        (Some((sa, na)), Some((sb, nb))) => {
            let s = if sa == Scalar::Float || sb == Scalar::Float {
                Scalar::Float
            } else {
                sa
            };
            Ty::numeric(s, na.max(nb))
        }
        _ => match (a, b) {
            (Ty::Matrix(..), t @ Ty::Vector(..)) | (t @ Ty::Vector(..), Ty::Matrix(..)) => {
                t.clone()
            }
            (m @ Ty::Matrix(..), _) => m.clone(),
            _ => a.clone(),
        },
    }
}

fn bin_op(op: &ast::BinaryOpData) -> BinOp {
    use ast::BinaryOpData as B;
    match op {
        B::Or => BinOp::Or,
        B::Xor => BinOp::Xor,
        B::And => BinOp::And,
        B::BitOr => BinOp::BitOr,
        B::BitXor => BinOp::BitXor,
        B::BitAnd => BinOp::BitAnd,
        B::Equal => BinOp::Eq,
        B::NonEqual => BinOp::Ne,
        B::Lt => BinOp::Lt,
        B::Gt => BinOp::Gt,
        B::Lte => BinOp::Le,
        B::Gte => BinOp::Ge,
        B::LShift => BinOp::Shl,
        B::RShift => BinOp::Shr,
        B::Add => BinOp::Add,
        B::Sub => BinOp::Sub,
        B::Mult => BinOp::Mul,
        B::Div => BinOp::Div,
        B::Mod => BinOp::Mod,
    }
}

/// The arithmetic of a compound assignment (`+=` is `Add`); `None` for plain `=`.
fn compound_op(op: &ast::AssignmentOpData) -> Option<BinOp> {
    use ast::AssignmentOpData as A;
    Some(match op {
        A::Equal => return None,
        A::Mult => BinOp::Mul,
        A::Div => BinOp::Div,
        A::Mod => BinOp::Mod,
        A::Add => BinOp::Add,
        A::Sub => BinOp::Sub,
        A::LShift => BinOp::Shl,
        A::RShift => BinOp::Shr,
        A::And => BinOp::BitAnd,
        A::Xor => BinOp::BitXor,
        A::Or => BinOp::BitOr,
    })
}

/// A matrix constructor of numbers as its columns: `mat3(0.01)` (a diagonal), `mat3(p, p, p)`,
/// nine scalars. `None` for the forms the interpreter does not follow (a matrix from a
/// matrix, an argument it cannot see into).
fn matrix_of(cols: usize, rows: usize, vals: &[Value]) -> Option<Value> {
    let mut flat = Vec::new();
    for v in vals {
        match v {
            Value::Num {
                comps,
                normalized: 0,
                ..
            } => flat.extend(comps.iter().cloned()),
            _ => return None,
        }
    }
    let column = |c: usize| -> Vec<Poly> {
        (0..rows)
            .map(|r| {
                if vals.len() == 1 && flat.len() == 1 {
                    if r == c {
                        flat[0].clone()
                    } else {
                        Poly::zero()
                    }
                } else {
                    flat[c * rows + r].clone()
                }
            })
            .collect()
    };
    if !(vals.len() == 1 && flat.len() == 1) && flat.len() != cols * rows {
        return None;
    }
    Some(Value::Array(
        (0..cols)
            .map(|c| Value::num(Scalar::Float, column(c)))
            .collect(),
    ))
}
