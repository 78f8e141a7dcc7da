//! Dense maps from sparse correspondences: functional maps (Ovsjanikov et
//! al. 2012) with the orientation-preserving term of Ren et al. 2018,
//! refined by ZoomOut (Melzi et al. 2019).
//!
//! Directions follow `docs/conventions.md`: shape 1 is the source, shape 2
//! the target; `p2p_12[v1] = v2`; `fmap_12` is `k2 x k1` and takes
//! coefficients of source functions to coefficients of target functions.
//! All spectral quantities are taken on unit-area copies of the shapes
//! ([`SpectralShape`]), which makes every result scale invariant.
//!
//! - [`dense_map`]: the one-shot stage (correspondences to `p2p_12`).
//! - [`correspondence_descriptors`], [`functional_map_from_descriptors`]:
//!   the initial functional map.
//! - [`zoomout`], [`p2p_from_fmap`], [`fmap_from_p2p`]: refinement and
//!   conversions.
//! - [`orientation_score`]: detects a reflected map; [`heat_kernel_energy`]:
//!   how well a map preserves local intrinsic geometry;
//!   [`front_back_energy`]: whether it keeps the two faces of thin parts;
//!   [`map_coverage`]: how much of the target it leaves without preimages.
//! - [`intrinsic_reflection`], [`repair_mirroring`]: a shape's left-right
//!   self-map, and the repair of whole and partial mirror flips with it;
//!   [`intrinsic_rotation`]: its orientation-preserving self-map.
//! - [`repair_tears`]: maps again the small parts a map cuts off from the
//!   rest (a hand sent to the other hand).
//! - [`nearest_rows`]: blocked exact nearest neighbours.

mod error;
mod fmap;
mod map;
mod nearest;
pub(crate) mod orientation;
mod quality;
mod repair;
mod shape;
mod symmetry;
mod tears;
mod zoomout;

pub use error::*;
pub use fmap::*;
pub use map::*;
pub use nearest::*;
pub use orientation::{orientation_field, orientation_score};
pub(crate) use quality::MapEnergy;
pub use quality::{front_back_energy, heat_kernel_energy, map_coverage};
pub use repair::*;
pub use shape::*;
pub use symmetry::*;
pub use tears::*;
pub use zoomout::*;
