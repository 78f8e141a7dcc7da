//! The Ensemble of Shape Functions (ESF) global descriptor of a point cloud.
//!
//! Wohlkinger & Vincze, "Ensemble of shape functions for 3D object
//! classification", IEEE ROBIO 2011, as implemented by PCL's
//! `pcl::ESFEstimation` (`features/include/pcl/features/impl/esf.hpp`).
//!
//! Outline (PCL's `computeFeature`):
//! 1. `scale_points_unit_sphere`: centre the cloud on its centroid and scale
//!    it so that the farthest point lies at distance `grid_size / 2`.
//! 2. `voxelize9`: mark the voxel of every point and its 26 neighbours in a
//!    `grid_size^3` occupancy grid (here a bitset, dilated with word
//!    operations instead of 27 writes per point; the result is the same).
//! 3. `computeESF`: draw `samples` random triples of distinct points (redrawn
//!    when the triangle is degenerate), trace the three sides through the
//!    grid with a 3-D Bresenham walk (`lci`) and count occupied voxels, which
//!    classifies every side (and every triangle) as lying *in* the surface,
//!    *out* of it, or *mixed*; accumulate D2 (side lengths), the D2
//!    occupancy ratio of mixed sides, D3 (square root of the triangle area)
//!    and A3 (angles) into ten 64-bin histograms, weight them and normalise
//!    the concatenation to sum 1.

use crate::SolverError;
use crate::vec3::{norm, sub};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::f64::consts::FRAC_PI_2;

/// Number of bins of each of the ten ESF histograms.
pub const ESF_HISTOGRAM_BINS: usize = 64;

/// Length of the ESF descriptor: ten histograms of [`ESF_HISTOGRAM_BINS`] bins.
pub const ESF_DESCRIPTOR_LEN: usize = 10 * ESF_HISTOGRAM_BINS;

/// Random triples drawn per requested sample before [`esf_descriptor`]
/// gives up on a degenerate (coincident or collinear) cloud. PCL retries
/// forever; on a surface cloud fewer than 1 % of the draws are rejected.
const MAX_DRAWS_PER_SAMPLE: usize = 100;

/// Triangles with `s (s - a) (s - b) (s - c)` (Heron's squared area, in voxel
/// units) at or below this value are redrawn, as in PCL.
const MIN_SQUARED_AREA: f64 = 0.001;

/// A side with at most this many occupied voxels lies *out* of the surface
/// (PCL's `lci`).
const OUT_MAX_OCCUPIED: usize = 7;

/// A triangle whose three sides have at most this many occupied voxels in
/// total lies *out* of the surface (PCL's `computeESF`: `vxlcnt_sum <= 21`).
const TRIANGLE_OUT_MAX_OCCUPIED: usize = 21;

/// A triangle whose sides miss fewer than this many voxels in total lies *in*
/// the surface (PCL's `computeESF`: `p_cnt - vxlcnt_sum < 4`).
const TRIANGLE_IN_MAX_EMPTY: usize = 4;

/// Parameters of [`esf_descriptor`].
///
/// The defaults are PCL's fixed values (20,000 triangles, a 64^3 grid) and
/// seed 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EsfParams {
    /// Number of accepted random point triples (triangles). Each contributes
    /// one D3 value, three A3 angles and three D2 sides. Must be at least 1;
    /// default 20,000 (PCL's `sample_size`). The histograms' sampling noise
    /// falls as `1 / sqrt(samples)`.
    pub samples: usize,
    /// Voxels per side of the occupancy grid used for the in/out/mixed
    /// classification. Must be even and in `4..=256`; default 64 (PCL's
    /// `GRIDSIZE`). The classification thresholds (7, 21, 4 voxels) are PCL's
    /// constants, tuned for 64.
    pub grid_size: usize,
    /// Seed of the random generator (PCG-64 MCG) that draws the triples. The
    /// descriptor is a deterministic function of the points and the
    /// parameters.
    pub seed: u64,
}

impl Default for EsfParams {
    fn default() -> Self {
        Self {
            samples: 20_000,
            grid_size: 64,
            seed: 0,
        }
    }
}

/// One of the ten 64-bin histograms of an [`EsfDescriptor`], in the order in
/// which PCL concatenates them (the order of [`EsfHistogram::ALL`]).
///
/// "In", "out" and "mixed" say whether a line (or all three sides of a
/// triangle) runs through occupied voxels of the cloud, through empty space,
/// or through both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EsfHistogram {
    /// A3: angles of triangles lying in the surface, weighted by the voxel
    /// length of the opposite side. Bins 0..64.
    A3In,
    /// A3 of triangles lying out of the surface. Bins 64..128.
    A3Out,
    /// A3 of mixed triangles. Bins 128..192.
    A3Mixed,
    /// D3: square roots of the areas of triangles in the surface. Bins 192..256.
    D3In,
    /// D3 of triangles out of the surface. Bins 256..320.
    D3Out,
    /// D3 of mixed triangles. Bins 320..384.
    D3Mixed,
    /// D2: lengths of point-pair lines lying in the surface. Bins 384..448.
    D2In,
    /// D2 of lines out of the surface. Bins 448..512.
    D2Out,
    /// D2 of mixed lines. Bins 512..576.
    D2Mixed,
    /// Fraction of occupied voxels along each mixed line (PCL's `h_mix_ratio`).
    /// Bins 576..640.
    D2Ratio,
}

impl EsfHistogram {
    /// The ten histograms in PCL's output order.
    pub const ALL: [Self; 10] = [
        Self::A3In,
        Self::A3Out,
        Self::A3Mixed,
        Self::D3In,
        Self::D3Out,
        Self::D3Mixed,
        Self::D2In,
        Self::D2Out,
        Self::D2Mixed,
        Self::D2Ratio,
    ];

