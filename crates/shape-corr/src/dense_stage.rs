//! The pipeline's dense stage: from a pair's sparse matches to a map of
//! every source vertex, with the extremity map, the mirror repair and the
//! rotation check. What does not depend on the matches is built once per
//! pair and shared by the restarts.

use crate::dense::orientation::orientation_score_on_faces;
use crate::dense::{InvolutionCandidates, MapEnergy};
use crate::{
    DENSE_MAP_MIN_CORRESPONDENCES, DenseConfig, DenseMap, DenseMapper, DenseShapeSide, MatchConfig,
    MatchError, Mirror, MirrorRepairParams, PairKind, PreparedShape, Reflection, ReflectionParams,
    SparseMatch, SpectralShape, TearRepairParams, intrinsic_reflection, map_coverage,
    orientation_score, repair_mirroring, repair_tears,
};
use rayon::prelude::*;
use shape_features::farthest_point_sampling;
use std::cell::{Cell, OnceCell};
use std::collections::HashMap;
use std::time::Instant;

/// The result of [`crate::Matcher::dense_map`].
#[derive(Debug, Clone)]
pub struct DenseCorrespondence {
    /// `p2p_12[v1]` is the target vertex of source vertex `v1` (input ids;
    /// vertices outside the source's largest component take the image of
    /// their nearest vertex inside it).
    pub p2p_12: Vec<usize>,
    /// Area-weighted share of source faces whose image keeps its orientation,
    /// mapped to `[-1, 1]`: near 1 for a proper map, negative for a mirrored one.
    pub orientation_score: f64,
    /// Correspondences the map was built with after composing them with the
    /// target's left-right reflection (with the source's when the target has
    /// none), because that preserved orientation better (0: none; all of
    /// them: a whole-map flip was repaired; see
    /// [`crate::DenseConfig::repair_reflection`]).
    pub reflected_correspondences: usize,
    /// The shape whose intrinsic reflection the mirror repair, the rotation
    /// check or the twist check had at hand: the target's, or the source's when none
    /// was found on the target (`None`: none was searched, or neither shape
    /// has one that was found).
    pub reflection: Option<DenseShapeSide>,
    /// Which of the dense stage's maps this is.
    pub origin: MapOrigin,
    /// Source vertices that the tear repair mapped again (see
    /// [`crate::DenseConfig::tear_repair`]; 0: none, or the repair is off),
    /// summed over its rounds (a vertex mapped again in two rounds counts
    /// twice).
    pub tear_repaired_vertices: usize,
    /// [`crate::heat_kernel_energy`] of the map: lower is better; it tells a
    /// true map from one that swaps front and back.
    pub heat_kernel_energy: f64,
    /// The heat kernel energy over the source's vertices within 0.2
    /// `sqrt(area)` of its heat kernel signature maxima (head, hands, feet):
    /// the measure the orientation fit compares
    /// ([`crate::DenseConfig::orientation_fit`]), since over the whole
    /// surface the energy is mostly the torso's, whose front and back differ
    /// little (docs/benchmarks.md, "The energy near the extremities").
    pub extremity_energy: f64,
    /// Runs of the seeded stages that [`crate::Matcher::match_and_map`]
    /// compared to keep this map: 1 for a near-isometric pair whose first
    /// map's orientation score was at least
    /// [`crate::MatchConfig::restart_below`] (and from
    /// [`crate::Matcher::dense_map`]), else [`crate::MatchConfig::restarts`].
    pub runs: usize,
    /// Seconds spent on this map; with [`crate::MatchConfig::restarts`], the
    /// pair's shared setup (ZoomOut's samples, the reflection search) counts
    /// in the run that first needed it.
    pub seconds: f64,
}

/// Which of the dense stage's maps a [`DenseCorrespondence`] holds: the one
/// of the step that replaced the map last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapOrigin {
    /// The map of all correspondences (after the mirror repair, if it ran).
    AllMatches,
    /// The map of the correspondences of the source's extremities alone,
    /// which preserved orientation better (see
    /// [`crate::DenseConfig::extremity_map`]).
    Extremities,
    /// The rotation check's map of the extremities' reflected matches (see
    /// [`crate::DenseConfig::rotation_check`]).
    RotationCheck,
    /// The twist check's map of the correspondences with those of one
    /// left-right pair of extremities (and their cells) composed with the
    /// reflection (see [`crate::DenseConfig::twist_check`]).
    TwistCheck,
    /// The orientation fit's map of the correspondences fitted with the
    /// orientation-preserving term (see
    /// [`crate::DenseConfig::orientation_fit`]).
    OrientationFit,
    /// The front-back check's: the kept map composed with the target's
    /// intrinsic rotation (see [`crate::DenseConfig::front_back_check`]).
    FrontBackCheck,
    /// The extremity swap's: a map with one extremity moved from a target
    /// extremity that another shares to a free one (see
    /// [`crate::DenseConfig::extremity_swap`]).
    ExtremitySwap,
}

impl MapOrigin {
    /// Whether the map was built from the extremities' matches alone (the
    /// extremity map and the rotation check's).
    pub fn from_extremities(self) -> bool {
        matches!(self, Self::Extremities | Self::RotationCheck)
    }
}

/// Geodesic radius (over `sqrt(area)`) around an extremity that the
/// extremity swap moves, inside which the source's feature points leave
/// their matches out of the candidate's map: they lie on the limb being
/// moved and would hold it where it was.
const SWAP_RADIUS: f64 = 0.3;

/// Correspondences `(source vertex, target vertex, weight)` in the ids of
/// the prepared meshes.
type Correspondences = Vec<(usize, usize, f64)>;

/// Orientation-preserving weight of the maps of the rotation and twist
/// checks (see [`crate::DenseConfig::rotation_check`] and
/// [`crate::DenseConfig::twist_check`]): without the term reflected matches
/// give maps whose torso is reversed.
const CHECK_ORIENTATION_WEIGHT: f64 = 0.1;

/// Geodesic radius (over `sqrt(area)`) around the source's extremities in
/// which the rotation check compares orientation.
const ROTATION_CHECK_RADIUS: f64 = 0.3;

/// How much lower the whole-map orientation score of the rotation or twist
/// check's map may be than the map's it replaces.
const CHECK_MARGIN: f64 = 0.1;

/// Geodesic distance (over `sqrt(area)`) within which the mirror image of
/// one extremity's match must land on another's for the twist check to
/// take them for a left-right pair.
const TWIST_PARTNER_RADIUS: f64 = 0.15;

/// The lowest orientation score of a map the twist check checks: a twist
/// keeps orientation, a map scored lower is partly mirrored (the mirror
/// repair's case), and its candidates are no better oriented. Added after
/// TOSCA victoria21 -> victoria0 (orientation 0.30; docs/benchmarks.md,
/// "Twist check").
const TWISTED_ORIENTATION: f64 = 0.5;

/// Orientation-preserving weight of the orientation fit's map (see
/// [`crate::DenseConfig::orientation_fit`]): the weight of the data term,
/// strong enough to turn a torso whose front and back the plain fit swapped.
const ORIENTATION_FIT_WEIGHT: f64 = 1.0;

/// The front-back check's rotated map replaces the map only if its
/// [`crate::front_back_energy`] is below this fraction of the map's: on
/// SHREC teddy and ant, where no rotation was the better map, the ratio was
/// at least 0.943; on glasses the better rotations had 0.65, 0.83 and 0.95
/// (docs/benchmarks.md, "Front-back check").
const FRONT_BACK_MARGIN: f64 = 0.95;

