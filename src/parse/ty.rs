//! What a glsl-lang type specifier names, in the one model of GLSL types
//! ([`crate::glsl::ty`]) that the analysis, the rules and the harness's gap passes all read.

use glsl_lang::ast::{self, TypeSpecifierNonArrayData as T};

pub use crate::glsl::ty::{Dim, Scalar, Ty};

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
