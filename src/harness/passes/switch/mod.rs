//! `switch` statements: an empty last label, a case falling through (which naga's WGSL writer
//! cannot write), a case that ends in a jump yet counts as falling through.

pub mod switch_case_terminators;
pub mod switch_empty_tail;
pub mod switch_fallthrough;