/// Geodesic radius (over `sqrt(area)`) around the source's extremities over
/// which [`DenseStage::extremity_energy`] compares heat kernel signatures.
const EXTREMITY_ENERGY_RADIUS: f64 = 0.2;

/// Farthest-point samples of the source whose near pairs measure the twist
/// check's distortion.
const TWIST_SAMPLES: usize = 80;

/// Geodesic distance (over `sqrt(area)`) under which two samples count as
/// a near pair.
const TWIST_NEAR: f64 = 0.25;

/// The seed-independent part of one pair's dense stage: ZoomOut's plan, the
/// signatures of the heat kernel energy, and, searched the first time a map
/// needs them, the intrinsic reflection and the faces near the source's
/// extremities. [`DenseStage::map`] builds the map of one sparse match.
pub(crate) struct DenseStage<'a> {
    config: &'a DenseConfig,
    /// [`DenseConfig::twist_check`], for near-isometric pairs only.
    twist_check: bool,
    /// [`DenseConfig::orientation_fit`], for near-isometric pairs only.
    orientation_fit: bool,
    /// Whether the maps leave out the correspondences of the source's
    /// extremities (see [`DenseConfig::nonisometric_extremities`]).
    without_extremities: bool,
    /// The pair's kind: the front-back check runs for non-isometric pairs
    /// only.
    pair_kind: PairKind,
    source: &'a PreparedShape,
    target: &'a PreparedShape,
    spectral: &'a (SpectralShape<'a>, SpectralShape<'a>),
    mapper: DenseMapper<'a, 'a>,
    energy: MapEnergy<'a>,
    /// The Dijkstra distance of each source vertex to its nearest heat
    /// kernel signature maximum; computed once per pair.
    extremity_distance: OnceCell<Vec<f64>>,
    /// The source's lumped mass within [`EXTREMITY_ENERGY_RADIUS`] of its
    /// extremities, zero elsewhere: the weights of
    /// [`DenseStage::extremity_energy`]; computed once per pair.
    extremity_mass: OnceCell<Vec<f64>>,
    reflection: OnceCell<Option<(DenseShapeSide, Reflection)>>,
    /// The reflection search's candidates on the target, which its
    /// reflection and its rotation are chosen from.
    target_involutions: OnceCell<InvolutionCandidates<'a, 'a>>,
    extremity_faces: OnceCell<(Vec<usize>, Vec<[f64; 3]>)>,
    extremity_cells: OnceCell<Vec<Option<usize>>>,
    /// The front-back check's half turn of the target (if it has one) and
    /// energy, shared by the restarts' maps.
    front_back: OnceCell<Option<(Reflection, MapEnergy<'a>)>>,
    /// The twist check's farthest-point samples of the source and their
    /// pairwise distances (row-major).
    distortion_samples: OnceCell<(Vec<usize>, Vec<f64>)>,
    /// Seconds of [`DenseStage::new`], until the first map reports them.
    setup_seconds: Cell<f64>,
}

/// The spectral shapes of a prepared pair, which [`DenseStage::new`] borrows.
pub(crate) fn spectral_shapes<'a>(
    source: &'a PreparedShape,
    target: &'a PreparedShape,
) -> Result<(SpectralShape<'a>, SpectralShape<'a>), MatchError> {
    Ok((
        SpectralShape::from_spectrum(&source.mesh, &source.spectrum)?,
        SpectralShape::from_spectrum(&target.mesh, &target.spectrum)?,
    ))
}

impl<'a> DenseStage<'a> {
    /// The stage of `source` and `target` (whose spectral shapes are
    /// `spectral`) with `config`'s dense-stage settings.
    pub(crate) fn new(
        config: &'a MatchConfig,
        source: &'a PreparedShape,
        target: &'a PreparedShape,
        spectral: &'a (SpectralShape<'a>, SpectralShape<'a>),
    ) -> Result<Self, MatchError> {
        let clock = Instant::now();
        let (s, t) = (&spectral.0, &spectral.1);
        let params = config
            .dense
            .params(source.spectrum.len().min(target.spectrum.len()));
        let stage = Self {
            config: &config.dense,
            // The check's distortion assumes geodesic distances are kept.
            twist_check: config.dense.twist_check && config.pair_kind == PairKind::NearIsometric,
            orientation_fit: config.dense.orientation_fit
                && config.pair_kind == PairKind::NearIsometric,
            without_extremities: config.pair_kind == PairKind::NonIsometric
                && !config.dense.nonisometric_extremities,
            pair_kind: config.pair_kind,
            source,
            target,
            spectral,
            mapper: DenseMapper::new(s, t, &params)?,
            energy: MapEnergy::heat_kernel(s, t)?,
            extremity_distance: OnceCell::new(),
            extremity_mass: OnceCell::new(),
            reflection: OnceCell::new(),
            target_involutions: OnceCell::new(),
            extremity_faces: OnceCell::new(),
            extremity_cells: OnceCell::new(),
            front_back: OnceCell::new(),
            distortion_samples: OnceCell::new(),
            setup_seconds: Cell::new(0.0),
        };
        stage.setup_seconds.set(clock.elapsed().as_secs_f64());
        Ok(stage)
    }

    /// The target's intrinsic reflection, or the source's when none is found
    /// on the target (not every symmetric mesh has a reflection that is
    /// found); searched once per pair.
    fn reflection(&self) -> Result<Option<(DenseShapeSide, &Reflection)>, MatchError> {
        if self.reflection.get().is_none() {
            let search = ReflectionParams::default();
            let found = match self.target_involutions()?.reflection(&search)? {
                Some(r) => Some((DenseShapeSide::Target, r)),
                None => intrinsic_reflection(&self.spectral.0, &search)?
                    .map(|r| (DenseShapeSide::Source, r)),
            };
            let _ = self.reflection.set(found);
        }
        Ok(self
            .reflection
            .get()
            .and_then(|found| found.as_ref().map(|(side, r)| (*side, r))))
    }

    /// The reflection search's candidates on the target (with
    /// [`ReflectionParams::default`]); searched once per pair.
    fn target_involutions(&self) -> Result<&InvolutionCandidates<'a, 'a>, MatchError> {
        if self.target_involutions.get().is_none() {
            let candidates =
                InvolutionCandidates::search(&self.spectral.1, &ReflectionParams::default())?;
            let _ = self.target_involutions.set(candidates);
        }
        Ok(self.target_involutions.get().expect("set above"))
    }

    /// The geodesic (Dijkstra) distance of every source vertex to the
    /// nearest of its heat kernel signature maxima; computed once per pair.
    fn distance_to_source_extremities(&self) -> Result<&[f64], MatchError> {
        if self.extremity_distance.get().is_none() {
            let shape = self.source;
            let distance = shape
                .geodesics
                .distances(&shape.feature_points[..shape.hks_maxima])
                .map_err(|e| MatchError::Dense(e.into()))?;
            let _ = self.extremity_distance.set(distance);
        }
        Ok(self.extremity_distance.get().expect("set above"))
    }

