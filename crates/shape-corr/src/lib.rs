#![doc = include_str!("../README.md")]

mod agreement;
pub mod benchmark;
/// The generic matching crate, re-exported for custom potentials.
pub use hypermatch_core;
/// The geometry crate, re-exported so that `shape-corr` alone is enough to
/// read meshes and build inputs.
pub use shape_features;
mod config;
mod dense;
mod dense_stage;
mod error;
mod pipeline;
mod potentials;
mod refine;
mod shape;

pub use agreement::*;
pub use config::*;
pub use dense::*;
pub use dense_stage::{DenseCorrespondence, MapOrigin};
pub use error::*;
pub use pipeline::*;
pub use potentials::*;
pub use refine::*;
pub use shape::*;
