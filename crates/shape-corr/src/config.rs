//! Configuration of the matcher; the defaults follow Remil et al. 2018.

use serde::{Deserialize, Serialize};

/// How close to an isometry the two shapes are; sets the default weights of
/// the geodesic and prior potentials (Remil et al. 2018, section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PairKind {
    /// Two poses of one shape (SCAPE, TOSCA): alpha = beta = 0.5.
    #[default]
    NearIsometric,
    /// Different shapes of one class (humans, animals): alpha = 0.7, beta = 0.3.
    NonIsometric,
}

impl PairKind {
    /// The paper's `(alpha, beta)` weights of the geodesic and prior potentials.
    pub fn default_weights(self) -> (f64, f64) {
        match self {
            Self::NearIsometric => (0.5, 0.5),
            Self::NonIsometric => (0.7, 0.3),
        }
    }
}

/// Which of the restarts' maps [`crate::Matcher::match_and_map`] keeps for
/// a non-isometric pair; near-isometric pairs always keep the lowest heat
/// kernel energy.
///
/// # Example
/// ```
/// use shape_corr::{MatchConfig, RestartChoice};
/// let config: MatchConfig = toml::from_str("restart_choice = \"heat-kernel-energy\"").unwrap();
/// assert_eq!(config.restart_choice, RestartChoice::HeatKernelEnergy);
/// assert_eq!(MatchConfig::default().restart_choice, RestartChoice::Coverage);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RestartChoice {
    /// The map with the largest [`crate::map_coverage`], each run's map
    /// taken through the front-back check and the tear repair first.
    #[default]
    Coverage,
    /// The map with the lowest [`crate::heat_kernel_energy`] (the choice for
    /// every pair before 2026-12-24).
    HeatKernelEnergy,
}

