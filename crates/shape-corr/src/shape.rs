//! Per-shape precomputation: spectrum, heat kernel signature, feature points,
//! their geodesic distances and their ESF priors.

use crate::{MatchConfig, MatchError};
use rand::SeedableRng;
use rayon::prelude::*;
use shape_features::vec3::{cross, dot, sub};
use shape_features::{
    Adjacency, BallSampler, EdgeGeodesics, EsfParams, Spectrum, SpectrumParams, TriMesh,
    connected_components, esf_descriptor, faces_to_flip, farthest_point_sampling,
    geodesically_separated, heat_kernel_chirality, heat_kernel_signature, laplacian_spectrum,
    largest_component, local_maxima, scaled_heat_kernel_signature,
};
use std::borrow::Cow;
use std::time::Instant;

/// Seconds spent preparing one shape, stage by stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ShapeTimings {
    /// Cotangent Laplacian, mass matrix and eigenpairs.
    pub spectrum: f64,
    /// Heat kernel signature, its maxima and farthest point completion.
    pub feature_points: f64,
    /// Geodesic distances and directions among the feature points, their
    /// heat kernel chirality and the vertex signatures when they are on.
    pub geodesics: f64,
    /// Ball sampling and ESF descriptors of the priors.
    pub priors: f64,
}

/// Everything the matcher computes on one shape before comparing it with
/// another: reusable when one shape is matched against many.
///
/// All per-vertex data refer to [`PreparedShape::mesh`], the largest connected
/// component of the input with its faces oriented consistently;
/// [`PreparedShape::input_vertices`] maps its vertex ids back to the input's.
#[derive(Debug, Clone)]
pub struct PreparedShape {
    /// The mesh the features live on: the input's largest component, its
    /// faces oriented consistently and outward
    /// ([`shape_features::faces_to_flip`]), so that orientation means the
    /// same on both shapes of a pair.
    pub mesh: TriMesh,
    /// Faces of the largest component whose corner order was reversed for
    /// that; 0 for a consistently oriented, outward-facing input.
    pub reoriented_faces: usize,
    /// `input_vertices[v]` is the input vertex id of vertex `v` of `mesh`.
    pub input_vertices: Vec<usize>,
    /// Number of vertices of the input mesh.
    pub input_vertex_count: usize,
    /// Input vertices outside the largest component, each with its nearest
    /// (Euclidean) vertex of `mesh`; empty for a connected input.
    pub outside_vertices: Vec<(usize, usize)>,
    /// `sqrt(area)` of `mesh`, the unit of every normalised distance.
    pub sqrt_area: f64,
    /// The low Laplace-Beltrami eigenpairs of `mesh`.
    pub spectrum: Spectrum,
    /// Dijkstra geodesics on the edge graph of `mesh`.
    pub geodesics: EdgeGeodesics,
    /// The absolute heat kernel signature time: `MatchConfig::hks_time`
    /// divided by the first non-zero eigenvalue.
    pub hks_time: f64,
    /// Heat kernel signature of every vertex at `hks_time`.
    pub hks: Vec<f64>,
    /// Feature points (vertex ids of `mesh`): HKS maxima first, then
    /// geodesic farthest points.
    pub feature_points: Vec<usize>,
    /// How many of `feature_points` are HKS maxima.
    pub hks_maxima: usize,
    /// HKS value of each feature point.
    pub feature_hks: Vec<f64>,
    /// Position of each feature point.
    pub feature_positions: Vec<[f64; 3]>,
    /// Unit vertex normal of each feature point.
    pub feature_normals: Vec<[f64; 3]>,
    /// Row-major `n x n` geodesic distances among the feature points,
    /// divided by `sqrt_area`.
    pub feature_distances: Vec<f64>,
    /// Edge-graph geodesic distance field of each feature point
    /// (`n_feature_points` vectors over the vertices of `mesh`, unnormalised),
    /// kept for the trilateration of matches that land on feature points.
    pub feature_fields: Vec<Vec<f64>>,
    /// Row-major `n x n` unit tangent directions: entry `a * n + b` is the
    /// direction at feature point `a` in which the geodesic distance to
    /// feature point `b` falls fastest (zero where undefined).
    pub feature_directions: Vec<[f64; 3]>,
    /// [`shape_features::heat_kernel_chirality`] of every ordered triple of
    /// feature points (`n^3` values, entry `(a * n + b) * n + c`) at
    /// [`MatchConfig::orientation_time`]; empty when the orientation
    /// potential is off or that time is zero.
    pub feature_chirality: Vec<f64>,
    /// Standardised multi-scale log heat kernel signature of every vertex
    /// (`SIGNATURE_TIMES.len()` values per vertex, row-major), compared by
    /// trilateration when [`MatchConfig::refinement_signature_weight`] is
    /// positive; empty otherwise.
    pub vertex_signatures: Vec<f64>,
    /// ESF descriptor (640 bins) of each feature point's prior ball; empty
    /// when the prior is switched off.
    pub feature_descriptors: Vec<Vec<f64>>,
    /// Seconds per stage.
    pub timings: ShapeTimings,
}