    /// Index of the first bin of this histogram in the 640-bin descriptor.
    ///
    /// # Example
    /// ```
    /// use shape_features::EsfHistogram;
    /// assert_eq!(EsfHistogram::A3In.offset(), 0);
    /// assert_eq!(EsfHistogram::D2Ratio.offset(), 576);
    /// ```
    pub const fn offset(self) -> usize {
        self as usize * ESF_HISTOGRAM_BINS
    }

    /// PCL's weight of this histogram before the final normalisation (the
    /// `weights` array of `computeESF`, times the extra `0.5` PCL applies to
    /// D2-in and D2-ratio).
    pub const fn weight(self) -> f64 {
        match self {
            Self::A3In | Self::A3Out | Self::A3Mixed | Self::D3In | Self::D3Out | Self::D2In => 0.5,
            Self::D3Mixed | Self::D2Ratio => 1.0,
            Self::D2Out | Self::D2Mixed => 2.0,
        }
    }
}

/// A 640-bin ESF descriptor: ten weighted 64-bin histograms, normalised to
/// sum 1, in PCL's order (see [`EsfHistogram`]).
#[derive(Clone, Debug, PartialEq)]
pub struct EsfDescriptor {
    histogram: [f64; ESF_DESCRIPTOR_LEN],
    draws: usize,
}

impl EsfDescriptor {
    /// All 640 bins, in PCL's order; they sum to 1.
    pub fn as_slice(&self) -> &[f64] {
        &self.histogram
    }

    /// All 640 bins as an array.
    pub fn as_array(&self) -> &[f64; ESF_DESCRIPTOR_LEN] {
        &self.histogram
    }

    /// The 64 bins of one histogram.
    pub fn histogram(&self, which: EsfHistogram) -> &[f64] {
        &self.histogram[which.offset()..which.offset() + ESF_HISTOGRAM_BINS]
    }

    /// A3 of triangles in the surface ([`EsfHistogram::A3In`]).
    pub fn a3_in(&self) -> &[f64] {
        self.histogram(EsfHistogram::A3In)
    }

    /// A3 of triangles out of the surface ([`EsfHistogram::A3Out`]).
    pub fn a3_out(&self) -> &[f64] {
        self.histogram(EsfHistogram::A3Out)
    }

    /// A3 of mixed triangles ([`EsfHistogram::A3Mixed`]).
    pub fn a3_mixed(&self) -> &[f64] {
        self.histogram(EsfHistogram::A3Mixed)
    }

    /// D3 of triangles in the surface ([`EsfHistogram::D3In`]).
    pub fn d3_in(&self) -> &[f64] {
        self.histogram(EsfHistogram::D3In)
    }

    /// D3 of triangles out of the surface ([`EsfHistogram::D3Out`]).
    pub fn d3_out(&self) -> &[f64] {
        self.histogram(EsfHistogram::D3Out)
    }

    /// D3 of mixed triangles ([`EsfHistogram::D3Mixed`]).
    pub fn d3_mixed(&self) -> &[f64] {
        self.histogram(EsfHistogram::D3Mixed)
    }

    /// D2 of lines in the surface ([`EsfHistogram::D2In`]).
    pub fn d2_in(&self) -> &[f64] {
        self.histogram(EsfHistogram::D2In)
    }

    /// D2 of lines out of the surface ([`EsfHistogram::D2Out`]).
    pub fn d2_out(&self) -> &[f64] {
        self.histogram(EsfHistogram::D2Out)
    }

    /// D2 of mixed lines ([`EsfHistogram::D2Mixed`]).
    pub fn d2_mixed(&self) -> &[f64] {
        self.histogram(EsfHistogram::D2Mixed)
    }

    /// Occupied fraction of mixed lines ([`EsfHistogram::D2Ratio`]).
    pub fn d2_ratio(&self) -> &[f64] {
        self.histogram(EsfHistogram::D2Ratio)
    }

    /// Random triples drawn, including the ones redrawn because two indices
    /// coincided or the triangle was degenerate (at least `samples`).
    pub fn draws(&self) -> usize {
        self.draws
    }
}