/// Parameters of [`crate::Matcher`]. Every field has a default; a TOML file
/// may set any subset of them (see `docs/parameters.md`).
///
/// # Example
/// ```
/// let config: shape_corr::MatchConfig = toml::from_str("feature_points = 25\nseed = 7").unwrap();
/// assert_eq!(config.feature_points, 25);
/// assert_eq!(config.triangles_per_point, 50);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MatchConfig {
    /// Number of feature points per shape (the paper uses 15-40).
    pub feature_points: usize,
    /// The target gets this many times more feature points than the source
    /// (at least 1), so every source point has a close candidate; extra
    /// target points stay unmatched.
    pub target_oversampling: f64,
    /// Eigenpairs of the Laplace-Beltrami operator computed per shape (used by
    /// the heat kernel signature and the dense map).
    pub eigenpairs: usize,
    /// Heat kernel signature time in units of `1 / lambda_1` (the first
    /// non-zero eigenvalue), so the choice does not depend on the shape's
    /// scale; large times make the limb tips stand out.
    pub hks_time: f64,
    /// Rings of the neighbourhood over which an HKS value must be maximal.
    pub hks_rings: usize,
    /// HKS maxima closer than this (normalised geodesic distance, units of
    /// `sqrt(area)`) to a higher one are dropped, so that a fine mesh does not
    /// yield one maximum per finger or toe where the paper's 2-ring rule
    /// yields one per hand or foot on a coarse one; 0 keeps every maximum.
    pub hks_separation: f64,
    /// Near-isometric or not: sets `alpha` and `beta` unless they are given.
    pub pair_kind: PairKind,
    /// Weight of the geodesic potential; `None` takes it from `pair_kind`.
    pub geodesic_weight: Option<f64>,
    /// Weight of the ESF prior potential; `None` takes it from `pair_kind`.
    /// Zero switches the prior (and its cost) off.
    pub prior_weight: Option<f64>,
    /// Weight of the triangle-orientation potential that tells a map from its
    /// mirror image; zero switches it off.
    pub orientation_weight: f64,
    /// The orientation potential counts a triangle corner only when both of
    /// its sides are shorter than this (normalised geodesic distance).
    pub orientation_radius: f64,
    /// Diffusion time (units of the area) of the heat kernel chirality the
    /// orientation potential compares (see
    /// [`shape_features::heat_kernel_chirality`]; `orientation_radius` then
    /// does not apply); zero compares the angles between geodesic directions
    /// instead.
    pub orientation_time: f64,
    /// Triangles sampled on the source per feature point (the paper's 50).
    pub triangles_per_point: usize,
    /// Nearest target triangles retrieved per source triangle (the paper's 300).
    pub nearest_triangles: usize,
    /// Radius of the prior's ball as a fraction of the bounding-box diagonal
    /// (the paper's 0.05-0.1).
    pub prior_radius: f64,
    /// Surface points sampled inside each prior ball (the paper's 20,000).
    pub prior_samples: usize,
    /// Point triplets drawn by each ESF descriptor.
    pub esf_samples: usize,
    /// Maximum number of power iterations.
    pub iterations: usize,
    /// The power iteration stops when the relative score change is below this.
    pub tolerance: f64,
    /// Further power iterations, each holding one of the most confident
    /// matches of the first (one per source point, most confident first);
    /// the run whose trilaterated matches preserve geodesic distances best
    /// is kept. On a left-right symmetric shape the relaxed assignment can
    /// mix the true and the mirrored solution, and holding one match breaks
    /// the tie. Zero keeps the first run.
    pub held_match_trials: usize,
    /// Rounds of discrete ascent on the tensor objective after each
    /// Hungarian discretisation ([`hypermatch_core::discrete_ascent`]; 0 =
    /// off, the paper's discretisation, the default). The Hungarian
    /// assignment of the relaxed iterate is not a maximum of the discrete
    /// objective; the ascent raises it, usually within one or two rounds,
    /// and stops by itself. Not the default: it made SCAPE's maps better
    /// and TOSCA's and Humans' worse (docs/benchmarks.md, "Discrete ascent").
    pub ascent_rounds: usize,
    /// Rounds of geodesic trilateration that move each matched target point
    /// to where its distances to the other matches agree best (0 = off).
    pub refinement_rounds: usize,
    /// How far (normalised geodesic distance) trilateration may move a
    /// match per round. The default 2.0 sets no limit (normalised geodesic
    /// distances on a body stay below about 1.5): on the five SCAPE tuning
    /// pairs a limit of 0.1 lowered the average maximum error (0.76 to 0.65)
    /// but raised the average error (0.166 to 0.170) and left more sparse
    /// matches wrong.
    pub refinement_radius: f64,
    /// Weight, per anchor and relative to the squared distance residuals, of
    /// the squared difference of standardised multi-scale heat kernel
    /// signatures in trilateration's score of a candidate vertex: distances
    /// to the other matches hardly tell a point of the chest from the point
    /// of the back behind it, local curvature does. Zero switches it off.
    pub refinement_signature_weight: f64,
    /// Trilateration weighs each anchor by `exp(-(d / scale)^2)`, `d` its
    /// normalised geodesic distance on the source to the match being moved
    /// (0 = all anchors alike; `TrilaterationParams::anchor_scale`). 0.3
    /// helps poses that bend limbs at the joints (SCAPE) and hurts TOSCA.
    pub refinement_anchor_scale: f64,
    /// Seed of every random choice; equal seeds give equal results.
    pub seed: u64,
    /// Runs of the seeded stages (priors, tensor, power iteration,
    /// trilateration, dense map) with the seeds `seed, seed + 1, ...`, of
    /// which [`crate::Matcher::match_and_map`] keeps one (see
    /// [`MatchConfig::restart_choice`]); for near-isometric pairs only when the
    /// first run's map is oriented below [`MatchConfig::restart_below`].
    /// 1 is a single run; each restart costs about one more match of the
    /// pair (the spectra and geodesics are shared).
    pub restarts: usize,
    /// Orientation score (in `[-1, 1]`) of the first run's dense map under
    /// which the other [`MatchConfig::restarts`] run, for near-isometric
    /// pairs: a well-oriented map is kept without them. Above 1, every
    /// pair restarts; non-isometric pairs always do.
    pub restart_below: f64,
    /// How the restarts' map of a non-isometric pair is chosen
    /// (`"coverage"` or `"heat-kernel-energy"` in TOML); near-isometric
    /// pairs keep the lowest heat kernel energy.
    pub restart_choice: RestartChoice,
    /// The dense map (a `[dense]` table in TOML).
    pub dense: DenseConfig,
}

