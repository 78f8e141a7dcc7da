//! Point descriptors: the heat kernel signature and the ESF descriptor, and
//! the heat kernel chirality of point triples.

mod chirality;
mod esf;
mod hks;

pub use chirality::*;
pub use esf::*;
pub use hks::*;