/// The 640-bin Ensemble of Shape Functions descriptor of a point cloud.
///
/// Wohlkinger & Vincze, "Ensemble of shape functions for 3D object
/// classification", IEEE ROBIO 2011. Follows PCL's `pcl::ESFEstimation`
/// (`computeFeature`, `scale_points_unit_sphere`, `voxelize9`, `computeESF`,
/// `lci`) step by step: the cloud is centred on its centroid and scaled so
/// that its farthest point lies at `grid_size / 2`; every point marks its
/// voxel and the 26 neighbours; `samples` random triples of distinct points
/// are drawn, redrawn when Heron's `s (s-a) (s-b) (s-c) <= 0.001` (voxel
/// units); each side is walked voxel by voxel with PCL's 3-D Bresenham and
/// classified *in* (all visited voxels but one occupied), *out* (at most 7
/// occupied) or *mixed*; a triangle is *out* if its sides meet at most 21
/// occupied voxels, *in* if they miss fewer than 4, else *mixed*. The bins
/// are PCL's: D2 `round(63 d / max d)`, D3 `round(63 sqrt(area) / max)`,
/// A3 `round(63 acos|cos| / (pi/2))` weighted by the voxel count of the
/// opposite side over 32, ratio `round(63 occupied / visited)` of mixed
/// sides; the ten histograms are weighted ([`EsfHistogram::weight`]),
/// concatenated in PCL's order ([`EsfHistogram::ALL`]) and normalised to sum 1.
///
/// The descriptor is invariant to translation and uniform scaling up to
/// floating-point rounding at voxel and bin boundaries, and to rotation up to
/// the changed voxelisation, which moves some lines between the in, out and
/// mixed classes (on 20,000-point patches an L2 change of up to 0.02, against
/// 0.066-0.12 between a plane, a half cylinder and a sphere cap and a sampling
/// noise of about 0.005; see `tests/esf.rs`).
///
/// # Deviations from PCL
/// * Random triples come from a seeded PCG-64 MCG generator (unbiased
///   `random_range`) instead of `srand(time(0))` and `rand() % n`, so the
///   result is deterministic for a given `seed`; numbers differ from PCL's
///   run by run, as PCL's differ between its own runs.
/// * Arithmetic is `f64` (PCL: `f32`); a bin or voxel index can differ where
///   a value lies within rounding of a boundary.
/// * Voxel indices are clamped into the grid (PCL can index one voxel past
///   it when rounding puts the farthest point beyond `grid_size / 2`), and
///   `|cos|` is clamped to 1 before `acos` (PCL gets NaN and redraws).
/// * Draws are capped at `100 * samples`, and coincident points are rejected
///   up front, with [`SolverError::EsfDegenerateCloud`]; PCL loops forever on
///   collinear clouds and divides by zero on coincident ones.
/// * `grid_size` is a parameter (PCL: the constant 64); the A3 weight
///   divides by `grid_size / 2` (PCL's literal 32), the in/out thresholds
///   stay PCL's constants.
///
/// # Arguments
/// * `points` - the cloud, `n >= 3` points; duplicates are allowed.
/// * `params` - number of triangles, grid size and seed ([`EsfParams`]).
///
/// # Returns
/// The normalised descriptor; every bin is non-negative and they sum to 1.
///
/// # Errors
/// * [`SolverError::EsfTooFewPoints`] if `points.len() < 3`.
/// * [`SolverError::EsfNonFinitePoint`] if a coordinate is NaN or infinite.
/// * [`SolverError::EsfDegenerateCloud`] if the points all coincide, or no
///   `samples` non-degenerate triangles were found in `100 * samples` draws
///   (collinear points).
/// * [`SolverError::InvalidArgument`] if `samples == 0` or `grid_size` is odd
///   or outside `4..=256`.
///
/// # Complexity
/// `O(n + g^3 / 64 + samples * g)` time for `n` points and grid size `g`:
/// one pass over the points, a bitset of `g^3` bits and three Bresenham walks
/// of at most `g` voxels per triangle. Memory `O(g^3 / 8 + samples)` bytes.
/// Single-threaded; run several descriptors in parallel from the caller.
///
/// # Example
/// ```
/// use shape_features::{esf_descriptor, EsfParams};
///
/// // A flat 60 x 60 lattice and the same lattice bent into a half cylinder.
/// let flat: Vec<[f64; 3]> = (0..3600)
///     .map(|k| [(k % 60) as f64 / 59.0, (k / 60) as f64 / 59.0, 0.0])
///     .collect();
/// let bent: Vec<[f64; 3]> = flat
///     .iter()
///     .map(|p| {
///         let t = p[0] * std::f64::consts::PI;
///         [t.cos(), p[1], t.sin()]
///     })
///     .collect();
/// let params = EsfParams { samples: 5_000, ..EsfParams::default() };
/// let plane = esf_descriptor(&flat, &params)?;
/// let cylinder = esf_descriptor(&bent, &params)?;
///
/// assert_eq!(plane.as_slice().len(), 640);
/// assert!((plane.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
/// // Every line between two points of a plane lies in the surface; chords of
/// // a half cylinder cross empty space.
/// let mass = |h: &[f64]| h.iter().sum::<f64>();
/// assert!(mass(plane.d2_in()) > mass(plane.d2_out()));
/// assert!(mass(cylinder.d2_out()) > mass(plane.d2_out()));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn esf_descriptor(
    points: &[[f64; 3]],
    params: &EsfParams,
) -> Result<EsfDescriptor, SolverError> {
    let n = points.len();
    if params.samples == 0 {
        return Err(SolverError::InvalidArgument(
            "esf descriptor: samples must be at least 1".into(),
        ));
    }
    let g = params.grid_size;
    if !g.is_multiple_of(2) || !(4..=256).contains(&g) {
        return Err(SolverError::InvalidArgument(format!(
            "esf descriptor: grid_size must be even and in 4..=256, got {g}"
        )));
    }
    if n < 3 {
        return Err(SolverError::EsfTooFewPoints { n_points: n });
    }
    if let Some(point) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(SolverError::EsfNonFinitePoint { point });
    }

    let frame =
        UnitSphereFrame::new(points, (g / 2) as f64).ok_or(SolverError::EsfDegenerateCloud {
            n_points: n,
            samples: params.samples,
            accepted: 0,
            draws: 0,
        })?;
    let mut grid = VoxelGrid::new(g);
    for p in points {
        grid.mark(frame.voxel(p));
    }
    grid.dilate();

    let sampled = sample_triangles(points, &frame, &grid, params)?;
    Ok(sampled.finish())
}

/// PCL's `scale_points_unit_sphere`: `x -> (x - centroid) * scale` with the
/// farthest point at distance `half` (half the grid size), followed by the
/// voxel index of `voxelize9` and `computeESF`.
struct UnitSphereFrame {
    centroid: [f64; 3],
    scale: f64,
    half: i32,
    max_index: i32,
}

