//! The Princeton Surface Correspondence Benchmark: reading its pair lists,
//! ground truth and stored results, evaluating maps by its protocol, and
//! plotting cumulative error curves.

mod error;
mod evaluate;
mod plot;
mod scb;

pub use error::*;
pub use evaluate::*;
pub use plot::*;
pub use scb::*;
