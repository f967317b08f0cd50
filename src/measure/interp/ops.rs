//! Operators, conversions and selection, component-wise with scalar broadcasting.

use super::value::{Scalar, Value, Vector};
use super::InterpError;
use naga::{BinaryOperator as B, ScalarKind, UnaryOperator as U};

/// Applies `f` to every scalar of a scalar or vector.
pub fn map1(
    v: &Value,
    f: impl Fn(Scalar) -> Result<Scalar, InterpError>,
) -> Result<Value, InterpError> {
    map1_dyn(v, &f)
}

fn map1_dyn(
    v: &Value,
    f: &dyn Fn(Scalar) -> Result<Scalar, InterpError>,
) -> Result<Value, InterpError> {
    match v {
        Value::Scalar(s) => Ok(Value::Scalar(f(*s)?)),
        Value::Vector(x) => {
            let mut out = *x;
            for c in &mut out.c[..x.len as usize] {
                *c = f(*c)?;
            }
            Ok(Value::Vector(out))
        }
        Value::Composite(items) => Ok(Value::Composite(
            items
                .iter()
                .map(|i| map1_dyn(i, f))
                .collect::<Result<_, _>>()?,
        )),
        other => Err(InterpError::internal(format!("no arithmetic on {other:?}"))),
    }
}

/// Applies `f` pairwise; a scalar on either side is broadcast.
pub fn map2(
    a: &Value,
    b: &Value,
    f: impl Fn(Scalar, Scalar) -> Result<Scalar, InterpError>,
) -> Result<Value, InterpError> {
    map2_dyn(a, b, &f)
}

fn map2_dyn(
    a: &Value,
    b: &Value,
    f: &dyn Fn(Scalar, Scalar) -> Result<Scalar, InterpError>,
) -> Result<Value, InterpError> {
    match (a, b) {
        (Value::Scalar(x), Value::Scalar(y)) => Ok(Value::Scalar(f(*x, *y)?)),
        (Value::Vector(x), Value::Vector(y)) => {
            let mut out = *x;
            for i in 0..x.len as usize {
                out.c[i] = f(x.c[i], y.c[i])?;
            }
            Ok(Value::Vector(out))
        }
        (Value::Vector(x), Value::Scalar(y)) => {
            let mut out = *x;
            for i in 0..x.len as usize {
                out.c[i] = f(x.c[i], *y)?;
            }
            Ok(Value::Vector(out))
        }
        (Value::Scalar(x), Value::Vector(y)) => {
            let mut out = *y;
            for i in 0..y.len as usize {
                out.c[i] = f(*x, y.c[i])?;
            }
            Ok(Value::Vector(out))
        }
        (Value::Composite(x), Value::Composite(y)) if x.len() == y.len() => Ok(Value::Composite(
            x.iter()
                .zip(y)
                .map(|(p, q)| map2_dyn(p, q, f))
                .collect::<Result<_, _>>()?,
        )),
        (Value::Composite(x), s @ Value::Scalar(_)) => Ok(Value::Composite(
            x.iter()
                .map(|p| map2_dyn(p, s, f))
                .collect::<Result<_, _>>()?,
        )),
        (s @ Value::Scalar(_), Value::Composite(y)) => Ok(Value::Composite(
            y.iter()
                .map(|q| map2_dyn(s, q, f))
                .collect::<Result<_, _>>()?,
        )),
        _ => Err(InterpError::internal(format!(
            "mismatched operands {a:?} and {b:?}"
        ))),
    }
}

/// Three operands, any of them broadcast.
pub fn map3(
    a: &Value,
    b: &Value,
    c: &Value,
    f: impl Fn(Scalar, Scalar, Scalar) -> Result<Scalar, InterpError>,
) -> Result<Value, InterpError> {
    let len = [a, b, c].iter().find_map(|v| match v {
        Value::Vector(x) => Some(x.len as usize),
        _ => None,
    });
    let Some(len) = len else {
        return Ok(Value::Scalar(f(a.scalar()?, b.scalar()?, c.scalar()?)?));
    };
    let comp = |v: &Value, i: usize| -> Result<Scalar, InterpError> {
        match v {
            Value::Vector(x) => Ok(x.c[i]),
            other => other.scalar(),
        }
    };
    let mut out = [Scalar::F(0.0); 4];
    for (i, o) in out.iter_mut().enumerate().take(len) {
        *o = f(comp(a, i)?, comp(b, i)?, comp(c, i)?)?;
    }
    Ok(Value::Vector(Vector::new(&out[..len])))
}