impl UnitSphereFrame {
    /// `None` if all points coincide.
    fn new(points: &[[f64; 3]], half: f64) -> Option<Self> {
        let inv_n = 1.0 / points.len() as f64;
        let mut centroid = [0.0; 3];
        for p in points {
            for k in 0..3 {
                centroid[k] += p[k];
            }
        }
        centroid = centroid.map(|c| c * inv_n);
        let max_distance = points
            .iter()
            .map(|p| distance(p, &centroid))
            .fold(0.0, f64::max);
        // Points closer than this are indistinguishable from rounding noise of
        // the centroid.
        let extent = points
            .iter()
            .flatten()
            .fold(0.0, |m: f64, c| m.max(c.abs()));
        if max_distance <= 1e-12 * extent || max_distance == 0.0 {
            return None;
        }
        Some(Self {
            centroid,
            scale: half / max_distance,
            half: half as i32,
            max_index: 2 * half as i32 - 1,
        })
    }

    fn scaled(&self, p: &[f64; 3]) -> [f64; 3] {
        [
            (p[0] - self.centroid[0]) * self.scale,
            (p[1] - self.centroid[1]) * self.scale,
            (p[2] - self.centroid[2]) * self.scale,
        ]
    }

    fn voxel(&self, p: &[f64; 3]) -> [i32; 3] {
        self.scaled(p)
            .map(|c| voxel_coordinate(c, self.half, self.max_index))
    }
}

/// PCL's voxel index of a scaled coordinate `c` in `[-half, half]`:
/// `floor(c) + half` for negative `c`, `ceil(c) + half - 1` otherwise, clamped
/// to `0..=max_index` (PCL can step one voxel out of the grid when rounding
/// puts the farthest point just beyond `half`).
fn voxel_coordinate(c: f64, half: i32, max_index: i32) -> i32 {
    // Exact floor and ceil from the truncating cast (`|c|` is far below
    // `i32::MAX`); the baseline x86-64 target has no rounding instruction and
    // would call libm.
    let t = c as i32;
    let v = if c < 0.0 {
        t - i32::from(f64::from(t) > c) + half
    } else {
        t + i32::from(f64::from(t) < c) + half - 1
    };
    v.clamp(0, max_index)
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Occupancy of a `size^3` voxel grid as a bitset: bit `z` of row `(x, y)`,
/// rows of `words_per_row` 64-bit words.
struct VoxelGrid {
    size: usize,
    words_per_row: usize,
    words: Vec<u64>,
}

impl VoxelGrid {
    fn new(size: usize) -> Self {
        let words_per_row = size.div_ceil(64);
        Self {
            size,
            words_per_row,
            words: vec![0; size * size * words_per_row],
        }
    }

    /// Bit offsets of one step along x, y and z.
    fn strides(&self) -> [isize; 3] {
        let row = (self.words_per_row * 64) as isize;
        [row * self.size as isize, row, 1]
    }

    fn bit(&self, v: [i32; 3]) -> isize {
        let s = self.strides();
        v[0] as isize * s[0] + v[1] as isize * s[1] + v[2] as isize * s[2]
    }

    fn mark(&mut self, v: [i32; 3]) {
        let b = self.bit(v) as usize;
        self.words[b / 64] |= 1 << (b % 64);
    }

    fn is_occupied_bit(&self, bit: isize) -> bool {
        let b = bit as usize;
        (self.words[b / 64] >> (b % 64)) & 1 == 1
    }

    /// Dilation by the 3x3x3 box, clipped at the grid boundary: PCL's
    /// `voxelize9` marks every voxel within one step (in each axis) of a
    /// point's voxel. The box is separable: dilate along z (bit shifts within
    /// a row), then y and x (OR of neighbouring rows).
    fn dilate(&mut self) {
        let (g, w) = (self.size, self.words_per_row);
        let last_mask = if g.is_multiple_of(64) {
            u64::MAX
        } else {
            (1u64 << (g % 64)) - 1
        };
        for row in self.words.chunks_exact_mut(w) {
            // In place: word i + 1 is still unmodified when word i is
            // written, and the old bit 63 of word i - 1 is kept in `carry_up`.
            let mut carry_up = 0u64;
            for i in 0..w {
                let cur = row[i];
                let from_next = if i + 1 < w { row[i + 1] << 63 } else { 0 };
                row[i] = cur | (cur << 1) | carry_up | (cur >> 1) | from_next;
                carry_up = cur >> 63;
            }
            row[w - 1] &= last_mask;
        }
        // y then x: a row (x, y) ORs rows at distance one in that axis.
        for axis_rows in [1, g] {
            let source = self.words.clone();
            for x in 0..g {
                for y in 0..g {
                    let r = x * g + y;
                    let coord = if axis_rows == 1 { y } else { x };
                    for neighbor in [coord.wrapping_sub(1), coord + 1] {
                        if neighbor >= g {
                            continue;
                        }
                        let nr = if axis_rows == 1 {
                            x * g + neighbor
                        } else {
                            neighbor * g + y
                        };
                        for i in 0..w {
                            self.words[r * w + i] |= source[nr * w + i];
                        }
                    }
                }
            }
        }
    }
}

/// PCL's `lci` walk: a 3-D Bresenham line from voxel `start` towards `end`,
/// driven by the axis of largest extent (x, then y, then z on ties), over bit
/// offsets into a [`VoxelGrid`] (`strides` per axis step). As in PCL it
/// visits `max(1, L)` voxels, where `L` is the largest coordinate difference:
/// the start voxel and the next `L - 1`, so the end voxel itself is not
/// visited when `L >= 1`.
#[derive(Clone, Copy, Debug)]
struct LineWalk {
    /// Bit offset of the current voxel.
    pos: isize,
    /// Steps to take after the first visit (`max(L, 1) - 1`).
    steps: usize,
    step_a: isize,
    step_b: isize,
    step_c: isize,
    err_b: i32,
    err_c: i32,
    la2: i32,
    lb2: i32,
    lc2: i32,
}

impl LineWalk {
    fn new(start: [i32; 3], end: [i32; 3], strides: [isize; 3]) -> Self {
        let delta = [end[0] - start[0], end[1] - start[1], end[2] - start[2]];
        let len = delta.map(i32::abs);
        let step = [0, 1, 2].map(|k| {
            if delta[k] < 0 {
                -strides[k]
            } else {
                strides[k]
            }
        });
        let (a, b, c) = if len[0] >= len[1] && len[0] >= len[2] {
            (0, 1, 2)
        } else if len[1] >= len[0] && len[1] >= len[2] {
            (1, 0, 2)
        } else {
            (2, 1, 0)
        };
        Self {
            pos: start[0] as isize * strides[0]
                + start[1] as isize * strides[1]
                + start[2] as isize * strides[2],
            steps: len[a].max(1) as usize - 1,
            step_a: step[a],
            step_b: step[b],
            step_c: step[c],
            err_b: 2 * len[b] - len[a],
            err_c: 2 * len[c] - len[a],
            la2: 2 * len[a],
            lb2: 2 * len[b],
            lc2: 2 * len[c],
        }
    }

    /// One Bresenham step. Branch-free form of PCL's `if err > 0 { step;
    /// err -= 2 L }`: the secondary steps are unpredictable, and this is the
    /// hot loop of the descriptor.
    #[inline]
    fn advance(&mut self) {
        let move_b = self.err_b > 0;
        let move_c = self.err_c > 0;
        self.pos +=
            self.step_a + isize::from(move_b) * self.step_b + isize::from(move_c) * self.step_c;
        self.err_b += self.lb2 - i32::from(move_b) * self.la2;
        self.err_c += self.lc2 - i32::from(move_c) * self.la2;
    }
}

/// Calls `visit` with the bit offset of every voxel of the walk from `start`
/// to `end` (see [`LineWalk`]).
#[cfg(test)]
fn trace_line(start: [i32; 3], end: [i32; 3], strides: [isize; 3], mut visit: impl FnMut(isize)) {
    let mut walk = LineWalk::new(start, end, strides);
    for _ in 0..walk.steps {
        visit(walk.pos);
        walk.advance();
    }
    visit(walk.pos);
}

/// Where a traced line runs (PCL's `lci` return value 0, 1 or 2).
#[derive(Clone, Copy, Debug, PartialEq)]
enum LineClass {
    /// All visited voxels but at most one are occupied.
    In,
    /// At most [`OUT_MAX_OCCUPIED`] visited voxels are occupied.
    Out,
    /// Anything else; carries the occupied fraction of the visited voxels.
    Mixed(f64),
}

/// Result of tracing one line through the occupancy grid.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LineTrace {
    class: LineClass,
    /// Occupied voxels visited (PCL's `incnt`).
    occupied: usize,
    /// Voxels visited (PCL's `pointcount`).
    visited: usize,
}

