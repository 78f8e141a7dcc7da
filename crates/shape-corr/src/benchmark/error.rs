//! The error type of the benchmark module.

use std::path::PathBuf;

use shape_features::{MeshError, SolverError};

/// Errors from reading the benchmark, evaluating a map or writing a plot.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchmarkError {
    /// The folder given as the benchmark root lacks `Data/` or `Results/`.
    #[error(
        "{path}: not a surface correspondence benchmark folder (expected Data/ and Results/ inside)"
    )]
    NotABenchmark {
        /// The folder.
        path: PathBuf,
    },
    /// An operating-system error while reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A benchmark file (query, landmarks, symmetry, stored result) is malformed.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file (or the name given to in-memory text).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A benchmark mesh could not be read.
    #[error("reading mesh {path}: {source}")]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// The reader's error.
        source: MeshError,
    },
    /// A geodesic query failed.
    #[error("geodesic distances: {0}")]
    Geodesics(#[from] SolverError),
    /// The map does not have one entry per source vertex.
    #[error("the map has {len} entries but the source mesh has {n_vertices} vertices")]
    MapLength {
        /// Entries in the map.
        len: usize,
        /// Vertices of the source mesh.
        n_vertices: usize,
    },
    /// The map sends a source vertex outside the target mesh.
    #[error(
        "the map sends source vertex {source_vertex} to {target_vertex}, but the target mesh has {n_vertices} vertices"
    )]
    MapOutOfBounds {
        /// The source vertex.
        source_vertex: usize,
        /// Its image.
        target_vertex: usize,
        /// Vertices of the target mesh.
        n_vertices: usize,
    },
    /// A landmark is not a vertex of its mesh.
    #[error(
        "{side} landmark {landmark} is vertex {vertex}, but the {side} mesh has {n_vertices} vertices"
    )]
    LandmarkOutOfBounds {
        /// `"source"` or `"target"`.
        side: &'static str,
        /// Index of the landmark.
        landmark: usize,
        /// The vertex it names.
        vertex: usize,
        /// Vertices of the mesh.
        n_vertices: usize,
    },
    /// Source and target have different numbers of landmarks.
    #[error("the source has {source_count} landmarks but the target has {target_count}")]
    LandmarkCountMismatch {
        /// Landmarks of the source.
        source_count: usize,
        /// Landmarks of the target.
        target_count: usize,
    },
    /// A pair has no landmarks, so the reflection-allowed error is undefined.
    #[error("the pair has no landmarks")]
    NoLandmarks,
    /// [`EvaluationParams::n_samples`](super::EvaluationParams::n_samples)
    /// is 0, so a shared-numbering pair has nothing to evaluate.
    #[error("no samples to evaluate (n_samples is 0)")]
    NoSamples,
    /// The symmetry does not have one entry per landmark.
    #[error("the symmetry covers {symmetry_len} landmarks but the pair has {landmarks}")]
    SymmetrySizeMismatch {
        /// Entries of the symmetry.
        symmetry_len: usize,
        /// Landmarks of the pair.
        landmarks: usize,
    },
    /// A landmark symmetry is not an involution (i maps to j but j does not map back to i).
    #[error("landmark {landmark} maps to {partner}, which maps to {partner_of_partner}")]
    SymmetryNotInvolution {
        /// The landmark.
        landmark: usize,
        /// Its partner.
        partner: usize,
        /// The partner's partner.
        partner_of_partner: usize,
    },
    /// Shared-numbering ground truth on meshes of different sizes.
    #[error(
        "shared numbering needs meshes of equal size, got {source_vertices} and {target_vertices} vertices"
    )]
    VertexCountMismatch {
        /// Vertices of the source mesh.
        source_vertices: usize,
        /// Vertices of the target mesh.
        target_vertices: usize,
    },
    /// The geodesics given were built on another mesh than the target.
    #[error(
        "the geodesics have {geodesic_vertices} vertices but the target mesh has {mesh_vertices}"
    )]
    GeodesicsMismatch {
        /// Vertices of the geodesic graph.
        geodesic_vertices: usize,
        /// Vertices of the target mesh.
        mesh_vertices: usize,
    },
    /// Errors are normalised by the square root of the target's area, which is zero.
    #[error("the target mesh has zero area")]
    ZeroArea,
    /// The plot could not be drawn or encoded.
    #[error("{path}: cannot draw the plot: {message}")]
    Plot {
        /// The output file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}