impl PreparedShape {
    /// Precomputes what `config` needs on `mesh`, with `n_feature_points`
    /// feature points.
    ///
    /// `role` names the shape in error messages (`"source"` or `"target"`).
    ///
    /// # Errors
    /// [`MatchError::TooFewVertices`] if the largest component is too small
    /// for the feature points and eigenpairs, or the errors of the solvers.
    pub fn new(
        mesh: &TriMesh,
        config: &MatchConfig,
        n_feature_points: usize,
        role: &'static str,
    ) -> Result<Self, MatchError> {
        config.validate()?;
        // A mesh of one component is its own largest component: it is used in
        // place and copied into the result only at the end, after the peak
        // memory of the eigensolver (36 MB less at a million faces).
        let (mut mesh_c, input_vertices) = if connected_components(mesh).vertex_counts.len() == 1 {
            (Cow::Borrowed(mesh), (0..mesh.n_vertices()).collect())
        } else {
            let component = largest_component(mesh);
            (Cow::Owned(component.mesh), component.kept_vertices)
        };
        // Mixed or inward face orientation would corrupt every comparison of
        // handedness (orientation scores, mirror repair); the intrinsic
        // quantities do not depend on it.
        let flips = faces_to_flip(&mesh_c);
        let reoriented_faces = flips.len();
        if reoriented_faces > 0 {
            mesh_c = Cow::Owned(mesh_c.with_faces_reversed(&flips));
        }
        let needed = (config.eigenpairs + 1).max(n_feature_points);
        if mesh_c.n_vertices() <= needed {
            return Err(MatchError::TooFewVertices {
                shape: role,
                vertices: mesh_c.n_vertices(),
                needed: needed + 1,
            });
        }
        let sqrt_area = mesh_c.area().sqrt();

        let clock = Instant::now();
        let spectrum = laplacian_spectrum(
            &mesh_c,
            &SpectrumParams {
                k: config.eigenpairs,
                ..SpectrumParams::default()
            },
        )?;
        let spectrum_seconds = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let geodesics = EdgeGeodesics::new(&mesh_c);
        let lambda_1 = first_nonzero_eigenvalue(&spectrum.eigenvalues);
        let hks_time = config.hks_time / lambda_1;
        let hks_matrix = heat_kernel_signature(&spectrum, &[hks_time])?;
        let hks: Vec<f64> = (0..mesh_c.n_vertices())
            .map(|v| hks_matrix[(v, 0)])
            .collect();
        let adjacency = Adjacency::new(&mesh_c);
        let mut maxima = local_maxima(&adjacency, &hks, config.hks_rings);
        if config.hks_separation > 0.0 {
            maxima =
                geodesically_separated(&geodesics, &maxima, config.hks_separation * sqrt_area)?;
        }
        maxima.truncate(n_feature_points);
        let hks_maxima = maxima.len();
        let feature_points = farthest_point_sampling(&geodesics, n_feature_points, &maxima)?;
        let feature_seconds = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let n = feature_points.len();
        let fields = geodesics.distances_from_each(&feature_points)?;
        let mut feature_distances = vec![0.0; n * n];
        for (a, &va) in feature_points.iter().enumerate() {
            for (b, field) in fields.iter().enumerate() {
                feature_distances[a * n + b] = field[va] / sqrt_area;
            }
        }
        let feature_directions = geodesic_directions(&mesh_c, &feature_points, &fields);
        let feature_chirality = if config.orientation_weight > 0.0 && config.orientation_time > 0.0
        {
            heat_kernel_chirality(&mesh_c, &spectrum, &feature_points, config.orientation_time)?
        } else {
            Vec::new()
        };
        let vertex_signatures = if config.refinement_signature_weight > 0.0 {
            vertex_signatures(&spectrum)?
        } else {
            Vec::new()
        };
        let geodesic_seconds = clock.elapsed().as_secs_f64();

        let normals = mesh_c.vertex_normals();
        let feature_positions: Vec<[f64; 3]> = feature_points
            .iter()
            .map(|&v| mesh_c.vertices()[v])
            .collect();
        let feature_normals = feature_points.iter().map(|&v| normals[v]).collect();
        let feature_hks = feature_points.iter().map(|&v| hks[v]).collect();

        let clock = Instant::now();
        let feature_descriptors = priors_if_weighted(&mesh_c, &feature_positions, config)?;
        let prior_seconds = clock.elapsed().as_secs_f64();
        debug_assert_eq!(feature_distances.len(), n * n);

        let outside_vertices = nearest_inside(mesh, &mesh_c, &input_vertices);
        Ok(Self {
            input_vertex_count: mesh.n_vertices(),
            outside_vertices,
            mesh: mesh_c.into_owned(),
            reoriented_faces,
            input_vertices,
            sqrt_area,
            spectrum,
            geodesics,
            hks_time,
            hks,
            feature_points,
            hks_maxima,
            feature_hks,
            feature_positions,
            feature_normals,
            feature_distances,
            feature_fields: fields,
            feature_directions,
            feature_chirality,
            vertex_signatures,
            feature_descriptors,
            timings: ShapeTimings {
                spectrum: spectrum_seconds,
                feature_points: feature_seconds,
                geodesics: geodesic_seconds,
                priors: prior_seconds,
            },
        })
    }
}

