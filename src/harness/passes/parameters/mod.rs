//! Parameters: qualifiers naga refuses (`const in`, precision), prototypes without names,
//! sampler parameters, and components of locals passed to `out`/`inout`.

pub mod component_out_args;
pub mod const_params;
pub mod param_precision;
pub mod prototype_param_names;
pub mod sampler_params;
