//! GLSL built-in functions in the symbolic interpreter: folded when their arguments are
//! constants (by the one table, [`crate::glsl::builtins`]), kept exact where they are
//! polynomial (`dot`, `cross`), and the idiom the normal-estimation code relies on
//! (`min(iFrame, 0)` is 0, by [`crate::glsl::zero`]'s rule).

use super::poly::{Atom, Atoms, Poly};
use super::value::{Scalar, Ty, Value};
use crate::glsl::{builtins, zero};

/// Result of a built-in call, or `None` when it cannot be represented (the caller makes an
/// opaque value of [`result_type`]).
pub fn call(name: &str, args: &[Value], atoms: &Atoms) -> Option<Value> {
    if let Some(v) = symbolic(name, args, atoms) {
        return Some(v);
    }
    let consts: Vec<Vec<f64>> = args
        .iter()
        .map(|a| match a {
            Value::Num {
                comps,
                normalized: 0,
                ..
            } => comps
                .iter()
                .map(Poly::as_const)
                .collect::<Option<Vec<f64>>>(),
            _ => None,
        })
        .collect::<Option<_>>()?;
    let scalar = match args.first()? {
        Value::Num { scalar, .. } => *scalar,
        _ => return None,
    };
    fold(name, &consts, scalar)
}

fn symbolic(name: &str, args: &[Value], atoms: &Atoms) -> Option<Value> {
    match (name, args) {
        (
            "normalize",
            [Value::Num {
                scalar,
                comps,
                normalized,
            }],
        ) => Some(Value::Num {
            scalar: *scalar,
            comps: comps.clone(),
            normalized: normalized.saturating_add(1),
        }),
        ("min", [a, b]) | ("min", [b, a]) if is_zero_idiom(a, b, atoms) => Some(b.clone()),
        (
            "dot",
            [Value::Num {
                comps: a,
                normalized: 0,
                ..
            }, Value::Num {
                comps: b,
                normalized: 0,
                ..
            }],
        ) if a.len() == b.len() && a.len() > 1 => {
            let mut sum = Poly::zero();
            for (x, y) in a.iter().zip(b) {
                sum = sum.add(&x.mul(y)?)?;
            }
            Some(Value::num(Scalar::Float, vec![sum]))
        }
        (
            "cross",
            [Value::Num {
                comps: a,
                normalized: 0,
                ..
            }, Value::Num {
                comps: b,
                normalized: 0,
                ..
            }],
        ) if a.len() == 3 && b.len() == 3 => {
            let c =
                |i: usize, j: usize| -> Option<Poly> { a[i].mul(&b[j])?.sub(&a[j].mul(&b[i])?) };
            Some(Value::num(
                Scalar::Float,
                vec![c(1, 2)?, c(2, 0)?, c(0, 1)?],
            ))
        }
        _ => None,
    }
}

/// `min(iFrame, 0)` (either order): the idiom's rule ([`zero::min_folds`]) on the values.
fn is_zero_idiom(uniform: &Value, constant: &Value, atoms: &Atoms) -> bool {
    let operand = |v: &Value| {
        if let Some(c) = v.as_const_scalar() {
            return zero::Operand::Constant(c);
        }
        let Value::Num { comps, .. } = v else {
            return zero::Operand::Other;
        };
        let non_negative = match comps.as_slice() {
            [p] => p.single_term().is_some_and(|(m, k)| {
                k > 0.0
                    && matches!(m.0.as_slice(), [(atom, 1)]
                        if matches!(atoms.get(*atom), Atom::Global(n) if zero::is_non_negative_input(n)))
            }),
            _ => false,
        };
        if non_negative {
            zero::Operand::NonNegativeInput
        } else {
            zero::Operand::Other
        }
    };
    matches!(operand(uniform), zero::Operand::NonNegativeInput)
        && zero::min_folds(operand(uniform), operand(constant)).is_some()
}

/// A built-in on constant arguments, by its row's fold ([`builtins::Fold`]).
fn fold(name: &str, a: &[Vec<f64>], scalar: Scalar) -> Option<Value> {
    let f = builtins::get(name)?.fold?;
    let (v, same) = f.apply(a)?;
    Some(Value::Num {
        scalar: if same { scalar } else { Scalar::Float },
        comps: v.into_iter().map(Poly::constant).collect(),
        normalized: u8::from(matches!(f, builtins::Fold::Normalize)),
    })
}

/// The type a built-in returns for arguments of these types (for opaque results), from the
/// table ([`builtins::result_type`]); for a function the table does not type (or no built-in:
/// a function defined in a Common tab), the widest argument's shape.
pub fn result_type(name: &str, args: &[Ty]) -> Ty {
    let known: Vec<Option<Ty>> = args.iter().cloned().map(Some).collect();
    if let Some(t) = builtins::result_type(name, &known) {
        return t;
    }
    let first = args.first().cloned().unwrap_or(Ty::Scalar(Scalar::Float));
    args.iter()
        .filter_map(|t| t.components().map(|(s, n)| (s, n, t)))
        .max_by_key(|(_, n, _)| *n)
        .map(|(_, _, t)| t.clone())
        .unwrap_or(first)
}

/// GLSL built-in functions by name ([`builtins::BUILTINS`]): a call of any other name that
/// the pass does not define is to a function defined elsewhere (a Common tab).
pub fn is_glsl_function(name: &str) -> bool {
    builtins::is_builtin(name)
}
