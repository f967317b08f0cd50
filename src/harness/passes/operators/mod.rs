//! Operators and constructors naga reads otherwise than GLSL (`vecN(bool)`, `-uint`,
//! `ivec % int`, `==` on structs, a constructor starting a `for` condition).

pub mod bool_vector_ctor;
pub mod for_condition_parens;
pub mod int_vector_mod;
pub mod struct_equality;
pub mod uint_negate;
