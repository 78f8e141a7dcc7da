//! Reading the Princeton Surface Correspondence Benchmark (SCB) in its
//! original layout: pair lists (`Results/*.query`), landmarks (`.pid`,
//! `.vts`), landmark symmetries (`.sym.info`) and the stored results of
//! published methods (`BenchResult_<Method>_<src>_to_<tgt>.txt`).
//!
//! Layout (relative to the benchmark root):
//! - `Data/SCAPE/Meshes/meshNNN.off`, `Data/SCAPE/Corrs/1.pid`, `1.sym.info`;
//! - `Data/TOSCA/Meshes/<class><k>.off`, `Data/TOSCA/Corrs/<class>.pid`, `<class>.sym.info`;
//! - `Data/watertight_shrec07/Meshes/<id>.off`, `Corrs/<id>.vts`, `Corrs/<class>.sym.info`;
//! - `Results/Corr_<Set>.query` and `Results/Results_Corr_<Set>/`.
//!
//! Every parser has a `parse_*` form that takes the text and a name used in
//! error messages, so it can be tested and documented without files.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use shape_features::TriMesh;

use super::error::BenchmarkError;

/// One of the benchmark's pair lists.
///
/// Each set has a query file listing its pairs and a folder holding the
/// results of the published methods on those pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BenchmarkSet {
    /// 71 SCAPE-to-SCAPE pairs (`Corr_Scape.query`), shared numbering.
    Scape,
    /// TOSCA pairs within a class (`Corr_NRW.query`), shared numbering.
    Tosca,
    /// Human pairs across SCAPE, TOSCA and SHREC (`Corr_Humans.query`), landmarks.
    Humans,
    /// Four-legged animal pairs across TOSCA and SHREC (`Corr_Animals.query`), landmarks.
    Animals,
    /// SHREC'07 pairs within a class (`Corr_SHREC.query`), landmarks.
    Shrec,
}

impl BenchmarkSet {
    /// All sets, in the order of the published tables.
    pub const ALL: [Self; 5] = [
        Self::Scape,
        Self::Tosca,
        Self::Humans,
        Self::Animals,
        Self::Shrec,
    ];

    /// File name of the set's pair list inside `Results/`.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::BenchmarkSet;
    /// assert_eq!(BenchmarkSet::Tosca.query_file_name(), "Corr_NRW.query");
    /// ```
    pub fn query_file_name(self) -> &'static str {
        match self {
            Self::Scape => "Corr_Scape.query",
            Self::Tosca => "Corr_NRW.query",
            Self::Humans => "Corr_Humans.query",
            Self::Animals => "Corr_Animals.query",
            Self::Shrec => "Corr_SHREC.query",
        }
    }

    /// Name of the folder inside `Results/` that holds the published methods' results.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::BenchmarkSet;
    /// assert_eq!(BenchmarkSet::Tosca.results_folder_name(), "Results_Corr_TOSCA");
    /// ```
    pub fn results_folder_name(self) -> &'static str {
        match self {
            Self::Scape => "Results_Corr_Scape",
            Self::Tosca => "Results_Corr_TOSCA",
            Self::Humans => "Results_Corr_Humans",
            Self::Animals => "Results_Corr_Animals",
            Self::Shrec => "Results_Corr_SHREC",
        }
    }

    /// Short lower-case name (`scape`, `tosca`, `humans`, `animals`, `shrec`),
    /// the one [`FromStr`] accepts.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scape => "scape",
            Self::Tosca => "tosca",
            Self::Humans => "humans",
            Self::Animals => "animals",
            Self::Shrec => "shrec",
        }
    }
}

impl fmt::Display for BenchmarkSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of [`BenchmarkSet::from_str`] and [`Method::from_str`]: the name is unknown.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {name:?} (expected one of: {expected})")]
pub struct UnknownNameError {
    /// What was being parsed (`"benchmark set"` or `"method"`).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The accepted names, comma-separated.
    pub expected: String,
}

impl FromStr for BenchmarkSet {
    type Err = UnknownNameError;

    /// Parses a set name case-insensitively: the [`BenchmarkSet::name`]s,
    /// plus `nrw` for [`BenchmarkSet::Tosca`].
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::BenchmarkSet;
    /// assert_eq!("NRW".parse::<BenchmarkSet>().unwrap(), BenchmarkSet::Tosca);
    /// assert!("faust".parse::<BenchmarkSet>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase();
        if lower == "nrw" {
            return Ok(Self::Tosca);
        }
        Self::ALL
            .into_iter()
            .find(|set| set.name() == lower)
            .ok_or_else(|| UnknownNameError {
                what: "benchmark set",
                name: s.to_string(),
                expected: Self::ALL.map(Self::name).join(", "),
            })
    }
}

/// The dataset a benchmark model comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dataset {
    /// SCAPE: 71 poses of one person, shared numbering.
    Scape,
    /// TOSCA: classes of animals and humans, shared numbering within a class.
    Tosca,
    /// SHREC'07 watertight models: classes of 20, no shared numbering.
    Shrec,
}