    /// The faces of the source whose corners all lie within
    /// [`ROTATION_CHECK_RADIUS`] `x sqrt(area)` (Dijkstra) of one of its heat
    /// kernel signature maxima, and the target's vertex normals; computed
    /// once per pair.
    fn extremity_faces(&self) -> Result<&(Vec<usize>, Vec<[f64; 3]>), MatchError> {
        if self.extremity_faces.get().is_none() {
            let shape = self.source;
            let distance = self.distance_to_source_extremities()?;
            let limit = ROTATION_CHECK_RADIUS * shape.sqrt_area;
            let faces = (0..shape.mesh.n_faces())
                .filter(|&f| shape.mesh.faces()[f].iter().all(|&v| distance[v] <= limit))
                .collect();
            let _ = self
                .extremity_faces
                .set((faces, self.target.mesh.vertex_normals()));
        }
        Ok(self.extremity_faces.get().expect("set above"))
    }

    /// The heat kernel energy of `p2p_12` (local ids) over the source
    /// vertices within [`EXTREMITY_ENERGY_RADIUS`] `x sqrt(area)` (Dijkstra)
    /// of one of its heat kernel signature maxima: the head, hands and feet,
    /// whose fine features (a face, the toes) tell a map from the one that
    /// swaps the front and back of a body. Over the whole surface the
    /// energy is mostly the torso's, whose two faces differ little at the
    /// signature's scale.
    fn extremity_energy(&self, p2p_12: &[usize]) -> Result<f64, MatchError> {
        if self.extremity_mass.get().is_none() {
            let distance = self.distance_to_source_extremities()?;
            let limit = EXTREMITY_ENERGY_RADIUS * self.source.sqrt_area;
            let mass = self.spectral.0.mass();
            let near = mass
                .iter()
                .zip(distance)
                .map(|(&m, &d)| if d <= limit { m } else { 0.0 })
                .collect();
            let _ = self.extremity_mass.set(near);
        }
        let mass = self.extremity_mass.get().expect("set above");
        Ok(self.energy.of_weighted(p2p_12, mass)?)
    }

    /// The target's half turn for the front-back check (if it has one) and
    /// the check's energy; computed once per pair.
    fn front_back(&self) -> Result<&Option<(Reflection, MapEnergy<'a>)>, MatchError> {
        if self.front_back.get().is_none() {
            let rotation = self
                .target_involutions()?
                .rotation(&ReflectionParams::default())?;
            let found =
                rotation.map(|r| (r, MapEnergy::front_back(&self.spectral.0, &self.spectral.1)));
            let _ = self.front_back.set(found);
        }
        Ok(self.front_back.get().expect("set above"))
    }

    /// `cells[v]`: the position among the source's heat kernel signature
    /// maxima of the one geodesically nearest to vertex `v` (its Voronoi
    /// cell); computed once per pair.
    fn extremity_cells(&self) -> Result<&[Option<usize>], MatchError> {
        if self.extremity_cells.get().is_none() {
            let shape = self.source;
            let (_, nearest) = shape
                .geodesics
                .nearest_sources(&shape.feature_points[..shape.hks_maxima])
                .map_err(|e| MatchError::Dense(e.into()))?;
            let _ = self.extremity_cells.set(nearest);
        }
        Ok(self.extremity_cells.get().expect("set above"))
    }

