//! sdf-normals: lint, rewrite, compile, verify and measure the normal estimators of Shadertoy
//! raymarching shaders.
//!
//! Data flows one way: [`source`] -> [`parse`] -> analysis -> (diagnostics | rewrite) ->
//! harness -> naga -> wgpu.

pub mod diagnostic;
pub mod emit;
pub mod harness;
pub mod parse;
pub mod printer;
pub mod shadertoy;
pub mod source;