/// PCL's `lci` decision from the counts of one walk.
fn line_trace(occupied: usize, visited: usize) -> LineTrace {
    let class = if occupied + 1 >= visited {
        LineClass::In
    } else if occupied <= OUT_MAX_OCCUPIED {
        LineClass::Out
    } else {
        LineClass::Mixed(occupied as f64 / visited as f64)
    };
    LineTrace {
        class,
        occupied,
        visited,
    }
}

#[cfg(test)]
fn classify_line(grid: &VoxelGrid, start: [i32; 3], end: [i32; 3]) -> LineTrace {
    let mut occupied = 0;
    let mut visited = 0;
    trace_line(start, end, grid.strides(), |bit| {
        visited += 1;
        occupied += usize::from(grid.is_occupied_bit(bit));
    });
    line_trace(occupied, visited)
}

/// The three sides of a triangle `q1 q2, q1 q3, q2 q3`, traced together:
/// the walks are independent, so interleaving their common steps lets the
/// processor overlap them.
fn classify_sides(grid: &VoxelGrid, q1: [i32; 3], q2: [i32; 3], q3: [i32; 3]) -> [LineTrace; 3] {
    let strides = grid.strides();
    let mut walks = [
        LineWalk::new(q1, q2, strides),
        LineWalk::new(q1, q3, strides),
        LineWalk::new(q2, q3, strides),
    ];
    let mut occupied = [0usize; 3];
    let common = walks.iter().map(|w| w.steps).min().unwrap_or(0);
    for _ in 0..common {
        for (w, o) in walks.iter_mut().zip(&mut occupied) {
            *o += usize::from(grid.is_occupied_bit(w.pos));
            w.advance();
        }
    }
    for (w, o) in walks.iter_mut().zip(&mut occupied) {
        for _ in common..w.steps {
            *o += usize::from(grid.is_occupied_bit(w.pos));
            w.advance();
        }
        *o += usize::from(grid.is_occupied_bit(w.pos));
    }
    [0, 1, 2].map(|k| line_trace(occupied[k], walks[k].steps + 1))
}

/// Where a triangle lies, from the occupancy of its three sides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TriangleClass {
    In,
    Out,
    Mixed,
}

