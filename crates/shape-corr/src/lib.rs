#![doc = include_str!("../README.md")]

pub mod benchmark;
mod config;
mod dense;
mod error;
mod pipeline;
mod potentials;
mod refine;
mod shape;

pub use config::*;
pub use dense::*;
pub use error::*;
pub use pipeline::*;
pub use potentials::*;
pub use refine::*;
pub use shape::*;
