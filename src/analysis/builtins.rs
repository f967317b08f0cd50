//! GLSL built-in functions in the symbolic interpreter: folded when their arguments are
//! constants, kept exact where they are polynomial (`dot`, `cross`), and a few idioms the
//! normal-estimation code relies on (`min(iFrame, 0)` is 0).

use super::poly::{Atom, Atoms, Poly};
use super::value::{Scalar, Ty, Value};

/// A Shadertoy uniform that is never negative, so `min(u, 0)` folds to 0: the anti-inlining
/// `ZERO` idiom.
fn is_non_negative_uniform(name: &str) -> bool {
    crate::shadertoy::Uniform::from_name(name).is_some_and(|u| u.is_non_negative())
}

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

/// `min(iFrame, 0)` (either order): the uniform is never negative, so the minimum is the
/// constant.
fn is_zero_idiom(uniform: &Value, constant: &Value, atoms: &Atoms) -> bool {
    let Some(c) = constant.as_const_scalar() else {
        return false;
    };
    let Value::Num { comps, .. } = uniform else {
        return false;
    };
    let [p] = comps.as_slice() else {
        return false;
    };
    let Some((m, k)) = p.single_term() else {
        return false;
    };
    let [(atom, 1)] = m.0.as_slice() else {
        return false;
    };
    c <= 0.0 && k > 0.0 && matches!(atoms.get(*atom), Atom::Global(n) if is_non_negative_uniform(n))
}

fn fold(name: &str, a: &[Vec<f64>], scalar: Scalar) -> Option<Value> {
    let out = |v: Vec<f64>| {
        Some(Value::num(
            scalar,
            v.into_iter().map(Poly::constant).collect(),
        ))
    };
    let float = |v: Vec<f64>| {
        Some(Value::num(
            Scalar::Float,
            v.into_iter().map(Poly::constant).collect(),
        ))
    };
    let map1 = |f: fn(f64) -> f64| float(a[0].iter().map(|&x| f(x)).collect());
    let n = a.first()?.len();
    let at = |k: usize, i: usize| -> f64 { a[k][if a[k].len() == 1 { 0 } else { i }] };
    let map2 = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
        let n = a[0].len().max(a[1].len());
        (0..n).map(|i| f(at(0, i), at(1, i))).collect()
    };
    match (name, a.len()) {
        ("abs", 1) => out(a[0].iter().map(|x| x.abs()).collect()),
        ("sign", 1) => out(a[0]
            .iter()
            .map(|&x| {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            })
            .collect()),
        ("floor", 1) => map1(f64::floor),
        ("ceil", 1) => map1(f64::ceil),
        ("fract", 1) => map1(|x| x - x.floor()),
        ("sqrt", 1) => map1(f64::sqrt),
        ("inversesqrt", 1) => map1(|x| 1.0 / x.sqrt()),
        ("exp", 1) => map1(f64::exp),
        ("exp2", 1) => map1(f64::exp2),
        ("log", 1) => map1(f64::ln),
        ("log2", 1) => map1(f64::log2),
        ("sin", 1) => map1(f64::sin),
        ("cos", 1) => map1(f64::cos),
        ("tan", 1) => map1(f64::tan),
        ("asin", 1) => map1(f64::asin),
        ("acos", 1) => map1(f64::acos),
        ("atan", 1) => map1(f64::atan),
        ("radians", 1) => map1(f64::to_radians),
        ("degrees", 1) => map1(f64::to_degrees),
        ("atan", 2) => float(map2(&|y, x| y.atan2(x))),
        ("pow", 2) => float(map2(&|x, y| x.powf(y))),
        ("mod", 2) => float(map2(&|x, y| x - y * (x / y).floor())),
        ("min", 2) => out(map2(&f64::min)),
        ("max", 2) => out(map2(&f64::max)),
        ("step", 2) => float(map2(&|e, x| if x < e { 0.0 } else { 1.0 })),
        ("clamp", 3) => out((0..n)
            .map(|i| at(0, i).max(at(1, i)).min(at(2, i)))
            .collect()),
        ("mix", 3) => float(
            (0..n)
                .map(|i| at(0, i) * (1.0 - at(2, i)) + at(1, i) * at(2, i))
                .collect(),
        ),
        ("smoothstep", 3) => {
            let n = a[2].len();
            float(
                (0..n)
                    .map(|i| {
                        let t = ((at(2, i) - at(0, i)) / (at(1, i) - at(0, i))).clamp(0.0, 1.0);
                        t * t * (3.0 - 2.0 * t)
                    })
                    .collect(),
            )
        }
        ("length", 1) => float(vec![a[0].iter().map(|x| x * x).sum::<f64>().sqrt()]),
        ("distance", 2) => float(vec![map2(&|x, y| (x - y) * (x - y))
            .iter()
            .sum::<f64>()
            .sqrt()]),
        ("dot", 2) => float(vec![map2(&|x, y| x * y).iter().sum()]),
        ("normalize", 1) => {
            let len = a[0].iter().map(|x| x * x).sum::<f64>().sqrt();
            if len <= 0.0 {
                return None;
            }
            Some(Value::Num {
                scalar: Scalar::Float,
                comps: a[0].iter().map(|x| Poly::constant(x / len)).collect(),
                normalized: 1,
            })
        }
        ("intBitsToFloat", 1) => map1(|x| f32::from_bits(x as i32 as u32) as f64),
        ("uintBitsToFloat", 1) => map1(|x| f32::from_bits(x as u32) as f64),
        _ => None,
    }
}

