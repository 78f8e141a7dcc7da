//! Error type of the pipeline.

/// Errors of the matching pipeline.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MatchError {
    /// A mesh could not be read or is invalid.
    #[error(transparent)]
    Mesh(#[from] shape_features::MeshError),
    /// A numerical routine of shape-features failed.
    #[error(transparent)]
    Solver(#[from] shape_features::SolverError),
    /// The tensor matching failed.
    #[error(transparent)]
    Matching(#[from] hypermatch_core::HypermatchError),
    /// The dense map could not be computed.
    #[error(transparent)]
    Dense(#[from] crate::DenseMapError),
    /// A configuration value is out of range.
    #[error("invalid configuration: {field} {problem}")]
    InvalidConfig {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// A mesh is too small for the requested number of feature points.
    #[error("{shape} mesh has {vertices} vertices, fewer than the {needed} the matcher needs")]
    TooFewVertices {
        /// `"source"` or `"target"`.
        shape: &'static str,
        /// Its vertex count.
        vertices: usize,
        /// The minimum required.
        needed: usize,
    },
}
