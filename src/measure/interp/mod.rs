//! A tree-walking interpreter for naga IR that computes in f64.
//!
//! Why: the reference normal must be more accurate than every f32 candidate, and at f32 a
//! finite difference is limited by the rounding noise of the SDF itself (~1e-7 at unit scale:
//! over a 4th-order difference's best step of ~0.04 that is ~1e-4 degrees, barely below an f32
//! central difference's best of ~3e-4). Running the scene's own `map()` in f64 (with its f32
//! constants) removes that floor: the same difference is then good to ~1e-10 degrees. naga has already
//! resolved every overload, conversion and swizzle, so interpreting its IR is far simpler
//! and more faithful than interpreting GLSL.
//!
//! It evaluates the subset an SDF uses: arithmetic, built-ins, loops, calls with `inout`
//! parameters, private globals and the uniform block. Textures and derivatives are refused
//! (`Unsupported`); the caller then falls back to an f32 reference on the GPU.

mod math;
mod ops;
pub mod value;

use naga::{Expression as E, Handle, Statement as S};
use std::fmt;
use value::{zero_of, Pointer, Root, Scalar, Value, Vector};

/// Loop iterations allowed in one call, so a non-terminating loop cannot hang the CPU side.
const MAX_ITERATIONS: u64 = 1_000_000;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterpErrorKind {
    /// The code uses something the interpreter does not evaluate (textures, derivatives).
    Unsupported,
    /// Too many loop iterations.
    Limit,
    /// Malformed IR or a bug here.
    Internal,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InterpError {
    pub kind: InterpErrorKind,
    pub message: String,
}

impl InterpError {
    pub fn unsupported(what: impl fmt::Display) -> InterpError {
        InterpError {
            kind: InterpErrorKind::Unsupported,
            message: format!("the f64 interpreter does not evaluate {what}"),
        }
    }

    pub fn internal(what: impl fmt::Display) -> InterpError {
        InterpError {
            kind: InterpErrorKind::Internal,
            message: format!("f64 interpreter: {what}"),
        }
    }
}

impl fmt::Display for InterpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for InterpError {}

/// A module ready to run: constants evaluated, globals at their initial values.
#[derive(Debug)]
pub struct Interpreter<'m> {
    module: &'m naga::Module,
    constants: Vec<Value>,
    globals: Vec<Value>,
}

enum Flow {
    Normal,
    Break,
    Continue,
    Return(Option<Value>),
}

struct Frame {
    exprs: Vec<Option<Value>>,
    args: Vec<Value>,
    depth: usize,
}

struct Ctx {
    globals: Vec<Value>,
    locals: Vec<Vec<Value>>,
    iterations: u64,
    /// Emptied buffers of returned calls, for the next call's expression cache and locals: an
    /// SDF calls its primitives hundreds of times per evaluation, and allocating both per
    /// call was a tenth of the interpreter's time.
    spare_exprs: Vec<Vec<Option<Value>>>,
    /// Also the arguments' buffers.
    spare_locals: Vec<Vec<Value>>,
}