/// Parameters of the dense map (functional map and ZoomOut), see
/// [`crate::DenseMapParams`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
// Each switch turns one of the dense stage's repairs on or off, as one TOML
// key; an enum of states would not be simpler.
#[allow(clippy::struct_excessive_bools)]
pub struct DenseConfig {
    /// Eigenfunctions of the initial functional map.
    pub k_initial: usize,
    /// Eigenfunctions at the end of ZoomOut (at most `eigenpairs`).
    pub k_final: usize,
    /// Eigenfunctions added per ZoomOut step.
    pub zoomout_step: usize,
    /// Weight of Laplacian commutativity in the initial map.
    pub laplacian_weight: f64,
    /// Weight of the orientation-preserving term (Ren et al. 2018) in the
    /// initial map; zero (the default) switches it off, and the sparse
    /// stage's orientation potential carries the orientation instead.
    pub orientation_weight: f64,
    /// ZoomOut runs on this many farthest-point samples per shape (0 = all
    /// vertices); the final map is computed on all vertices.
    pub zoomout_samples: usize,
    /// Weight of ZoomOut's heat kernel guidance
    /// ([`crate::ZoomOutParams::hks_weight`]; 0 = plain ZoomOut).
    pub hks_weight: f64,
    /// Target samples ZoomOut also matches back to the source, so that it
    /// fits the nearest neighbours of both directions
    /// ([`crate::ZoomOutParams::reverse_samples`]); 0 is plain ZoomOut.
    pub zoomout_reverse_samples: usize,
    /// Repair whole-map mirror flips: when the map's orientation score is
    /// below [`DenseConfig::reflection_check_below`], compute the target's
    /// intrinsic reflection ([`crate::intrinsic_reflection`]; the source's
    /// if none is found on the target, see [`crate::Mirror`]), rebuild the
    /// map from the reflected correspondences and keep whichever of the two
    /// maps preserves orientation better.
    pub repair_reflection: bool,
    /// Orientation score under which the mirrored alternative is tried (in
    /// `[-1, 1]`; a correct map scores about 0.6 on SCAPE, a mirrored one
    /// below 0; 1 tries it on every pair).
    pub reflection_check_below: f64,
    /// Rounds of local repair after the whole-map one (see
    /// [`crate::MirrorRepairParams::local_rounds`]).
    pub reflection_local_rounds: usize,
    /// Also build the map from the correspondences of the source's
    /// extremities alone (its heat kernel signature maxima: hands, feet,
    /// head), composed with the target's reflection when that map scores
    /// below [`DenseConfig::reflection_check_below`], and keep it if it
    /// scores at least that and the map of all correspondences does not, or
    /// both do and it has the lower [`crate::heat_kernel_energy`].
    /// This repairs maps that swap left and right at the extremities and
    /// front and back in between (a rotation about the body's long axis,
    /// which preserves orientation); see `docs/algorithm.md`, step 8.
    pub extremity_map: bool,
    /// Check the map against a rotation about the body's long axis that the
    /// other repairs miss, when its orientation score near the extremities
    /// (faces within 0.3 `sqrt(area)` of the source's HKS maxima) is below
    /// [`DenseConfig::rotation_check_below`]: build the map of the
    /// extremities' matches composed with the target's reflection (the
    /// source's if the target has none), fitted with the
    /// orientation-preserving term (weight 0.1), and keep it if it scores
    /// higher near the extremities and at most 0.1 lower on the whole map.
    /// Chosen on SCAPE and checked on TOSCA and Humans (`docs/benchmarks.md`,
    /// "Rotation check"); costs a reflection search and one dense map per
    /// checked pair.
    pub rotation_check: bool,
    /// Orientation score near the extremities (in `[-1, 1]`) under which
    /// the rotation check runs; a correct SCAPE map scores about 0.6 there,
    /// 1.1 checks every pair.
    pub rotation_check_below: f64,
    /// Check the map of a near-isometric pair ([`PairKind::NearIsometric`];
    /// the check's distortion assumes geodesic distances are kept, and on
    /// the non-isometric Humans pairs it was mixed) against a twist at the
    /// waist (legs matched right, arms and head left to right, or the other
    /// way round) when its orientation score is at least 0.5 (a twist keeps
    /// orientation) and below [`DenseConfig::twist_check_below`]: for each pair of
    /// the source's extremities whose matches are mirror images under the
    /// reflection, compose the correspondences in their geodesic Voronoi
    /// cells with it and fit them with the orientation-preserving term
    /// (weight 0.1); among the candidates whose orientation score is at most
    /// 0.1 lower than the map's, keep the one that distorts the geodesic
    /// distances of near pairs of 80 farthest-point samples least, if less
    /// than the map. Costs a reflection search, one dense map per pair of
    /// extremities and, when a candidate is oriented well enough, about 80
    /// Dijkstra searches per map compared.
    pub twist_check: bool,
    /// Orientation score (in `[-1, 1]`) under which the twist check (and
    /// the orientation fit) runs; the twisted SCAPE maps scored 0.55-0.71,
    /// the speed pair 0.79.
    pub twist_check_below: f64,
    /// Check the map of a near-isometric pair ([`PairKind::NearIsometric`])
    /// oriented below [`DenseConfig::twist_check_below`] against the map of
    /// the same correspondences fitted with the orientation-preserving term
    /// at the weight of the data term: the plain fit can swap the front and
    /// back of a torso whose sparse matches lie near its sides (an
    /// orientation-reversing map that the mirror repair then turns into a
    /// half turn). The fitted map replaces the map if its orientation score
    /// is at most 0.1 lower, its heat kernel energy near the source's
    /// extremities ([`crate::DenseCorrespondence::extremity_energy`]) is
    /// lower and it distorts the geodesic distances of near pairs less (the
    /// twist check's measure, which assumes geodesic distances are kept).
    /// Costs one dense map with the orientation term per checked map and,
    /// when it is oriented well enough and of lower energy, about 160
    /// Dijkstra searches (`docs/benchmarks.md`, "Orientation fit" and "The
    /// energy near the extremities").
    pub orientation_fit: bool,
    /// Build the dense map of a non-isometric pair
    /// ([`PairKind::NonIsometric`]) from the correspondences of the source's
    /// extremities (its heat kernel signature maxima: hands, feet, head,
    /// tail) too; `false` leaves them out, and with them what is built from
    /// them (the extremity map and the rotation check); a pair with too few
    /// other correspondences keeps them. Near-isometric pairs always use
    /// them. Between animals of different kinds the sparse stage permutes
    /// the feet (on Animals the tips of the legs were 0.27-0.56 off on
    /// average, the other landmarks 0.09-0.17), and without them the map of
    /// the legs carries the feet along: Animals improved with `false`, but
    /// Humans, whose hands and feet are matched well, got worse
    /// (`docs/benchmarks.md`, "Extremity matches between different shapes"),
    /// so the default keeps them.
    pub nonisometric_extremities: bool,
    /// Check the map kept for a non-isometric pair
    /// ([`PairKind::NonIsometric`]) against its composition with the
    /// target's orientation-preserving intrinsic symmetry
    /// ([`crate::intrinsic_rotation`]; on a pair of glasses the half turn
    /// that swaps the lenses and front and back, which the intrinsic
    /// measures cannot tell from the map): the composition replaces the map
    /// if its [`crate::front_back_energy`] is at least 5% lower. Costs a
    /// rotation search (it reuses the target's reflection search when the
    /// mirror repair or a check made one) and the energy's functions,
    /// O(V x min(V, 20,000)), per pair (`docs/benchmarks.md`, "Front-back
    /// check").
    pub front_back_check: bool,
    /// For non-isometric pairs ([`PairKind::NonIsometric`]), after the
    /// restarts and the front-back check, map again the small parts of the
    /// source (each at most 10% of its area) that the map kept cuts off
    /// from the rest by torn edges, edges whose ends' images lie far
    /// apart: each goes, by the functional map fitted to the rest, to the
    /// target region its border's images can reach
    /// ([`crate::repair_tears`] with [`crate::TearRepairParams::default`],
    /// but [`DenseConfig::tear_max_parts`]).
    /// On SCB Humans such parts were hands sent to the other hand in maps
    /// right elsewhere; on poses of one shape (SCAPE, TOSCA) the maps it
    /// changed got worse (`docs/benchmarks.md`, "Tear repair").
    pub tear_repair: bool,
    /// The most parts that the tear repair maps again besides the largest
    /// ([`crate::TearRepairParams::max_parts`]): a map cut into more is
    /// broken too widely for its largest part to be a reference, and is
    /// left as it is.
    pub tear_max_parts: usize,
    /// Run ZoomOut again on a map the tear repair changed, from the
    /// functional map of the repaired map
    /// ([`crate::DenseMapper::refine_p2p`]): the repaired parts are mapped
    /// through a 30-function basis, coarsely. On SCB Humans and Animals it
    /// lowered the average (`docs/benchmarks.md`, "ZoomOut after the tear
    /// repair").
    pub tear_refine: bool,
    /// Rounds of the tear repair (with [`DenseConfig::tear_refine`], each
    /// followed by ZoomOut), each on the map the last one left, until a
    /// round finds no part to repair; 0 is the same as `tear_repair =
    /// false`. A refined map can still tear where the repaired parts were.
    pub tear_rounds: usize,
    /// For non-isometric pairs ([`PairKind::NonIsometric`]), after the tear
    /// repair of each run's map: where two of the source's extremities (its
    /// heat kernel signature maxima) land nearest one target extremity and
    /// another target extremity gets none, try each of the two at the free
    /// one, in a map of the map's own matches at the source's feature
    /// points away from the one moved (through the front-back check and
    /// the tear repair), and keep the candidate that covers the most of the
    /// target ([`crate::map_coverage`]) if it covers more than the map. A
    /// leg mapped whole onto its neighbour leaves the other target leg
    /// uncovered without tearing the surface, which the tear repair cannot
    /// see (`docs/benchmarks.md`, "The extremity swap"). On by default:
    /// chosen on Animals pairs 1-12, and held out it lowered the averages
    /// of Humans, Animals and SHREC glasses. Costs one more dense map per
    /// candidate.
    pub extremity_swap: bool,
    /// Rounds of the extremity swap, each on the map the last one left,
    /// until a round finds no candidate that covers more; 0 is the same as
    /// `extremity_swap = false`. A round moves one extremity, and the map
    /// it leaves can have another one on a wrong limb. Two by default:
    /// chosen on Animals pairs 1-12 in that set's configuration, and held
    /// out it lowered the average maximum of Humans, the Animals default
    /// and SHREC ant (`docs/benchmarks.md`, "Two rounds of the extremity
    /// swap by default").
    pub extremity_swap_rounds: usize,
}