impl Dataset {
    /// The name used in query files (`SCAPE`, `TOSCA`, `SHREC`).
    pub fn query_name(self) -> &'static str {
        match self {
            Self::Scape => "SCAPE",
            Self::Tosca => "TOSCA",
            Self::Shrec => "SHREC",
        }
    }

    /// The dataset's folder inside `Data/`.
    pub fn folder_name(self) -> &'static str {
        match self {
            Self::Scape => "SCAPE",
            Self::Tosca => "TOSCA",
            Self::Shrec => "watertight_shrec07",
        }
    }

    fn from_query_name(name: &str) -> Option<Self> {
        [Self::Scape, Self::Tosca, Self::Shrec]
            .into_iter()
            .find(|d| d.query_name() == name)
    }
}

/// A model named by a query file: dataset, class and the model id within it.
///
/// Invariant (checked by [`parse_query`]): for SHREC the class is a positive
/// integer and the id lies in `1..=20`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModelRef {
    /// The dataset.
    pub dataset: Dataset,
    /// The class: `1` for SCAPE, a name such as `cat` for TOSCA, a number for SHREC.
    pub class: String,
    /// The model id as written in the query file.
    pub id: u32,
}

impl ModelRef {
    /// The model's name: the stem of its mesh file and the name the stored
    /// result files use (`mesh007`, `cat3`, `384`).
    ///
    /// SCAPE model k is `meshNNN` (k zero-padded to 3 digits), TOSCA model k
    /// of class c is `<c><k>`, SHREC model k of class c is `20 (c - 1) + k`.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::{Dataset, ModelRef};
    /// let m = ModelRef { dataset: Dataset::Shrec, class: "20".into(), id: 4 };
    /// assert_eq!(m.name(), "384");
    /// let m = ModelRef { dataset: Dataset::Scape, class: "1".into(), id: 7 };
    /// assert_eq!(m.name(), "mesh007");
    /// ```
    pub fn name(&self) -> String {
        match self.dataset {
            Dataset::Scape => format!("mesh{:03}", self.id),
            Dataset::Tosca => format!("{}{}", self.class, self.id),
            Dataset::Shrec => {
                let class: u32 = self.class.parse().unwrap_or(1);
                (20 * (class.max(1) - 1) + self.id).to_string()
            }
        }
    }

    /// Path of the model's mesh relative to the benchmark root.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::{Dataset, ModelRef};
    /// let m = ModelRef { dataset: Dataset::Tosca, class: "cat".into(), id: 3 };
    /// assert_eq!(m.mesh_path(), std::path::Path::new("Data/TOSCA/Meshes/cat3.off"));
    /// ```
    pub fn mesh_path(&self) -> PathBuf {
        self.corrs_or_meshes("Meshes")
            .join(format!("{}.off", self.name()))
    }

    /// Path of the model's landmark file relative to the benchmark root:
    /// `Corrs/<class>.pid` for SCAPE and TOSCA (one file per class, by shared
    /// numbering), `Corrs/<name>.vts` for SHREC.
    pub fn landmark_path(&self) -> PathBuf {
        let file = match self.dataset {
            Dataset::Scape | Dataset::Tosca => format!("{}.pid", self.class),
            Dataset::Shrec => format!("{}.vts", self.name()),
        };
        self.corrs_or_meshes("Corrs").join(file)
    }

    /// Path of the class's landmark symmetry relative to the benchmark root:
    /// `Corrs/<class>.sym.info` in every dataset.
    pub fn symmetry_path(&self) -> PathBuf {
        self.corrs_or_meshes("Corrs")
            .join(format!("{}.sym.info", self.class))
    }

    /// Whether the two models share vertex numbering (SCAPE-SCAPE, or TOSCA
    /// within one class), so that the true image of vertex v is v.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::{Dataset, ModelRef};
    /// let cat = |id| ModelRef { dataset: Dataset::Tosca, class: "cat".into(), id };
    /// let dog = ModelRef { dataset: Dataset::Tosca, class: "dog".into(), id: 0 };
    /// assert!(cat(0).shares_numbering_with(&cat(1)));
    /// assert!(!cat(0).shares_numbering_with(&dog));
    /// ```
    pub fn shares_numbering_with(&self, other: &Self) -> bool {
        self.dataset == other.dataset && self.class == other.class && self.dataset != Dataset::Shrec
    }

    fn corrs_or_meshes(&self, sub: &str) -> PathBuf {
        Path::new("Data").join(self.dataset.folder_name()).join(sub)
    }
}

impl fmt::Display for ModelRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

/// A (source, target) pair of a query file: the map to evaluate goes from
/// `source` to `target`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModelPair {
    /// The source model (shape 1).
    pub source: ModelRef,
    /// The target model (shape 2).
    pub target: ModelRef,
}

