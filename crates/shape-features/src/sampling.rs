//! Uniform, area-weighted random points on a mesh surface, on the whole
//! surface or inside a Euclidean ball.

use rand::{Rng, RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::error::SolverError;
use crate::mesh::{TriMesh, dot, norm, sub};

/// A point on a mesh surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Index of the face the point lies on.
    pub face: usize,
    /// Barycentric coordinates with respect to the face's corners, in face
    /// order; non-negative and summing to 1.
    pub barycentric: [f64; 3],
    /// Position in space.
    pub position: [f64; 3],
}

/// Draws points uniformly with respect to surface area.
///
/// Holds the prefix sums of the face areas: a face is chosen by binary search
/// (O(log F) per sample) and a point inside it with the square-root trick
/// (Osada, Funkhouser, Chazelle, Dobkin, "Shape distributions", ACM TOG 2002,
/// eq. 1), which is uniform on the triangle. Faces of zero area are never
/// chosen.
///
/// # Example
/// ```
/// use rand::SeedableRng;
/// use shape_features::{icosphere, SurfaceSampler};
/// let sphere = icosphere(3);
/// let sampler = SurfaceSampler::new(&sphere)?;
/// let points = sampler.sample(1000, &mut rand_pcg::Pcg64::seed_from_u64(7));
/// assert_eq!(points.len(), 1000);
/// // Points lie on the faces, just inside the unit sphere.
/// assert!(points.iter().all(|p| {
///     let r = p.position.iter().map(|x| x * x).sum::<f64>().sqrt();
///     r > 0.99 && r <= 1.0 + 1e-12
/// }));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
#[derive(Debug, Clone)]
pub struct SurfaceSampler<'a> {
    mesh: &'a TriMesh,
    cumulative: Vec<f64>,
    last_positive: usize,
}

impl<'a> SurfaceSampler<'a> {
    /// Prepares sampling of `mesh` (O(F)).
    ///
    /// # Errors
    /// [`SolverError::ZeroArea`] if every face has zero area.
    pub fn new(mesh: &'a TriMesh) -> Result<Self, SolverError> {
        let areas = mesh.face_areas();
        let last_positive = areas
            .iter()
            .rposition(|&a| a > 0.0)
            .ok_or(SolverError::ZeroArea)?;
        let mut total = 0.0;
        let cumulative = areas
            .iter()
            .map(|&a| {
                total += a;
                total
            })
            .collect();
        Ok(Self {
            mesh,
            cumulative,
            last_positive,
        })
    }

    /// Total area of the surface.
    pub fn area(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// Draws one point.
    pub fn sample_one(&self, rng: &mut (impl Rng + ?Sized)) -> SurfacePoint {
        let x = rng.random::<f64>() * self.area();
        let face = self
            .cumulative
            .partition_point(|&c| c <= x)
            .min(self.last_positive);
        point_in_face(self.mesh, face, rng.random(), rng.random())
    }

    /// Draws `n` independent points.
    ///
    /// Complexity: O(n log F).
    pub fn sample(&self, n: usize, rng: &mut (impl Rng + ?Sized)) -> Vec<SurfacePoint> {
        (0..n).map(|_| self.sample_one(rng)).collect()
    }
}

/// `n` uniform random points on the surface of `mesh`, from a PCG-64 stream
/// seeded with `seed`: one-shot form of [`SurfaceSampler`].
///
/// # Errors
/// [`SolverError::ZeroArea`] if the mesh has zero area.
///
/// # Example
/// ```
/// let plane = shape_features::grid(4, 4, 2.0, 1.0);
/// let points = shape_features::sample_surface(&plane, 100, 42)?;
/// assert!(points.iter().all(|p| p.position[2] == 0.0 && p.position[0] <= 2.0));
/// assert_eq!(points, shape_features::sample_surface(&plane, 100, 42)?);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn sample_surface(
    mesh: &TriMesh,
    n: usize,
    seed: u64,
) -> Result<Vec<SurfacePoint>, SolverError> {
    let sampler = SurfaceSampler::new(mesh)?;
    Ok(sampler.sample(n, &mut Pcg64::seed_from_u64(seed)))
}

/// Uniform point in face `f` from two uniform numbers in [0, 1).
fn point_in_face(mesh: &TriMesh, face: usize, r1: f64, r2: f64) -> SurfacePoint {
    let s = r1.sqrt();
    let barycentric = [1.0 - s, s * (1.0 - r2), s * r2];
    let corners = mesh.face_corners(face);
    let mut position = [0.0; 3];
    for k in 0..3 {
        position[k] = barycentric[0] * corners[0][k]
            + barycentric[1] * corners[1][k]
            + barycentric[2] * corners[2][k];
    }
    SurfacePoint {
        face,
        barycentric,
        position,
    }
}

