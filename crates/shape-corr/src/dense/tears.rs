//! Tear repair: a dense map that sends one small part of the source (a
//! hand, a foot, a fingertip) to the wrong limb of the target, while the
//! rest is right, tears the surface along that part's border. The part is
//! mapped again, by the functional map of the rest of the map, inside the
//! target region its border's images can reach.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use shape_features::EdgeGeodesics;
use shape_features::vec3::{norm, sub};

use super::error::DenseMapError;
use super::nearest::nearest_rows;
use super::orientation::check_p2p;
use super::shape::SpectralShape;

/// Parameters of [`repair_tears`]; distances are over `sqrt(area)` of their
/// shape.
#[derive(Debug, Clone, PartialEq)]
pub struct TearRepairParams {
    /// A source edge is torn when the (Euclidean) distance between its two
    /// vertices' images exceeds `jump + stretch x` its own length: the
    /// distance bounds their geodesic distance from below; `jump` is about
    /// 20 edge lengths on a mesh of 10,000 vertices.
    pub jump: f64,
    /// See [`TearRepairParams::jump`]: keeps the long edges of coarse meshes
    /// from counting as torn.
    pub stretch: f64,
    /// The largest area share of a part cut off by torn edges that is
    /// mapped again; larger parts are left as they are.
    pub max_patch_area: f64,
    /// The part left after the cut-off ones must hold at least this area
    /// share for its map to be trusted (else nothing changes).
    pub min_trusted_area: f64,
    /// A map cut into more parts than this besides the largest is broken
    /// more widely than at a limb or two, and its largest part is no
    /// reference: nothing changes.
    pub max_parts: usize,
    /// Eigenfunctions per shape of the functional map fitted to the trusted
    /// part (capped at the eigenpairs of each shape).
    pub basis: usize,
    /// A part's vertices may go to target vertices within `reach_factor x
    /// r + reach_margin` of its border's images, `r` the part's largest
    /// source distance to its border.
    pub reach_factor: f64,
    /// See [`TearRepairParams::reach_factor`].
    pub reach_margin: f64,
}

impl Default for TearRepairParams {
    fn default() -> Self {
        Self {
            jump: 0.1,
            stretch: 3.0,
            max_patch_area: 0.1,
            min_trusted_area: 0.5,
            max_parts: 2,
            basis: 30,
            reach_factor: 1.5,
            reach_margin: 0.05,
        }
    }
}

/// The result of [`repair_tears`].
#[derive(Debug, Clone, PartialEq)]
pub struct TearRepair {
    /// The map with every repaired part mapped again (equal to the input
    /// when `patches` is 0).
    pub p2p_12: Vec<usize>,
    /// Parts cut off by torn edges that were mapped again (a part that
    /// borders only other cut-off parts has no trusted border and is
    /// left as it is).
    pub patches: usize,
    /// Source vertices in those parts.
    pub vertices: usize,
}

