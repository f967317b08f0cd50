//! Typed symbolic values and the GLSL arithmetic on them.

use super::poly::{Poly, MAX_TERMS};

/// The one model of GLSL types (see [`crate::glsl::ty`]); the interpreter reads `double` as
/// `float` (GLSL ES has no doubles).
pub use crate::parse::ty::{Scalar, Ty};

/// A value in the symbolic interpreter.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A scalar or vector: one polynomial per component. `normalized` counts how many times
    /// `normalize()` was applied to exactly these components (the direction is kept; the length
    /// is not modelled).
    Num {
        scalar: Scalar,
        comps: Vec<Poly>,
        normalized: u8,
    },
    /// The result of an SDF sample whose distance has not been read yet (a `vec2`, `vec4` or
    /// struct return); an accessor turns it into the sample's atom.
    Sdf {
        sample: usize,
        ty: Ty,
    },
    Array(Vec<Value>),
    /// A struct built by its constructor (`Ray(p + e.xyy, rd)`), field by field in declaration
    /// order.
    Struct {
        name: String,
        fields: Vec<Value>,
    },
    /// A value the analysis does not follow (a matrix, a struct, a sampler).
    Opaque(Ty),
}

impl Value {
    pub fn num(scalar: Scalar, comps: Vec<Poly>) -> Value {
        Value::Num {
            scalar,
            comps,
            normalized: 0,
        }
    }

    pub fn float(c: f64) -> Value {
        Value::num(Scalar::Float, vec![Poly::constant(c)])
    }

    pub fn int(c: i64) -> Value {
        Value::num(Scalar::Int, vec![Poly::constant(c as f64)])
    }

    pub fn boolean(b: bool) -> Value {
        Value::num(
            Scalar::Bool,
            vec![Poly::constant(if b { 1.0 } else { 0.0 })],
        )
    }

    pub fn zero(ty: &Ty) -> Value {
        match ty {
            Ty::Scalar(s) => Value::num(*s, vec![Poly::zero()]),
            Ty::Vector(s, n) => Value::num(*s, vec![Poly::zero(); *n as usize]),
            Ty::Array(elem, Some(n)) if *n <= 64 => Value::Array(vec![Value::zero(elem); *n]),
            other => Value::Opaque(other.clone()),
        }
    }

    pub fn ty(&self) -> Ty {
        match self {
            Value::Num { scalar, comps, .. } => Ty::numeric(*scalar, comps.len()),
            Value::Sdf { ty, .. } => ty.clone(),
            Value::Array(items) => Ty::Array(
                Box::new(items.first().map(Value::ty).unwrap_or(Ty::Void)),
                Some(items.len()),
            ),
            Value::Struct { name, .. } => Ty::Struct(name.clone()),
            Value::Opaque(ty) => ty.clone(),
        }
    }

    pub fn comps(&self) -> Option<&[Poly]> {
        match self {
            Value::Num { comps, .. } => Some(comps),
            _ => None,
        }
    }

    /// The constant value of a scalar, if it folds.
    pub fn as_const_scalar(&self) -> Option<f64> {
        match self {
            Value::Num { comps, .. } if comps.len() == 1 => comps[0].as_const(),
            _ => None,
        }
    }

    pub fn as_const_bool(&self) -> Option<bool> {
        self.as_const_scalar().map(|c| c != 0.0)
    }

    pub fn normalized(&self) -> u8 {
        match self {
            Value::Num { normalized, .. } => *normalized,
            _ => 0,
        }
    }

    /// Converts to another numeric type as GLSL constructors and initialisers do.
    pub fn convert(&self, to: Scalar) -> Value {
        match self {
            Value::Num {
                scalar,
                comps,
                normalized,
            } if *scalar != to => {
                let comps = comps
                    .iter()
                    .map(|p| match (p.as_const(), to) {
                        (Some(c), Scalar::Int | Scalar::Uint) => Poly::constant(c.trunc()),
                        (Some(c), Scalar::Bool) => Poly::constant(if c != 0.0 { 1.0 } else { 0.0 }),
                        _ => p.clone(),
                    })
                    .collect();
                Value::Num {
                    scalar: to,
                    comps,
                    normalized: *normalized,
                }
            }
            other => other.clone(),
        }
    }
}

/// Binary operators the interpreter evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Mod,
    Shl,
    Shr,
    BitAnd,
    BitOr,
    BitXor,
    Lt,
    Gt,
    Le,
    Ge,
    Eq,
    Ne,
    And,
    Or,
    Xor,
}

fn result_scalar(a: Scalar, b: Scalar) -> Scalar {
    match (a, b) {
        (Scalar::Float, _) | (_, Scalar::Float) => Scalar::Float,
        (Scalar::Uint, _) | (_, Scalar::Uint) => Scalar::Uint,
        (Scalar::Int, _) | (_, Scalar::Int) => Scalar::Int,
        _ => Scalar::Bool,
    }
}

