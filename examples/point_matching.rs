//! Matches two 2-D point sets with a third-order potential written here, on
//! the user's side of hypermatch-core's traits.
//!
//! Set 2 is set 1 rotated, scaled, shifted, jittered, with a few outliers
//! added and the order shuffled. The geometric potential describes an
//! ordered triangle `(i, j, k)` by its side lengths `(d_ij, d_jk, d_ki)`
//! divided by the perimeter (invariant under similarity); a second "prior"
//! potential concatenates a per-point descriptor of the three corners, as a
//! pipeline would concatenate three local shape descriptors. The two are
//! combined as `H = alpha G + beta P`, maximised by tensor power iteration and
//! discretised with the Hungarian algorithm.
//!
//! Run with `cargo run --example point_matching`.

use hypermatch_core::{
    HigherOrderPotentialBuilder, HigherOrderPotentialParams, ItemFeatures, MatchingProblem,
    Objective, PowerIterationParams, TupleFeatures, hungarian, power_iteration,
};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Geometric potential: normalised side lengths of an ordered triangle.
struct TriangleShape {
    points: Vec<[f64; 2]>,
}

impl TupleFeatures for TriangleShape {
    fn order(&self) -> usize {
        3
    }
    fn dimension(&self) -> usize {
        3
    }
    fn n_items(&self) -> usize {
        self.points.len()
    }
    fn features(&self, t: &[usize], out: &mut [f64]) {
        for l in 0..3 {
            let (a, b) = (self.points[t[l]], self.points[t[(l + 1) % 3]]);
            out[l] = (a[0] - b[0]).hypot(a[1] - b[1]);
        }
        let perimeter: f64 = out.iter().sum();
        for v in out.iter_mut() {
            *v /= perimeter.max(f64::MIN_POSITIVE);
        }
    }
}

/// Prior potential: for each corner its distances to its 4 nearest
/// neighbours over the mean of those; a triangle's prior feature is the
/// concatenation over its three corners (12-D).
struct CornerDescriptors {
    descriptors: Vec<[f64; 4]>,
}

impl CornerDescriptors {
    fn new(points: &[[f64; 2]]) -> Self {
        let descriptors = points
            .iter()
            .map(|p| {
                let mut d: Vec<f64> = points
                    .iter()
                    .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
                    .filter(|&d| d > 0.0)
                    .collect();
                d.sort_by(f64::total_cmp);
                let mean = d[..4].iter().sum::<f64>() / 4.0;
                [d[0] / mean, d[1] / mean, d[2] / mean, d[3] / mean]
            })
            .collect();
        Self { descriptors }
    }
}

/// Per-item features: the tuple feature is their concatenation in tuple
/// order, which the builder exploits (item distances computed once).
impl ItemFeatures for CornerDescriptors {
    fn dimension(&self) -> usize {
        4
    }
    fn n_items(&self) -> usize {
        self.descriptors.len()
    }
    fn features(&self, item: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.descriptors[item]);
    }
}

fn main() -> Result<(), hypermatch_core::HypermatchError> {
    let (n, n_outliers, sigma) = (40, 5, 0.004);
    let mut rng = Pcg64::seed_from_u64(2024);
    let p1: Vec<[f64; 2]> = (0..n).map(|_| [rng.random(), rng.random()]).collect();
    let (s, th) = (2.5f64, 2.0f64);
    let similarity = |x: f64, y: f64| {
        [
            s * (th.cos() * x - th.sin() * y) - 1.0,
            s * (th.sin() * x + th.cos() * y) + 4.0,
        ]
    };
    let mut moved: Vec<[f64; 2]> = p1
        .iter()
        .map(|p| {
            let jitter = |rng: &mut Pcg64| sigma * (rng.random::<f64>() - 0.5) * 12f64.sqrt();
            similarity(p[0] + jitter(&mut rng), p[1] + jitter(&mut rng))
        })
        .collect();
    moved.extend((0..n_outliers).map(|_| similarity(rng.random(), rng.random())));
    // shuffle: position k of set 2 holds original point order[k]
    let mut order: Vec<usize> = (0..moved.len()).collect();
    for a in (1..order.len()).rev() {
        order.swap(a, rng.random_range(0..=a));
    }
    let p2: Vec<[f64; 2]> = order.iter().map(|&o| moved[o]).collect();

    // the user's potentials, boxed as a configuration-driven pipeline would hold them
    let g1: Box<dyn TupleFeatures> = Box::new(TriangleShape { points: p1.clone() });
    let g2: Box<dyn TupleFeatures> = Box::new(TriangleShape { points: p2.clone() });
    let prior1: Box<dyn ItemFeatures> = Box::new(CornerDescriptors::new(&p1));
    let prior2: Box<dyn ItemFeatures> = Box::new(CornerDescriptors::new(&p2));
    let (alpha, beta) = (0.7, 0.3);
    let params = HigherOrderPotentialParams {
        n_sampled_tuples: 50 * n,
        k_nearest: 100,
        seed: 7,
        ..HigherOrderPotentialParams::default()
    };
    let potential = HigherOrderPotentialBuilder::new(&g1, &g2, params)
        .weight(alpha)
        .with_item_potential(beta, &prior1, &prior2)
        .build::<f64>()?;
    println!(
        "{} set-1 triangles x {} retrieved: {} entries, gammas {:.3?}",
        potential.n_set1_tuples,
        params.k_nearest,
        potential.tensor.nnz(),
        potential.gammas
    );

    let problem = MatchingProblem::from_tensor(potential.tensor);
    let relaxed = power_iteration(&problem, &PowerIterationParams::default());
    println!(
        "power iteration: {} iterations, converged {}, score {:.4e}",
        relaxed.iterations,
        relaxed.converged,
        relaxed.scores.last().copied().unwrap_or(0.0)
    );
    let assignment = hungarian(&relaxed.assignment, n, p2.len(), Objective::Maximize)?;

    let correct = assignment
        .row_to_col
        .iter()
        .enumerate()
        .filter(|&(i, c)| c.is_some_and(|c| order[c] == i))
        .count();
    println!("{correct} of {n} points matched correctly");
    assert!(relaxed.scores.len() >= 2);
    assert!(correct * 100 >= 95 * n, "only {correct} of {n} correct");
    Ok(())
}