impl<'m> Interpreter<'m> {
    /// `uniform(name)` gives the value of a member of a uniform block (`iTime`, ...); members
    /// it does not know are zero.
    pub fn new(
        module: &'m naga::Module,
        uniform: &dyn Fn(&str) -> Option<Value>,
    ) -> Result<Interpreter<'m>, InterpError> {
        let mut constants: Vec<Value> = Vec::with_capacity(module.constants.len());
        let mut cache: Vec<Option<Value>> = vec![None; module.global_expressions.len()];
        for (_, c) in module.constants.iter() {
            let v = const_eval(module, &constants, &mut cache, c.init)?;
            constants.push(v);
        }
        let mut globals = Vec::with_capacity(module.global_variables.len());
        for (_, g) in module.global_variables.iter() {
            let v = match (g.space, g.init) {
                (_, Some(init)) => const_eval(module, &constants, &mut cache, init)?,
                (naga::AddressSpace::Uniform, None) => {
                    let mut v = zero_of(module, g.ty)?;
                    if let naga::TypeInner::Struct { members, .. } = &module.types[g.ty].inner {
                        for (i, m) in members.iter().enumerate() {
                            if let Some(val) = m.name.as_deref().and_then(uniform) {
                                v.set_path(&[i as u32], val)?;
                            }
                        }
                    }
                    v
                }
                _ => zero_of(module, g.ty)?,
            };
            globals.push(v);
        }
        Ok(Interpreter {
            module,
            constants,
            globals,
        })
    }

    pub fn function(&self, name: &str) -> Option<Handle<naga::Function>> {
        self.module
            .functions
            .iter()
            .find(|(_, f)| f.name.as_deref() == Some(name))
            .map(|(h, _)| h)
    }

    /// Calls a function with fresh globals, as one shader invocation would.
    pub fn call(
        &self,
        function: Handle<naga::Function>,
        args: Vec<Value>,
    ) -> Result<Option<Value>, InterpError> {
        let mut ctx = Ctx {
            globals: self.globals.clone(),
            locals: Vec::new(),
            iterations: 0,
            spare_exprs: Vec::new(),
            spare_locals: Vec::new(),
        };
        self.call_function(&mut ctx, function, args)
    }

    fn call_function(
        &self,
        ctx: &mut Ctx,
        fh: Handle<naga::Function>,
        args: Vec<Value>,
    ) -> Result<Option<Value>, InterpError> {
        let f = &self.module.functions[fh];
        let depth = ctx.locals.len();
        if depth > 64 {
            return Err(InterpError::internal("call depth over 64 (recursion?)"));
        }
        let mut exprs = ctx.spare_exprs.pop().unwrap_or_default();
        exprs.resize(f.expressions.len(), None);
        let mut frame = Frame { exprs, args, depth };
        ctx.locals.push(ctx.spare_locals.pop().unwrap_or_default());
        for (_, lv) in f.local_variables.iter() {
            let v = match lv.init {
                Some(init) => self.eval(ctx, &mut frame, f, init)?,
                None => zero_of(self.module, lv.ty)?,
            };
            ctx.locals[depth].push(v);
        }
        let flow = self.exec_block(ctx, &mut frame, f, &f.body);
        if let Some(mut locals) = ctx.locals.pop() {
            locals.clear();
            ctx.spare_locals.push(locals);
        }
        frame.exprs.clear();
        ctx.spare_exprs.push(frame.exprs);
        frame.args.clear();
        ctx.spare_locals.push(frame.args);
        match flow? {
            Flow::Return(v) => Ok(v),
            _ => Ok(None),
        }
    }

    fn exec_block(
        &self,
        ctx: &mut Ctx,
        frame: &mut Frame,
        f: &naga::Function,
        block: &naga::Block,
    ) -> Result<Flow, InterpError> {
        for stmt in block.iter() {
            let flow = self.exec(ctx, frame, f, stmt)?;
            if !matches!(flow, Flow::Normal) {
                return Ok(flow);
            }
        }
        Ok(Flow::Normal)
    }

    fn exec(
        &self,
        ctx: &mut Ctx,
        frame: &mut Frame,
        f: &naga::Function,
        stmt: &S,
    ) -> Result<Flow, InterpError> {
        match stmt {
            S::Emit(range) => {
                for h in range.clone() {
                    let v = self.eval_uncached(ctx, frame, f, h)?;
                    frame.exprs[h.index()] = Some(v);
                }
            }
            S::Block(b) => return self.exec_block(ctx, frame, f, b),
            S::If {
                condition,
                accept,
                reject,
            } => {
                let c = self.eval(ctx, frame, f, *condition)?.as_bool()?;
                return self.exec_block(ctx, frame, f, if c { accept } else { reject });
            }
            S::Switch { selector, cases } => {
                let sel = self.eval(ctx, frame, f, *selector)?.scalar()?;
                let start = cases
                    .iter()
                    .position(|c| match (c.value, sel) {
                        (naga::SwitchValue::I32(v), Scalar::I(s)) => v == s,
                        (naga::SwitchValue::U32(v), Scalar::U(s)) => v == s,
                        _ => false,
                    })
                    .or_else(|| {
                        cases
                            .iter()
                            .position(|c| c.value == naga::SwitchValue::Default)
                    });
                if let Some(start) = start {
                    for case in &cases[start..] {
                        match self.exec_block(ctx, frame, f, &case.body)? {
                            Flow::Normal if case.fall_through => continue,
                            Flow::Normal | Flow::Break => break,
                            other => return Ok(other),
                        }
                    }
                }
            }
            S::Loop {
                body,
                continuing,
                break_if,
            } => loop {
                ctx.iterations += 1;
                if ctx.iterations > MAX_ITERATIONS {
                    return Err(InterpError {
                        kind: InterpErrorKind::Limit,
                        message: format!(
                            "f64 interpreter: more than {MAX_ITERATIONS} loop iterations in one call"
                        ),
                    });
                }
                match self.exec_block(ctx, frame, f, body)? {
                    Flow::Break => break,
                    r @ Flow::Return(_) => return Ok(r),
                    Flow::Continue | Flow::Normal => {}
                }
                match self.exec_block(ctx, frame, f, continuing)? {
                    Flow::Break => break,
                    r @ Flow::Return(_) => return Ok(r),
                    Flow::Continue | Flow::Normal => {}
                }
                if let Some(b) = break_if {
                    if self.eval(ctx, frame, f, *b)?.as_bool()? {
                        break;
                    }
                }
            },
            S::Break => return Ok(Flow::Break),
            S::Continue => return Ok(Flow::Continue),
            S::Return { value } => {
                let v = match value {
                    Some(h) => Some(self.eval(ctx, frame, f, *h)?),
                    None => None,
                };
                return Ok(Flow::Return(v));
            }
            S::Kill => return Err(InterpError::unsupported("`discard`")),
            S::ControlBarrier(_) | S::MemoryBarrier(_) => {}
            S::Store { pointer, value } => {
                let p = self.eval(ctx, frame, f, *pointer)?;
                let v = self.eval(ctx, frame, f, *value)?;
                let Value::Pointer(p) = p else {
                    return Err(InterpError::internal("store through a non-pointer"));
                };
                let root = match p.root {
                    Root::Local { frame, var } => &mut ctx.locals[frame][var],
                    Root::Global(g) => &mut ctx.globals[g],
                };
                root.set_path(&p.path, v)?;
            }
            S::Call {
                function,
                arguments,
                result,
            } => {
                let mut args = ctx.spare_locals.pop().unwrap_or_default();
                for a in arguments {
                    args.push(self.eval(ctx, frame, f, *a)?);
                }
                let r = self.call_function(ctx, *function, args)?;
                if let (Some(h), Some(v)) = (result, r) {
                    frame.exprs[h.index()] = Some(v);
                }
            }
            other => {
                return Err(InterpError::unsupported(format!(
                    "the statement {}",
                    statement_name(other)
                )))
            }
        }
        Ok(Flow::Normal)
    }

    fn eval(
        &self,
        ctx: &mut Ctx,
        frame: &mut Frame,
        f: &naga::Function,
        h: Handle<E>,
    ) -> Result<Value, InterpError> {
        if let Some(v) = &frame.exprs[h.index()] {
            return Ok(v.clone());
        }
        let v = self.eval_uncached(ctx, frame, f, h)?;
        // Only expressions that never change may be kept before their Emit: constants,
        // arguments and variable addresses.
        if !matches!(f.expressions[h], E::Load { .. } | E::CallResult(_)) {
            frame.exprs[h.index()] = Some(v.clone());
        }
        Ok(v)
    }

    fn eval_uncached(
        &self,
        ctx: &mut Ctx,
        frame: &mut Frame,
        f: &naga::Function,
        h: Handle<E>,
    ) -> Result<Value, InterpError> {
        let expr = &f.expressions[h];
        match expr {
            E::FunctionArgument(i) => frame
                .args
                .get(*i as usize)
                .cloned()
                .ok_or_else(|| InterpError::internal("missing argument")),
            E::GlobalVariable(g) => Ok(Value::Pointer(Pointer {
                root: Root::Global(g.index()),
                path: Vec::new(),
            })),
            E::LocalVariable(l) => Ok(Value::Pointer(Pointer {
                root: Root::Local {
                    frame: frame.depth,
                    var: l.index(),
                },
                path: Vec::new(),
            })),
            E::Load { pointer } => match self.eval(ctx, frame, f, *pointer)? {
                Value::Pointer(p) => {
                    let root = match p.root {
                        Root::Local { frame, var } => &ctx.locals[frame][var],
                        Root::Global(g) => &ctx.globals[g],
                    };
                    root.at_path(&p.path)
                }
                // Handles (textures) are loaded as themselves.
                other => Ok(other),
            },
            E::CallResult(_) => Err(InterpError::internal("call result read before the call")),
            E::Constant(c) => Ok(self.constants[c.index()].clone()),
            E::Access { base, index } => {
                let i = self.eval(ctx, frame, f, *index)?.scalar()?;
                let i = match i {
                    Scalar::I(i) => i.max(0) as u32,
                    Scalar::U(u) => u,
                    other => return Err(InterpError::internal(format!("index {other:?}"))),
                };
                let b = self.eval(ctx, frame, f, *base)?;
                access(b, i)
            }
            E::AccessIndex { base, index } => {
                let b = self.eval(ctx, frame, f, *base)?;
                access(b, *index)
            }
            other => {
                let mut operand = |o: Handle<E>| self.eval(ctx, frame, f, o);
                pure(self.module, other, &mut operand)
            }
        }
    }
}

