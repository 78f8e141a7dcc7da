//! Point descriptors: the heat kernel signature and the ESF descriptor.

mod esf;
mod hks;

pub use esf::*;
pub use hks::*;