/// The type a built-in returns for arguments of these types (for opaque results).
pub fn result_type(name: &str, args: &[Ty]) -> Ty {
    let first = args.first().cloned().unwrap_or(Ty::Scalar(Scalar::Float));
    match name {
        "length" | "distance" | "dot" | "determinant" => Ty::Scalar(Scalar::Float),
        "cross" => Ty::Vector(Scalar::Float, 3),
        "any" | "all" => Ty::Scalar(Scalar::Bool),
        "lessThan" | "greaterThan" | "lessThanEqual" | "greaterThanEqual" | "equal"
        | "notEqual" | "isnan" | "isinf" => match first.components() {
            Some((_, n)) => Ty::numeric(Scalar::Bool, n),
            None => Ty::Scalar(Scalar::Bool),
        },
        "texture" | "textureLod" | "texelFetch" | "textureGrad" | "texture2D" | "textureCube"
        | "texture2DLod" | "textureLodOffset" | "textureOffset" => Ty::Vector(Scalar::Float, 4),
        "textureSize" => Ty::Vector(Scalar::Int, 2),
        "floatBitsToInt" => match first.components() {
            Some((_, n)) => Ty::numeric(Scalar::Int, n),
            None => Ty::Scalar(Scalar::Int),
        },
        "floatBitsToUint" => match first.components() {
            Some((_, n)) => Ty::numeric(Scalar::Uint, n),
            None => Ty::Scalar(Scalar::Uint),
        },
        "intBitsToFloat" | "uintBitsToFloat" => match first.components() {
            Some((_, n)) => Ty::numeric(Scalar::Float, n),
            None => Ty::Scalar(Scalar::Float),
        },
        "step" | "smoothstep" => args.last().cloned().unwrap_or(first),
        _ => {
            // Componentwise built-ins take the widest argument's shape (`max(vec3, float)`).
            args.iter()
                .filter_map(|t| t.components().map(|(s, n)| (s, n, t)))
                .max_by_key(|(_, n, _)| *n)
                .map(|(_, _, t)| t.clone())
                .unwrap_or(first)
        }
    }
}

/// GLSL ES 3.0 / GLSL 4 built-in functions by name: a call of any other name that the pass
/// does not define is to a function defined elsewhere (a Common tab).
pub fn is_glsl_function(name: &str) -> bool {
    const NAMES: &[&str] = &[
        "radians",
        "degrees",
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "sinh",
        "cosh",
        "tanh",
        "asinh",
        "acosh",
        "atanh",
        "pow",
        "exp",
        "log",
        "exp2",
        "log2",
        "sqrt",
        "inversesqrt",
        "abs",
        "sign",
        "floor",
        "trunc",
        "round",
        "roundEven",
        "ceil",
        "fract",
        "mod",
        "modf",
        "min",
        "max",
        "clamp",
        "mix",
        "step",
        "smoothstep",
        "isnan",
        "isinf",
        "floatBitsToInt",
        "floatBitsToUint",
        "intBitsToFloat",
        "uintBitsToFloat",
        "fma",
        "frexp",
        "ldexp",
        "packSnorm2x16",
        "packUnorm2x16",
        "packHalf2x16",
        "packUnorm4x8",
        "packSnorm4x8",
        "unpackSnorm2x16",
        "unpackUnorm2x16",
        "unpackHalf2x16",
        "unpackUnorm4x8",
        "unpackSnorm4x8",
        "length",
        "distance",
        "dot",
        "cross",
        "normalize",
        "faceforward",
        "reflect",
        "refract",
        "matrixCompMult",
        "outerProduct",
        "transpose",
        "determinant",
        "inverse",
        "lessThan",
        "lessThanEqual",
        "greaterThan",
        "greaterThanEqual",
        "equal",
        "notEqual",
        "any",
        "all",
        "not",
        "uaddCarry",
        "usubBorrow",
        "umulExtended",
        "imulExtended",
        "bitfieldExtract",
        "bitfieldInsert",
        "bitfieldReverse",
        "bitCount",
        "findLSB",
        "findMSB",
        "textureSize",
        "textureQueryLod",
        "textureQueryLevels",
        "texture",
        "textureProj",
        "textureLod",
        "textureOffset",
        "texelFetch",
        "texelFetchOffset",
        "textureProjOffset",
        "textureLodOffset",
        "textureProjLod",
        "textureProjLodOffset",
        "textureGrad",
        "textureGradOffset",
        "textureProjGrad",
        "textureProjGradOffset",
        "textureGather",
        "textureGatherOffset",
        "textureGatherOffsets",
        "texture2D",
        "texture2DLod",
        "texture2DProj",
        "textureCube",
        "textureCubeLod",
        "texture3D",
        "dFdx",
        "dFdy",
        "fwidth",
        "dFdxFine",
        "dFdyFine",
        "dFdxCoarse",
        "dFdyCoarse",
        "fwidthFine",
        "fwidthCoarse",
        "interpolateAtCentroid",
        "interpolateAtSample",
        "interpolateAtOffset",
        "noise1",
        "noise2",
        "noise3",
        "noise4",
        "imageSize",
        "imageLoad",
        "imageStore",
        "atomicAdd",
        "atomicMin",
        "atomicMax",
        "atomicAnd",
        "atomicOr",
        "atomicXor",
        "atomicExchange",
        "atomicCompSwap",
        "barrier",
        "memoryBarrier",
        "groupMemoryBarrier",
        "EmitVertex",
        "EndPrimitive",
    ];
    NAMES.contains(&name)
}
