//! Built-in functions in f64.

use super::ops::{f64s, from_f64s, map1, map2, map3};
use super::value::{Scalar, Value};
use super::InterpError;
use naga::MathFunction as M;

fn float1(v: &Value, f: impl Fn(f64) -> f64) -> Result<Value, InterpError> {
    map1(v, |s| Ok(Scalar::F(f(s.as_f64()))))
}

fn float2(a: &Value, b: &Value, f: impl Fn(f64, f64) -> f64) -> Result<Value, InterpError> {
    map2(a, b, |x, y| Ok(Scalar::F(f(x.as_f64(), y.as_f64()))))
}

fn float3(
    a: &Value,
    b: &Value,
    c: &Value,
    f: impl Fn(f64, f64, f64) -> f64,
) -> Result<Value, InterpError> {
    map3(a, b, c, |x, y, z| {
        Ok(Scalar::F(f(x.as_f64(), y.as_f64(), z.as_f64())))
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn arg(args: &[Value], i: usize, fun: M) -> Result<&Value, InterpError> {
    args.get(i)
        .ok_or_else(|| InterpError::internal(format!("{fun:?} without argument {i}")))
}

fn matrix(v: &Value) -> Result<Vec<Vec<f64>>, InterpError> {
    match v {
        Value::Composite(cols) => cols.iter().map(|c| Ok(f64s(c)?.to_vec())).collect(),
        other => Err(InterpError::internal(format!(
            "expected a matrix, got {other:?}"
        ))),
    }
}

fn from_matrix(cols: Vec<Vec<f64>>) -> Value {
    Value::Composite(cols.iter().map(|c| from_f64s(c)).collect())
}

fn determinant(m: &[Vec<f64>]) -> Result<f64, InterpError> {
    Ok(match m.len() {
        2 => m[0][0] * m[1][1] - m[1][0] * m[0][1],
        3 => {
            m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2])
                - m[1][0] * (m[0][1] * m[2][2] - m[2][1] * m[0][2])
                + m[2][0] * (m[0][1] * m[1][2] - m[1][1] * m[0][2])
        }
        4 => {
            // Laplace expansion along the first column.
            let mut det = 0.0;
            for (r, sign) in [(0usize, 1.0), (1, -1.0), (2, 1.0), (3, -1.0)] {
                let minor: Vec<Vec<f64>> = m[1..]
                    .iter()
                    .map(|col| {
                        col.iter()
                            .enumerate()
                            .filter(|(i, _)| *i != r)
                            .map(|(_, x)| *x)
                            .collect()
                    })
                    .collect();
                det += sign * m[0][r] * determinant(&minor)?;
            }
            det
        }
        n => {
            return Err(InterpError::unsupported(format!(
                "determinant of a {n}x{n} matrix"
            )))
        }
    })
}

fn inverse(m: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, InterpError> {
    let n = m.len();
    // Gauss-Jordan on rows; `m` is column-major.
    let mut a: Vec<Vec<f64>> = (0..n)
        .map(|r| {
            let mut row: Vec<f64> = (0..n).map(|c| m[c][r]).collect();
            row.extend((0..n).map(|c| if c == r { 1.0 } else { 0.0 }));
            row
        })
        .collect();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        let p = a[col][col];
        for x in &mut a[col] {
            *x /= p;
        }
        for r in 0..n {
            if r != col {
                let f = a[r][col];
                let pivot_row = a[col].clone();
                for (x, y) in a[r].iter_mut().zip(pivot_row) {
                    *x -= f * y;
                }
            }
        }
    }
    Ok((0..n)
        .map(|c| (0..n).map(|r| a[r][n + c]).collect())
        .collect())
}

fn int_or_float(
    v: &Value,
    fi: impl Fn(i32) -> i32,
    fu: impl Fn(u32) -> u32,
    ff: impl Fn(f64) -> f64,
) -> Result<Value, InterpError> {
    map1(v, |s| {
        Ok(match s {
            Scalar::I(i) => Scalar::I(fi(i)),
            Scalar::U(u) => Scalar::U(fu(u)),
            Scalar::F(x) => Scalar::F(ff(x)),
            Scalar::B(_) => return Err(InterpError::internal("math on a bool")),
        })
    })
}

fn minmax(a: &Value, b: &Value, max: bool) -> Result<Value, InterpError> {
    map2(a, b, |x, y| {
        Ok(match (x, y) {
            (Scalar::I(p), Scalar::I(q)) => Scalar::I(if max { p.max(q) } else { p.min(q) }),
            (Scalar::U(p), Scalar::U(q)) => Scalar::U(if max { p.max(q) } else { p.min(q) }),
            _ => {
                let (p, q) = (x.as_f64(), y.as_f64());
                Scalar::F(if max { p.max(q) } else { p.min(q) })
            }
        })
    })
}

pub fn call(fun: M, args: &[Value]) -> Result<Value, InterpError> {
    let a = || arg(args, 0, fun);
    let b = || arg(args, 1, fun);
    let c = || arg(args, 2, fun);
    match fun {
        M::Abs => int_or_float(a()?, |i| i.wrapping_abs(), |u| u, f64::abs),
        M::Min => minmax(a()?, b()?, false),
        M::Max => minmax(a()?, b()?, true),
        M::Clamp => minmax(&minmax(a()?, b()?, true)?, c()?, false),
        M::Saturate => float1(a()?, |x| x.clamp(0.0, 1.0)),
        M::Cos => float1(a()?, f64::cos),
        M::Cosh => float1(a()?, f64::cosh),
        M::Sin => float1(a()?, f64::sin),
        M::Sinh => float1(a()?, f64::sinh),
        M::Tan => float1(a()?, f64::tan),
        M::Tanh => float1(a()?, f64::tanh),
        M::Acos => float1(a()?, f64::acos),
        M::Asin => float1(a()?, f64::asin),
        M::Atan => float1(a()?, f64::atan),
        M::Atan2 => float2(a()?, b()?, f64::atan2),
        M::Asinh => float1(a()?, f64::asinh),
        M::Acosh => float1(a()?, f64::acosh),
        M::Atanh => float1(a()?, f64::atanh),
        M::Radians => float1(a()?, f64::to_radians),
        M::Degrees => float1(a()?, f64::to_degrees),
        M::Ceil => float1(a()?, f64::ceil),
        M::Floor => float1(a()?, f64::floor),
        M::Round => float1(a()?, f64::round_ties_even),
        M::Fract => float1(a()?, |x| x - x.floor()),
        M::Trunc => float1(a()?, f64::trunc),
        M::Exp => float1(a()?, f64::exp),
        M::Exp2 => float1(a()?, f64::exp2),
        M::Log => float1(a()?, f64::ln),
        M::Log2 => float1(a()?, f64::log2),
        M::Pow => float2(a()?, b()?, f64::powf),
        M::Sqrt => float1(a()?, f64::sqrt),
        M::InverseSqrt => float1(a()?, |x| 1.0 / x.sqrt()),
        M::Sign => int_or_float(
            a()?,
            i32::signum,
            |u| (u > 0) as u32,
            |x| {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            },
        ),
        M::Fma => float3(a()?, b()?, c()?, |x, y, z| x.mul_add(y, z)),
        M::Mix => float3(a()?, b()?, c()?, |x, y, t| x * (1.0 - t) + y * t),
        M::Step => float2(a()?, b()?, |edge, x| if x < edge { 0.0 } else { 1.0 }),
        M::SmoothStep => float3(a()?, b()?, c()?, |e0, e1, x| {
            let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
            t * t * (3.0 - 2.0 * t)
        }),
        M::Ldexp => map2(a()?, b()?, |x, e| {
            Ok(Scalar::F(x.as_f64() * 2f64.powi(e.as_f64() as i32)))
        }),
        M::Dot => {
            let (x, y) = (a()?, b()?);
            match (x, y) {
                (Value::Vector(p), Value::Vector(q))
                    if matches!(p.c[0], Scalar::I(_) | Scalar::U(_)) =>
                {
                    let mut acc = p.c[0].zero_like();
                    for i in 0..p.len as usize {
                        let prod = super::ops::binary(
                            naga::BinaryOperator::Multiply,
                            &Value::Scalar(p.c[i]),
                            &Value::Scalar(q.c[i]),
                        )?;
                        acc = super::ops::binary(
                            naga::BinaryOperator::Add,
                            &Value::Scalar(acc),
                            &prod,
                        )?
                        .scalar()?;
                    }
                    Ok(Value::Scalar(acc))
                }
                _ => Ok(Value::f(dot(&f64s(x)?, &f64s(y)?))),
            }
        }
        M::Cross => {
            let (p, q) = (f64s(a()?)?, f64s(b()?)?);
            Ok(from_f64s(&[
                p[1] * q[2] - p[2] * q[1],
                p[2] * q[0] - p[0] * q[2],
                p[0] * q[1] - p[1] * q[0],
            ]))
        }
        M::Length => {
            let v = f64s(a()?)?;
            Ok(Value::f(dot(&v, &v).sqrt()))
        }
        M::Distance => {
            let (p, q) = (f64s(a()?)?, f64s(b()?)?);
            let d = p.zip_map(&q, |x, y| x - y);
            Ok(Value::f(dot(&d, &d).sqrt()))
        }
        M::Normalize => {
            let v = f64s(a()?)?;
            let l = dot(&v, &v).sqrt();
            Ok(from_f64s(&v.map(|x| x / l)))
        }
        M::FaceForward => {
            let (n, i, nref) = (f64s(a()?)?, f64s(b()?)?, f64s(c()?)?);
            let s = if dot(&nref, &i) < 0.0 { 1.0 } else { -1.0 };
            Ok(from_f64s(&n.map(|x| s * x)))
        }
        M::Reflect => {
            let (i, n) = (f64s(a()?)?, f64s(b()?)?);
            let d = dot(&n, &i);
            Ok(from_f64s(&i.zip_map(&n, |x, y| x - 2.0 * d * y)))
        }
        M::Refract => {
            let (i, n) = (f64s(a()?)?, f64s(b()?)?);
            let eta = c()?.as_f64()?;
            let d = dot(&n, &i);
            let k = 1.0 - eta * eta * (1.0 - d * d);
            let out = if k < 0.0 {
                i.map(|_| 0.0)
            } else {
                i.zip_map(&n, |x, y| eta * x - (eta * d + k.sqrt()) * y)
            };
            Ok(from_f64s(&out))
        }
        M::Outer => {
            let (p, q) = (f64s(a()?)?, f64s(b()?)?);
            Ok(from_matrix(
                q.iter()
                    .map(|y| p.iter().map(|x| x * y).collect())
                    .collect(),
            ))
        }
        M::Transpose => {
            let m = matrix(a()?)?;
            let rows = m.first().map_or(0, Vec::len);
            Ok(from_matrix(
                (0..rows)
                    .map(|r| m.iter().map(|col| col[r]).collect())
                    .collect(),
            ))
        }
        M::Determinant => Ok(Value::f(determinant(&matrix(a()?)?)?)),
        M::Inverse => Ok(from_matrix(inverse(&matrix(a()?)?)?)),
        M::CountOneBits => bits(a()?, |u| u.count_ones()),
        M::ReverseBits => bits(a()?, u32::reverse_bits),
        M::CountTrailingZeros => bits(a()?, u32::trailing_zeros),
        M::CountLeadingZeros => bits(a()?, u32::leading_zeros),
        M::FirstTrailingBit => bits(a()?, |u| if u == 0 { u32::MAX } else { u.trailing_zeros() }),
        M::FirstLeadingBit => map1(a()?, |s| {
            Ok(match s {
                Scalar::U(u) => Scalar::U(if u == 0 {
                    u32::MAX
                } else {
                    31 - u.leading_zeros()
                }),
                Scalar::I(i) => {
                    let v = if i < 0 { !i } else { i } as u32;
                    Scalar::I(if v == 0 {
                        -1
                    } else {
                        31 - v.leading_zeros() as i32
                    })
                }
                other => return Err(InterpError::internal(format!("bit search on {other:?}"))),
            })
        }),
        other => Err(InterpError::unsupported(format!("the built-in {other:?}"))),
    }
}

/// A bit operation on the 32-bit pattern, keeping the operand's signedness.
fn bits(v: &Value, f: impl Fn(u32) -> u32) -> Result<Value, InterpError> {
    map1(v, |s| {
        Ok(match s {
            Scalar::U(u) => Scalar::U(f(u)),
            Scalar::I(i) => Scalar::I(f(i as u32) as i32),
            other => return Err(InterpError::internal(format!("bit operation on {other:?}"))),
        })
    })
}