    /// Pairs `(i, j)`, `i < j`, of `extremities` whose matches are mirror
    /// images of each other: `mirror` takes match `i` within
    /// [`TWIST_PARTNER_RADIUS`] `x sqrt(area)` of match `j` (on the shape
    /// the reflection belongs to), `j` being the nearest. Each match is in
    /// at most one pair; a match nearest to its own mirror image (a head on
    /// the plane of symmetry) is in none.
    fn mirrored_pairs(
        &self,
        extremities: &[(usize, usize, f64)],
        mirror: Mirror<'_>,
    ) -> Result<Vec<(usize, usize)>, MatchError> {
        let on_target = mirror.side() == DenseShapeSide::Target;
        let shape = if on_target { self.target } else { self.source };
        let vertex = |c: (usize, usize, f64)| if on_target { c.1 } else { c.0 };
        let mut paired = vec![false; extremities.len()];
        let mut pairs = Vec::new();
        for i in 0..extremities.len() {
            if paired[i] {
                continue;
            }
            // Only the ball of the partner radius is searched: a nearest
            // match outside it pairs with nothing.
            let ball: HashMap<usize, f64> = shape
                .geodesics
                .within(
                    vertex(mirror.apply(extremities[i])),
                    TWIST_PARTNER_RADIUS * shape.sqrt_area,
                )
                .map_err(|e| MatchError::Dense(e.into()))?
                .into_iter()
                .collect();
            let nearest = (0..extremities.len())
                .filter_map(|a| ball.get(&vertex(extremities[a])).map(|&d| (a, d)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(a, _)| a);
            if let Some(nearest) = nearest
                && nearest != i
                && !paired[nearest]
            {
                paired[i] = true;
                paired[nearest] = true;
                pairs.push((i.min(nearest), i.max(nearest)));
            }
        }
        Ok(pairs)
    }

    /// The twist check's replacement for `map`, with the number of
    /// correspondences it composed with `mirror`, if one is better.
    ///
    /// Matches of the legs right and of the arms left to right (or the other
    /// way round) give a map twisted at the waist. For each pair of
    /// extremities whose matches are mirror images of each other, the
    /// correspondences in their cells are composed with the reflection and
    /// fitted with the orientation term; among the candidates whose
    /// orientation score is at most [`CHECK_MARGIN`] lower than the map's,
    /// the one of lowest [`DenseStage::near_pair_distortion`] replaces the
    /// map if that is lower than the map's: a twist tears the waist.
    fn untwist(
        &self,
        map: &DenseMap,
        correspondences: &[(usize, usize, f64)],
        extremities: &[(usize, usize, f64)],
        mirror: Mirror<'_>,
    ) -> Result<Option<(DenseMap, usize)>, MatchError> {
        let cells = self.extremity_cells()?;
        let candidates: Vec<Correspondences> = self
            .mirrored_pairs(extremities, mirror)?
            .into_iter()
            .map(|(i, j)| {
                // An extremity lies in its own cell.
                let flipped = [cells[extremities[i].0], cells[extremities[j].0]];
                correspondences
                    .iter()
                    .map(|&c| {
                        if flipped.contains(&cells[c.0]) {
                            mirror.apply(c)
                        } else {
                            c
                        }
                    })
                    .collect()
            })
            .collect();
        let mapper = &self.mapper;
        let built: Vec<(DenseMap, Correspondences)> = candidates
            .into_par_iter()
            .map(|c| {
                Ok((
                    mapper.map_with_orientation_weight(&c, CHECK_ORIENTATION_WEIGHT)?,
                    c,
                ))
            })
            .collect::<Result<_, MatchError>>()?;
        let oriented: Vec<_> = built
            .into_iter()
            .filter(|(m, _)| m.orientation_score >= map.orientation_score - CHECK_MARGIN)
            .collect();
        if oriented.is_empty() {
            return Ok(None);
        }
        let mut best = (self.near_pair_distortion(&map.p2p_12)?, None);
        for (candidate, c) in oriented {
            let distortion = self.near_pair_distortion(&candidate.p2p_12)?;
            if distortion < best.0 {
                let mirrored = c
                    .iter()
                    .zip(correspondences)
                    .filter(|(a, b)| a != b)
                    .count();
                best = (distortion, Some((candidate, mirrored)));
            }
        }
        Ok(best.1)
    }

    /// Mean `|d1 - d2|` (geodesic distances over `sqrt(area)`) over the pairs
    /// of [`TWIST_SAMPLES`] farthest-point samples of the source closer than
    /// [`TWIST_NEAR`], `d2` between their images under `p2p_12` (local ids):
    /// how much the map tears the surface locally.
    fn near_pair_distortion(&self, p2p_12: &[usize]) -> Result<f64, MatchError> {
        if self.distortion_samples.get().is_none() {
            let shape = self.source;
            let start = shape.feature_points.first().copied().unwrap_or(0);
            let samples = farthest_point_sampling(&shape.geodesics, TWIST_SAMPLES, &[start])
                .map_err(|e| MatchError::Dense(e.into()))?;
            let distances = shape
                .geodesics
                .pairwise(&samples)
                .map_err(|e| MatchError::Dense(e.into()))?;
            let _ = self.distortion_samples.set((samples, distances));
        }
        let (samples, source_distances) = self.distortion_samples.get().expect("set above");
        let images: Vec<usize> = samples.iter().map(|&v| p2p_12[v]).collect();
        let target_distances = self
            .target
            .geodesics
            .pairwise(&images)
            .map_err(|e| MatchError::Dense(e.into()))?;
        let (unit1, unit2) = (self.source.sqrt_area, self.target.sqrt_area);
        let (mut sum, mut count) = (0.0, 0usize);
        for (d1, d2) in source_distances.iter().zip(&target_distances) {
            let (d1, d2) = (d1 / unit1, d2 / unit2);
            if d1 > 0.0 && d1 < TWIST_NEAR {
                sum += (d1 - d2).abs();
                count += 1;
            }
        }
        Ok(if count == 0 { 0.0 } else { sum / count as f64 })
    }

    /// A map of this stage in the prepared meshes' ids, from one in the
    /// input ids ([`Self::in_input_ids`]'s inverse on the prepared source).
    fn in_prepared_ids(&self, p2p_12: &[usize]) -> Vec<usize> {
        let target_local = self.target.local_ids();
        self.source
            .input_vertices
            .iter()
            .map(|&v| target_local[p2p_12[v]].expect("the map's images are prepared vertices"))
            .collect()
    }

    /// `p2p_12` (prepared ids) in the input meshes' ids; vertices outside
    /// the source's largest component take the image of their nearest
    /// vertex inside it.
    fn in_input_ids(&self, p2p_12: &[usize]) -> Vec<usize> {
        let (source, target) = (self.source, self.target);
        let mut input = vec![0; source.input_vertex_count];
        for (v, &w) in p2p_12.iter().enumerate() {
            input[source.input_vertices[v]] = target.input_vertices[w];
        }
        for &(outside, inside) in &source.outside_vertices {
            input[outside] = input[source.input_vertices[inside]];
        }
        input
    }

    /// The front-back check (see [`DenseConfig::front_back_check`]) of
    /// `dense`, a map of this stage: replaced by its composition with the
    /// target's intrinsic rotation if that has the clearly lower
    /// [`crate::front_back_energy`]. Does nothing for near-isometric pairs,
    /// or when the target has no rotation.
    pub(crate) fn check_front_back(
        &self,
        dense: &mut DenseCorrespondence,
    ) -> Result<(), MatchError> {
        if !self.config.front_back_check || self.pair_kind != PairKind::NonIsometric {
            return Ok(());
        }
        let clock = Instant::now();
        let Some((rotation, energy)) = self.front_back()? else {
            dense.seconds += clock.elapsed().as_secs_f64();
            return Ok(());
        };
        let map = self.in_prepared_ids(&dense.p2p_12);
        let rotated: Vec<usize> = map.iter().map(|&w| rotation.p2p[w]).collect();
        if energy.of(&rotated)? < FRONT_BACK_MARGIN * energy.of(&map)? {
            dense.orientation_score =
                orientation_score(&self.source.mesh, &self.target.mesh, &rotated)?;
            dense.heat_kernel_energy = self.energy.of(&rotated)?;
            dense.extremity_energy = self.extremity_energy(&rotated)?;
            dense.p2p_12 = self.in_input_ids(&rotated);
            dense.origin = MapOrigin::FrontBackCheck;
        }
        dense.seconds += clock.elapsed().as_secs_f64();
        Ok(())
    }

    /// The checks of a map after [`DenseStage::map`], all of which skip
    /// near-isometric pairs: the front-back check, the tear repair and the
    /// extremity swap.
    pub(crate) fn finish(&self, dense: &mut DenseCorrespondence) -> Result<(), MatchError> {
        self.check_front_back(dense)?;
        self.repair_tears(dense)?;
        self.swap_extremities(dense)
    }

    /// The extremity swap (see [`DenseConfig::extremity_swap`]) of `dense`,
    /// a finished map of this stage: where two source extremities land
    /// nearest one target extremity (by its geodesic distance field) and
    /// another target extremity gets none, each of the two is moved to each
    /// free one in turn, and the candidate of largest coverage replaces the
    /// map if it covers more; repeated on the new map for up to
    /// [`DenseConfig::extremity_swap_rounds`] rounds. Does nothing for
    /// near-isometric pairs.
    pub(crate) fn swap_extremities(
        &self,
        dense: &mut DenseCorrespondence,
    ) -> Result<(), MatchError> {
        if !self.config.extremity_swap || self.pair_kind != PairKind::NonIsometric {
            return Ok(());
        }
        let clock = Instant::now();
        let seconds = dense.seconds;
        for _ in 0..self.config.extremity_swap_rounds {
            match self.swapped_extremity(dense)? {
                Some(candidate) => *dense = candidate,
                None => break,
            }
        }
        dense.seconds = seconds + clock.elapsed().as_secs_f64();
        Ok(())
    }

    /// One round of the extremity swap: the candidate of largest coverage,
    /// if it covers more than `dense`.
    fn swapped_extremity(
        &self,
        dense: &DenseCorrespondence,
    ) -> Result<Option<DenseCorrespondence>, MatchError> {
        let (source, target) = (self.source, self.target);
        let map = self.in_prepared_ids(&dense.p2p_12);
        let target_fields = &target.feature_fields[..target.hks_maxima];
        let landing: Vec<usize> = source.feature_points[..source.hks_maxima]
            .iter()
            .map(|&v| nearest_field(target_fields, map[v]))
            .collect();
        let (shared, free) = collisions(&landing, target.hks_maxima);
        if shared.is_empty() || free.is_empty() {
            return Ok(None);
        }
        let mut coverage = map_coverage(&self.spectral.0, &self.spectral.1, &map)?;
        let mut best = None;
        for &moved in &shared {
            let field = &source.feature_fields[moved];
            let kept: Correspondences = source
                .feature_points
                .iter()
                .filter(|&&p| field[p] > SWAP_RADIUS * source.sqrt_area)
                .map(|&p| (p, map[p], 1.0))
                .collect();
            if kept.len() + 1 < DENSE_MAP_MIN_CORRESPONDENCES {
                continue;
            }
            for &to in &free {
                let mut correspondences = kept.clone();
                correspondences.push((
                    source.feature_points[moved],
                    target.feature_points[to],
                    1.0,
                ));
                let built = self.mapper.map(&correspondences)?;
                let mut candidate = DenseCorrespondence {
                    p2p_12: self.in_input_ids(&built.p2p_12),
                    heat_kernel_energy: self.energy.of(&built.p2p_12)?,
                    extremity_energy: self.extremity_energy(&built.p2p_12)?,
                    orientation_score: built.orientation_score,
                    reflected_correspondences: 0,
                    reflection: dense.reflection,
                    origin: MapOrigin::ExtremitySwap,
                    tear_repaired_vertices: 0,
                    runs: dense.runs,
                    seconds: 0.0,
                };
                self.check_front_back(&mut candidate)?;
                self.repair_tears(&mut candidate)?;
                let covered = self.coverage(&candidate)?;
                if covered > coverage {
                    (best, coverage) = (Some(candidate), covered);
                }
            }
        }
        Ok(best)
    }

    /// [`crate::map_coverage`] of `dense`, a map of this stage.
    pub(crate) fn coverage(&self, dense: &DenseCorrespondence) -> Result<f64, MatchError> {
        let map = self.in_prepared_ids(&dense.p2p_12);
        Ok(map_coverage(&self.spectral.0, &self.spectral.1, &map)?)
    }

    /// The tear repair (see [`DenseConfig::tear_repair`]) of `dense`, a map
    /// of this stage: the small parts of the source that it cuts off from
    /// the rest are mapped again, for up to [`DenseConfig::tear_rounds`]
    /// rounds (each on the map the last one left) until a round finds none.
    /// Runs after the front-back check, on each run's map or on the run
    /// kept (see [`crate::MatchConfig::restart_choice`]). Does nothing for
    /// near-isometric pairs.
    pub(crate) fn repair_tears(&self, dense: &mut DenseCorrespondence) -> Result<(), MatchError> {
        if !self.config.tear_repair || self.pair_kind != PairKind::NonIsometric {
            return Ok(());
        }
        let clock = Instant::now();
        let params = TearRepairParams {
            max_parts: self.config.tear_max_parts,
            ..TearRepairParams::default()
        };
        let mut map = self.in_prepared_ids(&dense.p2p_12);
        let mut vertices = 0;
        // The refined map's orientation score, when the last round refined.
        let mut score = None;
        for _ in 0..self.config.tear_rounds {
            let repair = repair_tears(&self.spectral.0, &self.spectral.1, &map, &params)?;
            if repair.patches == 0 {
                break;
            }
            (map, score) = if self.config.tear_refine {
                let refined = self.mapper.refine_p2p(&repair.p2p_12)?;
                (refined.p2p_12, Some(refined.orientation_score))
            } else {
                (repair.p2p_12, None)
            };
            vertices += repair.vertices;
        }
        if vertices > 0 {
            dense.orientation_score = match score {
                Some(score) => score,
                None => orientation_score(&self.source.mesh, &self.target.mesh, &map)?,
            };
            dense.heat_kernel_energy = self.energy.of(&map)?;
            dense.extremity_energy = self.extremity_energy(&map)?;
            dense.p2p_12 = self.in_input_ids(&map);
            dense.tear_repaired_vertices = vertices;
        }
        dense.seconds += clock.elapsed().as_secs_f64();
        Ok(())
    }

    /// The dense map of `sparse` (see [`crate::Matcher::dense_map`]).
    pub(crate) fn map(&self, sparse: &SparseMatch) -> Result<DenseCorrespondence, MatchError> {
        let clock = Instant::now();
        let (source, target, dense) = (self.source, self.target, self.config);
        let (source_local, target_local) = (source.local_ids(), target.local_ids());
        let correspondences: Vec<(usize, usize, f64)> = sparse
            .correspondences
            .iter()
            .filter_map(|c| {
                Some((
                    source_local[c.source]?,
                    target_local[c.target]?,
                    c.confidence,
                ))
            })
            .collect();
        // The extremities' correspondences (the source's HKS maxima) and
        // the others, split once.
        let (extremities, others): (Vec<_>, Vec<_>) = correspondences
            .iter()
            .partition(|c| source.feature_points[..source.hks_maxima].contains(&c.0));
        // Between animals of different kinds the extremities' matches can be
        // the least reliable (see `DenseConfig::nonisometric_extremities`).
        let (correspondences, extremities) =
            if self.without_extremities && others.len() >= DENSE_MAP_MIN_CORRESPONDENCES {
                (others, Vec::new())
            } else {
                (correspondences, extremities)
            };
        let check_below = dense.reflection_check_below;
        // The map of the extremities' correspondences alone (see
        // `DenseConfig::extremity_map`) and the map of all correspondences
        // are built side by side.
        let use_extremities =
            dense.extremity_map && extremities.len() >= DENSE_MAP_MIN_CORRESPONDENCES;
        let mapper = &self.mapper;
        let (map, extremity) = rayon::join(
            || mapper.map(&correspondences),
            || use_extremities.then(|| mapper.map(&extremities)),
        );
        let mut map = map?;
        let mut extremity = extremity.transpose()?.map(|e| (e, 0));
        let mut reflected_correspondences = 0;
        let poorly_oriented = map.orientation_score < check_below
            || extremity
                .as_ref()
                .is_some_and(|(e, _)| e.orientation_score < check_below);
        let searched = dense.repair_reflection && poorly_oriented;
        let found = if searched { self.reflection()? } else { None };
        if let Some((side, r)) = found {
            let mirror = Mirror::on(side, r);
            // The repair of the map of all correspondences and the mirrored
            // extremity map are independent: build them side by side.
            let repair_extremity = extremity
                .as_ref()
                .is_some_and(|(e, _)| e.orientation_score < check_below);
            let (repaired, mirrored_extremity) = rayon::join(
                || -> Result<(DenseMap, usize), MatchError> {
                    if map.orientation_score >= check_below {
                        return Ok((map, 0));
                    }
                    let repair = repair_mirroring(
                        mapper,
                        &correspondences,
                        map,
                        mirror,
                        &MirrorRepairParams {
                            local_rounds: dense.reflection_local_rounds,
                            ..MirrorRepairParams::default()
                        },
                    )?;
                    Ok((repair.map, repair.reflected))
                },
                || -> Result<Option<(DenseMap, usize)>, MatchError> {
                    if !repair_extremity {
                        return Ok(None);
                    }
                    let mirrored: Vec<(usize, usize, f64)> =
                        extremities.iter().map(|&c| mirror.apply(c)).collect();
                    Ok(Some((mapper.map(&mirrored)?, mirrored.len())))
                },
            );
            (map, reflected_correspondences) = repaired?;
            if let (Some((e, reflected)), Some((built, count))) =
                (&mut extremity, mirrored_extremity?)
                && built.orientation_score > e.orientation_score
            {
                *e = built;
                *reflected = count;
            }
        }
        // The extremity map replaces the map of all correspondences if it is
        // well oriented (at least `check_below`) and the other is not, or
        // both are and it has the lower heat kernel energy, which sees front
        // from back. A poorly oriented extremity map is no evidence: both
        // maps are likely wrong then.
        let mut origin = MapOrigin::AllMatches;
        if let Some((e, reflected)) = extremity {
            let oriented = |m: &DenseMap| m.orientation_score >= check_below;
            let better = match (oriented(&e), oriented(&map)) {
                (true, true) => self.energy.of(&e.p2p_12)? < self.energy.of(&map.p2p_12)?,
                (true, false) => true,
                (false, _) => false,
            };
            if better {
                map = e;
                reflected_correspondences = reflected;
                origin = MapOrigin::Extremities;
            }
        }
        // The rotation check (see `DenseConfig::rotation_check`): when the
        // map is poorly oriented near the extremities, the extremities'
        // matches composed with a reflection, fitted with the
        // orientation-preserving term, replace it if their map is better
        // oriented there and not much worse overall.
        let mut checked = false;
        if dense.rotation_check && extremities.len() >= DENSE_MAP_MIN_CORRESPONDENCES {
            let (faces, normals) = self.extremity_faces()?;
            let near = |m: &DenseMap| {
                orientation_score_on_faces(&source.mesh, &target.mesh, normals, faces, |v| {
                    m.p2p_12[v]
                })
            };
            let near_map = near(&map);
            if near_map < dense.rotation_check_below {
                checked = true;
                if let Some((side, r)) = self.reflection()? {
                    let mirror = Mirror::on(side, r);
                    let mirrored: Vec<(usize, usize, f64)> =
                        extremities.iter().map(|&c| mirror.apply(c)).collect();
                    let candidate =
                        mapper.map_with_orientation_weight(&mirrored, CHECK_ORIENTATION_WEIGHT)?;
                    if near(&candidate) > near_map
                        && candidate.orientation_score > map.orientation_score - CHECK_MARGIN
                    {
                        map = candidate;
                        reflected_correspondences = mirrored.len();
                        origin = MapOrigin::RotationCheck;
                    }
                }
            }
        }
        // The twist check (see `DenseConfig::twist_check`).
        if self.twist_check
            && (TWISTED_ORIENTATION..dense.twist_check_below).contains(&map.orientation_score)
            && extremities.len() >= DENSE_MAP_MIN_CORRESPONDENCES
            && let Some((side, r)) = self.reflection()?
        {
            checked = true;
            let mirror = Mirror::on(side, r);
            if let Some((candidate, mirrored)) =
                self.untwist(&map, &correspondences, &extremities, mirror)?
            {
                map = candidate;
                reflected_correspondences = mirrored;
                origin = MapOrigin::TwistCheck;
            }
        }
        // The orientation fit (see `DenseConfig::orientation_fit`): the
        // correspondences fitted with the orientation-preserving term replace
        // a map that is not well oriented if they are about as well oriented,
        // have the lower heat kernel energy near the extremities and tear the
        // surface less.
        let mut energy = self.energy.of(&map.p2p_12)?;
        let mut extremity_energy = self.extremity_energy(&map.p2p_12)?;
        if self.orientation_fit && map.orientation_score < dense.twist_check_below {
            let candidate =
                mapper.map_with_orientation_weight(&correspondences, ORIENTATION_FIT_WEIGHT)?;
            let candidate_extremity_energy = self.extremity_energy(&candidate.p2p_12)?;
            if candidate.orientation_score >= map.orientation_score - CHECK_MARGIN
                && candidate_extremity_energy < extremity_energy
                && self.near_pair_distortion(&candidate.p2p_12)?
                    < self.near_pair_distortion(&map.p2p_12)?
            {
                energy = self.energy.of(&candidate.p2p_12)?;
                extremity_energy = candidate_extremity_energy;
                map = candidate;
                reflected_correspondences = 0;
                origin = MapOrigin::OrientationFit;
            }
        }
        let reflection = if searched || checked {
            self.reflection()?.map(|(side, _)| side)
        } else {
            None
        };
        let p2p_12 = self.in_input_ids(&map.p2p_12);
        // The constructor's seconds count in the first map.
        let setup = self.setup_seconds.replace(0.0);
        Ok(DenseCorrespondence {
            p2p_12,
            heat_kernel_energy: energy,
            extremity_energy,
            orientation_score: map.orientation_score,
            reflected_correspondences,
            reflection,
            origin,
            tear_repaired_vertices: 0,
            runs: 1,
            seconds: clock.elapsed().as_secs_f64() + setup,
        })
    }
}

/// The index of the field (one per target extremity) smallest at `vertex`:
/// the extremity `vertex` lies nearest to.
fn nearest_field(fields: &[Vec<f64>], vertex: usize) -> usize {
    (0..fields.len())
        .min_by(|&a, &b| fields[a][vertex].total_cmp(&fields[b][vertex]))
        .expect("at least one field")
}

/// For `landing[i]`, the target extremity source extremity `i` lands
/// nearest to (of `targets`): the source extremities that share theirs
/// with another, and the target extremities none lands on.
fn collisions(landing: &[usize], targets: usize) -> (Vec<usize>, Vec<usize>) {
    let mut count = vec![0; targets];
    for &t in landing {
        count[t] += 1;
    }
    let shared = (0..landing.len())
        .filter(|&i| count[landing[i]] > 1)
        .collect();
    let free = (0..targets).filter(|&t| count[t] == 0).collect();
    (shared, free)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Matcher, intrinsic_rotation};
    use shape_features::cylinder;

