//! GLSL's built-in functions as one table, as naga keeps its overloads in one: each row says
//! what the function returns for its arguments' types, how its result folds when every
//! argument is a constant, and how it reads a texture coordinate. The analysis's interpreter,
//! the harness's typed walk and its token-level scan of channel uses all read it, so a new
//! built-in is one row.

use super::ty::{Dim, Scalar, Ty};

/// What a built-in returns, from its arguments' types.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Returns {
    /// The shape of its first vector or matrix argument, else of its first argument: the
    /// component-wise functions (`mix(vec3, vec3, float)`, `step(float, vec3)` are `vec3`).
    Widest,
    /// One type: a scalar or vector of this kind and size (`dot` is a `float`, `texture` a
    /// `vec4`).
    Fixed(Scalar, u8),
    /// Its first argument's shape with this scalar kind (`lessThan(vec3, vec3)` is a `bvec3`).
    Resized(Scalar),
    /// The transpose of its matrix argument.
    Transposed,
    /// `outerProduct(c, r)`: the matrix of `r` columns of `c` rows.
    Outer,
    /// `textureSize`: an `ivec3` for a volume, else an `ivec2`.
    TextureSize,
    /// Not modelled (no value, images, atomics): the caller does not know the type.
    Unknown,
}

/// How a built-in folds on constant arguments (each a list of components; a scalar argument
/// of a component-wise function applies to every component).
#[derive(Debug, Clone, Copy)]
pub enum Fold {
    /// One argument, component-wise; a float.
    Float1(fn(f64) -> f64),
    /// One argument, component-wise; of the argument's scalar kind (`abs(-2)` is an int).
    Same1(fn(f64) -> f64),
    /// Two arguments, component-wise; a float.
    Float2(fn(f64, f64) -> f64),
    /// Two arguments, component-wise; of the first argument's scalar kind.
    Same2(fn(f64, f64) -> f64),
    /// `atan(y_over_x)` or `atan(y, x)`.
    Atan,
    Clamp,
    Mix,
    Smoothstep,
    Length,
    Distance,
    Dot,
    Normalize,
}

/// How a texture lookup's second argument tells the channel's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coordinate {
    /// A sampling coordinate: three components read a cubemap, two a 2D texture.
    Sampled,
    /// An integer texel coordinate (`texelFetch`): three read a volume, two a 2D texture.
    Texel,
}

/// One built-in function.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    pub name: &'static str,
    pub returns: Returns,
    pub fold: Option<Fold>,
    /// A texture lookup whose coordinate tells how its sampler is sampled.
    pub coordinate: Option<Coordinate>,
}

const fn row(name: &'static str, returns: Returns) -> Builtin {
    Builtin {
        name,
        returns,
        fold: None,
        coordinate: None,
    }
}

const fn folds(name: &'static str, returns: Returns, fold: Fold) -> Builtin {
    Builtin {
        name,
        returns,
        fold: Some(fold),
        coordinate: None,
    }
}

const fn lookup(name: &'static str, coordinate: Coordinate) -> Builtin {
    Builtin {
        name,
        returns: VEC4,
        fold: None,
        coordinate: Some(coordinate),
    }
}