impl ModelPair {
    /// File name of a published method's result on this pair:
    /// `BenchResult_<Method>_<source name>_to_<target name>.txt`.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::{Dataset, Method, ModelPair, ModelRef};
    /// let scape = |id| ModelRef { dataset: Dataset::Scape, class: "1".into(), id };
    /// let pair = ModelPair { source: scape(0), target: scape(37) };
    /// assert_eq!(
    ///     pair.result_file_name(Method::BlendedMap),
    ///     "BenchResult_BlendedMap_mesh000_to_mesh037.txt"
    /// );
    /// ```
    pub fn result_file_name(&self, method: Method) -> String {
        format!(
            "BenchResult_{}_{}_to_{}.txt",
            method.file_tag(),
            self.source.name(),
            self.target.name()
        )
    }

    /// Whether the pair shares vertex numbering (see [`ModelRef::shares_numbering_with`]).
    pub fn shares_numbering(&self) -> bool {
        self.source.shares_numbering_with(&self.target)
    }
}

impl fmt::Display for ModelPair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} -> {}", self.source, self.target)
    }
}

/// Why a listed pair cannot be evaluated.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum SkipReason {
    /// The mesh files of one or both models are not in the benchmark folder.
    MissingMesh {
        /// The missing files, relative to the benchmark root.
        paths: Vec<PathBuf>,
    },
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MissingMesh { paths } => {
                f.write_str("missing mesh")?;
                for p in paths {
                    write!(f, " {}", p.display())?;
                }
                Ok(())
            }
        }
    }
}

/// A listed pair that was left out, with the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedPair {
    /// The pair.
    pub pair: ModelPair,
    /// Why it was skipped.
    pub reason: SkipReason,
}

/// The pairs of a set that can be evaluated, and those that cannot.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PairList {
    /// Pairs whose meshes are present, in query order.
    pub pairs: Vec<ModelPair>,
    /// Listed pairs left out, in query order.
    pub skipped: Vec<SkippedPair>,
}

/// A published method whose results the benchmark stores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// Blended Intrinsic Maps (Kim, Lipman, Funkhouser 2011).
    BlendedMap,
    /// The best single conformal map of the Blended Intrinsic Maps candidates.
    BestConf,
    /// Möbius voting (Lipman, Funkhouser 2009).
    LipmanGMDS,
    /// Heat kernel maps from one correspondence (Ovsjanikov et al. 2010).
    Ovsjanikov1,
    /// Heat kernel maps from two correspondences (Ovsjanikov et al. 2010).
    Ovsjanikov2,
    /// Generalised multidimensional scaling (Bronstein et al. 2006).
    BronsteinGMDS,
}

impl Method {
    /// All methods, Blended Intrinsic Maps first.
    pub const ALL: [Self; 6] = [
        Self::BlendedMap,
        Self::BestConf,
        Self::LipmanGMDS,
        Self::Ovsjanikov1,
        Self::Ovsjanikov2,
        Self::BronsteinGMDS,
    ];

    /// The name in result file names (`BlendedMap`, `BestConf`, ...), the one
    /// [`FromStr`] accepts (case-insensitively).
    pub fn file_tag(self) -> &'static str {
        match self {
            Self::BlendedMap => "BlendedMap",
            Self::BestConf => "BestConf",
            Self::LipmanGMDS => "LipmanGMDS",
            Self::Ovsjanikov1 => "Ovsjanikov1",
            Self::Ovsjanikov2 => "Ovsjanikov2",
            Self::BronsteinGMDS => "BronsteinGMDS",
        }
    }

    /// A human-readable name for tables and plot legends.
    pub fn display_name(self) -> &'static str {
        match self {
            Self::BlendedMap => "Blended Intrinsic Maps",
            Self::BestConf => "best conformal map",
            Self::LipmanGMDS => "Möbius voting",
            Self::Ovsjanikov1 => "heat kernel map (1 corr.)",
            Self::Ovsjanikov2 => "heat kernel map (2 corr.)",
            Self::BronsteinGMDS => "GMDS",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.file_tag())
    }
}

impl FromStr for Method {
    type Err = UnknownNameError;

    /// Parses a [`Method::file_tag`] case-insensitively.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::Method;
    /// assert_eq!("blendedmap".parse::<Method>().unwrap(), Method::BlendedMap);
    /// ```
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.file_tag().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownNameError {
                what: "method",
                name: s.to_string(),
                expected: Self::ALL.map(Self::file_tag).join(", "),
            })
    }
}

/// Which landmarks swap under the left-right reflection of a class.
///
/// `partner(i)` is the landmark that i becomes under reflection (i itself
/// for landmarks on the symmetry plane). It is an involution.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LandmarkSymmetry {
    partners: Vec<usize>,
}

