//! `measure`: the speed/accuracy trade of normal estimators on the user's own scene.
//!
//! For the scene's SDF (as its normal function calls it), every estimator form runs on the
//! device at a sweep of epsilons at surface points found by sphere tracing, against a
//! reference normal computed in f64. Each form's compile and run time is measured cold, side
//! by side. The extremes test the scene far from the origin, at sharp edges and at degenerate
//! gradients. The recommendation is the cheapest estimator meeting `--max-error`.
//!
//! The pieces, one concept each: [`target`] (which SDF, and the user's normal), [`call_locals`]
//! (the normal's own variables its SDF call passes), [`estimators`]
//! (the forms as GLSL), [`candidates`] (the epsilons), [`probe_shader`] (the compute and
//! fragment harness: the one place to switch to `harness` + `emit`), [`rays`] and [`trace`]
//! (surface points), [`interp`] and [`reference`](mod@reference) (the f64 reference), [`reference_gpu`] (the
//! f32 fallback), [`select_reference`] (which one), [`evaluate`] and [`jobs`] (running probes),
//! [`sweep`] (every form at every epsilon), [`current`] (the user's own normal), [`stats`],
//! [`cost`], [`extremes`], [`translate`] and [`degenerate`] (the stability cases),
//! [`recommend`], [`report`], [`table`] and [`plot`] with [`pixel_font`] (output), [`run`] (the
//! whole measurement).

pub mod call_locals;
pub mod camera;
pub mod candidates;
pub mod cost;
pub mod current;
pub mod degenerate;
pub mod error;
pub mod estimators;
pub mod evaluate;
pub mod extremes;
pub mod geometry;
pub mod interp;
pub mod jobs;
pub mod options;
pub mod pixel_font;
pub mod plot;
pub mod probe_shader;
pub mod progress;
pub mod rays;
pub mod recommend;
pub mod reference;
pub mod reference_gpu;
pub mod report;
pub mod run;
pub mod select_reference;
pub mod stats;
pub mod sweep;
pub mod table;
pub mod target;
pub mod trace;
pub mod translate;

pub use error::MeasureError;
pub use progress::{NoProgress, Progress};
pub use report::Report;
pub use run::{measure, MeasureOptions, PointsSource, ReferenceChoice, Runners};
pub use target::{load_scene, Scene, SdfChoice};
