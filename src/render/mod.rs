//! Software rendering of meshes and correspondences to PNG (issue #7).
//!
//! A small CPU rasteriser, no GPU: a camera frames a mesh from
//! [`ViewAngles`] with a [`Projection`], a z-buffered framebuffer draws
//! its triangles with per-vertex colours and normals interpolated
//! barycentrically and lit by a headlight (Lambert + ambient, two-sided),
//! marker dots are shaded sphere impostors, and supersampling anti-aliases
//! the result into an [`Image`] saved as PNG.
//!
//! [`render_pair`] draws a source and a target side by side, the source
//! coloured by position ([`position_colours`]) and the target by those
//! colours carried over by a `p2p_12` map ([`transfer_colours`]), with
//! sparse correspondences as dots of matching colours.

mod camera;
mod colour;
mod image;
mod raster;
mod scene;

pub use camera::{Axis, Projection, ViewAngles};
pub use colour::*;
pub use image::Image;
pub use scene::*;