impl PreparedShape {
    /// This shape as [`PreparedShape::new`] would prepare it with seed
    /// `seed`: only the prior descriptors depend on the seed, so only they
    /// are computed again.
    ///
    /// # Errors
    /// As [`PreparedShape::new`] for the priors.
    pub fn reseeded(&self, config: &MatchConfig, seed: u64) -> Result<Self, MatchError> {
        let config = MatchConfig {
            seed,
            ..config.clone()
        };
        let clock = Instant::now();
        let feature_descriptors = priors_if_weighted(&self.mesh, &self.feature_positions, &config)?;
        let mut shape = Self {
            feature_descriptors,
            ..self.clone()
        };
        shape.timings.priors = clock.elapsed().as_secs_f64();
        Ok(shape)
    }

    /// `local[v_input]` is the vertex of `mesh` for input vertex `v_input`,
    /// `None` outside the largest component.
    pub fn local_ids(&self) -> Vec<Option<usize>> {
        let mut local = vec![None; self.input_vertex_count];
        for (v, &input) in self.input_vertices.iter().enumerate() {
            local[input] = Some(v);
        }
        local
    }
}

/// For every input vertex not kept in the component, its nearest kept vertex
/// (kd-tree on the kept positions).
fn nearest_inside(input: &TriMesh, component: &TriMesh, kept: &[usize]) -> Vec<(usize, usize)> {
    if kept.len() == input.n_vertices() {
        return Vec::new();
    }
    let tree: kiddo::ImmutableKdTree<f64, 3> =
        kiddo::ImmutableKdTree::new_from_slice(component.vertices())
            .expect("a validated mesh has finite vertices");
    let one = std::num::NonZeroUsize::MIN;
    let mut is_kept = vec![false; input.n_vertices()];
    for &v in kept {
        is_kept[v] = true;
    }
    (0..input.n_vertices())
        .filter(|&v| !is_kept[v])
        .map(|v| {
            let nearest = tree
                .query(&input.vertices()[v])
                .nearest_n::<kiddo::SquaredEuclidean<f64>>(one)
                .execute();
            (v, nearest[0].item as usize)
        })
        .collect()
}

/// Unit directions `-grad d_b` at every feature point `a` for every distance
/// field `d_b` (`fields[b]`, one per feature point): the area-weighted mean of
/// the per-face gradients of the piecewise-linear field over the faces around
/// `a`, projected on the tangent plane.
fn geodesic_directions(mesh: &TriMesh, points: &[usize], fields: &[Vec<f64>]) -> Vec<[f64; 3]> {
    let n = points.len();
    let mut rank = vec![usize::MAX; mesh.n_vertices()];
    for (a, &v) in points.iter().enumerate() {
        rank[v] = a;
    }
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (f, face) in mesh.faces().iter().enumerate() {
        for &v in face {
            if rank[v] != usize::MAX {
                faces_of[rank[v]].push(f);
            }
        }
    }
    let normals = mesh.vertex_normals();
    let mut directions = vec![[0.0; 3]; n * n];
    for a in 0..n {
        let normal = normals[points[a]];
        for (b, field) in fields.iter().enumerate() {
            if a == b {
                continue;
            }
            let mut g = [0.0; 3];
            for &f in &faces_of[a] {
                let face = mesh.faces()[f];
                let [p0, p1, p2] = mesh.face_corners(f);
                let values = face.map(|v| field[v]);
                if values.iter().any(|x| !x.is_finite()) {
                    continue;
                }
                // Per face, grad = sum_i f_i (N x e_i) / (2A) with e_i the edge
                // opposite corner i and N the unit normal; weighted by the area
                // A this is sum_i f_i (n x e_i) / (2 |n|) for n = 2A N.
                let nf = mesh.face_normal_scaled(f);
                let twice_area_sq = dot(nf, nf);
                if twice_area_sq <= 0.0 {
                    continue;
                }
                let edges = [sub(p2, p1), sub(p0, p2), sub(p1, p0)];
                for (value, edge) in values.iter().zip(edges) {
                    let c = cross(nf, edge);
                    for k in 0..3 {
                        g[k] += value * c[k] / (2.0 * twice_area_sq.sqrt());
                    }
                }
            }
            // Tangent part, pointing towards b.
            let along = dot(g, normal);
            let t = [
                -(g[0] - along * normal[0]),
                -(g[1] - along * normal[1]),
                -(g[2] - along * normal[2]),
            ];
            let len = dot(t, t).sqrt();
            if len > 0.0 {
                directions[a * n + b] = t.map(|c| c / len);
            }
        }
    }
    directions
}