impl Default for DenseConfig {
    fn default() -> Self {
        let params = crate::DenseMapParams::default();
        let samples = match params.samples {
            crate::ZoomOutSamples::FarthestPoint { count }
            | crate::ZoomOutSamples::Random { count, .. } => count,
            crate::ZoomOutSamples::All => 0,
        };
        Self {
            k_initial: params.k_initial,
            k_final: params.k_final,
            zoomout_step: params.zoomout_step,
            laplacian_weight: params.laplacian_weight,
            // Off by default: on the five SCAPE tuning pairs the term changed
            // the average error by 0.002 (0.166 with it, 0.164 without) and
            // cost about 0.3 s per SCAPE pair (2-3 s per TOSCA pair).
            orientation_weight: 0.0,
            zoomout_samples: samples,
            hks_weight: params.hks_weight,
            zoomout_reverse_samples: params.reverse_samples,
            repair_reflection: true,
            reflection_check_below: 0.3,
            reflection_local_rounds: crate::MirrorRepairParams::default().local_rounds,
            extremity_map: true,
            rotation_check: true,
            rotation_check_below: 0.4,
            twist_check: true,
            twist_check_below: 0.72,
            orientation_fit: true,
            nonisometric_extremities: true,
            front_back_check: true,
            tear_repair: true,
            tear_max_parts: crate::TearRepairParams::default().max_parts,
            tear_refine: true,
            tear_rounds: 1,
            extremity_swap: true,
            extremity_swap_rounds: 2,
        }
    }
}

