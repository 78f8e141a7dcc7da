//! Errors of the dense-map stage.

/// Which of the two shapes an error refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DenseShapeSide {
    /// Shape 1, the source.
    Source,
    /// Shape 2, the target.
    Target,
}

impl std::fmt::Display for DenseShapeSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Source => "source",
            Self::Target => "target",
        })
    }
}

/// Errors from building a dense map (functional map, ZoomOut, point-to-point
/// conversion).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DenseMapError {
    /// The spectrum does not fit the mesh (wrong number of rows or of eigenvalues).
    #[error(
        "spectrum does not fit the mesh: {eigenvector_rows} eigenvector rows, {eigenvalues} eigenvalues, {eigenvector_cols} eigenvectors, {mass} mass entries for {n_vertices} vertices"
    )]
    SpectrumShapeMismatch {
        /// Vertices of the mesh.
        n_vertices: usize,
        /// Rows of the eigenvector matrix.
        eigenvector_rows: usize,
        /// Columns of the eigenvector matrix.
        eigenvector_cols: usize,
        /// Number of eigenvalues.
        eigenvalues: usize,
        /// Length of the mass vector.
        mass: usize,
    },
    /// The spectrum has no eigenpairs.
    #[error("spectrum has no eigenpairs")]
    EmptySpectrum,
    /// An eigenvalue or eigenvector entry is NaN or infinite.
    #[error("spectrum has a non-finite entry")]
    NonFiniteSpectrum,
    /// A lumped mass entry is not a positive finite number.
    #[error("mass of vertex {vertex} is {mass}, not positive")]
    NonPositiveMass {
        /// The offending vertex.
        vertex: usize,
        /// Its mass.
        mass: f64,
    },
    /// A functional-map size exceeds the eigenpairs available on a shape.
    #[error(
        "{side} basis of size {requested} requested, but only {available} eigenpairs are available"
    )]
    BasisTooLarge {
        /// The shape.
        side: DenseShapeSide,
        /// Requested basis size.
        requested: usize,
        /// Eigenpairs available.
        available: usize,
    },
    /// Fewer correspondences (with positive confidence) than needed.
    #[error("{given} usable correspondences given, at least {needed} needed")]
    TooFewCorrespondences {
        /// Correspondences with positive confidence.
        given: usize,
        /// The minimum.
        needed: usize,
    },
    /// A correspondence refers to a vertex that does not exist.
    #[error(
        "correspondence {index} refers to {side} vertex {vertex}, but that shape has {n_vertices} vertices"
    )]
    CorrespondenceOutOfBounds {
        /// Position in the correspondence list.
        index: usize,
        /// The shape.
        side: DenseShapeSide,
        /// The offending vertex.
        vertex: usize,
        /// Vertices of that shape.
        n_vertices: usize,
    },
    /// A confidence is negative or not finite.
    #[error("correspondence {index} has confidence {confidence}, expected a finite value >= 0")]
    InvalidConfidence {
        /// Position in the correspondence list.
        index: usize,
        /// The offending confidence.
        confidence: f64,
    },
    /// A point-to-point map has the wrong length: a map of the source, or a
    /// reflection of the shape it belongs to.
    #[error("point-to-point map has {len} entries, the shape it maps has {n_vertices} vertices")]
    MapLengthMismatch {
        /// Entries of the map.
        len: usize,
        /// Vertices of the shape it maps (the source, or the reflection's own
        /// shape).
        n_vertices: usize,
    },
    /// A point-to-point map sends a vertex outside the target.
    #[error(
        "point-to-point map sends vertex {vertex} to {image}, but the target has {n_vertices} vertices"
    )]
    MapOutOfBounds {
        /// The source vertex.
        vertex: usize,
        /// Its image.
        image: usize,
        /// Vertices of the target.
        n_vertices: usize,
    },
    /// A descriptor matrix does not fit its shape or the other shape's descriptors.
    #[error(
        "descriptor matrices do not fit: source {source_rows} x {source_cols}, target {target_rows} x {target_cols}, {weights} weights"
    )]
    DescriptorShapeMismatch {
        /// Rows of the source descriptors.
        source_rows: usize,
        /// Columns of the source descriptors.
        source_cols: usize,
        /// Rows of the target descriptors.
        target_rows: usize,
        /// Columns of the target descriptors.
        target_cols: usize,
        /// Length of the weight vector.
        weights: usize,
    },
    /// A parameter is out of range.
    #[error("invalid parameter {name}: {problem}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// The normal equations of the functional-map fit are not positive definite
    /// (for example all descriptor weights zero and no regularisation).
    #[error("functional-map normal equations are singular")]
    SingularSystem,
    /// Geodesics or sampling in shape-features failed.
    #[error(transparent)]
    Solver(#[from] shape_features::SolverError),
}
