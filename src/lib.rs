//! sdf-normals: lint, rewrite, compile, verify and measure the normal estimators of Shadertoy
//! raymarching shaders.
//!
//! Data flows: [`source`] (loading, Common-tab composition, the token-level repairs with the
//! byte map back to the user's files) -> [`parse`] (glsl-lang) -> [`analysis`] -> ([`rules`] /
//! [`check`] -> [`printer`] | [`fix`]) -> [`harness`] (over [`naga_front`]: naga's GLSL front
//! end and validator) -> [`emit`] (naga's back ends) -> [`gpu`] (wgpu);
//! [`verify`], [`measure`] and [`server`] sit on top. [`measure`] reuses [`verify`]'s
//! capture-render probe for its camera points.
//!
//! Where it does not flow one way yet (the front-end issue, #12): [`rules`] and [`fix`] import
//! each other (a rule asks `fix` for its fix's applicability). [`printer`] reads [`check`]'s
//! report types.

pub mod analysis;
pub mod check;
pub mod config;
pub mod diagnostic;
pub mod emit;
pub mod fix;
pub mod gpu;
pub mod harness;
pub mod image;
pub mod measure;
pub mod naga_front;
pub mod parse;
pub mod printer;
pub mod rewrite;
pub mod rules;
pub mod server;
pub mod shadertoy;
pub mod source;
pub mod verify;