impl DenseConfig {
    /// The dense-map parameters, with `k_final` capped at `eigenpairs`.
    pub fn params(&self, eigenpairs: usize) -> crate::DenseMapParams {
        crate::DenseMapParams {
            k_initial: self.k_initial.min(eigenpairs),
            k_final: self.k_final.min(eigenpairs),
            zoomout_step: self.zoomout_step,
            laplacian_weight: self.laplacian_weight,
            orientation_weight: self.orientation_weight,
            samples: if self.zoomout_samples == 0 {
                crate::ZoomOutSamples::All
            } else {
                crate::ZoomOutSamples::FarthestPoint {
                    count: self.zoomout_samples,
                }
            },
            hks_weight: self.hks_weight,
            reverse_samples: self.zoomout_reverse_samples,
            ..crate::DenseMapParams::default()
        }
    }
}

impl Default for MatchConfig {
    fn default() -> Self {
        Self {
            feature_points: 30,
            target_oversampling: 1.0,
            eigenpairs: 100,
            hks_time: 0.5,
            hks_rings: 2,
            hks_separation: 0.25,
            pair_kind: PairKind::NearIsometric,
            geodesic_weight: None,
            prior_weight: None,
            orientation_weight: 1.0,
            orientation_radius: 1.0,
            orientation_time: 0.0,
            triangles_per_point: 50,
            nearest_triangles: 300,
            prior_radius: 0.075,
            prior_samples: 20_000,
            esf_samples: 20_000,
            iterations: 100,
            tolerance: 1e-8,
            held_match_trials: 4,
            ascent_rounds: 0,
            refinement_rounds: 3,
            refinement_radius: 2.0,
            refinement_signature_weight: 0.003,
            refinement_anchor_scale: 0.0,
            seed: 0,
            restarts: 3,
            restart_below: 0.72,
            restart_choice: RestartChoice::Coverage,
            dense: DenseConfig::default(),
        }
    }
}