/// Finds the parts of the source that `p2p_12` cuts off from the rest by
/// torn edges (edges whose ends' images lie far apart, see
/// [`TearRepairParams::jump`]) and maps each again: the functional map
/// (`basis x basis`) is fitted by least squares to the map of the largest
/// part, and each cut-off vertex goes to the target vertex nearest to its
/// embedding among those within reach of the images of the part's border
/// (see [`TearRepairParams::reach_factor`]). A map whose largest part holds
/// less than [`TearRepairParams::min_trusted_area`], or that is cut into
/// more than [`TearRepairParams::max_parts`] other parts, is left alone.
///
/// Such parts are the spectral map's typical local failure between
/// left-right symmetric limbs: on SCB Humans, maps right everywhere but at
/// one hand, whose fingertip lands on the other hand more than one
/// `sqrt(area)` away (docs/benchmarks.md, "Tear repair").
///
/// # Errors
/// [`DenseMapError::MapLengthMismatch`] or [`DenseMapError::MapOutOfBounds`]
/// for a map that does not fit the shapes; [`DenseMapError::InvalidParameter`]
/// for a non-finite or negative parameter or a basis of 0.
///
/// Complexity: O(E) for the cut; for each repaired part two Dijkstra
/// searches and O(P R k) for the nearest neighbours (P part vertices, R
/// target vertices within reach); O(n1 k²) for the fit when a part is
/// repaired.
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{repair_tears, SpectralShape, TearRepairParams};
/// use shape_features::icosphere;
/// let mesh = icosphere(3);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// let phi = Mat::from_fn(n, 4, |v, j| if j == 0 { 1.0 } else { mesh.vertices()[v][j - 1] });
/// let sphere = SpectralShape::new(&mesh, &[0.0, 2.0, 2.0, 2.0], phi.as_ref(), &mass)?;
/// // The identity, except that a cap around the north pole goes to the south.
/// let pole = |v: usize| mesh.vertices()[v][2] > 0.95;
/// let south = (0..n).min_by(|&a, &b| mesh.vertices()[a][2].total_cmp(&mesh.vertices()[b][2])).unwrap();
/// let torn: Vec<usize> = (0..n).map(|v| if pole(v) { south } else { v }).collect();
/// let params = TearRepairParams { basis: 4, ..TearRepairParams::default() };
/// let repair = repair_tears(&sphere, &sphere, &torn, &params)?;
/// assert_eq!(repair.patches, 1);
/// assert!((0..n).filter(|&v| pole(v)).all(|v| mesh.vertices()[repair.p2p_12[v]][2] > 0.8));
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
pub fn repair_tears(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    p2p_12: &[usize],
    params: &TearRepairParams,
) -> Result<TearRepair, DenseMapError> {
    check_params(params)?;
    check_p2p(p2p_12, source.n_vertices(), target.n_vertices())?;
    let unchanged = || TearRepair {
        p2p_12: p2p_12.to_vec(),
        patches: 0,
        vertices: 0,
    };
    let parts = Parts::cut(source, target, p2p_12, params);
    let Some(trusted) = parts.largest() else {
        return Ok(unchanged());
    };
    if parts.area[trusted] < params.min_trusted_area || parts.area.len() > params.max_parts + 1 {
        return Ok(unchanged());
    }
    let patches: Vec<usize> = (0..parts.area.len())
        .filter(|&p| p != trusted && parts.area[p] <= params.max_patch_area)
        .collect();
    if patches.is_empty() {
        return Ok(unchanged());
    }
    let k1 = params.basis.min(source.n_eigen());
    let k2 = params.basis.min(target.n_eigen());
    let embedding = trusted_embedding(source, target, p2p_12, k1, k2, |v| {
        !patches.contains(&parts.label[v])
    })?;
    let phi2 = target.basis(k2, super::DenseShapeSide::Target)?;
    let (source_geodesics, target_geodesics) = (
        EdgeGeodesics::new(source.mesh()),
        EdgeGeodesics::new(target.mesh()),
    );
    let (source_unit, target_unit) = (source.area().sqrt(), target.area().sqrt());
    let mut repaired = p2p_12.to_vec();
    let (mut repaired_parts, mut vertices) = (0, 0);
    for &patch in &patches {
        let members: Vec<usize> = (0..source.n_vertices())
            .filter(|&v| parts.label[v] == patch)
            .collect();
        let border = parts.border(source, &members, trusted);
        if border.is_empty() {
            continue;
        }
        let from_border = source_geodesics.distances(&border)?;
        let depth = members.iter().map(|&v| from_border[v]).fold(0.0, f64::max) / source_unit;
        let images: Vec<usize> = border.iter().map(|&v| p2p_12[v]).collect();
        let reach = (params.reach_factor * depth + params.reach_margin) * target_unit;
        let to_images = target_geodesics.distances(&images)?;
        let candidates: Vec<usize> = (0..target.n_vertices())
            .filter(|&w| to_images[w] <= reach)
            .collect();
        let queries = Mat::from_fn(members.len(), k2, |i, j| embedding[(members[i], j)]);
        let database = Mat::from_fn(candidates.len(), k2, |i, j| phi2[(candidates[i], j)]);
        for (&v, nearest) in members
            .iter()
            .zip(nearest_rows(queries.as_ref(), database.as_ref()))
        {
            repaired[v] = candidates[nearest];
        }
        repaired_parts += 1;
        vertices += members.len();
    }
    Ok(TearRepair {
        p2p_12: repaired,
        patches: repaired_parts,
        vertices,
    })
}

fn check_params(params: &TearRepairParams) -> Result<(), DenseMapError> {
    let values = [
        ("jump", params.jump),
        ("stretch", params.stretch),
        ("max_patch_area", params.max_patch_area),
        ("min_trusted_area", params.min_trusted_area),
        ("reach_factor", params.reach_factor),
        ("reach_margin", params.reach_margin),
    ];
    if let Some((name, value)) = values.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
        return Err(DenseMapError::InvalidParameter {
            name,
            problem: format!("{value} must be finite and non-negative"),
        });
    }
    if params.basis == 0 {
        return Err(DenseMapError::InvalidParameter {
            name: "basis",
            problem: "0 must be positive".into(),
        });
    }
    Ok(())
}

