//! `bool_vector_ctor`: converts the `bool` in a one-argument vector constructor explicitly,
//! `vec4(a < b)` to `vec4(float(a < b))`.
//!
//! GLSL converts the bool (to 0.0 or 1.0) and then replicates it; naga replicates the bool and
//! builds a `bvec4`, which then fails where a `vec4` is needed ("The type of [..] doesn't match
//! the type stored in [..]"). `float(b)` is the conversion GLSL's constructor performs, made
//! explicit, so the value is the same.
//!
//! A bool vector given to a shorter vector constructor, `vec3(bvec4)`, takes its first
//! components, converted. naga builds no valid conversion for it (passed to a function, the
//! call then finds no overload: "Unknown function"); it converts a bool vector of the same size
//! and truncates a float one, so `vec3(m)` becomes `vec3(vec4(m))`: the same components,
//! converted the same way.

use glsl_lang::ast::{self, ExprData, TypeSpecifierNonArrayData as T};

use crate::harness::passes::{Each, Family, Found, Pass, Start};
use crate::harness::syntax::{self, span};
use crate::harness::types::{Env, Scalar, Ty};

pub const PASS: Pass = Pass {
    name: "bool_vector_ctor",
    family: Family::Operators,
    gap: "`vecN(bool)` replicates the bool instead of converting it",
    start: Start::Each(Each::on(&[]).expr(expr)),
};

/// The scalar of a vector constructor's type, its size, and the prefix of its vector types.
fn scalar_of(t: &T) -> Option<(&'static str, u8, &'static str)> {
    Some(match t {
        T::Vec2 => ("float", 2, ""),
        T::Vec3 => ("float", 3, ""),
        T::Vec4 => ("float", 4, ""),
        T::IVec2 => ("int", 2, "i"),
        T::IVec3 => ("int", 3, "i"),
        T::IVec4 => ("int", 4, "i"),
        T::UVec2 => ("uint", 2, "u"),
        T::UVec3 => ("uint", 3, "u"),
        T::UVec4 => ("uint", 4, "u"),
        T::DVec2 => ("double", 2, "d"),
        T::DVec3 => ("double", 3, "d"),
        T::DVec4 => ("double", 4, "d"),
        _ => return None,
    })
}

fn expr(found: &mut Found, e: &ast::Expr, env: &Env) {
    let ExprData::FunCall(f, args) = &e.content else {
        return;
    };
    let Some(t) = syntax::constructor_type(f) else {
        return;
    };
    let Some((scalar, size, prefix)) = scalar_of(&t.ty.content) else {
        return;
    };
    let [arg] = args.as_slice() else { return };
    if t.array_specifier.is_some() {
        return;
    }
    let convert = match env.type_of(arg) {
        Some(Ty::Scalar(Scalar::Bool)) => scalar.to_string(),
        Some(Ty::Vector(Scalar::Bool, n)) if n > size => format!("{prefix}vec{n}"),
        _ => return,
    };
    let Some(r) = span(arg) else { return };
    if !found.claim(&r) {
        return;
    }
    found.edits.insert(r.start, format!("{convert}("));
    found.edits.insert(r.end, ")");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::passes::testing::{assert_closes, assert_untouched, repro};

    #[test]
    fn closes_vec_from_bool() {
        let out = assert_closes(&PASS, &repro("vec_from_bool"));
        assert!(
            out.contains("fragColor = vec4(float(x > 3.0 || x < -3.0));"),
            "{out}"
        );
    }

    /// `vec3(bvec4)` keeps the first three components: converted at the bool vector's size,
    /// then truncated.
    #[test]
    fn closes_truncating_bool_vector_constructors() {
        let out = assert_closes(&PASS, &repro("bvec_truncating_ctor"));
        assert!(out.contains("shade(vec3(vec4(m)))"), "{out}");
        assert!(out.contains("ivec2 k = ivec2(ivec3(m.xyz));"), "{out}");
        assert_untouched(
            &PASS,
            "#version 450\nvoid main(){ bvec3 m = bvec3(true); vec3 a = vec3(m); vec2 b = vec2(m.xy); }\n",
        );
    }

    #[test]
    fn bool_variables_and_int_vectors() {
        let out = assert_closes(
            &PASS,
            "#version 450\nlayout(location=0) out vec4 o;\nvoid main(){ bool b = gl_FragCoord.x < 8.0; ivec2 v = ivec2(b); o = vec4(vec2(b), vec2(v)); }\n",
        );
        assert!(
            out.contains("ivec2(int(b))") && out.contains("vec2(float(b))"),
            "{out}"
        );
        assert_untouched(
            &PASS,
            "#version 450\nvoid main(){ float a = 1.0; vec4 x = vec4(a < 2.0, 1.0, 0.0, 1.0) + vec4(float(a > 0.0)) + vec4(lessThan(x, x)); }\n",
        );
    }
}