/// The smallest eigenvalue that is clearly above zero (the Fiedler value of a
/// connected mesh), used as the natural time unit of the heat kernel.
fn first_nonzero_eigenvalue(eigenvalues: &[f64]) -> f64 {
    let largest = eigenvalues
        .last()
        .copied()
        .unwrap_or(1.0)
        .abs()
        .max(f64::MIN_POSITIVE);
    eigenvalues
        .iter()
        .copied()
        .find(|&l| l > 1e-8 * largest)
        .unwrap_or(largest)
}

/// [`prior_descriptors`] when the prior potential has weight, none otherwise.
fn priors_if_weighted(
    mesh: &TriMesh,
    centres: &[[f64; 3]],
    config: &MatchConfig,
) -> Result<Vec<Vec<f64>>, MatchError> {
    if config.weights().1 > 0.0 {
        prior_descriptors(mesh, centres, config)
    } else {
        Ok(Vec::new())
    }
}

/// ESF descriptors of the surface inside a ball of radius
/// `prior_radius * bounding-box diagonal` around each point, in parallel.
/// Each ball has its own seed, derived from the configuration's seed and the
/// point's rank, so the result does not depend on thread scheduling.
fn prior_descriptors(
    mesh: &TriMesh,
    centres: &[[f64; 3]],
    config: &MatchConfig,
) -> Result<Vec<Vec<f64>>, MatchError> {
    let sampler = BallSampler::new(mesh);
    let radius = config.prior_radius * mesh.bounding_box_diagonal();
    centres
        .par_iter()
        .enumerate()
        .map(|(rank, &centre)| {
            let seed = config.seed ^ (0x9E37_79B9_7F4A_7C15_u64.wrapping_mul(rank as u64 + 1));
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
            let points = sampler.sample(centre, radius, config.prior_samples, &mut rng)?;
            let descriptor = esf_descriptor(
                &points,
                &EsfParams {
                    samples: config.esf_samples,
                    seed,
                    ..EsfParams::default()
                },
            )?;
            Ok(descriptor.as_slice().to_vec())
        })
        .collect()
}

/// Diffusion times of [`PreparedShape::vertex_signatures`], in units of the area: from
/// about the smallest time 100 eigenpairs resolve (`4 ln 10 / lambda_100`
/// is about 0.007 by Weyl's law) up by factors of two, the scales of local
/// curvature (a chest against a back).
pub const SIGNATURE_TIMES: [f64; 4] = [0.008, 0.016, 0.032, 0.064];

/// `ln` of the scale-normalised heat kernel signature of every vertex at
/// [`SIGNATURE_TIMES`] (times the area), each time standardised with its
/// area-weighted mean and deviation over the shape; row-major `V x T`.
fn vertex_signatures(spectrum: &Spectrum) -> Result<Vec<f64>, MatchError> {
    let area: f64 = spectrum.mass.iter().sum();
    let times: Vec<f64> = SIGNATURE_TIMES.iter().map(|t| t * area).collect();
    let hks = scaled_heat_kernel_signature(spectrum, &times)?;
    let (n, nt) = (hks.nrows(), times.len());
    let mut out = vec![0.0; n * nt];
    for j in 0..nt {
        let logs: Vec<f64> = hks
            .col(j)
            .iter()
            .map(|&x| x.max(f64::MIN_POSITIVE).ln())
            .collect();
        let mean = logs
            .iter()
            .zip(&spectrum.mass)
            .map(|(x, m)| x * m)
            .sum::<f64>()
            / area;
        let variance = logs
            .iter()
            .zip(&spectrum.mass)
            .map(|(x, m)| (x - mean).powi(2) * m)
            .sum::<f64>()
            / area;
        let deviation = variance.sqrt().max(1e-12);
        for (v, x) in logs.iter().enumerate() {
            out[v * nt + j] = (x - mean) / deviation;
        }
    }
    Ok(out)
}