/// Componentwise arithmetic with GLSL's scalar broadcasting. `None` when the result is not a
/// polynomial the interpreter keeps (the caller makes it opaque).
pub fn binary(op: BinOp, a: &Value, b: &Value) -> Option<Value> {
    if let (Value::Array(_), _) | (_, Value::Array(_)) = (a, b) {
        return matrix_binary(op, a, b);
    }
    let (
        Value::Num {
            scalar: sa,
            comps: ca,
            normalized: na,
        },
        Value::Num {
            scalar: sb,
            comps: cb,
            normalized: nb,
        },
    ) = (a, b)
    else {
        return None;
    };
    let n = match (ca.len(), cb.len()) {
        (x, y) if x == y => x,
        (1, y) => y,
        (x, 1) => x,
        _ => return None,
    };
    let pick = |c: &[Poly], i: usize| -> Poly { c[if c.len() == 1 { 0 } else { i }].clone() };
    let scalar = result_scalar(*sa, *sb);
    // A normalized direction survives scaling by a constant (a sign flip shows as a negative
    // scale); anything else done to it leaves the linear model.
    if *na > 0 || *nb > 0 {
        let (dir, other, nd) = if *na > 0 {
            (ca, cb, *na)
        } else {
            (cb, ca, *nb)
        };
        let k = (other.len() == 1).then(|| other[0].as_const()).flatten();
        match (op, k) {
            (BinOp::Mul, Some(k)) | (BinOp::Div, Some(k)) if (*na == 0 || *nb == 0) => {
                let k = if op == BinOp::Div {
                    if *na == 0 {
                        return None;
                    }
                    1.0 / k
                } else {
                    k
                };
                return Some(Value::Num {
                    scalar: Scalar::Float,
                    comps: dir.iter().map(|p| p.scale(k)).collect(),
                    normalized: nd,
                });
            }
            _ => return None,
        }
    }
    let mut comps = Vec::with_capacity(n);
    for i in 0..n {
        let (x, y) = (pick(ca, i), pick(cb, i));
        let r = match op {
            BinOp::Add => x.add(&y)?,
            BinOp::Sub => x.sub(&y)?,
            BinOp::Mul => x.mul(&y)?,
            BinOp::Div => {
                if scalar != Scalar::Float {
                    let (p, q) = (x.as_const()?, y.as_const()?);
                    if q == 0.0 {
                        return None;
                    }
                    Poly::constant((p / q).trunc())
                } else {
                    x.div(&y)?
                }
            }
            _ => {
                let (p, q) = (x.as_const()?, y.as_const()?);
                Poly::constant(const_op(op, p, q, scalar)?)
            }
        };
        comps.push(r);
    }
    let scalar = match op {
        BinOp::Lt
        | BinOp::Gt
        | BinOp::Le
        | BinOp::Ge
        | BinOp::Eq
        | BinOp::Ne
        | BinOp::And
        | BinOp::Or
        | BinOp::Xor => {
            // Vector == vector is one bool in GLSL.
            if matches!(op, BinOp::Eq | BinOp::Ne) && comps.len() > 1 {
                let all = comps.iter().all(|c| c.as_const() == Some(1.0));
                let any_false = comps.iter().any(|c| c.as_const() == Some(0.0));
                let v = if op == BinOp::Eq { all } else { any_false };
                return Some(Value::boolean(v));
            }
            Scalar::Bool
        }
        _ => scalar,
    };
    if comps.iter().map(|c| c.terms().len()).sum::<usize>() > MAX_TERMS * 4 {
        return None;
    }
    Some(Value::num(scalar, comps))
}

fn const_op(op: BinOp, p: f64, q: f64, scalar: Scalar) -> Option<f64> {
    let (ip, iq) = (p as i64, q as i64);
    let b = |v: bool| if v { 1.0 } else { 0.0 };
    Some(match op {
        BinOp::Mod => {
            if scalar == Scalar::Float || iq == 0 {
                return None;
            }
            (ip % iq) as f64
        }
        BinOp::Shl => (ip.checked_shl(iq as u32)?) as f64,
        BinOp::Shr => (ip >> iq.clamp(0, 63)) as f64,
        BinOp::BitAnd => (ip & iq) as f64,
        BinOp::BitOr => (ip | iq) as f64,
        BinOp::BitXor => (ip ^ iq) as f64,
        BinOp::Lt => b(p < q),
        BinOp::Gt => b(p > q),
        BinOp::Le => b(p <= q),
        BinOp::Ge => b(p >= q),
        BinOp::Eq => b(p == q),
        BinOp::Ne => b(p != q),
        BinOp::And => b(p != 0.0 && q != 0.0),
        BinOp::Or => b(p != 0.0 || q != 0.0),
        BinOp::Xor => b((p != 0.0) != (q != 0.0)),
        BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div => return None,
    })
}

pub fn negate(v: &Value) -> Option<Value> {
    match v {
        Value::Num {
            scalar,
            comps,
            normalized,
        } => Some(Value::Num {
            scalar: *scalar,
            comps: comps.iter().map(Poly::neg).collect(),
            normalized: *normalized,
        }),
        _ => None,
    }
}

