//! Triangle meshes: the validated type, file formats, hygiene, topology and
//! generated primitives.

mod articulated;
mod hygiene;
mod io;
mod orientation;
mod primitives;
mod topology;
mod types;

pub(crate) use crate::vec3::{cross, dot, norm, sub};
pub use articulated::{ARTICULATED_JOINTS, articulated_figure, articulated_figure_from};
pub use hygiene::*;
pub use io::*;
pub use orientation::{consistently_oriented, faces_to_flip};
pub use primitives::{cylinder, geodesic_sphere, grid, icosphere, torus};
pub use topology::Adjacency;
pub use types::TriMesh;
