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
//!
//! Features: `native` (the default) compiles everything that needs an operating system
//! ([`gpu`], [`verify`], [`measure`], [`server`], [`browser`], [`image`], the filesystem
//! paths, the worker threads). Without it the library is `check`, `fix` (with its proof) and
//! `emit` over text, and builds for `wasm32-unknown-unknown`; `wasm` adds the C ABI the
//! playground page calls (`wasm`, see docs/playground.md).

pub mod analysis;
#[cfg(feature = "native")]
pub mod browser;
pub mod check;
pub mod config;
pub mod diagnostic;
pub mod emit;
pub mod fix;
pub mod glsl;
#[cfg(feature = "native")]
pub mod gpu;
pub mod harness;
#[cfg(feature = "native")]
pub mod image;
#[cfg(feature = "native")]
pub mod measure;
pub mod multipass;
pub mod naga_front;
pub mod parse;
pub mod printer;
pub mod rewrite;
pub mod rules;
#[cfg(feature = "native")]
pub mod server;
pub mod source;
#[cfg(feature = "native")]
pub mod verify;
// Also under test, so that the native `cargo test` covers what the page calls.
#[cfg(any(feature = "wasm", test))]
pub mod wasm;

/// The path [`glsl::shadertoy`] had before it joined the other GLSL facts, kept so that code
/// written against it still builds; new code names `glsl::shadertoy`.
#[doc(hidden)]
pub use glsl::shadertoy;
