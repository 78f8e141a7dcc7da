//! Geodesic distances on meshes: Dijkstra on the edge graph, the heat method,
//! and geodesic farthest point sampling.

mod dijkstra;
mod farthest_point;
mod heat;

pub use dijkstra::*;
pub use farthest_point::*;
pub use heat::*;