    const AROUND: usize = 32;
    const RINGS: usize = 24;

    /// The map that turns ring `j` of the cylinder by half a turn where
    /// `turned(j)` holds.
    fn half_turn(turned: impl Fn(usize) -> bool) -> Vec<usize> {
        (0..=RINGS)
            .flat_map(|j| (0..AROUND).map(move |i| (i, j)))
            .map(|(i, j)| {
                let i = if turned(j) {
                    (i + AROUND / 2) % AROUND
                } else {
                    i
                };
                j * AROUND + i
            })
            .collect()
    }

    /// The open tube (`RINGS` cells high, `AROUND` around), prepared as
    /// both source and target with the configuration of the tube tests.
    fn prepared_tube() -> Result<(MatchConfig, PreparedShape, PreparedShape), MatchError> {
        let tube = cylinder(0.5, 3.0, AROUND, RINGS);
        let config = MatchConfig {
            feature_points: 8,
            eigenpairs: 30,
            prior_weight: Some(0.0),
            ..Default::default()
        };
        let matcher = Matcher::new(config.clone())?;
        let (s, t) = (
            matcher.prepare_source(&tube)?,
            matcher.prepare_target(&tube)?,
        );
        Ok((config, s, t))
    }

    #[test]
    fn near_pair_distortion_sees_a_twist_and_not_a_rotation() -> Result<(), MatchError> {
        let (config, s, t) = prepared_tube()?;
        assert_eq!(
            s.input_vertices,
            (0..s.mesh.n_vertices()).collect::<Vec<_>>()
        );
        let spectral = spectral_shapes(&s, &t)?;
        let stage = DenseStage::new(&config, &s, &t, &spectral)?;

        let identity = half_turn(|_| false);
        let rotation = half_turn(|_| true);
        let twist = half_turn(|j| j > RINGS / 2);
        assert_eq!(stage.near_pair_distortion(&identity)?, 0.0);
        let (rotated, twisted) = (
            stage.near_pair_distortion(&rotation)?,
            stage.near_pair_distortion(&twist)?,
        );
        // The half turn is an isometry of the tube; the twist tears it at
        // the middle ring.
        assert!(rotated < 1e-9, "rotation distortion {rotated}");
        assert!(twisted > 0.01, "twist distortion {twisted}");
        Ok(())
    }

