//! Sparse symmetric affinity tensors over an assignment space.

mod builder;
mod contraction;
mod grouped;
mod storage;

pub use builder::*;
pub use contraction::*;
pub use storage::*;

pub(crate) use grouped::GroupedTensor;
pub(crate) use storage::{check_space, check_value};