use Returns::{Resized, Unknown, Widest};
const FLOAT: Returns = Returns::Fixed(Scalar::Float, 1);
const VEC4: Returns = Returns::Fixed(Scalar::Float, 4);

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Every built-in function of GLSL ES 3.0 and GLSL 4.50 (and the GLSL ES 1.0 texture
/// functions Shadertoy ports still call): a call of any other name that the pass does not
/// define is to a function defined elsewhere (a Common tab).
pub const BUILTINS: &[Builtin] = &[
    // Angle and trigonometry.
    folds("radians", Widest, Fold::Float1(f64::to_radians)),
    folds("degrees", Widest, Fold::Float1(f64::to_degrees)),
    folds("sin", Widest, Fold::Float1(f64::sin)),
    folds("cos", Widest, Fold::Float1(f64::cos)),
    folds("tan", Widest, Fold::Float1(f64::tan)),
    folds("asin", Widest, Fold::Float1(f64::asin)),
    folds("acos", Widest, Fold::Float1(f64::acos)),
    folds("atan", Widest, Fold::Atan),
    row("sinh", Widest),
    row("cosh", Widest),
    row("tanh", Widest),
    row("asinh", Widest),
    row("acosh", Widest),
    row("atanh", Widest),
    // Exponential.
    folds("pow", Widest, Fold::Float2(f64::powf)),
    folds("exp", Widest, Fold::Float1(f64::exp)),
    folds("log", Widest, Fold::Float1(f64::ln)),
    folds("exp2", Widest, Fold::Float1(f64::exp2)),
    folds("log2", Widest, Fold::Float1(f64::log2)),
    folds("sqrt", Widest, Fold::Float1(f64::sqrt)),
    folds("inversesqrt", Widest, Fold::Float1(|x| 1.0 / x.sqrt())),
    // Common.
    folds("abs", Widest, Fold::Same1(f64::abs)),
    folds("sign", Widest, Fold::Same1(sign)),
    folds("floor", Widest, Fold::Float1(f64::floor)),
    row("trunc", Widest),
    row("round", Widest),
    row("roundEven", Widest),
    folds("ceil", Widest, Fold::Float1(f64::ceil)),
    folds("fract", Widest, Fold::Float1(|x| x - x.floor())),
    folds("mod", Widest, Fold::Float2(|x, y| x - y * (x / y).floor())),
    row("modf", Widest),
    folds("min", Widest, Fold::Same2(f64::min)),
    folds("max", Widest, Fold::Same2(f64::max)),
    folds("clamp", Widest, Fold::Clamp),
    folds("mix", Widest, Fold::Mix),
    folds(
        "step",
        Widest,
        Fold::Float2(|e, x| if x < e { 0.0 } else { 1.0 }),
    ),
    folds("smoothstep", Widest, Fold::Smoothstep),
    row("isnan", Resized(Scalar::Bool)),
    row("isinf", Resized(Scalar::Bool)),
    row("floatBitsToInt", Resized(Scalar::Int)),
    row("floatBitsToUint", Resized(Scalar::Uint)),
    folds(
        "intBitsToFloat",
        Resized(Scalar::Float),
        Fold::Float1(|x| f32::from_bits(x as i32 as u32) as f64),
    ),
    folds(
        "uintBitsToFloat",
        Resized(Scalar::Float),
        Fold::Float1(|x| f32::from_bits(x as u32) as f64),
    ),
    row("fma", Widest),
    row("frexp", Widest),
    row("ldexp", Widest),
    // Packing.
    row("packSnorm2x16", Returns::Fixed(Scalar::Uint, 1)),
    row("packUnorm2x16", Returns::Fixed(Scalar::Uint, 1)),
    row("packHalf2x16", Returns::Fixed(Scalar::Uint, 1)),
    row("packUnorm4x8", Returns::Fixed(Scalar::Uint, 1)),
    row("packSnorm4x8", Returns::Fixed(Scalar::Uint, 1)),
    row("unpackSnorm2x16", Returns::Fixed(Scalar::Float, 2)),
    row("unpackUnorm2x16", Returns::Fixed(Scalar::Float, 2)),
    row("unpackHalf2x16", Returns::Fixed(Scalar::Float, 2)),
    row("unpackUnorm4x8", VEC4),
    row("unpackSnorm4x8", VEC4),
    // Geometric.
    folds("length", FLOAT, Fold::Length),
    folds("distance", FLOAT, Fold::Distance),
    folds("dot", FLOAT, Fold::Dot),
    row("cross", Returns::Fixed(Scalar::Float, 3)),
    folds("normalize", Widest, Fold::Normalize),
    row("faceforward", Widest),
    row("reflect", Widest),
    row("refract", Widest),
    // Matrices.
    row("matrixCompMult", Widest),
    row("outerProduct", Returns::Outer),
    row("transpose", Returns::Transposed),
    row("determinant", FLOAT),
    row("inverse", Widest),
    // Vector relations.
    row("lessThan", Resized(Scalar::Bool)),
    row("lessThanEqual", Resized(Scalar::Bool)),
    row("greaterThan", Resized(Scalar::Bool)),
    row("greaterThanEqual", Resized(Scalar::Bool)),
    row("equal", Resized(Scalar::Bool)),
    row("notEqual", Resized(Scalar::Bool)),
    row("any", Returns::Fixed(Scalar::Bool, 1)),
    row("all", Returns::Fixed(Scalar::Bool, 1)),
    row("not", Widest),
    // Integers.
    row("uaddCarry", Widest),
    row("usubBorrow", Widest),
    row("umulExtended", Unknown),
    row("imulExtended", Unknown),
    row("bitfieldExtract", Widest),
    row("bitfieldInsert", Widest),
    row("bitfieldReverse", Widest),
    row("bitCount", Resized(Scalar::Int)),
    row("findLSB", Resized(Scalar::Int)),
    row("findMSB", Resized(Scalar::Int)),
    // Textures.
    row("textureSize", Returns::TextureSize),
    row("textureQueryLod", Returns::Fixed(Scalar::Float, 2)),
    row("textureQueryLevels", Returns::Fixed(Scalar::Int, 1)),
    lookup("texture", Coordinate::Sampled),
    row("textureProj", VEC4),
    lookup("textureLod", Coordinate::Sampled),
    lookup("textureOffset", Coordinate::Sampled),
    lookup("texelFetch", Coordinate::Texel),
    row("texelFetchOffset", VEC4),
    row("textureProjOffset", VEC4),
    lookup("textureLodOffset", Coordinate::Sampled),
    row("textureProjLod", VEC4),
    row("textureProjLodOffset", VEC4),
    lookup("textureGrad", Coordinate::Sampled),
    row("textureGradOffset", VEC4),
    row("textureProjGrad", VEC4),
    row("textureProjGradOffset", VEC4),
    lookup("textureGather", Coordinate::Sampled),
    row("textureGatherOffset", VEC4),
    row("textureGatherOffsets", VEC4),
    row("texture2D", VEC4),
    row("texture2DLod", VEC4),
    row("texture2DProj", VEC4),
    row("textureCube", VEC4),
    row("textureCubeLod", VEC4),
    row("texture3D", VEC4),
    // Derivatives and interpolation.
    row("dFdx", Widest),
    row("dFdy", Widest),
    row("fwidth", Widest),
    row("dFdxFine", Widest),
    row("dFdyFine", Widest),
    row("dFdxCoarse", Widest),
    row("dFdyCoarse", Widest),
    row("fwidthFine", Widest),
    row("fwidthCoarse", Widest),
    row("interpolateAtCentroid", Widest),
    row("interpolateAtSample", Widest),
    row("interpolateAtOffset", Widest),
    row("noise1", FLOAT),
    row("noise2", Returns::Fixed(Scalar::Float, 2)),
    row("noise3", Returns::Fixed(Scalar::Float, 3)),
    row("noise4", VEC4),
    // Images, atomics, barriers and geometry output: nothing a normal reads.
    row("imageSize", Unknown),
    row("imageLoad", Unknown),
    row("imageStore", Unknown),
    row("atomicAdd", Unknown),
    row("atomicMin", Unknown),
    row("atomicMax", Unknown),
    row("atomicAnd", Unknown),
    row("atomicOr", Unknown),
    row("atomicXor", Unknown),
    row("atomicExchange", Unknown),
    row("atomicCompSwap", Unknown),
    row("barrier", Unknown),
    row("memoryBarrier", Unknown),
    row("groupMemoryBarrier", Unknown),
    row("EmitVertex", Unknown),
    row("EndPrimitive", Unknown),
];

/// The built-in function of this name.
pub fn get(name: &str) -> Option<&'static Builtin> {
    // Asked of every identifier of a pass (the harness's scan, the analysis), so by binary
    // search over the table sorted once, not a walk of its 143 entries; names are unique.
    static BY_NAME: std::sync::OnceLock<Vec<&'static Builtin>> = std::sync::OnceLock::new();
    let sorted = BY_NAME.get_or_init(|| {
        let mut v: Vec<&Builtin> = BUILTINS.iter().collect();
        v.sort_by_key(|b| b.name);
        v
    });
    sorted
        .binary_search_by(|b| b.name.cmp(name))
        .ok()
        .map(|i| sorted[i])
}