/// Draws surface points inside a Euclidean ball: the support region of a
/// local shape descriptor (Remil et al. 2018 sample about 20,000 points in a
/// ball of radius 0.05-0.1 times the bounding-box diagonal around each feature
/// point and describe them with ESF).
///
/// Keeps each face's area and bounding sphere; a query scans the faces,
/// keeps those whose closest point to the centre lies within the radius (an
/// exact ball-triangle test), samples them by area and rejects points outside
/// the ball. The accepted points are uniform on the part of the surface inside
/// the ball.
///
/// # Example
/// ```
/// use rand::SeedableRng;
/// use shape_features::{grid, BallSampler};
/// let plane = grid(20, 20, 1.0, 1.0);
/// let sampler = BallSampler::new(&plane);
/// let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
/// let points = sampler.sample([0.5, 0.5, 0.0], 0.2, 500, &mut rng)?;
/// assert_eq!(points.len(), 500);
/// assert!(points.iter().all(|p| (p[0] - 0.5).hypot(p[1] - 0.5) <= 0.2));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
#[derive(Debug, Clone)]
pub struct BallSampler<'a> {
    mesh: &'a TriMesh,
    areas: Vec<f64>,
    centroids: Vec<[f64; 3]>,
    bounding_radii: Vec<f64>,
}

/// Upper bound on draws per requested point before [`BallSampler::sample`]
/// gives up on a ball that holds a vanishing fraction of its candidate faces.
const MAX_DRAWS_PER_POINT: usize = 1000;

impl<'a> BallSampler<'a> {
    /// Prepares ball queries on `mesh` (O(F)).
    pub fn new(mesh: &'a TriMesh) -> Self {
        let mut centroids = Vec::with_capacity(mesh.n_faces());
        let mut bounding_radii = Vec::with_capacity(mesh.n_faces());
        for f in 0..mesh.n_faces() {
            let [a, b, c] = mesh.face_corners(f);
            let g = [
                (a[0] + b[0] + c[0]) / 3.0,
                (a[1] + b[1] + c[1]) / 3.0,
                (a[2] + b[2] + c[2]) / 3.0,
            ];
            let r = norm(sub(a, g)).max(norm(sub(b, g))).max(norm(sub(c, g)));
            centroids.push(g);
            bounding_radii.push(r);
        }
        Self {
            mesh,
            areas: mesh.face_areas(),
            centroids,
            bounding_radii,
        }
    }

    /// Up to `n` uniform random surface points within distance `radius` of
    /// `center`.
    ///
    /// # Returns
    /// `n` points, unless the ball holds (almost) no surface: if no face of
    /// positive area meets the ball the result is empty, and the search stops
    /// after `1000 n` draws (returning the points found so far) when less
    /// than about 0.1% of the candidate faces' area lies inside the ball,
    /// which only happens for a radius far below the edge length.
    ///
    /// # Errors
    /// [`SolverError::InvalidArgument`] if `radius` is negative or not finite,
    /// or `center` is not finite.
    ///
    /// Complexity: O(F) for the face scan plus O(n log F_ball) for sampling.
    pub fn sample(
        &self,
        center: [f64; 3],
        radius: f64,
        n: usize,
        rng: &mut (impl Rng + ?Sized),
    ) -> Result<Vec<[f64; 3]>, SolverError> {
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(SolverError::InvalidArgument(format!(
                "ball radius must be finite and non-negative, got {radius}"
            )));
        }
        if center.iter().any(|c| !c.is_finite()) {
            return Err(SolverError::InvalidArgument(format!(
                "ball centre must be finite, got {center:?}"
            )));
        }
        let r2 = radius * radius;
        let mut faces = Vec::new();
        let mut cumulative = Vec::new();
        let mut total = 0.0;
        for f in 0..self.mesh.n_faces() {
            if self.areas[f] <= 0.0 {
                continue;
            }
            let reach = radius + self.bounding_radii[f];
            let gap = sub(self.centroids[f], center);
            if dot(gap, gap) > reach * reach {
                continue;
            }
            let [a, b, c] = self.mesh.face_corners(f);
            let q = closest_point_on_triangle(center, a, b, c);
            let d = sub(q, center);
            if dot(d, d) <= r2 {
                total += self.areas[f];
                faces.push(f);
                cumulative.push(total);
            }
        }
        let mut points = Vec::with_capacity(n);
        if faces.is_empty() {
            return Ok(points);
        }
        let max_draws = n.saturating_mul(MAX_DRAWS_PER_POINT);
        let mut draws = 0;
        while points.len() < n && draws < max_draws {
            draws += 1;
            let x = rng.random::<f64>() * total;
            let k = cumulative.partition_point(|&c| c <= x).min(faces.len() - 1);
            let p = point_in_face(self.mesh, faces[k], rng.random(), rng.random()).position;
            let d = sub(p, center);
            if dot(d, d) <= r2 {
                points.push(p);
            }
        }
        Ok(points)
    }
}

