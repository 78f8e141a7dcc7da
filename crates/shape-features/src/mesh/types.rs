use crate::error::MeshError;
use crate::vec3::{cross, norm, sub};

/// A validated triangle mesh: finite vertex positions and faces whose three
/// indices are distinct and in range.
///
/// Construction checks the data once, so every algorithm downstream may assume
/// a valid mesh. Faces are counter-clockwise seen from outside (outward normals
/// for closed generated primitives).
///
/// # Example
/// ```
/// use shape_features::TriMesh;
/// let mesh = TriMesh::new(
///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
///     vec![[0, 1, 2]],
/// )?;
/// assert!((mesh.area() - 0.5).abs() < 1e-15);
/// assert!(TriMesh::new(vec![[0.0; 3]], vec![[0, 0, 1]]).is_err());
/// # Ok::<(), shape_features::MeshError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    vertices: Vec<[f64; 3]>,
    faces: Vec<[usize; 3]>,
}

impl TriMesh {
    /// Builds a mesh after checking it.
    ///
    /// # Errors
    /// [`MeshError::NoVertices`], [`MeshError::NoFaces`],
    /// [`MeshError::NonFiniteCoordinate`], [`MeshError::FaceIndexOutOfBounds`]
    /// or [`MeshError::RepeatedFaceIndex`].
    pub fn new(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>) -> Result<Self, MeshError> {
        if vertices.is_empty() {
            return Err(MeshError::NoVertices);
        }
        if faces.is_empty() {
            return Err(MeshError::NoFaces);
        }
        if let Some(vertex) = vertices
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(MeshError::NonFiniteCoordinate { vertex });
        }
        let vertex_count = vertices.len();
        for (face, f) in faces.iter().enumerate() {
            if let Some(&index) = f.iter().find(|&&i| i >= vertex_count) {
                return Err(MeshError::FaceIndexOutOfBounds {
                    face,
                    index,
                    vertex_count,
                });
            }
            if f[0] == f[1] || f[0] == f[2] {
                return Err(MeshError::RepeatedFaceIndex { face, index: f[0] });
            }
            if f[1] == f[2] {
                return Err(MeshError::RepeatedFaceIndex { face, index: f[1] });
            }
        }
        Ok(Self { vertices, faces })
    }

    /// Vertex positions.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// Faces as triples of vertex indices.
    pub fn faces(&self) -> &[[usize; 3]] {
        &self.faces
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// The three corner positions of face `f`.
    pub fn face_corners(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.faces[f];
        [self.vertices[a], self.vertices[b], self.vertices[c]]
    }

    /// Area-weighted normal of face `f` (its length is twice the face area).
    pub fn face_normal_scaled(&self, f: usize) -> [f64; 3] {
        let [a, b, c] = self.face_corners(f);
        cross(sub(b, a), sub(c, a))
    }

    /// Area of face `f`.
    pub fn face_area(&self, f: usize) -> f64 {
        0.5 * norm(self.face_normal_scaled(f))
    }

    /// Areas of all faces, in face order.
    pub fn face_areas(&self) -> Vec<f64> {
        (0..self.n_faces()).map(|f| self.face_area(f)).collect()
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.n_faces()).map(|f| self.face_area(f)).sum()
    }

    /// Axis-aligned bounding box as `(min, max)`.
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }

    /// Length of the bounding-box diagonal.
    pub fn bounding_box_diagonal(&self) -> f64 {
        let (lo, hi) = self.bounding_box();
        norm(sub(hi, lo))
    }

    /// Unit vertex normals: the area-weighted average of the incident face
    /// normals (zero for a vertex whose faces all have zero area).
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut normals = vec![[0.0; 3]; self.n_vertices()];
        for (f, face) in self.faces.iter().enumerate() {
            let n = self.face_normal_scaled(f);
            for &v in face {
                for k in 0..3 {
                    normals[v][k] += n[k];
                }
            }
        }
        for n in &mut normals {
            let len = norm(*n);
            if len > 0.0 {
                for c in n.iter_mut() {
                    *c /= len;
                }
            }
        }
        normals
    }

    /// The mirror image through the plane `x = 0`, with every face rewound so
    /// that normals still point outwards: vertex `v` of the copy is the mirror
    /// image of vertex `v`, so the identity map between the two reverses
    /// orientation.
    ///
    /// # Example
    /// ```
    /// let mesh = shape_features::icosphere(1);
    /// let mirror = mesh.mirrored();
    /// assert_eq!(mirror.vertices()[3][0], -mesh.vertices()[3][0]);
    /// assert_eq!(mirror.faces()[0], [mesh.faces()[0][0], mesh.faces()[0][2], mesh.faces()[0][1]]);
    /// ```
    #[must_use]
    pub fn mirrored(&self) -> Self {
        Self {
            vertices: self.vertices.iter().map(|p| [-p[0], p[1], p[2]]).collect(),
            faces: self.faces.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        }
    }

    /// A copy with the corner order of the faces in `which` reversed (their
    /// normals turned over); ids out of range are ignored.
    ///
    /// # Example
    /// ```
    /// let sphere = shape_features::icosphere(1);
    /// let turned = sphere.with_faces_reversed(&[0]);
    /// let [a, b, c] = sphere.faces()[0];
    /// assert_eq!(turned.faces()[0], [a, c, b]);
    /// assert_eq!(turned.faces()[1], sphere.faces()[1]);
    /// ```
    #[must_use]
    pub fn with_faces_reversed(&self, which: &[usize]) -> Self {
        let mut faces = self.faces.clone();
        for &f in which {
            if let Some([_, b, c]) = faces.get_mut(f) {
                std::mem::swap(b, c);
            }
        }
        Self {
            vertices: self.vertices.clone(),
            faces,
        }
    }

    /// A copy with every vertex moved by `transform` (same connectivity).
    ///
    /// # Errors
    /// [`MeshError::NonFiniteCoordinate`] if the transform produces NaN or infinity.
    pub fn map_vertices(
        &self,
        transform: impl Fn([f64; 3]) -> [f64; 3],
    ) -> Result<Self, MeshError> {
        Self::new(
            self.vertices.iter().map(|&p| transform(p)).collect(),
            self.faces.clone(),
        )
    }

    /// A copy whose vertices are renumbered: old vertex `v` becomes new vertex
    /// `new_of_old[v]`. Faces are rewritten accordingly, so the surface is the
    /// same; only the numbering changes.
    ///
    /// # Panics
    /// If `new_of_old` is not a permutation of `0..n_vertices()`.
    #[must_use]
    pub fn permute_vertices(&self, new_of_old: &[usize]) -> Self {
        let n = self.n_vertices();
        assert_eq!(new_of_old.len(), n, "permutation has the wrong length");
        let mut vertices = vec![[f64::NAN; 3]; n];
        let mut seen = vec![false; n];
        for (old, &new) in new_of_old.iter().enumerate() {
            assert!(new < n && !seen[new], "not a permutation");
            seen[new] = true;
            vertices[new] = self.vertices[old];
        }
        let faces = self
            .faces
            .iter()
            .map(|f| f.map(|v| new_of_old[v]))
            .collect();
        Self { vertices, faces }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(matches!(
            TriMesh::new(vec![], vec![[0, 1, 2]]),
            Err(MeshError::NoVertices)
        ));
        assert!(matches!(
            TriMesh::new(v.clone(), vec![]),
            Err(MeshError::NoFaces)
        ));
        assert!(matches!(
            TriMesh::new(v.clone(), vec![[0, 1, 3]]),
            Err(MeshError::FaceIndexOutOfBounds {
                face: 0,
                index: 3,
                vertex_count: 3
            })
        ));
        assert!(matches!(
            TriMesh::new(v.clone(), vec![[0, 2, 2]]),
            Err(MeshError::RepeatedFaceIndex { face: 0, index: 2 })
        ));
        let mut bad = v;
        bad[1][2] = f64::NAN;
        assert!(matches!(
            TriMesh::new(bad, vec![[0, 1, 2]]),
            Err(MeshError::NonFiniteCoordinate { vertex: 1 })
        ));
    }

    #[test]
    fn permutation_keeps_the_surface() {
        let mesh = crate::icosphere(1);
        let n = mesh.n_vertices();
        let perm: Vec<usize> = (0..n).map(|v| (v * 5 + 3) % n).collect();
        let shuffled = mesh.permute_vertices(&perm);
        assert!((shuffled.area() - mesh.area()).abs() < 1e-12);
        for v in 0..n {
            assert_eq!(shuffled.vertices()[perm[v]], mesh.vertices()[v]);
        }
    }
}
