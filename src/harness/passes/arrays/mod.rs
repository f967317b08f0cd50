//! Arrays: sizes naga does not work out (unsized declarations, local constants), a size
//! leaking to later declarators, whole arrays moved into and out of struct members.

pub mod local_const_array_size;
pub mod split_array_declarators;
pub mod struct_array_members;
pub mod unsized_array_sizes;
