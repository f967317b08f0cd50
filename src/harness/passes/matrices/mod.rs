//! Matrices: `mat2(vec4)`, two-row matrices in structs, and stores to a swizzle of a column.

pub mod mat2_from_vec4;
pub mod matrix_column_store;
pub mod struct_matrix_columns;