impl LandmarkSymmetry {
    /// Builds the symmetry from its partner table.
    ///
    /// # Errors
    /// [`BenchmarkError::SymmetryNotInvolution`] if some `partners[partners[i]] != i`
    /// (including partners out of range, reported with `partner_of_partner = usize::MAX`).
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::LandmarkSymmetry;
    /// let sym = LandmarkSymmetry::from_partners(vec![1, 0, 2])?;
    /// assert_eq!(sym.partner(0), 1);
    /// assert!(LandmarkSymmetry::from_partners(vec![1, 2, 0]).is_err());
    /// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
    /// ```
    pub fn from_partners(partners: Vec<usize>) -> Result<Self, BenchmarkError> {
        for (i, &p) in partners.iter().enumerate() {
            let back = partners.get(p).copied().unwrap_or(usize::MAX);
            if back != i {
                return Err(BenchmarkError::SymmetryNotInvolution {
                    landmark: i,
                    partner: p,
                    partner_of_partner: back,
                });
            }
        }
        Ok(Self { partners })
    }

    /// The identity: no landmark moves.
    pub fn identity(n_landmarks: usize) -> Self {
        Self {
            partners: (0..n_landmarks).collect(),
        }
    }

    /// The landmark that `i` becomes under reflection.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn partner(&self, i: usize) -> usize {
        self.partners[i]
    }

    /// The partner table, one entry per landmark.
    pub fn partners(&self) -> &[usize] {
        &self.partners
    }

    /// Number of landmarks.
    pub fn len(&self) -> usize {
        self.partners.len()
    }

    /// Whether there are no landmarks.
    pub fn is_empty(&self) -> bool {
        self.partners.is_empty()
    }
}

/// The ground truth of a pair, with what the reflection-allowed error needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GroundTruth {
    /// The meshes share vertex numbering: the true image of source vertex v
    /// is target vertex v. The class's landmarks (the same vertex ids on
    /// both shapes) and their symmetry serve the reflection-allowed error.
    SharedNumbering {
        /// Landmark vertex ids, valid on both meshes.
        landmarks: Vec<usize>,
        /// Reflection of the landmark labels.
        symmetry: LandmarkSymmetry,
    },
    /// Source landmark i should map to target landmark i.
    Landmarks {
        /// Landmark vertex ids on the source.
        source: Vec<usize>,
        /// Landmark vertex ids on the target, in the same order.
        target: Vec<usize>,
        /// Reflection of the landmark labels (the target class's `sym.info`).
        symmetry: LandmarkSymmetry,
    },
}

impl GroundTruth {
    /// Landmark vertex ids on the source.
    pub fn source_landmarks(&self) -> &[usize] {
        match self {
            Self::SharedNumbering { landmarks, .. } => landmarks,
            Self::Landmarks { source, .. } => source,
        }
    }

    /// Landmark vertex ids on the target.
    pub fn target_landmarks(&self) -> &[usize] {
        match self {
            Self::SharedNumbering { landmarks, .. } => landmarks,
            Self::Landmarks { target, .. } => target,
        }
    }

    /// Reflection of the landmark labels.
    pub fn symmetry(&self) -> &LandmarkSymmetry {
        match self {
            Self::SharedNumbering { symmetry, .. } | Self::Landmarks { symmetry, .. } => symmetry,
        }
    }
}

/// One `Stats` or `StatsWithFlip` block of a stored result file.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorStats {
    /// One normalised geodesic error per evaluated sample (`PerSampleErrors`).
    pub per_sample: Vec<f64>,
    /// The stored mean (`Average`), rounded to 6 significant digits.
    pub average: f64,
    /// `Flipped` (only in `StatsWithFlip` blocks): whether the reflected labelling was chosen.
    pub flipped: Option<bool>,
    /// `Time` (only in the first `Stats` block), as stored; the benchmark
    /// does not document its unit.
    pub time: Option<f64>,
}

impl ErrorStats {
    /// The mean of `per_sample`.
    pub fn mean(&self) -> f64 {
        self.per_sample.iter().sum::<f64>() / self.per_sample.len() as f64
    }