/// Whether `name` is a GLSL built-in function.
pub fn is_builtin(name: &str) -> bool {
    get(name).is_some()
}

/// The type built-in `name` returns for arguments of these types (`None` where an argument
/// it depends on is not known, or the function is not modelled).
pub fn result_type(name: &str, args: &[Option<Ty>]) -> Option<Ty> {
    let first = || args.first().cloned().flatten();
    Some(match get(name)?.returns {
        Returns::Widest => args
            .iter()
            .flatten()
            .find(|t| matches!(t, Ty::Vector(..) | Ty::Matrix(..)))
            .cloned()
            .or_else(first)?,
        Returns::Fixed(s, n) => Ty::numeric(s, n as usize),
        Returns::Resized(s) => match first()?.components() {
            Some((_, n)) => Ty::numeric(s, n),
            None => return None,
        },
        Returns::Transposed => match first()? {
            Ty::Matrix(c, r) => Ty::Matrix(r, c),
            _ => return None,
        },
        Returns::Outer => match (first()?, args.get(1).cloned().flatten()?) {
            (Ty::Vector(_, r), Ty::Vector(_, c)) => Ty::Matrix(c, r),
            _ => return None,
        },
        Returns::TextureSize => match first()? {
            Ty::Sampler(Dim::D3) | Ty::Texture(Dim::D3) => Ty::Vector(Scalar::Int, 3),
            _ => Ty::Vector(Scalar::Int, 2),
        },
        Returns::Unknown => return None,
    })
}

