//! GLSL's types: the one model every reader of a pass shares (the analysis, the rules, the
//! harness's gap passes), and the names that spell the built-in ones. A type nothing here
//! models is [`Ty::Other`]. The front end maps glsl-lang's type specifiers onto this model
//! ([`crate::parse::ty::from_non_array`]).

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Scalar {
    Bool,
    Int,
    Uint,
    Float,
    Double,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dim {
    D2,
    Cube,
    D3,
    Other,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Ty {
    Void,
    Scalar(Scalar),
    Vector(Scalar, u8),
    /// Columns, rows.
    Matrix(u8, u8),
    Array(Box<Ty>, Option<usize>),
    Struct(String),
    Sampler(Dim),
    Texture(Dim),
    /// A separate `sampler` object.
    SamplerState,
    /// Anything else (images, atomic counters, a field the reader could not type), by name.
    Other(String),
}

impl Ty {
    /// Scalar kind and component count of a scalar or vector (`None` for other types).
    pub fn components(&self) -> Option<(Scalar, usize)> {
        match self {
            Ty::Scalar(s) => Some((*s, 1)),
            Ty::Vector(s, n) => Some((*s, *n as usize)),
            _ => None,
        }
    }

    pub fn is_vec3(&self) -> bool {
        matches!(self, Ty::Vector(Scalar::Float, 3))
    }

    /// The scalar (`n == 1`) or vector of `n` components.
    pub fn numeric(scalar: Scalar, n: usize) -> Ty {
        if n == 1 {
            Ty::Scalar(scalar)
        } else {
            Ty::Vector(scalar, n as u8)
        }
    }

    pub fn scalar(&self) -> Option<Scalar> {
        match self {
            Ty::Scalar(s) | Ty::Vector(s, _) => Some(*s),
            Ty::Matrix(..) => Some(Scalar::Float),
            _ => None,
        }
    }

    /// Number of components of a scalar or vector.
    pub fn size(&self) -> Option<u8> {
        match self {
            Ty::Scalar(_) => Some(1),
            Ty::Vector(_, n) => Some(*n),
            _ => None,
        }
    }

    pub fn with_scalar(&self, s: Scalar) -> Ty {
        match self {
            Ty::Scalar(_) => Ty::Scalar(s),
            Ty::Vector(_, n) => Ty::Vector(s, *n),
            other => other.clone(),
        }
    }

    /// GLSL spelling of scalars, vectors and matrices.
    pub fn glsl(&self) -> Option<String> {
        Some(match self {
            Ty::Scalar(s) => scalar_name(*s).to_string(),
            Ty::Vector(s, n) => format!("{}vec{n}", vector_prefix(*s)),
            Ty::Matrix(c, r) if c == r => format!("mat{c}"),
            Ty::Matrix(c, r) => format!("mat{c}x{r}"),
            _ => return None,
        })
    }
}

/// The scalar types' names, and the prefix of their vectors (`ivec3`).
const SCALARS: [(Scalar, &str, &str); 5] = [
    (Scalar::Bool, "bool", "b"),
    (Scalar::Int, "int", "i"),
    (Scalar::Uint, "uint", "u"),
    (Scalar::Float, "float", ""),
    (Scalar::Double, "double", "d"),
];

fn scalar_name(s: Scalar) -> &'static str {
    SCALARS.iter().find(|r| r.0 == s).map_or("float", |r| r.1)
}

fn vector_prefix(s: Scalar) -> &'static str {
    SCALARS.iter().find(|r| r.0 == s).map_or("", |r| r.2)
}

/// The opaque types by name: combined samplers, separate textures and the sampler object.
/// Integer samplers (`isampler2D`), shadow and array samplers, images and atomic counters
/// exist as well but are read as [`Ty::Other`] or [`Dim::Other`] (see [`named`]).
const OPAQUE: [(&str, Ty); 7] = [
    ("sampler2D", Ty::Sampler(Dim::D2)),
    ("samplerCube", Ty::Sampler(Dim::Cube)),
    ("sampler3D", Ty::Sampler(Dim::D3)),
    ("texture2D", Ty::Texture(Dim::D2)),
    ("textureCube", Ty::Texture(Dim::Cube)),
    ("texture3D", Ty::Texture(Dim::D3)),
    ("sampler", Ty::SamplerState),
];

