//! What the tool knows about GLSL and Shadertoy, in one place below everything that reads a
//! pass: the front end, the analysis, the rewrites, the harness and `measure` all ask here.
//!
//! - the model of GLSL types and the names of the built-in ones ([`ty`]);
//! - the built-in functions, one row each: result type, constant folding, how a texture
//!   lookup's coordinate tells a channel's kind ([`builtins`]);
//! - swizzles such as `p.xzy` ([`swizzle`]);
//! - the uniforms and channels a pass reads, their types and layout ([`shadertoy`]);
//! - the `ZERO` idiom, `min(iFrame, 0)` ([`zero`]);
//! - the one writer of numbers, in messages and in the GLSL the tool writes ([`float`]).

pub mod builtins;
pub mod float;
pub mod shadertoy;
pub mod swizzle;
pub mod ty;
pub mod webgl2;
pub mod zero;