/// The type of a built-in variable a shader reads without declaring it (`gl_FragCoord`).
pub fn variable(name: &str) -> Option<Ty> {
    use Scalar::*;
    Some(match name {
        "gl_FragCoord" => Ty::Vector(Float, 4),
        "gl_FrontFacing" => Ty::Scalar(Bool),
        "gl_PointCoord" => Ty::Vector(Float, 2),
        "gl_GlobalInvocationID"
        | "gl_LocalInvocationID"
        | "gl_WorkGroupID"
        | "gl_NumWorkGroups" => Ty::Vector(Uint, 3),
        "gl_LocalInvocationIndex" => Ty::Scalar(Uint),
        _ => return None,
    })
}

/// The texture lookup `name`'s coordinate, when it tells a channel's kind.
pub fn coordinate(name: &str) -> Option<Coordinate> {
    get(name)?.coordinate
}

/// Whether `name` is component-wise: its result has the size of its widest argument.
pub fn is_componentwise(name: &str) -> bool {
    get(name).is_some_and(|b| b.returns == Returns::Widest)
}

impl Fold {
    /// The components of the result on constant arguments, and whether they keep the first
    /// argument's scalar kind (else they are floats); `None` for the wrong number of
    /// arguments or a value GLSL leaves undefined (`normalize` of a zero vector).
    pub fn apply(self, a: &[Vec<f64>]) -> Option<(Vec<f64>, bool)> {
        let n = a.first()?.len();
        // A scalar argument applies to every component.
        let at = |k: usize, i: usize| -> f64 { a[k][if a[k].len() == 1 { 0 } else { i }] };
        let map2 = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> {
            let n = a[0].len().max(a[1].len());
            (0..n).map(|i| f(at(0, i), at(1, i))).collect()
        };
        let float = |v: Vec<f64>| Some((v, false));
        let same = |v: Vec<f64>| Some((v, true));
        match (self, a.len()) {
            (Fold::Float1(f), 1) => float(a[0].iter().map(|&x| f(x)).collect()),
            (Fold::Same1(f), 1) => same(a[0].iter().map(|&x| f(x)).collect()),
            (Fold::Atan, 1) => float(a[0].iter().map(|x| x.atan()).collect()),
            (Fold::Atan, 2) => float(map2(&|y, x| y.atan2(x))),
            (Fold::Float2(f), 2) => float(map2(&f)),
            (Fold::Same2(f), 2) => same(map2(&f)),
            (Fold::Clamp, 3) => same(
                (0..n)
                    .map(|i| at(0, i).max(at(1, i)).min(at(2, i)))
                    .collect(),
            ),
            (Fold::Mix, 3) => float(
                (0..n)
                    .map(|i| at(0, i) * (1.0 - at(2, i)) + at(1, i) * at(2, i))
                    .collect(),
            ),
            (Fold::Smoothstep, 3) => float(
                (0..a[2].len())
                    .map(|i| {
                        let t = ((at(2, i) - at(0, i)) / (at(1, i) - at(0, i))).clamp(0.0, 1.0);
                        t * t * (3.0 - 2.0 * t)
                    })
                    .collect(),
            ),
            (Fold::Length, 1) => float(vec![a[0].iter().map(|x| x * x).sum::<f64>().sqrt()]),
            (Fold::Distance, 2) => float(vec![map2(&|x, y| (x - y) * (x - y))
                .iter()
                .sum::<f64>()
                .sqrt()]),
            (Fold::Dot, 2) => float(vec![map2(&|x, y| x * y).iter().sum()]),
            (Fold::Normalize, 1) => {
                let len = a[0].iter().map(|x| x * x).sum::<f64>().sqrt();
                if len <= 0.0 {
                    return None;
                }
                float(a[0].iter().map(|x| x / len).collect())
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_row_per_name() {
        let mut names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "a built-in has two rows");
    }

    #[test]
    fn every_row_is_found_by_its_name_and_nothing_else_is() {
        for b in BUILTINS {
            assert_eq!(get(b.name).map(|g| g.name), Some(b.name));
        }
        for name in ["", "map", "Sin", "sinh_", "texture2", "zzz"] {
            assert!(get(name).is_none(), "{name}");
        }
    }

    #[test]
    fn result_types_follow_the_arguments() {
        use Scalar::*;
        let v = |n| Some(Ty::Vector(Float, n));
        let f = Some(Ty::Scalar(Float));
        assert_eq!(result_type("mix", &[v(3), v(3), f.clone()]), v(3));
        assert_eq!(result_type("step", &[f.clone(), v(2)]), v(2));
        assert_eq!(result_type("dot", &[v(3), v(3)]), f);
        assert_eq!(
            result_type("lessThan", &[v(3), v(3)]),
            Some(Ty::Vector(Bool, 3))
        );
        assert_eq!(
            result_type("outerProduct", &[v(3), v(2)]),
            Some(Ty::Matrix(2, 3))
        );
        assert_eq!(
            result_type("textureSize", &[Some(Ty::Sampler(Dim::D3)), None]),
            Some(Ty::Vector(Int, 3))
        );
        assert_eq!(result_type("texture2D", &[None, v(2)]), v(4));
        assert_eq!(result_type("atomicAdd", &[None, None]), None);
        assert_eq!(result_type("myFunction", &[v(3)]), None);
        assert!(is_componentwise("smoothstep") && !is_componentwise("dot"));
        assert_eq!(coordinate("textureLod"), Some(Coordinate::Sampled));
        assert_eq!(coordinate("texelFetch"), Some(Coordinate::Texel));
        assert_eq!(coordinate("textureSize"), None);
    }

    #[test]
    fn constants_fold_component_wise() {
        let fold = |name: &str, a: &[Vec<f64>]| get(name).and_then(|b| b.fold?.apply(a));
        assert_eq!(
            fold("max", &[vec![1.0, -3.0], vec![0.0]]),
            Some((vec![1.0, 0.0], true))
        );
        assert_eq!(
            fold("atan", &[vec![1.0], vec![0.0]]).unwrap().0[0],
            std::f64::consts::FRAC_PI_2
        );
        assert_eq!(fold("length", &[vec![3.0, 4.0]]), Some((vec![5.0], false)));
        assert_eq!(fold("normalize", &[vec![0.0, 0.0]]), None);
        assert_eq!(
            fold("clamp", &[vec![2.0], vec![0.0], vec![1.0]]),
            Some((vec![1.0], true))
        );
        assert_eq!(fold("pow", &[vec![2.0]]), None);
    }
}