/// The connected parts of the source's edge graph without its torn edges.
struct Parts {
    /// Part of each source vertex.
    label: Vec<usize>,
    /// Area share of each part (the source's normalised mass).
    area: Vec<f64>,
}

impl Parts {
    fn cut(
        source: &SpectralShape<'_>,
        target: &SpectralShape<'_>,
        p2p_12: &[usize],
        params: &TearRepairParams,
    ) -> Self {
        let n = source.n_vertices();
        let (points, images) = (source.mesh().vertices(), target.mesh().vertices());
        let scale = (target.area() / source.area()).sqrt();
        let limit = params.jump * target.area().sqrt();
        let distance = |p: [f64; 3], q: [f64; 3]| norm(sub(p, q));
        let mut kept = vec![Vec::new(); n];
        for face in source.mesh().faces() {
            for (a, b) in [(face[0], face[1]), (face[1], face[2]), (face[2], face[0])] {
                let apart = distance(images[p2p_12[a]], images[p2p_12[b]]);
                if apart <= limit + params.stretch * scale * distance(points[a], points[b]) {
                    kept[a].push(b);
                    kept[b].push(a);
                }
            }
        }
        // Breadth-first labelling of the kept edges' components.
        let mut label = vec![usize::MAX; n];
        let mut area = Vec::new();
        let mut queue = std::collections::VecDeque::new();
        for start in 0..n {
            if label[start] != usize::MAX {
                continue;
            }
            let part = area.len();
            area.push(0.0);
            label[start] = part;
            queue.push_back(start);
            while let Some(v) = queue.pop_front() {
                area[part] += source.mass()[v];
                for &w in &kept[v] {
                    if label[w] == usize::MAX {
                        label[w] = part;
                        queue.push_back(w);
                    }
                }
            }
        }
        Self { label, area }
    }

    fn largest(&self) -> Option<usize> {
        (0..self.area.len()).max_by(|&a, &b| self.area[a].total_cmp(&self.area[b]))
    }

    /// Vertices of part `trusted` that share an edge with `members`.
    fn border(&self, source: &SpectralShape<'_>, members: &[usize], trusted: usize) -> Vec<usize> {
        let inside: std::collections::HashSet<usize> = members.iter().copied().collect();
        let mut border = std::collections::BTreeSet::new();
        for face in source.mesh().faces() {
            for (a, b) in [(face[0], face[1]), (face[1], face[2]), (face[2], face[0])] {
                for (u, w) in [(a, b), (b, a)] {
                    if inside.contains(&u) && self.label[w] == trusted {
                        border.insert(w);
                    }
                }
            }
        }
        border.into_iter().collect()
    }
}

/// `Φ1 C12ᵀ` (`n1 x k2`) for the functional map `C12` fitted by weighted
/// least squares to `p2p_12` on the vertices where `trusted` holds:
/// `min Σ_v m_v ||Φ1[v] C12ᵀ - Φ2[p2p_12[v]]||²`.
fn trusted_embedding(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    p2p_12: &[usize],
    k1: usize,
    k2: usize,
    trusted: impl Fn(usize) -> bool,
) -> Result<Mat<f64>, DenseMapError> {
    let phi1 = source.basis(k1, super::DenseShapeSide::Source)?;
    let phi2 = target.basis(k2, super::DenseShapeSide::Target)?;
    let mass = source.mass();
    let weight = |v: usize| if trusted(v) { mass[v] } else { 0.0 };
    let weighted = Mat::from_fn(phi1.nrows(), k1, |v, j| weight(v) * phi1[(v, j)]);
    let pulled = Mat::from_fn(phi1.nrows(), k2, |v, j| phi2[(p2p_12[v], j)]);
    let gram = weighted.transpose() * phi1;
    let rhs = weighted.transpose() * &pulled;
    // The trusted part holds at least half the area: the Gram matrix of a
    // low basis restricted to it is well conditioned (regularised anyway).
    let regularised = Mat::from_fn(k1, k1, |i, j| {
        gram[(i, j)] + if i == j { 1e-9 } else { 0.0 }
    });
    let c21 = regularised
        .llt(Side::Lower)
        .map_err(|_| DenseMapError::SingularSystem)?
        .solve(&rhs);
    Ok(phi1 * &c21)
}
