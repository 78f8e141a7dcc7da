//! Non-rigid 3D shape correspondence by tensor-based optimisation
//! (Remil et al. 2018), with dense maps and the Surface Correspondence
//! Benchmark.

pub mod benchmark;
mod config;
mod dense;
mod error;
mod pipeline;
mod potentials;

pub use config::*;
pub use dense::*;
pub use error::*;
pub use pipeline::*;
pub use potentials::*;
