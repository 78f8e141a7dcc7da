//! The pipeline's dense stage: from a pair's sparse matches to a map of
//! every source vertex, with the extremity map, the mirror repair and the
//! rotation check. What does not depend on the matches is built once per
//! pair and shared by the restarts.

use crate::dense::HeatKernelEnergy;
use crate::dense::orientation::orientation_score_on_faces;
use crate::{
    DENSE_MAP_MIN_CORRESPONDENCES, DenseConfig, DenseMap, DenseMapper, DenseShapeSide, MatchError,
    Mirror, MirrorRepairParams, PreparedShape, Reflection, ReflectionParams, SparseMatch,
    SpectralShape, intrinsic_reflection, repair_mirroring,
};
use std::cell::{Cell, OnceCell};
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
    /// The shape whose intrinsic reflection the mirror repair or the
    /// rotation check had at hand: the target's, or the source's when none
    /// was found on the target (`None`: none was searched, or neither shape
    /// has one that was found).
    pub reflection: Option<DenseShapeSide>,
    /// Whether the map was built from the correspondences of the source's
    /// extremities alone, because it preserved orientation better than the
    /// map of all of them (see [`crate::DenseConfig::extremity_map`]).
    pub from_extremities: bool,
    /// Whether the rotation check replaced the map by the map of the
    /// extremities' reflected matches (see
    /// [`crate::DenseConfig::rotation_check`]; `from_extremities` is then
    /// true as well).
    pub rotated: bool,
    /// [`crate::heat_kernel_energy`] of the map: lower is better; it tells a
    /// true map from one that swaps front and back.
    pub heat_kernel_energy: f64,
    /// Seconds spent on this map; with [`crate::MatchConfig::restarts`], the
    /// pair's shared setup (ZoomOut's samples, the reflection search) counts
    /// in the run that first needed it.
    pub seconds: f64,
}

/// Orientation-preserving weight of the rotation check's map (see
/// [`crate::DenseConfig::rotation_check`]): without the term the reflected
/// matches of the extremities give maps whose torso is reversed.
const ROTATION_CHECK_ORIENTATION_WEIGHT: f64 = 0.1;

/// Geodesic radius (over `sqrt(area)`) around the source's extremities in
/// which the rotation check compares orientation.
const ROTATION_CHECK_RADIUS: f64 = 0.3;

/// How much lower the whole-map orientation score of the rotation check's
/// map may be than the map's it replaces.
const ROTATION_CHECK_MARGIN: f64 = 0.1;

/// The seed-independent part of one pair's dense stage: ZoomOut's plan, the
/// signatures of the heat kernel energy, and, searched the first time a map
/// needs them, the intrinsic reflection and the faces near the source's
/// extremities. [`DenseStage::map`] builds the map of one sparse match.
pub(crate) struct DenseStage<'a> {
    config: &'a DenseConfig,
    source: &'a PreparedShape,
    target: &'a PreparedShape,
    spectral: (&'a SpectralShape<'a>, &'a SpectralShape<'a>),
    mapper: DenseMapper<'a, 'a>,
    energy: HeatKernelEnergy<'a>,
    reflection: OnceCell<Option<(DenseShapeSide, Reflection)>>,
    extremity_faces: OnceCell<(Vec<usize>, Vec<[f64; 3]>)>,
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
    /// The stage of `source` and `target`, whose spectral shapes are `spectral`.
    pub(crate) fn new(
        config: &'a DenseConfig,
        source: &'a PreparedShape,
        target: &'a PreparedShape,
        spectral: &'a (SpectralShape<'a>, SpectralShape<'a>),
    ) -> Result<Self, MatchError> {
        let clock = Instant::now();
        let (s, t) = (&spectral.0, &spectral.1);
        let params = config.params(source.spectrum.len().min(target.spectrum.len()));
        let stage = Self {
            config,
            source,
            target,
            spectral: (s, t),
            mapper: DenseMapper::new(s, t, &params)?,
            energy: HeatKernelEnergy::new(s, t)?,
            reflection: OnceCell::new(),
            extremity_faces: OnceCell::new(),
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
            let (s, t) = self.spectral;
            let search = ReflectionParams::default();
            let found = match intrinsic_reflection(t, &search)? {
                Some(r) => Some((DenseShapeSide::Target, r)),
                None => intrinsic_reflection(s, &search)?.map(|r| (DenseShapeSide::Source, r)),
            };
            let _ = self.reflection.set(found);
        }
        Ok(self
            .reflection
            .get()
            .and_then(|found| found.as_ref().map(|(side, r)| (*side, r))))
    }

    /// The faces of the source whose corners all lie within
    /// [`ROTATION_CHECK_RADIUS`] `x sqrt(area)` (Dijkstra) of one of its heat
    /// kernel signature maxima, and the target's vertex normals; computed
    /// once per pair.
    fn extremity_faces(&self) -> Result<&(Vec<usize>, Vec<[f64; 3]>), MatchError> {
        if self.extremity_faces.get().is_none() {
            let shape = self.source;
            let distance = shape
                .geodesics
                .distances(&shape.feature_points[..shape.hks_maxima])
                .map_err(|e| MatchError::Dense(e.into()))?;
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
        let check_below = dense.reflection_check_below;
        // The extremities' correspondences alone (see
        // `DenseConfig::extremity_map`): the source's HKS maxima. Their map
        // and the map of all correspondences are built side by side.
        let extremities: Vec<(usize, usize, f64)> = correspondences
            .iter()
            .filter(|c| source.feature_points[..source.hks_maxima].contains(&c.0))
            .copied()
            .collect();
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
        let mut from_extremities = false;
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
                from_extremities = true;
            }
        }
        // The rotation check (see `DenseConfig::rotation_check`): when the
        // map is poorly oriented near the extremities, the extremities'
        // matches composed with a reflection, fitted with the
        // orientation-preserving term, replace it if their map is better
        // oriented there and not much worse overall.
        let mut rotated = false;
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
                    let candidate = mapper.map_with_orientation_weight(
                        &mirrored,
                        ROTATION_CHECK_ORIENTATION_WEIGHT,
                    )?;
                    if near(&candidate) > near_map
                        && candidate.orientation_score
                            > map.orientation_score - ROTATION_CHECK_MARGIN
                    {
                        map = candidate;
                        reflected_correspondences = mirrored.len();
                        from_extremities = true;
                        rotated = true;
                    }
                }
            }
        }
        let reflection = if searched || checked {
            self.reflection()?.map(|(side, _)| side)
        } else {
            None
        };
        let mut p2p_12 = vec![0; source.input_vertex_count];
        for (v, &w) in map.p2p_12.iter().enumerate() {
            p2p_12[source.input_vertices[v]] = target.input_vertices[w];
        }
        for &(outside, inside) in &source.outside_vertices {
            p2p_12[outside] = p2p_12[source.input_vertices[inside]];
        }
        // The constructor's seconds count in the first map.
        let setup = self.setup_seconds.replace(0.0);
        Ok(DenseCorrespondence {
            p2p_12,
            heat_kernel_energy: self.energy.of(&map.p2p_12)?,
            orientation_score: map.orientation_score,
            reflected_correspondences,
            reflection,
            from_extremities,
            rotated,
            seconds: clock.elapsed().as_secs_f64() + setup,
        })
    }
}