    #[test]
    fn extremity_energy_looks_only_near_the_extremities() -> Result<(), MatchError> {
        let (config, s, t) = prepared_tube()?;
        let spectral = spectral_shapes(&s, &t)?;
        let stage = DenseStage::new(&config, &s, &t, &spectral)?;
        // The open tube's signature peaks at its two rims, 3 apart; the
        // radius is 0.2 sqrt(area) = 0.61, so the middle ring is far from
        // both.
        let rings: Vec<usize> = s.feature_points[..s.hks_maxima]
            .iter()
            .map(|&v| v / AROUND)
            .collect();
        assert!(
            rings.iter().all(|&j| j <= 1 || j + 1 >= RINGS),
            "maxima on rings {rings:?}"
        );
        let identity = half_turn(|_| false);
        // The middle ring sent onto the first, and the first onto the middle.
        let sent = |from: usize, to: usize| -> Vec<usize> {
            let mut map = identity.clone();
            for i in 0..AROUND {
                map[from * AROUND + i] = to * AROUND + i;
            }
            map
        };
        let (middle_moved, rim_moved) = (sent(RINGS / 2, 0), sent(0, RINGS / 2));
        assert_eq!(stage.extremity_energy(&identity)?, 0.0);
        assert_eq!(stage.extremity_energy(&middle_moved)?, 0.0);
        assert!(stage.energy.of(&middle_moved)? > 0.0);
        assert!(stage.extremity_energy(&rim_moved)? > 0.0);
        Ok(())
    }

