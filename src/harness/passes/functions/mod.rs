//! Functions: their order, their returns, code after a jump, and prototypes never defined.

pub mod function_order;
pub mod implicit_return;
pub mod prototype_returns;
pub mod unreachable_calls;
