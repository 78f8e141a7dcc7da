//! Geometry for shape correspondence: triangle meshes, the Laplace-Beltrami
//! spectrum, the heat kernel signature, geodesic distances, surface sampling
//! and the ESF descriptor.
//!
//! Everything here is `f64` and works on a validated [`TriMesh`].

mod descriptor;
mod error;
mod geodesic;
mod laplacian;
mod mesh;
mod sampling;
mod spectrum;

pub use descriptor::*;
pub use error::{MeshError, SolverError};
pub use geodesic::*;
pub use laplacian::*;
pub use mesh::*;
pub use sampling::*;
pub use spectrum::*;