impl MatchConfig {
    /// The geodesic and prior weights in force.
    pub fn weights(&self) -> (f64, f64) {
        let (alpha, beta) = self.pair_kind.default_weights();
        (
            self.geodesic_weight.unwrap_or(alpha),
            self.prior_weight.unwrap_or(beta),
        )
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`crate::MatchError::InvalidConfig`] naming the first bad field.
    pub fn validate(&self) -> Result<(), crate::MatchError> {
        let bad = |field: &'static str, problem: &str| {
            Err(crate::MatchError::InvalidConfig {
                field,
                problem: problem.to_owned(),
            })
        };
        let (alpha, beta) = self.weights();
        if !(1..=16).contains(&self.restarts) {
            return bad("restarts", "must be between 1 and 16");
        }
        if !self.restart_below.is_finite() {
            return bad("restart_below", "must be a finite number");
        }
        if !(3..=200).contains(&self.feature_points) {
            return bad("feature_points", "must be between 3 and 200");
        }
        if !(self.target_oversampling.is_finite()
            && (1.0..=4.0).contains(&self.target_oversampling))
        {
            return bad("target_oversampling", "must be between 1 and 4");
        }
        if self.eigenpairs < 2 {
            return bad("eigenpairs", "must be at least 2");
        }
        if !(self.hks_time.is_finite() && self.hks_time > 0.0) {
            return bad("hks_time", "must be positive");
        }
        if !(self.hks_separation.is_finite() && self.hks_separation >= 0.0) {
            return bad("hks_separation", "must be non-negative");
        }
        if !(alpha.is_finite() && alpha >= 0.0 && beta.is_finite() && beta >= 0.0) {
            return bad("geodesic_weight", "and prior_weight must be non-negative");
        }
        if alpha + beta + self.orientation_weight <= 0.0 {
            return bad(
                "geodesic_weight",
                "prior_weight and orientation_weight are all zero",
            );
        }
        if !(self.orientation_weight.is_finite() && self.orientation_weight >= 0.0) {
            return bad("orientation_weight", "must be non-negative");
        }
        if !(self.orientation_time.is_finite() && self.orientation_time >= 0.0) {
            return bad("orientation_time", "must be non-negative");
        }
        if self.triangles_per_point == 0 || self.nearest_triangles == 0 {
            return bad(
                "triangles_per_point",
                "and nearest_triangles must be positive",
            );
        }
        if !(self.prior_radius.is_finite() && self.prior_radius > 0.0) {
            return bad("prior_radius", "must be positive");
        }
        if beta > 0.0 && (self.prior_samples < 3 || self.esf_samples == 0) {
            return bad("prior_samples", "must be at least 3 when the prior is on");
        }
        if !(self.refinement_signature_weight.is_finite()
            && self.refinement_signature_weight >= 0.0)
        {
            return bad("refinement_signature_weight", "must be non-negative");
        }
        if !(self.refinement_anchor_scale.is_finite() && self.refinement_anchor_scale >= 0.0) {
            return bad("refinement_anchor_scale", "must be non-negative");
        }
        if self.iterations == 0 {
            return bad("iterations", "must be positive");
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad("tolerance", "must be non-negative");
        }
        Ok(())
    }
}
