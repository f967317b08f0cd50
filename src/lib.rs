//! sdf-normals: lint, rewrite, compile, verify and measure the normal estimators of Shadertoy
//! raymarching shaders.
//!
//! Data flows one way (`tests/layering.rs` holds every module to it): [`glsl`] (what the tool
//! knows about GLSL and Shadertoy: types, built-ins, swizzles, the inputs, the `ZERO` idiom,
//! the number writer; everything below reads it) -> [`source`] (loading,
//! Common-tab composition, the named repairs glsl-lang needs, with the byte map back to the
//! user's files; [`source::edit`], the one edit type) -> [`parse`] (glsl-lang; [`parse::visit`],
//! the one traversal; [`parse::ty`], the one model of GLSL types) -> [`analysis`] ->
//! [`rewrite`] (the rewrites `fix` makes, planned once per file, and their proof) -> [`rules`]
//! (each finding with its [`diagnostic::Fix`]: the edit and its applicability) -> [`check`] ->
//! [`printer`] | [`fix`] (proves and applies the fixes the findings check reports carry).
//! Beside them, [`harness`] (the Vulkan harness and naga's gap passes, over [`naga_front`]:
//! naga's GLSL front end and validator, and WGSL's uniformity analysis on its module) ->
//! [`emit`] (naga's back ends) -> [`gpu`] (wgpu).
//! [`verify`], [`measure`] and [`server`] sit on top; [`measure`] reuses [`verify`]'s
//! capture-render probe for its camera points. [`glsl::shadertoy`] is the one table of
//! Shadertoy's inputs.
//!
//! Where a file is parsed, always by [`parse::parse_text`] (the one call of glsl-lang):
//! `check` and `fix` once; `emit` not at all while naga accepts the pass as written, else the
//! front end parses the harness's code (the pass and its `main()`, never the generated
//! declarations) once, and again per round of gap passes (see [`harness`]); `verify` and
//! `measure` parse for the analysis and build a harness, which parses only when naga needs
//! the gap passes.

pub mod analysis;
pub mod browser;
pub mod check;
pub mod config;
pub mod diagnostic;
pub mod emit;
pub mod fix;
pub mod glsl;
pub mod gpu;
pub mod harness;
pub mod image;
pub mod measure;
pub mod multipass;
pub mod naga_front;
pub mod parse;
pub mod printer;
pub mod rewrite;
pub mod rules;
pub mod server;
pub mod source;
pub mod verify;

/// The path [`glsl::shadertoy`] had before it joined the other GLSL facts, kept so that code
/// written against it still builds; new code names `glsl::shadertoy`.
#[doc(hidden)]
pub use glsl::shadertoy;
