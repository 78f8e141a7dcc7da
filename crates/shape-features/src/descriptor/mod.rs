//! Point descriptors: the heat kernel signature, the ESF descriptor and the
//! area in front of each tangent plane, and the heat kernel chirality of
//! point triples.

mod chirality;
mod esf;
mod hks;
mod tangent_half_space;

pub use chirality::*;
pub use esf::*;
pub use hks::*;
pub use tangent_half_space::*;