    /// A thin plate, egg-shaped in outline (longer towards +x) and bent
    /// into an arc about an axis parallel to y: like a pair of glasses, its
    /// one extrinsic symmetry is the mirror `y -> -y`, and the half turn
    /// about its long axis, which swaps the concave and the convex face,
    /// is an intrinsic symmetry only (up to the plate's thickness).
    fn bent_plate() -> shape_features::TriMesh {
        let radius = 2.5;
        shape_features::icosphere(4)
            .map_vertices(|p| {
                let (x, y, z) = (p[0] * if p[0] > 0.0 { 2.0 } else { 1.3 }, p[1], 0.08 * p[2]);
                let angle = x / radius;
                [
                    (radius - z) * angle.sin(),
                    y,
                    radius - (radius - z) * angle.cos(),
                ]
            })
            .expect("finite vertices")
    }

    /// The bent plate matched to itself as a non-isometric pair: the
    /// plate, the configuration, its matcher and the prepared shapes.
    fn plate_pair() -> Result<
        (
            shape_features::TriMesh,
            MatchConfig,
            Matcher,
            PreparedShape,
            PreparedShape,
        ),
        MatchError,
    > {
        let plate = bent_plate();
        let config = MatchConfig {
            feature_points: 8,
            eigenpairs: 40,
            prior_weight: Some(0.0),
            pair_kind: PairKind::NonIsometric,
            ..Default::default()
        };
        let matcher = Matcher::new(config.clone())?;
        let (s, t) = (
            matcher.prepare_source(&plate)?,
            matcher.prepare_target(&plate)?,
        );
        Ok((plate, config, matcher, s, t))
    }

    /// A map of all correspondences with `p2p_12` as its vertex map, for
    /// the checks that run on the map kept.
    fn given_map(p2p_12: Vec<usize>) -> DenseCorrespondence {
        DenseCorrespondence {
            p2p_12,
            orientation_score: 1.0,
            reflected_correspondences: 0,
            reflection: None,
            origin: MapOrigin::AllMatches,
            heat_kernel_energy: 0.0,
            extremity_energy: 0.0,
            tear_repaired_vertices: 0,
            runs: 1,
            seconds: 0.0,
        }
    }

    #[test]
    fn the_front_back_check_turns_a_map_that_swaps_the_faces() -> Result<(), MatchError> {
        let (plate, config, _, s, t) = plate_pair()?;
        let spectral = spectral_shapes(&s, &t)?;
        let stage = DenseStage::new(&config, &s, &t, &spectral)?;
        let rotation = intrinsic_rotation(&spectral.1, &ReflectionParams::default())?
            .expect("the plate has a half turn");
        // The half turn takes the concave face (z > 0 before bending) to the
        // convex one.
        let points = plate.vertices();
        let swapped = (0..plate.n_vertices())
            .filter(|&v| {
                let (a, b) = (points[v], points[rotation.p2p[v]]);
                let height = |q: [f64; 3]| q[0] * q[0] + (2.5 - q[2]).powi(2);
                (height(a) < 6.25) != (height(b) < 6.25)
            })
            .count();
        assert!(
            swapped > plate.n_vertices() * 8 / 10,
            "{swapped} of {}",
            plate.n_vertices()
        );
        let identity: Vec<usize> = (0..plate.n_vertices()).collect();
        // The identity is kept; the half turn is turned back to (about) the
        // identity.
        let mut kept = given_map(identity.clone());
        stage.check_front_back(&mut kept)?;
        assert_eq!(kept.origin, MapOrigin::AllMatches);
        assert_eq!(kept.p2p_12, identity);
        let mut turned = given_map(rotation.p2p.clone());
        stage.check_front_back(&mut turned)?;
        assert_eq!(turned.origin, MapOrigin::FrontBackCheck);
        let moved = turned.p2p_12.iter().enumerate().filter(|&(v, &w)| {
            let (a, b) = (points[v], points[w]);
            shape_features::vec3::norm(shape_features::vec3::sub(a, b)) > 0.1
        });
        assert!(moved.count() < plate.n_vertices() / 20);
        // Off, and for near-isometric pairs, the map stays as it is.
        for config in [
            MatchConfig {
                dense: DenseConfig {
                    front_back_check: false,
                    ..config.dense.clone()
                },
                ..config.clone()
            },
            MatchConfig {
                pair_kind: PairKind::NearIsometric,
                ..config.clone()
            },
        ] {
            let stage = DenseStage::new(&config, &s, &t, &spectral)?;
            let mut left = given_map(rotation.p2p.clone());
            stage.check_front_back(&mut left)?;
            assert_eq!(left.p2p_12, rotation.p2p);
        }
        Ok(())
    }

    #[test]
    fn dense_map_runs_the_front_back_check() -> Result<(), MatchError> {
        let (_, config, matcher, s, t) = plate_pair()?;
        let spectral = spectral_shapes(&s, &t)?;
        let rotation = intrinsic_rotation(&spectral.1, &ReflectionParams::default())?
            .expect("the plate has a half turn");
        // Every feature point matched to the image of itself under the half
        // turn, which swaps the plate's faces.
        let mut sparse = matcher.match_prepared(&s, &t)?;
        for c in &mut sparse.correspondences {
            c.target = rotation.p2p[c.source];
        }
        let turned = matcher.dense_map(&s, &t, &sparse)?;
        assert_eq!(turned.origin, MapOrigin::FrontBackCheck);
        let off = Matcher::new(MatchConfig {
            dense: DenseConfig {
                front_back_check: false,
                ..config.dense.clone()
            },
            ..config
        })?;
        assert_ne!(
            off.dense_map(&s, &t, &sparse)?.origin,
            MapOrigin::FrontBackCheck
        );
        Ok(())
    }