/// Component indices of a swizzle, checked against the vector's size (GLSL's rule, in
/// [`crate::glsl::swizzle`]).
pub use crate::glsl::swizzle::indices as swizzle_indices;

/// Builds `vecN(...)`/`ivecN(...)`/`float(...)` from its arguments.
pub fn construct(scalar: Scalar, n: usize, args: &[Value]) -> Option<Value> {
    let mut comps = Vec::with_capacity(n);
    for a in args {
        let Value::Num {
            comps: c,
            normalized,
            ..
        } = a.convert(scalar)
        else {
            return None;
        };
        if normalized > 0 && !(args.len() == 1 && c.len() == n) {
            return None;
        }
        comps.extend(c);
    }
    let normalized = match args {
        [only] if only.comps().is_some_and(|c| c.len() == n) => only.normalized(),
        _ => 0,
    };
    match comps.len() {
        0 => None,
        1 if n > 1 => Some(Value::num(scalar, vec![comps[0].clone(); n])),
        len if len >= n => {
            comps.truncate(n);
            Some(Value::Num {
                scalar,
                comps,
                normalized,
            })
        }
        _ => None,
    }
}

/// The columns of a matrix the interpreter follows (a `mat3` built from numbers), when `v`
/// is one: an array of plain vectors of one length.
fn columns(v: &Value) -> Option<&[Value]> {
    let Value::Array(cols) = v else { return None };
    let len = cols.first()?.comps()?.len();
    cols.iter()
        .all(|c| matches!(c, Value::Num { comps, normalized: 0, .. } if comps.len() == len && len > 1))
        .then_some(cols.as_slice())
}

/// Matrix arithmetic on column arrays: `A ± B`, `A * k`, `A / k`, `A * v` and `v * A`. Arrays
/// that are not matrices take part in no arithmetic in GLSL, so nothing else reaches here.
fn matrix_binary(op: BinOp, a: &Value, b: &Value) -> Option<Value> {
    let scalar_of = |v: &Value| match v {
        Value::Num {
            comps,
            normalized: 0,
            ..
        } if comps.len() == 1 => Some(v.clone()),
        _ => None,
    };
    let each = |cols: &[Value], f: &dyn Fn(&Value) -> Option<Value>| {
        cols.iter()
            .map(f)
            .collect::<Option<Vec<_>>>()
            .map(Value::Array)
    };
    match (columns(a), columns(b)) {
        (Some(x), Some(y)) if matches!(op, BinOp::Add | BinOp::Sub) && x.len() == y.len() => x
            .iter()
            .zip(y)
            .map(|(p, q)| binary(op, p, q))
            .collect::<Option<Vec<_>>>()
            .map(Value::Array),
        (Some(x), None) => match op {
            BinOp::Mul | BinOp::Div if scalar_of(b).is_some() => each(x, &|c| binary(op, c, b)),
            // Matrix times column vector: the columns weighted by the vector's components.
            BinOp::Mul => {
                let v = b.comps()?;
                if v.len() != x.len() || !matches!(b, Value::Num { normalized: 0, .. }) {
                    return None;
                }
                let mut sum: Option<Value> = None;
                for (col, vi) in x.iter().zip(v) {
                    let term = binary(
                        BinOp::Mul,
                        col,
                        &Value::num(Scalar::Float, vec![vi.clone()]),
                    )?;
                    sum = Some(match sum {
                        None => term,
                        Some(s) => binary(BinOp::Add, &s, &term)?,
                    });
                }
                sum
            }
            _ => None,
        },
        (None, Some(y)) => match op {
            BinOp::Mul if scalar_of(a).is_some() => each(y, &|c| binary(op, a, c)),
            // Row vector times matrix: one dot product per column.
            BinOp::Mul => {
                let v = a.comps()?;
                if !matches!(a, Value::Num { normalized: 0, .. }) {
                    return None;
                }
                let mut out = Vec::with_capacity(y.len());
                for col in y {
                    let c = col.comps()?;
                    if c.len() != v.len() {
                        return None;
                    }
                    let mut sum = Poly::zero();
                    for (x, w) in v.iter().zip(c) {
                        sum = sum.add(&x.mul(w)?)?;
                    }
                    out.push(sum);
                }
                Some(Value::num(Scalar::Float, out))
            }
            _ => None,
        },
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broadcasting_and_int_bit_ops() {
        let i = Value::int(2);
        let three = Value::int(3);
        let one = Value::int(1);
        let s = binary(BinOp::Add, &i, &three).unwrap();
        let sh = binary(BinOp::Shr, &s, &one).unwrap();
        let bit = binary(BinOp::BitAnd, &sh, &one).unwrap();
        assert_eq!(bit.as_const_scalar(), Some(0.0));
        let v = construct(Scalar::Float, 3, &[Value::float(2.0)]).unwrap();
        let w = binary(BinOp::Mul, &v, &Value::float(0.5)).unwrap();
        assert_eq!(w.comps().unwrap()[2].as_const(), Some(1.0));
    }
}
