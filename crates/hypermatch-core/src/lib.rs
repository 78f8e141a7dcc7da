#![doc = include_str!("../README.md")]

mod ascent;
mod assignment;
mod error;
mod higher_order;
mod potential;
mod power_iteration;
mod retrieval;
mod sinkhorn;
mod tensor;

pub use ascent::*;
pub use assignment::*;
pub use error::*;
pub use higher_order::*;
pub use potential::*;
pub use power_iteration::*;
pub use sinkhorn::*;
pub use tensor::*;

/// The floating-point types hypermatch-core computes in (`f32`, `f64`).
///
/// `f32` halves the memory of large tensors; `f64` is the safe default.
///
/// # Example
///
/// ```
/// fn half<T: hypermatch_core::Real>(x: T) -> T {
///     x / (T::one() + T::one())
/// }
/// assert_eq!(half(3.0f32), 1.5);
/// ```
pub trait Real:
    num_traits::Float
    + num_traits::FromPrimitive
    + Send
    + Sync
    + std::fmt::Debug
    + std::iter::Sum
    + 'static
{
}

impl<T> Real for T where
    T: num_traits::Float
        + num_traits::FromPrimitive
        + Send
        + Sync
        + std::fmt::Debug
        + std::iter::Sum
        + 'static
{
}
