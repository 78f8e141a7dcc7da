//! Error types of the crate.

use std::path::PathBuf;

/// Errors from building, reading or writing a mesh.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no vertices.
    #[error("mesh has no vertices")]
    NoVertices,
    /// The mesh has no faces.
    #[error("mesh has no faces")]
    NoFaces,
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFiniteCoordinate {
        /// Index of the offending vertex.
        vertex: usize,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the mesh has {vertex_count} vertices")]
    FaceIndexOutOfBounds {
        /// Index of the offending face.
        face: usize,
        /// The out-of-range vertex index.
        index: usize,
        /// Number of vertices of the mesh.
        vertex_count: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} uses vertex {index} more than once")]
    RepeatedFaceIndex {
        /// Index of the offending face.
        face: usize,
        /// The repeated vertex index.
        index: usize,
    },
    /// A file could not be parsed.
    #[error("{path}: {location}: {message}")]
    Parse {
        /// The file being read.
        path: PathBuf,
        /// Where in the file (for example `line 12` or `face 3`).
        location: String,
        /// What is wrong.
        message: String,
    },
    /// The file extension names no supported format.
    #[error("{path}: unsupported mesh format (expected .off, .obj or .ply)")]
    UnsupportedFormat {
        /// The file.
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
}

/// Errors from the numerical routines (factorisations, eigensolvers).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    /// A sparse factorisation failed, for example because the matrix is not positive definite.
    #[error("sparse factorisation failed: {0}")]
    Factorization(String),
    /// An argument is outside its valid range.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// A vertex index (for example a geodesic source) is not a vertex of the mesh.
    #[error("vertex index {vertex} is out of bounds for a mesh with {vertex_count} vertices")]
    VertexOutOfBounds {
        /// The offending index.
        vertex: usize,
        /// Number of vertices of the mesh.
        vertex_count: usize,
    },
    /// The surface (or the part of it selected) has zero area, so it cannot be sampled.
    #[error("the surface has zero area")]
    ZeroArea,
    /// The ESF descriptor needs at least three points.
    #[error("esf descriptor needs at least 3 points, got {n_points}")]
    EsfTooFewPoints {
        /// Number of points given.
        n_points: usize,
    },
    /// A point given to the ESF descriptor has a NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    EsfNonFinitePoint {
        /// Index of the first offending point.
        point: usize,
    },
    /// The cloud spans no area (all points coincide or lie on a line), so the
    /// ESF descriptor finds too few non-degenerate triangles.
    #[error(
        "esf descriptor: {accepted} of {samples} non-degenerate triangles after {draws} draws from {n_points} points (coincident or collinear points)"
    )]
    EsfDegenerateCloud {
        /// Number of points given.
        n_points: usize,
        /// Triangles requested.
        samples: usize,
        /// Non-degenerate triangles found.
        accepted: usize,
        /// Random triples drawn (0 when all points coincide).
        draws: usize,
    },
    /// A lumped mass entry is not positive (an unreferenced vertex, or one whose
    /// faces all have zero area), so the eigenproblem `L phi = lambda M phi` is singular.
    #[error("vertex {vertex} has mass {mass:e}; the eigensolver needs positive masses")]
    NonPositiveMass {
        /// Index of the first offending vertex.
        vertex: usize,
        /// Its mass.
        mass: f64,
    },
    /// More eigenpairs were requested than the matrix has, or none.
    #[error("requested {requested} eigenpairs of a {dimension} x {dimension} problem")]
    InvalidEigenpairCount {
        /// Number of eigenpairs requested.
        requested: usize,
        /// Dimension of the problem (number of vertices).
        dimension: usize,
    },
    /// An iterative solver stopped without reaching its tolerance where a result is required.
    #[error("{what} did not converge after {iterations} iterations (residual {residual:e})")]
    NotConverged {
        /// Which solver.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Final residual.
        residual: f64,
    },
}
