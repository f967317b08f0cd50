//! Names: GLSL 4.x keywords used as names, a parameter named like a channel, and loose
//! uniforms, all legal in WebGL2.

pub mod channel_params;
pub mod keyword_idents;
pub mod loose_uniforms;