fn access(base: Value, i: u32) -> Result<Value, InterpError> {
    match base {
        Value::Pointer(mut p) => {
            p.path.push(i);
            Ok(Value::Pointer(p))
        }
        v => v.index(i as usize),
    }
}

/// Expressions whose value depends only on their operands.
fn pure(
    module: &naga::Module,
    expr: &E,
    operand: &mut dyn FnMut(Handle<E>) -> Result<Value, InterpError>,
) -> Result<Value, InterpError> {
    use naga::TypeInner as T;
    match expr {
        E::Literal(l) => Ok(match *l {
            naga::Literal::F64(x) | naga::Literal::AbstractFloat(x) => Value::f(x),
            naga::Literal::F32(x) => Value::f(x as f64),
            naga::Literal::U32(u) => Value::Scalar(Scalar::U(u)),
            naga::Literal::I32(i) => Value::Scalar(Scalar::I(i)),
            naga::Literal::AbstractInt(i) => Value::Scalar(Scalar::I(i as i32)),
            naga::Literal::Bool(b) => Value::Scalar(Scalar::B(b)),
            other => return Err(InterpError::unsupported(format!("the literal {other:?}"))),
        }),
        E::ZeroValue(ty) => zero_of(module, *ty),
        E::Compose { ty, components } => match &module.types[*ty].inner {
            // Vectors are built on the stack: `vec3(...)` is among the commonest expressions
            // of an SDF, and two allocations per constructor were a visible share of its time.
            T::Vector { .. } => {
                let mut items = [Scalar::F(0.0); 4];
                let mut n = 0;
                for c in components {
                    match operand(*c)? {
                        Value::Scalar(s) => {
                            if n < 4 {
                                items[n] = s;
                            }
                            n += 1;
                        }
                        Value::Vector(v) => {
                            for s in v.items() {
                                if n < 4 {
                                    items[n] = *s;
                                }
                                n += 1;
                            }
                        }
                        other => {
                            return Err(InterpError::internal(format!(
                                "vector built from {other:?}"
                            )))
                        }
                    }
                }
                Ok(Value::Vector(Vector::new(&items[..n.min(4)])))
            }
            _ => {
                let mut parts = Vec::with_capacity(components.len());
                for c in components {
                    parts.push(operand(*c)?);
                }
                Ok(Value::Composite(parts))
            }
        },
        E::Splat { size, value } => {
            let s = operand(*value)?.scalar()?;
            Ok(Value::Vector(Vector::new(&[s; 4][..*size as usize])))
        }
        E::Swizzle {
            size,
            vector,
            pattern,
        } => {
            let Value::Vector(v) = operand(*vector)? else {
                return Err(InterpError::internal("swizzle of a non-vector"));
            };
            let mut items = [Scalar::F(0.0); 4];
            for (item, c) in items.iter_mut().zip(&pattern[..*size as usize]) {
                *item = v.c[*c as usize];
            }
            Ok(Value::Vector(Vector::new(&items[..*size as usize])))
        }
        E::Access { base, index } => {
            let i = operand(*index)?.as_f64()? as usize;
            operand(*base)?.index(i)
        }
        E::AccessIndex { base, index } => operand(*base)?.index(*index as usize),
        E::Unary { op, expr } => ops::unary(*op, &operand(*expr)?),
        E::Binary { op, left, right } => {
            let (a, b) = (operand(*left)?, operand(*right)?);
            ops::binary(*op, &a, &b)
        }
        E::Select {
            condition,
            accept,
            reject,
        } => {
            let c = operand(*condition)?;
            let (a, r) = (operand(*accept)?, operand(*reject)?);
            ops::select(&c, &a, &r)
        }
        E::Relational { fun, argument } => ops::relational(*fun, &operand(*argument)?),
        E::Math {
            fun,
            arg,
            arg1,
            arg2,
            arg3,
        } => {
            // On the stack, as vectors are: one allocation per `length` or `max` was too many.
            let a0 = operand(*arg)?;
            match (arg1, arg2, arg3) {
                (None, _, _) => math::call(*fun, &[a0]),
                (Some(b), None, _) => math::call(*fun, &[a0, operand(*b)?]),
                (Some(b), Some(c), None) => {
                    let b = operand(*b)?;
                    math::call(*fun, &[a0, b, operand(*c)?])
                }
                (Some(b), Some(c), Some(d)) => {
                    let (b, c) = (operand(*b)?, operand(*c)?);
                    math::call(*fun, &[a0, b, c, operand(*d)?])
                }
            }
        }
        E::As {
            expr,
            kind,
            convert,
        } => ops::cast(&operand(*expr)?, *kind, convert.is_some()),
        E::ImageSample { .. } | E::ImageLoad { .. } | E::ImageQuery { .. } => Err(
            InterpError::unsupported("texture reads (the SDF samples a channel)"),
        ),
        E::Derivative { .. } => Err(InterpError::unsupported(
            "screen-space derivatives (dFdx, dFdy, fwidth)",
        )),
        E::Override(_) => Err(InterpError::unsupported("pipeline overrides")),
        other => Err(InterpError::unsupported(format!(
            "the expression {}",
            expression_name(other)
        ))),
    }
}

/// Evaluates a global (constant) expression.
fn const_eval(
    module: &naga::Module,
    constants: &[Value],
    cache: &mut Vec<Option<Value>>,
    h: Handle<E>,
) -> Result<Value, InterpError> {
    if let Some(v) = &cache[h.index()] {
        return Ok(v.clone());
    }
    let v = match &module.global_expressions[h] {
        E::Constant(c) => constants
            .get(c.index())
            .cloned()
            .ok_or_else(|| InterpError::internal("constant used before its definition"))?,
        other => {
            let mut operand = |o: Handle<E>| const_eval(module, constants, cache, o);
            pure(module, other, &mut operand)?
        }
    };
    cache[h.index()] = Some(v.clone());
    Ok(v)
}

fn expression_name(e: &E) -> String {
    let s = format!("{e:?}");
    s.split([' ', '(', '{']).next().unwrap_or("?").to_string()
}

fn statement_name(s: &S) -> String {
    let t = format!("{s:?}");
    t.split([' ', '(', '{']).next().unwrap_or("?").to_string()
}

#[cfg(test)]
mod tests;
