//! Constants: initializers naga cannot fold, builtins folded out of their domain, and
//! constant arguments WGSL rejects.

pub mod const_builtin_init;
pub mod const_math_domain;
pub mod const_smoothstep_edges;