/// The components of a scalar or vector as floats, on the stack: `length`, `dot` and
/// `normalize` take them for every call, and a `Vec` each was an allocation per call.
#[derive(Clone, Copy)]
pub struct F64s {
    len: usize,
    x: [f64; 4],
}

impl std::ops::Deref for F64s {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.x[..self.len]
    }
}

impl F64s {
    /// `len` zeros (at most 4: a vector's or a matrix column's).
    fn zeros(len: usize) -> F64s {
        F64s {
            len: len.min(4),
            x: [0.0; 4],
        }
    }

    /// `f` of each component.
    pub fn map(mut self, f: impl Fn(f64) -> f64) -> F64s {
        for x in &mut self.x[..self.len] {
            *x = f(*x);
        }
        self
    }

    /// `f` of each pair of components, as long as the shorter.
    pub fn zip_map(mut self, other: &F64s, f: impl Fn(f64, f64) -> f64) -> F64s {
        self.len = self.len.min(other.len);
        for (x, y) in self.x[..self.len].iter_mut().zip(other.iter()) {
            *x = f(*x, *y);
        }
        self
    }
}

pub fn f64s(v: &Value) -> Result<F64s, InterpError> {
    let mut x = [0.0; 4];
    match v {
        Value::Scalar(s) => {
            x[0] = s.as_f64();
            Ok(F64s { len: 1, x })
        }
        Value::Vector(v) => {
            for (o, s) in x.iter_mut().zip(v.items()) {
                *o = s.as_f64();
            }
            Ok(F64s {
                len: v.items().len(),
                x,
            })
        }
        other => Err(InterpError::internal(format!(
            "expected a vector, got {other:?}"
        ))),
    }
}

pub fn from_f64s(v: &[f64]) -> Value {
    if v.len() == 1 {
        return Value::f(v[0]);
    }
    let mut items = [Scalar::F(0.0); 4];
    for (o, &x) in items.iter_mut().zip(v) {
        *o = Scalar::F(x);
    }
    Value::Vector(Vector::new(&items[..v.len().min(4)]))
}

pub fn unary(op: U, v: &Value) -> Result<Value, InterpError> {
    map1(v, |s| {
        Ok(match (op, s) {
            (U::Negate, Scalar::F(x)) => Scalar::F(-x),
            (U::Negate, Scalar::I(x)) => Scalar::I(x.wrapping_neg()),
            (U::Negate, Scalar::U(x)) => Scalar::U(x.wrapping_neg()),
            (U::LogicalNot, Scalar::B(b)) => Scalar::B(!b),
            (U::BitwiseNot, Scalar::I(x)) => Scalar::I(!x),
            (U::BitwiseNot, Scalar::U(x)) => Scalar::U(!x),
            (U::BitwiseNot, Scalar::B(b)) => Scalar::B(!b),
            _ => return Err(InterpError::internal(format!("{op:?} on {s:?}"))),
        })
    })
}

fn is_matrix(v: &Value) -> bool {
    matches!(v, Value::Composite(items) if matches!(items.first(), Some(Value::Vector(_))))
}

fn columns(m: &Value) -> Result<Vec<F64s>, InterpError> {
    match m {
        Value::Composite(cols) => cols.iter().map(f64s).collect(),
        other => Err(InterpError::internal(format!(
            "expected a matrix, got {other:?}"
        ))),
    }
}

fn from_columns(cols: &[F64s]) -> Value {
    Value::Composite(cols.iter().map(|c| from_f64s(c)).collect())
}

