#![doc = include_str!("../README.md")]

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