    /// The largest of `per_sample`.
    pub fn max(&self) -> f64 {
        self.per_sample
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// What a published method achieved on one pair: the `Stats` block (plain
/// error) and the `StatsWithFlip` block (landmarks, reflection allowed).
///
/// The files also hold alternative blocks (`Stats1`, `StatsWithFlip1`, ...)
/// for other candidate maps of the method; they are not read.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredResult {
    /// The plain error.
    pub stats: ErrorStats,
    /// The reflection-allowed error, if the file has that block.
    pub stats_with_flip: Option<ErrorStats>,
}

fn parse_error(path: &Path, line: usize, message: impl Into<String>) -> BenchmarkError {
    BenchmarkError::Parse {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// Non-empty lines with their 1-based numbers, trimmed.
fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
}

/// Parses a query file: entries of three lines (`dataset`, `class`, `model
/// id`), consecutive entries forming (source, target) pairs.
///
/// Blank lines and surrounding spaces are ignored.
///
/// # Arguments
/// * `text` - the file's content.
/// * `path` - the name used in error messages.
///
/// # Returns
/// The pairs in file order.
///
/// # Errors
/// [`BenchmarkError::Parse`] for an unknown dataset, a model id that is not
/// a non-negative integer, a SHREC class that is not a positive integer or
/// a SHREC id outside `1..=20`, an incomplete entry, or an entry without a
/// partner at the end.
///
/// # Example
/// ```
/// use shape_corr::benchmark::{parse_query, Dataset};
/// let text = "SCAPE\n1\n0\nSCAPE\n1\n37\nTOSCA\ncat\n0\nSHREC\n20\n4\n";
/// let pairs = parse_query(text, "inline.query".as_ref())?;
/// assert_eq!(pairs.len(), 2);
/// assert_eq!(pairs[0].target.name(), "mesh037");
/// assert_eq!(pairs[1].source.dataset, Dataset::Tosca);
/// assert_eq!(pairs[1].target.name(), "384");
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
pub fn parse_query(text: &str, path: &Path) -> Result<Vec<ModelPair>, BenchmarkError> {
    let lines: Vec<(usize, &str)> = content_lines(text).collect();
    let mut models = Vec::with_capacity(lines.len() / 3);
    for entry in lines.chunks(3) {
        let &[(dataset_line, dataset), (class_line, class), (id_line, id)] = entry else {
            let (line, _) = entry[0];
            return Err(parse_error(
                path,
                line,
                "incomplete entry: expected three lines (dataset, class, model id)",
            ));
        };
        let dataset = Dataset::from_query_name(dataset).ok_or_else(|| {
            parse_error(
                path,
                dataset_line,
                format!("unknown dataset {dataset:?} (expected SCAPE, TOSCA or SHREC)"),
            )
        })?;
        let id: u32 = id.parse().map_err(|_| {
            parse_error(
                path,
                id_line,
                format!("model id {id:?} is not a non-negative integer"),
            )
        })?;
        if dataset == Dataset::Shrec {
            if !class.parse::<u32>().is_ok_and(|c| c >= 1) {
                return Err(parse_error(
                    path,
                    class_line,
                    format!("SHREC class {class:?} is not a positive integer"),
                ));
            }
            if !(1..=20).contains(&id) {
                return Err(parse_error(
                    path,
                    id_line,
                    format!("SHREC model id {id} is outside 1..=20"),
                ));
            }
        }
        models.push((
            dataset_line,
            ModelRef {
                dataset,
                class: class.to_string(),
                id,
            },
        ));
    }
    if models.len() % 2 == 1 {
        let (line, _) = models[models.len() - 1];
        return Err(parse_error(
            path,
            line,
            "odd number of models: the last source has no target",
        ));
    }
    let mut pairs = Vec::with_capacity(models.len() / 2);
    let mut it = models.into_iter().map(|(_, m)| m);
    while let (Some(source), Some(target)) = (it.next(), it.next()) {
        pairs.push(ModelPair { source, target });
    }
    Ok(pairs)
}

/// Parses a landmark file: one landmark per non-empty line, its 0-based
/// vertex id first.
///
/// This reads both formats: `.pid` (SCAPE, TOSCA: `vertex_id` followed by
/// three unused numbers) and `.vts` (SHREC: `vertex_id x y z`). The fields
/// after the id are not used and not checked.
///
/// # Errors
/// [`BenchmarkError::Parse`] if a line does not start with a non-negative integer.
///
/// # Example
/// ```
/// use shape_corr::benchmark::parse_landmark_ids;
/// let pid = "361 0 0 0\n459 0 0 0\n";
/// assert_eq!(parse_landmark_ids(pid, "1.pid".as_ref())?, [361, 459]);
/// let vts = "  1836     0.172326     0.114202      -0.9722\n";
/// assert_eq!(parse_landmark_ids(vts, "1.vts".as_ref())?, [1836]);
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
pub fn parse_landmark_ids(text: &str, path: &Path) -> Result<Vec<usize>, BenchmarkError> {
    content_lines(text)
        .map(|(line, l)| {
            let first = l.split_whitespace().next().unwrap_or_default();
            first.parse().map_err(|_| {
                parse_error(
                    path,
                    line,
                    format!("landmark vertex id {first:?} is not a non-negative integer"),
                )
            })
        })
        .collect()
}

/// Parses a `.sym.info` file: one line per landmark pair that swaps under
/// reflection (`i j`), a lone index for a landmark on the symmetry plane.
///
/// Indices are 0-based landmark indices (positions in the `.pid`/`.vts`
/// list). Landmarks the file does not mention stay in place.
///
/// # Arguments
/// * `text` - the file's content.
/// * `path` - the name used in error messages.
/// * `n_landmarks` - number of landmarks of the class.
///
/// # Errors
/// [`BenchmarkError::Parse`] for a line with more than two indices, an
/// index that is not an integer or not below `n_landmarks`, or an index
/// that appears twice.
///
/// # Example
/// ```
/// use shape_corr::benchmark::parse_symmetry;
/// let sym = parse_symmetry("0 1\n2 3 \n\n4\n", "x.sym.info".as_ref(), 5)?;
/// assert_eq!(sym.partners(), [1, 0, 3, 2, 4]);
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
pub fn parse_symmetry(
    text: &str,
    path: &Path,
    n_landmarks: usize,
) -> Result<LandmarkSymmetry, BenchmarkError> {
    let mut partners: Vec<Option<usize>> = vec![None; n_landmarks];
    for (line, l) in content_lines(text) {
        let mut indices = Vec::with_capacity(2);
        for token in l.split_whitespace() {
            let i: usize = token.parse().map_err(|_| {
                parse_error(
                    path,
                    line,
                    format!("landmark index {token:?} is not a non-negative integer"),
                )
            })?;
            if i >= n_landmarks {
                return Err(parse_error(
                    path,
                    line,
                    format!("landmark index {i} is out of range for {n_landmarks} landmarks"),
                ));
            }
            indices.push(i);
        }
        let (a, b) = match indices[..] {
            [a] => (a, a),
            [a, b] => (a, b),
            _ => {
                return Err(parse_error(
                    path,
                    line,
                    format!(
                        "expected one or two landmark indices, got {}",
                        indices.len()
                    ),
                ));
            }
        };
        if let Some(i) = [a, b].into_iter().find(|&i| partners[i].is_some()) {
            return Err(parse_error(
                path,
                line,
                format!("landmark {i} appears more than once"),
            ));
        }
        partners[a] = Some(b);
        partners[b] = Some(a);
    }
    let partners = partners
        .into_iter()
        .enumerate()
        .map(|(i, p)| p.unwrap_or(i))
        .collect();
    Ok(LandmarkSymmetry { partners })
}

/// Parses a stored result file (`BenchResult_*.txt`).
///
/// The format: a block starts with a line `Name:` (`Stats`, `Stats1`, ...,
/// `StatsWithFlip`, `StatsWithFlip1`, ...); its fields follow, one per line,
/// as `<tab>Key<tab>[v1, v2, ...]`. Only the `Stats` and `StatsWithFlip`
/// blocks are read, and in them `PerSampleErrors`, `Average`, `Flipped` and
/// `Time`; other fields (`Folder`, `Guessed`, `NumGen`, `ObjFn`, `Time*`)
/// are skipped. Any whitespace may separate key and value.
///
/// # Errors
/// [`BenchmarkError::Parse`] if a field line comes before any block, a
/// field line has no `[...]` value, a number or boolean does not parse, a
/// field of a read block appears twice, the `Stats` block is missing, or a
/// read block lacks `PerSampleErrors` or `Average` or has no per-sample
/// errors.
///
/// # Example
/// ```
/// use shape_corr::benchmark::parse_stored_result;
/// let text = "Stats:\n\tAverage\t[0.2]\n\tFolder\t[mesh000]\n\tPerSampleErrors\t[0.1, 0.3]\n\
///             StatsWithFlip:\n\tAverage\t[0.1]\n\tFlipped\t[true]\n\tPerSampleErrors\t[0.1]\n";
/// let r = parse_stored_result(text, "inline.txt".as_ref())?;
/// assert_eq!(r.stats.per_sample, [0.1, 0.3]);
/// assert_eq!(r.stats_with_flip.unwrap().flipped, Some(true));
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
pub fn parse_stored_result(text: &str, path: &Path) -> Result<StoredResult, BenchmarkError> {
    #[derive(Default)]
    struct Block {
        header_line: usize,
        per_sample: Option<Vec<f64>>,
        average: Option<f64>,
        flipped: Option<bool>,
        time: Option<f64>,
    }

    fn numbers(
        path: &Path,
        line: usize,
        key: &str,
        value: &str,
    ) -> Result<Vec<f64>, BenchmarkError> {
        if value.trim().is_empty() {
            return Ok(Vec::new());
        }
        value
            .split(',')
            .map(|t| {
                let t = t.trim();
                t.parse::<f64>()
                    .map_err(|_| parse_error(path, line, format!("{key}: {t:?} is not a number")))
            })
            .collect()
    }

    fn single(path: &Path, line: usize, key: &str, value: &str) -> Result<f64, BenchmarkError> {
        match numbers(path, line, key, value)?[..] {
            [x] => Ok(x),
            ref v => Err(parse_error(
                path,
                line,
                format!("{key}: expected one number, got {}", v.len()),
            )),
        }
    }

    fn finish(path: &Path, name: &str, block: Block) -> Result<ErrorStats, BenchmarkError> {
        let line = block.header_line;
        let per_sample = block.per_sample.ok_or_else(|| {
            parse_error(path, line, format!("block {name} has no PerSampleErrors"))
        })?;
        if per_sample.is_empty() {
            return Err(parse_error(
                path,
                line,
                format!("block {name} has no per-sample errors"),
            ));
        }
        let average = block
            .average
            .ok_or_else(|| parse_error(path, line, format!("block {name} has no Average")))?;
        Ok(ErrorStats {
            per_sample,
            average,
            flipped: block.flipped,
            time: block.time,
        })
    }

    let mut stats: Option<Block> = None;
    let mut with_flip: Option<Block> = None;
    // Which block the current lines belong to: 0 = Stats, 1 = StatsWithFlip,
    // 2 = a block that is not read; None before the first header.
    let mut current: Option<u8> = None;
    for (line, l) in content_lines(text) {
        if let Some(name) = l
            .strip_suffix(':')
            .filter(|n| !n.contains(char::is_whitespace))
        {
            let (slot, which) = match name {
                "Stats" => (&mut stats, 0),
                "StatsWithFlip" => (&mut with_flip, 1),
                _ => {
                    current = Some(2);
                    continue;
                }
            };
            if slot.is_some() {
                return Err(parse_error(
                    path,
                    line,
                    format!("block {name} appears twice"),
                ));
            }
            *slot = Some(Block {
                header_line: line,
                ..Block::default()
            });
            current = Some(which);
            continue;
        }
        let Some(which) = current else {
            return Err(parse_error(
                path,
                line,
                "expected a block header such as `Stats:` before the fields",
            ));
        };
        let (key, rest) = l
            .split_once(char::is_whitespace)
            .map_or((l, ""), |(k, r)| (k, r.trim()));
        let Some(value) = rest.strip_prefix('[').and_then(|r| r.strip_suffix(']')) else {
            return Err(parse_error(
                path,
                line,
                format!("field {key:?}: expected a value in brackets, as in `Key [1, 2]`"),
            ));
        };
        let block = match which {
            0 => stats.as_mut(),
            1 => with_flip.as_mut(),
            _ => None,
        };
        let Some(block) = block else {
            continue;
        };
        let duplicate = || {
            parse_error(
                path,
                line,
                format!("field {key} appears twice in its block"),
            )
        };
        match key {
            "PerSampleErrors" => {
                if block.per_sample.is_some() {
                    return Err(duplicate());
                }
                block.per_sample = Some(numbers(path, line, key, value)?);
            }
            "Average" => {
                if block.average.is_some() {
                    return Err(duplicate());
                }
                block.average = Some(single(path, line, key, value)?);
            }
            "Time" => {
                if block.time.is_some() {
                    return Err(duplicate());
                }
                block.time = Some(single(path, line, key, value)?);
            }
            "Flipped" => {
                if block.flipped.is_some() {
                    return Err(duplicate());
                }
                block.flipped = Some(match value.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    other => {
                        return Err(parse_error(
                            path,
                            line,
                            format!("Flipped: {other:?} is not true or false"),
                        ));
                    }
                });
            }
            _ => {}
        }
    }
    let stats = stats.ok_or_else(|| parse_error(path, 1, "no `Stats:` block"))?;
    Ok(StoredResult {
        stats: finish(path, "Stats", stats)?,
        stats_with_flip: with_flip
            .map(|b| finish(path, "StatsWithFlip", b))
            .transpose()?,
    })
}

/// The benchmark folder: where its files are and how to read them.
///
/// # Example
/// ```
/// use shape_corr::benchmark::{BenchmarkError, Scb};
/// // A folder without Data/ and Results/ is refused.
/// let err = Scb::new(std::env::temp_dir().join("no-such-benchmark-folder")).unwrap_err();
/// assert!(matches!(err, BenchmarkError::NotABenchmark { .. }));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scb {
    root: PathBuf,
}