/// Linear algebra products; `None` when neither side is a matrix. Each sum runs over the
/// columns in order, as it always has: the f64 results are part of measure's numbers.
fn matrix_product(a: &Value, b: &Value) -> Result<Option<Value>, InterpError> {
    match (is_matrix(a), is_matrix(b)) {
        (true, true) => {
            let (ma, mb) = (columns(a)?, columns(b)?);
            let rows = ma[0].len();
            let out: Vec<F64s> = mb
                .iter()
                .map(|col| {
                    let mut o = F64s::zeros(rows);
                    for r in 0..rows {
                        o.x[r] = ma.iter().zip(col.iter()).map(|(ca, x)| ca[r] * x).sum();
                    }
                    o
                })
                .collect();
            Ok(Some(from_columns(&out)))
        }
        (true, false) if matches!(b, Value::Vector(_)) => {
            let (m, v) = (columns(a)?, f64s(b)?);
            let rows = m[0].len();
            let mut out = F64s::zeros(rows);
            for r in 0..rows {
                out.x[r] = m.iter().zip(v.iter()).map(|(c, x)| c[r] * x).sum();
            }
            Ok(Some(from_f64s(&out)))
        }
        (false, true) if matches!(a, Value::Vector(_)) => {
            let (v, m) = (f64s(a)?, columns(b)?);
            let mut out = F64s::zeros(m.len());
            for (o, c) in out.x.iter_mut().zip(&m) {
                *o = c.iter().zip(v.iter()).map(|(x, y)| x * y).sum();
            }
            Ok(Some(from_f64s(&out)))
        }
        _ => Ok(None),
    }
}

pub fn binary(op: B, a: &Value, b: &Value) -> Result<Value, InterpError> {
    if op == B::Multiply {
        if let Some(v) = matrix_product(a, b)? {
            return Ok(v);
        }
    }
    map2(a, b, |x, y| scalar_binary(op, x, y))
}

fn scalar_binary(op: B, x: Scalar, y: Scalar) -> Result<Scalar, InterpError> {
    use Scalar::{B as Bo, F, I, U as Ui};
    if matches!(op, B::ShiftLeft | B::ShiftRight) {
        let amount = match y {
            Ui(u) => u,
            I(i) => i as u32,
            _ => return Err(InterpError::internal(format!("shift by {y:?}"))),
        } % 32;
        return Ok(match (x, op) {
            (I(a), B::ShiftLeft) => I(a.wrapping_shl(amount)),
            // Arithmetic shift for signed values, as in GLSL.
            (I(a), _) => I(a.wrapping_shr(amount)),
            (Ui(a), B::ShiftLeft) => Ui(a.wrapping_shl(amount)),
            (Ui(a), _) => Ui(a.wrapping_shr(amount)),
            _ => return Err(InterpError::internal(format!("shift of {x:?}"))),
        });
    }
    Ok(match (x, y) {
        (F(a), F(b)) => match op {
            B::Add => F(a + b),
            B::Subtract => F(a - b),
            B::Multiply => F(a * b),
            B::Divide => F(a / b),
            // naga's `%` on floats truncates (GLSL `mod` is lowered to floor arithmetic).
            B::Modulo => F(a - b * (a / b).trunc()),
            _ => compare(op, a, b)
                .ok_or_else(|| InterpError::internal(format!("{op:?} on floats")))?,
        },
        (I(a), I(b)) => match op {
            B::Add => I(a.wrapping_add(b)),
            B::Subtract => I(a.wrapping_sub(b)),
            B::Multiply => I(a.wrapping_mul(b)),
            // WGSL's defined results for the cases GLSL leaves undefined.
            B::Divide => I(if b == 0 { a } else { a.wrapping_div(b) }),
            B::Modulo => I(if b == 0 { 0 } else { a.wrapping_rem(b) }),
            B::And => I(a & b),
            B::InclusiveOr => I(a | b),
            B::ExclusiveOr => I(a ^ b),
            _ => {
                compare(op, a, b).ok_or_else(|| InterpError::internal(format!("{op:?} on ints")))?
            }
        },
        (Ui(a), Ui(b)) => match op {
            B::Add => Ui(a.wrapping_add(b)),
            B::Subtract => Ui(a.wrapping_sub(b)),
            B::Multiply => Ui(a.wrapping_mul(b)),
            B::Divide => Ui(a.checked_div(b).unwrap_or(a)),
            B::Modulo => Ui(if b == 0 { 0 } else { a % b }),
            B::And => Ui(a & b),
            B::InclusiveOr => Ui(a | b),
            B::ExclusiveOr => Ui(a ^ b),
            _ => compare(op, a, b)
                .ok_or_else(|| InterpError::internal(format!("{op:?} on uints")))?,
        },
        (Bo(a), Bo(b)) => match op {
            B::LogicalAnd | B::And => Bo(a && b),
            B::LogicalOr | B::InclusiveOr => Bo(a || b),
            B::ExclusiveOr | B::NotEqual => Bo(a != b),
            B::Equal => Bo(a == b),
            _ => return Err(InterpError::internal(format!("{op:?} on bools"))),
        },
        _ => return Err(InterpError::internal(format!("{op:?} on {x:?} and {y:?}"))),
    })
}

