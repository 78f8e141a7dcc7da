//! Small 3-vector arithmetic on `[f64; 3]` (positions, normals, directions),
//! shared by the mesh code here and by the crates built on it.
//!
//! # Example
//! ```
//! use shape_features::vec3::{cross, dot, norm, sub};
//! let (x, y) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
//! assert_eq!(cross(x, y), [0.0, 0.0, 1.0]);
//! assert_eq!(dot(x, y), 0.0);
//! assert_eq!(norm(sub([3.0, 4.0, 0.0], [0.0, 0.0, 0.0])), 5.0);
//! ```

/// `a - b`.
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The dot product `a . b`.
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a x b`.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The Euclidean length `|a|`.
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
