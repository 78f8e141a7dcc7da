#![doc = include_str!("../README.md")]

mod descriptor;
mod error;
mod geodesic;
mod laplacian;
mod mesh;
mod sampling;
mod spectrum;
pub mod vec3;

pub use descriptor::*;
pub use error::{MeshError, SolverError};
pub use geodesic::*;
pub use laplacian::*;
pub use mesh::*;
pub use sampling::*;
pub use spectrum::*;