/// Shapes of the sampler, texture and image families (`sampler2DArrayShadow`), after the
/// family name and an optional `i`/`u` prefix.
const OPAQUE_SHAPES: [&str; 14] = [
    "1D",
    "2D",
    "3D",
    "Cube",
    "2DRect",
    "1DArray",
    "2DArray",
    "CubeArray",
    "Buffer",
    "2DMS",
    "2DMSArray",
    "1DShadow",
    "2DShadow",
    "CubeShadow",
];

/// The built-in type a name spells (`vec3`, `mat4x3`, `dvec2`, `sampler2D`, `void`), or `None`
/// for any other name. A type GLSL has and this model does not follow is [`Ty::Other`] (or a
/// sampler of [`Dim::Other`]).
pub fn named(name: &str) -> Option<Ty> {
    if name == "void" {
        return Some(Ty::Void);
    }
    if let Some(&(s, ..)) = SCALARS.iter().find(|r| r.1 == name) {
        return Some(Ty::Scalar(s));
    }
    if let Some((_, t)) = OPAQUE.iter().find(|(n, _)| *n == name) {
        return Some(t.clone());
    }
    if let Some((prefix, n)) = name.split_once("vec") {
        let &(s, ..) = SCALARS.iter().find(|r| r.2 == prefix)?;
        let n: u8 = match n {
            "2" => 2,
            "3" => 3,
            "4" => 4,
            _ => return None,
        };
        return Some(Ty::Vector(s, n));
    }
    if let Some(shape) = name.strip_prefix("mat") {
        return matrix_shape(shape).map(|(c, r)| Ty::Matrix(c, r));
    }
    if let Some(shape) = name.strip_prefix("dmat") {
        return matrix_shape(shape).map(|_| Ty::Other(name.to_string()));
    }
    for family in ["sampler", "texture", "image"] {
        let rest = name
            .strip_prefix(family)
            .or_else(|| name.strip_prefix('i')?.strip_prefix(family))
            .or_else(|| name.strip_prefix('u')?.strip_prefix(family));
        let Some(rest) = rest else { continue };
        let shape = rest.strip_suffix("Shadow").unwrap_or(rest);
        if OPAQUE_SHAPES.contains(&rest) || OPAQUE_SHAPES.contains(&shape) {
            return Some(if family == "sampler" && name.starts_with("sampler") {
                Ty::Sampler(Dim::Other)
            } else {
                Ty::Other(name.to_string())
            });
        }
    }
    (name == "atomic_uint").then(|| Ty::Other(name.to_string()))
}

/// `2`, `3`, `4` or `CxR` with each of 2 to 4: columns and rows.
fn matrix_shape(shape: &str) -> Option<(u8, u8)> {
    let dim = |s: &str| match s {
        "2" => Some(2u8),
        "3" => Some(3),
        "4" => Some(4),
        _ => None,
    };
    match shape.split_once('x') {
        Some((c, r)) => Some((dim(c)?, dim(r)?)),
        None => dim(shape).map(|n| (n, n)),
    }
}

/// Whether `name` is a built-in type that a variable can have (any but `void`).
pub fn is_value_type_name(name: &str) -> bool {
    named(name).is_some_and(|t| t != Ty::Void)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_spell_every_shape() {
        use Scalar::*;
        for (name, ty) in [
            ("float", Ty::Scalar(Float)),
            ("uint", Ty::Scalar(Uint)),
            ("vec3", Ty::Vector(Float, 3)),
            ("ivec2", Ty::Vector(Int, 2)),
            ("bvec4", Ty::Vector(Bool, 4)),
            ("dvec2", Ty::Vector(Double, 2)),
            ("mat3", Ty::Matrix(3, 3)),
            ("mat4x3", Ty::Matrix(4, 3)),
            ("mat2x4", Ty::Matrix(2, 4)),
            ("samplerCube", Ty::Sampler(Dim::Cube)),
            ("sampler2DShadow", Ty::Sampler(Dim::Other)),
            ("texture3D", Ty::Texture(Dim::D3)),
            ("isampler2D", Ty::Other("isampler2D".into())),
            ("dmat3x2", Ty::Other("dmat3x2".into())),
        ] {
            assert_eq!(named(name), Some(ty.clone()), "{name}");
            if let Some(spelled) = ty.glsl() {
                assert_eq!(spelled, name);
            }
        }
        for not in [
            "vec",
            "vec5",
            "mat5",
            "mat2x",
            "xvec3",
            "samplerFoo",
            "light",
            "Vec3",
        ] {
            assert_eq!(named(not), None, "{not}");
        }
        assert!(!is_value_type_name("void") && is_value_type_name("mat4x3"));
    }
}