/// Uniform random surface points of `mesh` inside the ball of `radius` around
/// `center`, from a PCG-64 stream seeded with `seed`: one-shot form of
/// [`BallSampler::sample`] (same returns and errors).
///
/// # Errors
/// [`SolverError::InvalidArgument`] for a negative or non-finite radius or a
/// non-finite centre.
///
/// # Example
/// ```
/// let sphere = shape_features::icosphere(4);
/// let north = [0.0, 0.0, 1.0];
/// let points = shape_features::ball_samples(&sphere, north, 0.3, 200, 5)?;
/// assert_eq!(points.len(), 200);
/// assert!(points.iter().all(|p| p[2] > 0.9));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn ball_samples(
    mesh: &TriMesh,
    center: [f64; 3],
    radius: f64,
    n: usize,
    seed: u64,
) -> Result<Vec<[f64; 3]>, SolverError> {
    BallSampler::new(mesh).sample(center, radius, n, &mut Pcg64::seed_from_u64(seed))
}

/// Closest point to `p` on triangle `abc` (Ericson, Real-Time Collision
/// Detection, 2005, section 5.1.5). Works for degenerate triangles too.
pub(crate) fn closest_point_on_triangle(
    p: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
) -> [f64; 3] {
    let lerp = |u: [f64; 3], w: [f64; 3], t: f64| {
        [
            u[0] + t * (w[0] - u[0]),
            u[1] + t * (w[1] - u[1]),
            u[2] + t * (w[2] - u[2]),
        ]
    };
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return lerp(a, b, d1 / (d1 - d3));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return lerp(a, c, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return lerp(b, c, (d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom <= 0.0 {
        // Degenerate (collinear) triangle: the closest of its three edges.
        let mut best = a;
        let mut best_d = f64::INFINITY;
        for (u, w) in [(a, b), (b, c), (c, a)] {
            let e = sub(w, u);
            let ee = dot(e, e);
            let t = if ee > 0.0 {
                (dot(sub(p, u), e) / ee).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = lerp(u, w, t);
            let dq = sub(q, p);
            if dot(dq, dq) < best_d {
                best_d = dot(dq, dq);
                best = q;
            }
        }
        return best;
    }
    let v = vb / denom;
    let w = vc / denom;
    [
        a[0] + ab[0] * v + ac[0] * w,
        a[1] + ab[1] * v + ac[1] * w,
        a[2] + ab[2] * v + ac[2] * w,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_regions() {
        let near = |p: [f64; 3], q: [f64; 3]| norm(sub(p, q)) < 1e-15;
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let cases = [
            ([0.2, 0.2, 3.0], [0.2, 0.2, 0.0]), // above the face
            ([-1.0, -1.0, 0.0], a),             // vertex regions
            ([2.0, -0.5, 1.0], b),
            ([-0.5, 2.0, -1.0], c),
            ([0.5, -2.0, 0.0], [0.5, 0.0, 0.0]), // edge regions
            ([-3.0, 0.25, 0.0], [0.0, 0.25, 0.0]),
            ([1.0, 1.0, 0.0], [0.5, 0.5, 0.0]),
        ];
        for (p, expected) in cases {
            assert!(
                near(closest_point_on_triangle(p, a, b, c), expected),
                "{p:?}"
            );
        }
        // A collinear triangle: the closest point of its segments.
        let line = closest_point_on_triangle([0.5, 1.0, 0.0], a, b, [2.0, 0.0, 0.0]);
        assert!(near(line, [0.5, 0.0, 0.0]));
    }

    #[test]
    fn zero_area_mesh_is_rejected() {
        let flat = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        assert!(matches!(
            SurfaceSampler::new(&flat),
            Err(SolverError::ZeroArea)
        ));
        let sampler = BallSampler::new(&flat);
        let mut rng = Pcg64::seed_from_u64(0);
        assert!(
            sampler
                .sample([0.0; 3], 1.0, 10, &mut rng)
                .unwrap()
                .is_empty()
        );
    }
}
