//! One printer per output format, all reading the same [`Diagnostic`](crate::diagnostic::Diagnostic)s.

pub mod diff;
pub mod human;
pub mod json;