    #[test]
    fn the_stage_repairs_a_torn_map_when_asked() -> Result<(), MatchError> {
        let (plate, config, _, s, t) = plate_pair()?;
        let spectral = spectral_shapes(&s, &t)?;
        let points = plate.vertices();
        // The identity, except that the tip of the long end (x > 1.5; the
        // bent plate reaches x = 1.79 there and -1.24 at the other end)
        // goes to the other end.
        let along = |v: usize| points[v][0];
        let far = (0..plate.n_vertices())
            .min_by(|&a, &b| along(a).total_cmp(&along(b)))
            .expect("vertices");
        let tip: Vec<usize> = (0..plate.n_vertices())
            .filter(|&v| along(v) > 1.5)
            .collect();
        assert!(tip.len() > 20, "{} vertices in the tip", tip.len());
        let mut torn: Vec<usize> = (0..plate.n_vertices()).collect();
        for &v in &tip {
            torn[v] = far;
        }
        let with_dense = |dense: DenseConfig| MatchConfig {
            dense,
            ..config.clone()
        };
        // With and without ZoomOut after the repair; more rounds stop once
        // the map is whole (the first round leaves it whole here).
        for tear_refine in [false, true] {
            let mut maps = Vec::new();
            for tear_rounds in [1, 3] {
                let config = with_dense(DenseConfig {
                    tear_refine,
                    tear_rounds,
                    ..config.dense.clone()
                });
                let stage = DenseStage::new(&config, &s, &t, &spectral)?;
                let mut repaired = given_map(torn.clone());
                stage.repair_tears(&mut repaired)?;
                assert_eq!(repaired.tear_repaired_vertices, tip.len());
                assert!(tip.iter().all(|&v| along(repaired.p2p_12[v]) > 1.2));
                maps.push(repaired.p2p_12);
            }
            assert_eq!(maps[0], maps[1]);
        }
        // Switched off, with no part or no round allowed, or for poses of one
        // shape, the map is kept.
        let off = with_dense(DenseConfig {
            tear_repair: false,
            ..config.dense.clone()
        });
        let no_part = with_dense(DenseConfig {
            tear_max_parts: 0,
            ..config.dense.clone()
        });
        let no_round = with_dense(DenseConfig {
            tear_rounds: 0,
            ..config.dense.clone()
        });
        let near_isometric = MatchConfig {
            pair_kind: PairKind::NearIsometric,
            ..config
        };
        for config in [off, no_part, no_round, near_isometric] {
            let stage = DenseStage::new(&config, &s, &t, &spectral)?;
            let mut kept = given_map(torn.clone());
            stage.repair_tears(&mut kept)?;
            assert!(kept.p2p_12 == torn && kept.tear_repaired_vertices == 0);
        }
        Ok(())
    }

    #[test]
    fn collisions_are_shared_and_free_extremities() {
        // Source extremities 1 and 2 land on target extremity 1; targets 2
        // and 4 get none.
        assert_eq!(collisions(&[0, 1, 1, 3], 5), (vec![1, 2], vec![2, 4]));
        assert_eq!(collisions(&[2, 0, 1], 3), (vec![], vec![]));
    }

    /// The five-limbed figure prepared as source and target for the
    /// extremity swap tests, with one round of the swap.
    fn prepared_figure() -> Result<
        (
            MatchConfig,
            shape_features::TriMesh,
            PreparedShape,
            PreparedShape,
        ),
        MatchError,
    > {
        let figure =
            shape_features::articulated_figure(3, [0.0; shape_features::ARTICULATED_JOINTS]);
        let config = MatchConfig {
            feature_points: 30,
            eigenpairs: 40,
            prior_weight: Some(0.0),
            pair_kind: PairKind::NonIsometric,
            dense: DenseConfig {
                extremity_swap: true,
                extremity_swap_rounds: 1,
                front_back_check: false,
                ..Default::default()
            },
            ..Default::default()
        };
        let matcher = Matcher::new(config.clone())?;
        let (s, t) = (
            matcher.prepare_source(&figure)?,
            matcher.prepare_target(&figure)?,
        );
        assert!(s.hks_maxima >= 4 && s.feature_points == t.feature_points);
        Ok((config, figure, s, t))
    }

    /// `map` with the limb of the source's extremity `from` (its vertices
    /// within `reach` `sqrt(area)` of the tip) sent whole onto the tip of
    /// extremity `onto`; returns the limb's vertices.
    fn collapse_limb(
        s: &PreparedShape,
        map: &mut [usize],
        (from, onto): (usize, usize),
        reach: f64,
    ) -> Vec<usize> {
        let limb: Vec<usize> = (0..map.len())
            .filter(|&v| s.feature_fields[from][v] < reach * s.sqrt_area)
            .collect();
        for &v in &limb {
            map[v] = s.feature_points[onto];
        }
        limb
    }

    /// The mean distance of `limb`'s images under `p2p` from the limb
    /// itself (the map of the figure onto itself), over `sqrt(area)`.
    fn limb_error(
        figure: &shape_features::TriMesh,
        s: &PreparedShape,
        limb: &[usize],
        p2p: &[usize],
    ) -> f64 {
        let points = figure.vertices();
        limb.iter()
            .map(|&v| {
                shape_features::vec3::norm(shape_features::vec3::sub(points[p2p[v]], points[v]))
            })
            .sum::<f64>()
            / limb.len() as f64
            / s.sqrt_area
    }

    /// A figure matched to itself, with one limb sent whole onto another
    /// limb's tip: the extremity swap moves it back, and leaves the right
    /// map alone.
    #[test]
    fn the_extremity_swap_moves_a_limb_off_another() -> Result<(), MatchError> {
        let (config, figure, s, t) = prepared_figure()?;
        let spectral = spectral_shapes(&s, &t)?;
        let stage = DenseStage::new(&config, &s, &t, &spectral)?;
        let identity: Vec<usize> = (0..figure.n_vertices()).collect();
        let mut right = given_map(identity.clone());
        stage.swap_extremities(&mut right)?;
        assert!(right.p2p_12 == identity && right.origin == MapOrigin::AllMatches);

        let mut collapsed = identity.clone();
        let limb = collapse_limb(&s, &mut collapsed, (0, 1), 0.2);
        assert_eq!(collapsed[s.feature_points[0]], s.feature_points[1]);
        let mut swapped = given_map(collapsed.clone());
        stage.swap_extremities(&mut swapped)?;
        let before = limb_error(&figure, &s, &limb, &collapsed);
        let after = limb_error(&figure, &s, &limb, &swapped.p2p_12);
        assert_eq!(swapped.origin, MapOrigin::ExtremitySwap);
        assert!(
            before > 0.3 && after < 0.05,
            "limb error {before} -> {after}"
        );
        Ok(())
    }

    /// Two limbs sent onto two others: no round of the swap leaves the map
    /// alone; on the figure one round moves both back (the candidate's map
    /// lets go of the other limb's collapsed matches too), and a second
    /// round then finds nothing to move.
    #[test]
    fn the_extremity_swap_rounds() -> Result<(), MatchError> {
        const REACH: f64 = 0.3;
        let (mut config, figure, s, t) = prepared_figure()?;
        let spectral = spectral_shapes(&s, &t)?;
        let mut collapsed: Vec<usize> = (0..figure.n_vertices()).collect();
        let limbs = [
            collapse_limb(&s, &mut collapsed, (0, 1), REACH),
            collapse_limb(&s, &mut collapsed, (2, 3), REACH),
        ];
        let mut maps = Vec::new();
        for rounds in [0, 1, 2] {
            config.dense.extremity_swap_rounds = rounds;
            let stage = DenseStage::new(&config, &s, &t, &spectral)?;
            let mut swapped = given_map(collapsed.clone());
            stage.swap_extremities(&mut swapped)?;
            let errors = limbs
                .each_ref()
                .map(|limb| limb_error(&figure, &s, limb, &swapped.p2p_12));
            if rounds == 0 {
                assert!(swapped.p2p_12 == collapsed && swapped.origin == MapOrigin::AllMatches);
                assert!(errors.iter().all(|&e| e > 0.3), "{errors:?}");
            } else {
                assert_eq!(swapped.origin, MapOrigin::ExtremitySwap);
                assert!(
                    errors.iter().all(|&e| e < 0.05),
                    "{rounds} rounds: {errors:?}"
                );
            }
            maps.push(swapped.p2p_12);
        }
        assert_eq!(maps[1], maps[2]);
        Ok(())
    }
}