fn classify_triangle(sides: &[LineTrace; 3]) -> TriangleClass {
    let occupied: usize = sides.iter().map(|s| s.occupied).sum();
    let visited: usize = sides.iter().map(|s| s.visited).sum();
    if occupied <= TRIANGLE_OUT_MAX_OCCUPIED {
        TriangleClass::Out
    } else if visited - occupied < TRIANGLE_IN_MAX_EMPTY {
        TriangleClass::In
    } else {
        TriangleClass::Mixed
    }
}

/// PCL's bin of a value in `[0, 1]`: `pcl_round(t * 63)`, which is
/// `floor(x + 0.5)` for non-negative `x` (the cast truncates).
fn bin_of_unit(t: f64) -> usize {
    ((t * (ESF_HISTOGRAM_BINS - 1) as f64 + 0.5) as usize).min(ESF_HISTOGRAM_BINS - 1)
}

/// PCL's A3 bin `round(63 acos(c) / (pi / 2))` of `c = |cos|` without `acos`:
/// the bin is at least `k` exactly when `c <= cos((k - 1/2) pi / 126)`, so it
/// is the number of these 63 decreasing thresholds that `c` does not exceed
/// (a binary search; equal to the `acos` formula except within rounding of a
/// threshold).
struct AngleBins {
    thresholds: [f64; ESF_HISTOGRAM_BINS - 1],
}

impl AngleBins {
    fn new() -> Self {
        let scale = FRAC_PI_2 / (ESF_HISTOGRAM_BINS - 1) as f64;
        Self {
            thresholds: std::array::from_fn(|k| ((k as f64 + 0.5) * scale).cos()),
        }
    }

    /// The bin of `c = |cos(angle)|`; values above 1 count as 1.
    fn bin(&self, c: f64) -> usize {
        self.thresholds.partition_point(|&t| c <= t)
    }
}

/// Raw (unweighted) histograms plus the values whose bins need the maxima.
struct TriangleSamples {
    hist: [[f64; ESF_HISTOGRAM_BINS]; 10],
    /// Side lengths with their classes (three per triangle).
    d2: Vec<(f64, LineClass)>,
    /// Square roots of triangle areas with their classes.
    d3: Vec<(f64, TriangleClass)>,
    draws: usize,
}