impl Scb {
    /// Opens the benchmark rooted at `root` (the folder holding `Data/` and `Results/`).
    ///
    /// # Errors
    /// [`BenchmarkError::NotABenchmark`] if `root/Data` or `root/Results` is not a folder.
    pub fn new(root: impl Into<PathBuf>) -> Result<Self, BenchmarkError> {
        let root = root.into();
        if !root.join("Data").is_dir() || !root.join("Results").is_dir() {
            return Err(BenchmarkError::NotABenchmark { path: root });
        }
        Ok(Self { root })
    }

    /// The benchmark root.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Full path of a set's query file.
    pub fn query_path(&self, set: BenchmarkSet) -> PathBuf {
        self.root.join("Results").join(set.query_file_name())
    }

    /// Full path of a model's mesh.
    pub fn mesh_path(&self, model: &ModelRef) -> PathBuf {
        self.root.join(model.mesh_path())
    }

    /// Full path of a published method's result on a pair.
    pub fn result_path(&self, set: BenchmarkSet, method: Method, pair: &ModelPair) -> PathBuf {
        self.root
            .join("Results")
            .join(set.results_folder_name())
            .join(pair.result_file_name(method))
    }

    /// The pairs of a set, split into those whose meshes are present and
    /// those skipped (for example TOSCA `dog8`, or classes absent from this copy).
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] if the query file cannot be read,
    /// [`BenchmarkError::Parse`] if it is malformed.
    pub fn pairs(&self, set: BenchmarkSet) -> Result<PairList, BenchmarkError> {
        let path = self.query_path(set);
        let text = read_text(&path)?;
        let mut list = PairList::default();
        for pair in parse_query(&text, &path)? {
            let paths: Vec<PathBuf> = [&pair.source, &pair.target]
                .into_iter()
                .map(ModelRef::mesh_path)
                .filter(|p| !self.root.join(p).is_file())
                .collect();
            if paths.is_empty() {
                list.pairs.push(pair);
            } else {
                list.skipped.push(SkippedPair {
                    pair,
                    reason: SkipReason::MissingMesh { paths },
                });
            }
        }
        Ok(list)
    }

    /// Reads a model's mesh (vertex ids are the file's).
    ///
    /// # Errors
    /// [`BenchmarkError::Mesh`] if the file is missing or not a valid mesh.
    pub fn read_mesh(&self, model: &ModelRef) -> Result<TriMesh, BenchmarkError> {
        let path = self.mesh_path(model);
        shape_features::read_mesh(&path)
            .map(|file| file.mesh)
            .map_err(|source| BenchmarkError::Mesh { path, source })
    }

    /// A model's landmark vertex ids (see [`ModelRef::landmark_path`]).
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] or [`BenchmarkError::Parse`].
    pub fn landmarks(&self, model: &ModelRef) -> Result<Vec<usize>, BenchmarkError> {
        let path = self.root.join(model.landmark_path());
        parse_landmark_ids(&read_text(&path)?, &path)
    }

    /// The landmark symmetry of a model's class (see [`ModelRef::symmetry_path`]).
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] or [`BenchmarkError::Parse`].
    pub fn symmetry(
        &self,
        model: &ModelRef,
        n_landmarks: usize,
    ) -> Result<LandmarkSymmetry, BenchmarkError> {
        let path = self.root.join(model.symmetry_path());
        parse_symmetry(&read_text(&path)?, &path, n_landmarks)
    }

    /// The ground truth of a pair: [`GroundTruth::SharedNumbering`] for
    /// SCAPE-SCAPE and TOSCA pairs within a class, [`GroundTruth::Landmarks`]
    /// otherwise. The symmetry is the target class's.
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] or [`BenchmarkError::Parse`] from the landmark
    /// and symmetry files; [`BenchmarkError::LandmarkCountMismatch`] if the
    /// two models have different numbers of landmarks.
    pub fn ground_truth(&self, pair: &ModelPair) -> Result<GroundTruth, BenchmarkError> {
        if pair.shares_numbering() {
            let landmarks = self.landmarks(&pair.target)?;
            let symmetry = self.symmetry(&pair.target, landmarks.len())?;
            return Ok(GroundTruth::SharedNumbering {
                landmarks,
                symmetry,
            });
        }
        let source = self.landmarks(&pair.source)?;
        let target = self.landmarks(&pair.target)?;
        if source.len() != target.len() {
            return Err(BenchmarkError::LandmarkCountMismatch {
                source_count: source.len(),
                target_count: target.len(),
            });
        }
        let symmetry = self.symmetry(&pair.target, target.len())?;
        Ok(GroundTruth::Landmarks {
            source,
            target,
            symmetry,
        })
    }

    /// A published method's stored result on a pair, `None` if the benchmark
    /// has no such file.
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] if the file exists but cannot be read,
    /// [`BenchmarkError::Parse`] if it is malformed.
    pub fn stored_result(
        &self,
        set: BenchmarkSet,
        method: Method,
        pair: &ModelPair,
    ) -> Result<Option<StoredResult>, BenchmarkError> {
        let path = self.result_path(set, method, pair);
        if !path.is_file() {
            return Ok(None);
        }
        parse_stored_result(&read_text(&path)?, &path).map(Some)
    }

    /// The methods with at least one stored result in a set's folder, in
    /// [`Method::ALL`] order.
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] if the folder cannot be listed.
    pub fn stored_methods(&self, set: BenchmarkSet) -> Result<Vec<Method>, BenchmarkError> {
        let folder = self.root.join("Results").join(set.results_folder_name());
        let io = |source| BenchmarkError::Io {
            path: folder.clone(),
            source,
        };
        let mut found = [false; Method::ALL.len()];
        for entry in std::fs::read_dir(&folder).map_err(io)? {
            let name = entry.map_err(io)?.file_name();
            let name = name.to_string_lossy();
            for (k, m) in Method::ALL.into_iter().enumerate() {
                if name.starts_with(&format!("BenchResult_{}_", m.file_tag())) {
                    found[k] = true;
                }
            }
        }
        Ok(Method::ALL
            .into_iter()
            .zip(found)
            .filter_map(|(m, f)| f.then_some(m))
            .collect())
    }
}

fn read_text(path: &Path) -> Result<String, BenchmarkError> {
    std::fs::read_to_string(path).map_err(|source| BenchmarkError::Io {
        path: path.to_path_buf(),
        source,
    })
}
