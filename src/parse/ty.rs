//! The one model of GLSL types: what a type specifier names, as the analysis, the rules and
//! the harness's gap passes all read it. A type nothing here models is [`Ty::Other`].

use glsl_lang::ast::{self, TypeSpecifierNonArrayData as T};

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
    /// The type of a Shadertoy uniform, from the one table in [`crate::shadertoy`].
    pub fn of_uniform(u: crate::shadertoy::Uniform) -> Ty {
        use crate::shadertoy::UniformType as U;
        let float = || Ty::Scalar(Scalar::Float);
        match u.ty() {
            U::Float => float(),
            U::Int => Ty::Scalar(Scalar::Int),
            U::Vec3 => Ty::Vector(Scalar::Float, 3),
            U::Vec4 => Ty::Vector(Scalar::Float, 4),
            U::FloatArray4 => Ty::Array(Box::new(float()), Some(4)),
            U::Vec3Array4 => Ty::Array(Box::new(Ty::Vector(Scalar::Float, 3)), Some(4)),
        }
    }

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
        let prefix = |s: Scalar| match s {
            Scalar::Float => "",
            Scalar::Int => "i",
            Scalar::Uint => "u",
            Scalar::Bool => "b",
            Scalar::Double => "d",
        };
        Some(match self {
            Ty::Scalar(Scalar::Float) => "float".into(),
            Ty::Scalar(Scalar::Int) => "int".into(),
            Ty::Scalar(Scalar::Uint) => "uint".into(),
            Ty::Scalar(Scalar::Bool) => "bool".into(),
            Ty::Scalar(Scalar::Double) => "double".into(),
            Ty::Vector(s, n) => format!("{}vec{n}", prefix(*s)),
            Ty::Matrix(c, r) if c == r => format!("mat{c}"),
            Ty::Matrix(c, r) => format!("mat{c}x{r}"),
            _ => return None,
        })
    }
}

/// The type a type specifier names, without array brackets.
pub fn from_non_array(t: &ast::TypeSpecifierNonArray) -> Option<Ty> {
    use Scalar::*;
    Some(match &t.content {
        T::Void => Ty::Void,
        T::Bool => Ty::Scalar(Bool),
        T::Int => Ty::Scalar(Int),
        T::UInt => Ty::Scalar(Uint),
        T::Float => Ty::Scalar(Float),
        T::Double => Ty::Scalar(Double),
        T::Vec2 => Ty::Vector(Float, 2),
        T::Vec3 => Ty::Vector(Float, 3),
        T::Vec4 => Ty::Vector(Float, 4),
        T::DVec2 => Ty::Vector(Double, 2),
        T::DVec3 => Ty::Vector(Double, 3),
        T::DVec4 => Ty::Vector(Double, 4),
        T::BVec2 => Ty::Vector(Bool, 2),
        T::BVec3 => Ty::Vector(Bool, 3),
        T::BVec4 => Ty::Vector(Bool, 4),
        T::IVec2 => Ty::Vector(Int, 2),
        T::IVec3 => Ty::Vector(Int, 3),
        T::IVec4 => Ty::Vector(Int, 4),
        T::UVec2 => Ty::Vector(Uint, 2),
        T::UVec3 => Ty::Vector(Uint, 3),
        T::UVec4 => Ty::Vector(Uint, 4),
        T::Mat2 | T::Mat22 => Ty::Matrix(2, 2),
        T::Mat3 | T::Mat33 => Ty::Matrix(3, 3),
        T::Mat4 | T::Mat44 => Ty::Matrix(4, 4),
        T::Mat23 => Ty::Matrix(2, 3),
        T::Mat24 => Ty::Matrix(2, 4),
        T::Mat32 => Ty::Matrix(3, 2),
        T::Mat34 => Ty::Matrix(3, 4),
        T::Mat42 => Ty::Matrix(4, 2),
        T::Mat43 => Ty::Matrix(4, 3),
        T::Sampler2D => Ty::Sampler(Dim::D2),
        T::SamplerCube => Ty::Sampler(Dim::Cube),
        T::Sampler3D => Ty::Sampler(Dim::D3),
        T::Texture2D => Ty::Texture(Dim::D2),
        T::TextureCube => Ty::Texture(Dim::Cube),
        T::Texture3D => Ty::Texture(Dim::D3),
        T::Sampler => Ty::SamplerState,
        T::Sampler1D
        | T::Sampler2DRect
        | T::Sampler1DArray
        | T::Sampler2DArray
        | T::SamplerCubeArray
        | T::Sampler2DShadow
        | T::SamplerCubeShadow => Ty::Sampler(Dim::Other),
        T::TypeName(n) => Ty::Struct(n.0.to_string()),
        T::Struct(s) => Ty::Struct(s.name.as_ref()?.0.to_string()),
        _ => return None,
    })
}