fn sample_triangles(
    points: &[[f64; 3]],
    frame: &UnitSphereFrame,
    grid: &VoxelGrid,
    params: &EsfParams,
) -> Result<TriangleSamples, SolverError> {
    let n = points.len();
    let samples = params.samples;
    let a3_weight = 1.0 / (grid.size / 2) as f64;
    let max_draws = samples.saturating_mul(MAX_DRAWS_PER_SAMPLE);
    let mut rng = Pcg64Mcg::seed_from_u64(params.seed);
    let mut out = TriangleSamples {
        hist: [[0.0; ESF_HISTOGRAM_BINS]; 10],
        d2: Vec::with_capacity(3 * samples),
        d3: Vec::with_capacity(samples),
        draws: 0,
    };
    let angles = AngleBins::new();
    let angle_bin = |u: [f64; 3], v: [f64; 3], lu: f64, lv: f64| {
        angles.bin(((u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (lu * lv)).abs())
    };
    while out.d3.len() < samples {
        if out.draws == max_draws {
            return Err(SolverError::EsfDegenerateCloud {
                n_points: n,
                samples,
                accepted: out.d3.len(),
                draws: out.draws,
            });
        }
        out.draws += 1;
        let i1 = rng.random_range(0..n);
        let i2 = rng.random_range(0..n);
        let i3 = rng.random_range(0..n);
        if i1 == i2 || i1 == i3 || i2 == i3 {
            continue;
        }
        let p1 = frame.scaled(&points[i1]);
        let p2 = frame.scaled(&points[i2]);
        let p3 = frame.scaled(&points[i3]);
        let v21 = sub(p2, p1);
        let v31 = sub(p3, p1);
        let v23 = sub(p2, p3);
        let a = norm(v21);
        let b = norm(v31);
        let c = norm(v23);
        let s = (a + b + c) * 0.5;
        let heron = s * (s - a) * (s - b) * (s - c);
        if heron <= MIN_SQUARED_AREA {
            continue;
        }
        // Angles folded into [0, pi/2] by |cos|, as in PCL: th1 at p1, th2 at
        // p3, th3 at p2.
        let th1 = angle_bin(v21, v31, a, b);
        let th2 = angle_bin(v23, v31, c, b);
        let th3 = angle_bin(v23, v21, c, a);

        let q1 = p1.map(|x| voxel_coordinate(x, frame.half, frame.max_index));
        let q2 = p2.map(|x| voxel_coordinate(x, frame.half, frame.max_index));
        let q3 = p3.map(|x| voxel_coordinate(x, frame.half, frame.max_index));
        let sides = classify_sides(grid, q1, q2, q3);
        for (side, length) in sides.iter().zip([a, b, c]) {
            if let LineClass::Mixed(ratio) = side.class {
                out.hist[EsfHistogram::D2Ratio as usize][bin_of_unit(ratio)] += 1.0;
            }
            out.d2.push((length, side.class));
        }
        let class = classify_triangle(&sides);
        let a3 = match class {
            TriangleClass::In => EsfHistogram::A3In,
            TriangleClass::Out => EsfHistogram::A3Out,
            TriangleClass::Mixed => EsfHistogram::A3Mixed,
        } as usize;
        // Each angle weighted by the voxel count of the opposite side.
        out.hist[a3][th1] += sides[2].visited as f64 * a3_weight;
        out.hist[a3][th2] += sides[0].visited as f64 * a3_weight;
        out.hist[a3][th3] += sides[1].visited as f64 * a3_weight;
        out.d3.push((heron.sqrt().sqrt(), class));
    }
    Ok(out)
}

impl TriangleSamples {
    /// Bins D2 and D3 by their maxima, weights and normalises (the end of
    /// PCL's `computeESF`).
    fn finish(mut self) -> EsfDescriptor {
        let max_d2 = self.d2.iter().map(|d| d.0).fold(0.0, f64::max);
        let max_d3 = self.d3.iter().map(|d| d.0).fold(0.0, f64::max);
        for &(d, class) in &self.d3 {
            let h = match class {
                TriangleClass::In => EsfHistogram::D3In,
                TriangleClass::Out => EsfHistogram::D3Out,
                TriangleClass::Mixed => EsfHistogram::D3Mixed,
            };
            self.hist[h as usize][bin_of_unit(d / max_d3)] += 1.0;
        }
        for &(d, class) in &self.d2 {
            let h = match class {
                LineClass::In => EsfHistogram::D2In,
                LineClass::Out => EsfHistogram::D2Out,
                LineClass::Mixed(_) => EsfHistogram::D2Mixed,
            };
            self.hist[h as usize][bin_of_unit(d / max_d2)] += 1.0;
        }
        let mut histogram = [0.0; ESF_DESCRIPTOR_LEN];
        for which in EsfHistogram::ALL {
            let raw = &self.hist[which as usize];
            let dst = &mut histogram[which.offset()..which.offset() + ESF_HISTOGRAM_BINS];
            for (o, r) in dst.iter_mut().zip(raw) {
                *o = r * which.weight();
            }
        }
        // At least one triangle was accepted, so the D3 histograms are not
        // empty and the sum is positive.
        let total: f64 = histogram.iter().sum();
        for h in &mut histogram {
            *h /= total;
        }
        EsfDescriptor {
            histogram,
            draws: self.draws,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traced(start: [i32; 3], end: [i32; 3], g: usize) -> Vec<[i32; 3]> {
        let grid = VoxelGrid::new(g);
        let strides = grid.strides();
        let mut out = Vec::new();
        trace_line(start, end, strides, |bit| {
            let x = bit / strides[0];
            let y = (bit % strides[0]) / strides[1];
            let z = bit % strides[1];
            out.push([x as i32, y as i32, z as i32]);
        });
        out
    }

    #[test]
    fn line_along_each_axis_visits_the_voxels_before_the_end() {
        // PCL's lci visits the start and the next L - 1 voxels.
        let x: Vec<_> = (2..9).map(|i| [i, 5, 7]).collect();
        assert_eq!(traced([2, 5, 7], [9, 5, 7], 16), x);
        let y: Vec<_> = (3..=10).rev().map(|i| [4, i, 1]).collect();
        assert_eq!(traced([4, 10, 1], [4, 2, 1], 16), y);
        let z: Vec<_> = (0..63).map(|i| [1, 2, i]).collect();
        assert_eq!(traced([1, 2, 0], [1, 2, 63], 64), z);
    }

    #[test]
    fn short_lines_visit_the_start_voxel_only() {
        assert_eq!(traced([3, 3, 3], [3, 3, 3], 8), vec![[3, 3, 3]]);
        assert_eq!(traced([3, 3, 3], [4, 2, 3], 8), vec![[3, 3, 3]]);
    }

    #[test]
    fn diagonal_line_steps_all_axes_together() {
        let d: Vec<_> = (0..5).map(|i| [i, 5 - i, 2 * i]).collect();
        // Driving axis z (length 10): x and y advance every other step.
        let t = traced([0, 5, 0], [5, 0, 10], 16);
        assert_eq!(t.len(), 10);
        for (k, v) in t.iter().enumerate() {
            assert_eq!(v[2], k as i32);
            // Bresenham stays within half a voxel of the exact line.
            let exact = k as f64 / 2.0;
            assert!((f64::from(v[0]) - exact).abs() <= 0.5, "{v:?}");
            assert!((f64::from(5 - v[1]) - exact).abs() <= 0.5, "{v:?}");
        }
        assert!(d.iter().all(|v| t.contains(v)));
    }

    #[test]
    fn bitset_z_rows_across_word_boundaries() {
        for g in [4, 64, 100, 128] {
            let mut grid = VoxelGrid::new(g);
            let last = g as i32 - 1;
            let corners = [[0, 0, 0], [last, last, last], [1, 2, 63.min(last)]];
            for c in corners {
                grid.mark(c);
            }
            for c in corners {
                assert!(grid.is_occupied_bit(grid.bit(c)));
            }
            let ones: u32 = grid.words.iter().map(|w| w.count_ones()).sum();
            assert_eq!(ones as usize, corners.len());
        }
    }

    #[test]
    fn dilation_matches_pcl_neighbourhood_marking() {
        // Brute force: voxelize9 marks the in-bounds 3x3x3 block around each
        // point voxel.
        for g in [8, 64, 70] {
            let last = g as i32 - 1;
            let centres = [
                [0, 0, 0],
                [last, 3, last],
                [4, last, 5],
                [2, 2, 63.min(last)],
                [5, 1, 64.min(last)],
            ];
            let mut grid = VoxelGrid::new(g);
            for c in centres {
                grid.mark(c);
            }
            grid.dilate();
            for x in 0..=last {
                for y in 0..=last {
                    for z in 0..=last {
                        let expected = centres.iter().any(|c| {
                            (c[0] - x).abs() <= 1 && (c[1] - y).abs() <= 1 && (c[2] - z).abs() <= 1
                        });
                        assert_eq!(
                            grid.is_occupied_bit(grid.bit([x, y, z])),
                            expected,
                            "g {g} voxel {x} {y} {z}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn line_classification_in_out_mixed() {
        let mut grid = VoxelGrid::new(64);
        // Occupied row along x at (y, z) = (10, 10), x in 0..40.
        for x in 0..40 {
            grid.mark([x, 10, 10]);
        }
        let inside = classify_line(&grid, [0, 10, 10], [30, 10, 10]);
        assert_eq!(inside.class, LineClass::In);
        assert_eq!((inside.occupied, inside.visited), (30, 30));
        // One missing voxel is tolerated ("all but one").
        let tail = classify_line(&grid, [20, 10, 10], [41, 10, 10]);
        assert_eq!((tail.occupied, tail.visited), (20, 21));
        assert_eq!(tail.class, LineClass::In);
        // A parallel line one voxel away meets nothing.
        let outside = classify_line(&grid, [0, 12, 10], [30, 12, 10]);
        assert_eq!(outside.class, LineClass::Out);
        assert_eq!(outside.occupied, 0);
        // Seven occupied voxels is still out, eight is mixed.
        let seven = classify_line(&grid, [33, 10, 10], [60, 10, 10]);
        assert_eq!((seven.occupied, seven.class), (7, LineClass::Out));
        let eight = classify_line(&grid, [32, 10, 10], [60, 10, 10]);
        assert_eq!(eight.occupied, 8);
        assert_eq!(eight.class, LineClass::Mixed(8.0 / 28.0));
    }

    #[test]
    fn interleaved_sides_match_single_walks() {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let mut grid = VoxelGrid::new(64);
        for _ in 0..3000 {
            grid.mark([0; 3].map(|_| rng.random_range(0..64)));
        }
        grid.dilate();
        for _ in 0..500 {
            let [q1, q2, q3] = [0; 3].map(|_| [0; 3].map(|_| rng.random_range(0..64)));
            let expected = [
                classify_line(&grid, q1, q2),
                classify_line(&grid, q1, q3),
                classify_line(&grid, q2, q3),
            ];
            assert_eq!(classify_sides(&grid, q1, q2, q3), expected);
        }
    }

    #[test]
    fn angle_bins_match_the_acos_formula() {
        let bins = AngleBins::new();
        let scale = FRAC_PI_2 / 63.0;
        for k in 0..=100_000 {
            let c = f64::from(k) / 100_000.0;
            let exact = c.acos() / FRAC_PI_2 * 63.0;
            // Skip values within rounding of a bin boundary.
            if (exact - exact.floor() - 0.5).abs() < 1e-9 {
                continue;
            }
            assert_eq!(bins.bin(c), bin_of_unit(c.acos() / FRAC_PI_2), "{c}");
        }
        assert_eq!(bins.bin(1.0 + 1e-15), 0);
        assert_eq!(bins.bin(0.0), 63);
        assert_eq!(bins.bin((10.2 * scale).cos()), 10);
    }

    #[test]
    fn triangle_classification_thresholds() {
        let side = |occupied, visited| LineTrace {
            class: LineClass::Out,
            occupied,
            visited,
        };
        assert_eq!(
            classify_triangle(&[side(7, 30), side(7, 30), side(7, 30)]),
            TriangleClass::Out
        );
        assert_eq!(
            classify_triangle(&[side(30, 30), side(29, 30), side(28, 30)]),
            TriangleClass::In
        );
        assert_eq!(
            classify_triangle(&[side(30, 30), side(28, 30), side(28, 30)]),
            TriangleClass::Mixed
        );
        assert_eq!(
            classify_triangle(&[side(8, 30), side(7, 30), side(7, 30)]),
            TriangleClass::Mixed
        );
    }

    #[test]
    fn voxel_coordinates_follow_pcl_rounding() {
        // Negative: floor + half; non-negative: ceil + half - 1; clamped.
        assert_eq!(voxel_coordinate(-32.0, 32, 63), 0);
        assert_eq!(voxel_coordinate(-0.5, 32, 63), 31);
        assert_eq!(voxel_coordinate(0.0, 32, 63), 31);
        assert_eq!(voxel_coordinate(0.5, 32, 63), 32);
        assert_eq!(voxel_coordinate(1.0, 32, 63), 32);
        assert_eq!(voxel_coordinate(32.0, 32, 63), 63);
        assert_eq!(voxel_coordinate(32.000_001, 32, 63), 63);
        assert_eq!(voxel_coordinate(-32.000_001, 32, 63), 0);
        // Against the libm formula on a fine lattice including integers.
        for k in -300..=300 {
            let c = f64::from(k) / 8.0 + if k % 3 == 0 { 1e-9 } else { 0.0 };
            let reference = if c < 0.0 {
                c.floor() as i32 + 32
            } else {
                c.ceil() as i32 + 31
            };
            assert_eq!(voxel_coordinate(c, 32, 63), reference.clamp(0, 63), "{c}");
        }
    }

    #[test]
    fn unit_sphere_frame_puts_farthest_point_at_half_grid() {
        let points = [
            [1.0, 2.0, 3.0],
            [3.0, 2.0, 3.0],
            [2.0, 5.0, 3.0],
            [2.0, -1.0, 3.0],
        ];
        let frame = UnitSphereFrame::new(&points, 32.0).unwrap();
        let r = points
            .iter()
            .map(|p| norm(frame.scaled(p)))
            .fold(0.0, f64::max);
        assert!((r - 32.0).abs() < 1e-12);
        assert!(UnitSphereFrame::new(&[[1.0, 1.0, 1.0]; 5], 32.0).is_none());
    }
}