/// The comparison `op` of two numbers of one kind; `None` when `op` is no comparison.
fn compare<T: PartialOrd>(op: B, a: T, b: T) -> Option<Scalar> {
    Some(Scalar::B(match op {
        B::Equal => a == b,
        B::NotEqual => a != b,
        B::Less => a < b,
        B::LessEqual => a <= b,
        B::Greater => a > b,
        B::GreaterEqual => a >= b,
        _ => return None,
    }))
}

/// `As`: a numeric conversion (`convert` is `Some`) or a bit cast through 32-bit patterns.
pub fn cast(v: &Value, kind: ScalarKind, convert: bool) -> Result<Value, InterpError> {
    map1(v, |s| {
        if convert {
            Ok(match kind {
                ScalarKind::Float | ScalarKind::AbstractFloat => Scalar::F(s.as_f64()),
                ScalarKind::Sint | ScalarKind::AbstractInt => Scalar::I(match s {
                    Scalar::F(x) => x as i32,
                    Scalar::I(i) => i,
                    Scalar::U(u) => u as i32,
                    Scalar::B(b) => b as i32,
                }),
                ScalarKind::Uint => Scalar::U(match s {
                    Scalar::F(x) => x as u32,
                    Scalar::I(i) => i as u32,
                    Scalar::U(u) => u,
                    Scalar::B(b) => b as u32,
                }),
                ScalarKind::Bool => Scalar::B(match s {
                    Scalar::F(x) => x != 0.0,
                    Scalar::I(i) => i != 0,
                    Scalar::U(u) => u != 0,
                    Scalar::B(b) => b,
                }),
            })
        } else {
            let bits = match s {
                Scalar::F(x) => (x as f32).to_bits(),
                Scalar::I(i) => i as u32,
                Scalar::U(u) => u,
                Scalar::B(b) => b as u32,
            };
            Ok(match kind {
                ScalarKind::Float | ScalarKind::AbstractFloat => {
                    Scalar::F(f32::from_bits(bits) as f64)
                }
                ScalarKind::Sint | ScalarKind::AbstractInt => Scalar::I(bits as i32),
                ScalarKind::Uint => Scalar::U(bits),
                ScalarKind::Bool => Scalar::B(bits != 0),
            })
        }
    })
}

pub fn select(cond: &Value, accept: &Value, reject: &Value) -> Result<Value, InterpError> {
    match cond {
        Value::Scalar(Scalar::B(b)) => Ok(if *b { accept } else { reject }.clone()),
        Value::Vector(c) => match (accept, reject) {
            (Value::Vector(a), Value::Vector(r)) => {
                let mut out = *a;
                for i in 0..c.len as usize {
                    if c.c[i] != Scalar::B(true) {
                        out.c[i] = r.c[i];
                    }
                }
                Ok(Value::Vector(out))
            }
            _ => Err(InterpError::internal(
                "select with a vector condition on scalars",
            )),
        },
        other => Err(InterpError::internal(format!("select condition {other:?}"))),
    }
}

pub fn relational(fun: naga::RelationalFunction, v: &Value) -> Result<Value, InterpError> {
    use naga::RelationalFunction as R;
    let one;
    let comps: &[Scalar] = match v {
        Value::Scalar(s) => {
            one = [*s];
            &one
        }
        Value::Vector(x) => x.items(),
        other => return Err(InterpError::internal(format!("relational on {other:?}"))),
    };
    match fun {
        R::All => Ok(Value::Scalar(Scalar::B(
            comps.iter().all(|c| *c == Scalar::B(true)),
        ))),
        R::Any => Ok(Value::Scalar(Scalar::B(comps.contains(&Scalar::B(true))))),
        R::IsNan => map1(v, |s| Ok(Scalar::B(s.as_f64().is_nan()))),
        R::IsInf => map1(v, |s| Ok(Scalar::B(s.as_f64().is_infinite()))),
    }
}
