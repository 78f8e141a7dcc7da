//! Speed of the hot paths: power iteration, Hungarian, potential building.
//!
//! Run with `cargo bench -p hypermatch-core --bench matching`.

use divan::Bencher;
use hypermatch_core::{
    DenseItemFeatures, DuplicatePolicy, FnTupleFeatures, HigherOrderPotentialBuilder,
    HigherOrderPotentialParams, MatchingProblem, Objective, Parallelism, PowerIterationParams,
    Real, SparseTensorBuilder, hungarian, power_iteration,
};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

fn main() {
    divan::main();
}

/// n1 = n2 = 40, 2,000 sampled triangles x 300 retrieved: 600,000
/// third-order entries over random candidates (the paper's sizes).
fn paper_sized_problem<T: Real>() -> MatchingProblem<T> {
    let n = 40;
    let mut rng = Pcg64::seed_from_u64(1);
    let mut b = SparseTensorBuilder::<T>::new(3, n, n).unwrap();
    let distinct = |rng: &mut Pcg64| loop {
        let t = [
            rng.random_range(0..n),
            rng.random_range(0..n),
            rng.random_range(0..n),
        ];
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            return t;
        }
    };
    for _ in 0..2000 {
        let t1 = distinct(&mut rng);
        for _ in 0..300 {
            let t2 = distinct(&mut rng);
            let v = T::from_f64(rng.random::<f64>()).unwrap();
            b.push(&[(t1[0], t2[0]), (t1[1], t2[1]), (t1[2], t2[2])], v)
                .unwrap();
        }
    }
    MatchingProblem::from_tensor(b.build(DuplicatePolicy::Keep))
}

fn hundred_iterations<T: Real>(bencher: Bencher, parallelism: Parallelism, sinkhorn: bool) {
    let problem = paper_sized_problem::<T>();
    let defaults = PowerIterationParams::<T>::default();
    let params = PowerIterationParams {
        max_iterations: 100,
        tolerance: T::zero(),
        parallelism,
        sinkhorn: if sinkhorn { defaults.sinkhorn } else { None },
    };
    bencher.bench_local(|| {
        let r = power_iteration(divan::black_box(&problem), &params);
        assert_eq!(r.iterations, 100);
        r
    });
}

/// (a) 100 power iterations, n = 40, 600,000 third-order entries, f64,
/// Sinkhorn (10 sweeps) after every step.
#[divan::bench(sample_count = 20)]
fn power_iteration_600k_f64(bencher: Bencher) {
    hundred_iterations::<f64>(bencher, Parallelism::Rayon, true);
}

/// As above in f32.
#[divan::bench(sample_count = 20)]
fn power_iteration_600k_f32(bencher: Bencher) {
    hundred_iterations::<f32>(bencher, Parallelism::Rayon, true);
}

/// As above, f64, one thread.
#[divan::bench(sample_count = 10)]
fn power_iteration_600k_f64_serial(bencher: Bencher) {
    hundred_iterations::<f64>(bencher, Parallelism::Serial, true);
}

/// As above, f64, l2 normalisation only.
#[divan::bench(sample_count = 20)]
fn power_iteration_600k_f64_no_sinkhorn(bencher: Bencher) {
    hundred_iterations::<f64>(bencher, Parallelism::Rayon, false);
}

fn random_matrix<T: Real>(n: usize, seed: u64) -> Vec<T> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n * n)
        .map(|_| T::from_f64(rng.random::<f64>()).unwrap())
        .collect()
}

/// (b) Hungarian on a random 1000 x 1000 matrix, f64.
#[divan::bench(sample_count = 10)]
fn hungarian_1000_f64(bencher: Bencher) {
    let cost = random_matrix::<f64>(1000, 2);
    bencher.bench_local(|| {
        hungarian(divan::black_box(&cost), 1000, 1000, Objective::Minimize).unwrap()
    });
}

/// Hungarian on a random 1000 x 1000 matrix, f32.
#[divan::bench(sample_count = 10)]
fn hungarian_1000_f32(bencher: Bencher) {
    let cost = random_matrix::<f32>(1000, 2);
    bencher.bench_local(|| {
        hungarian(divan::black_box(&cost), 1000, 1000, Objective::Minimize).unwrap()
    });
}

/// Building the paper-sized third-order potential from 3-D triangle features
/// of 40 random points per set (m = 2,000, k = 300, 59,280 ordered set-2
/// triangles in a kd-tree).
#[divan::bench(sample_count = 10)]
fn potential_build_n40_m2000_k300(bencher: Bencher) {
    let mut rng = Pcg64::seed_from_u64(3);
    let pts = |rng: &mut Pcg64| -> Vec<[f64; 2]> {
        (0..40).map(|_| [rng.random(), rng.random()]).collect()
    };
    let (p1, p2) = (pts(&mut rng), pts(&mut rng));
    let tri = |p: &[[f64; 2]], t: &[usize], o: &mut [f64]| {
        for l in 0..3 {
            let (a, b) = (p[t[l]], p[t[(l + 1) % 3]]);
            o[l] = (a[0] - b[0]).hypot(a[1] - b[1]);
        }
    };
    let f1 = FnTupleFeatures::new(3, 3, 40, |t: &[usize], o: &mut [f64]| tri(&p1, t, o));
    let f2 = FnTupleFeatures::new(3, 3, 40, |t: &[usize], o: &mut [f64]| tri(&p2, t, o));
    let params = HigherOrderPotentialParams::default();
    bencher.bench_local(|| {
        HigherOrderPotentialBuilder::new(&f1, &f2, params)
            .build::<f64>()
            .unwrap()
    });
}

/// As above plus a prior potential on the 600,000 retrieved pairs whose
/// feature concatenates three 640-D per-point descriptors (1920-D), as in
/// Remil et al.'s `H = alpha G + beta P` with ESF descriptors.
#[divan::bench(sample_count = 5)]
fn potential_build_n40_m2000_k300_with_1920d_prior(bencher: Bencher) {
    let mut rng = Pcg64::seed_from_u64(3);
    let pts = |rng: &mut Pcg64| -> Vec<[f64; 2]> {
        (0..40).map(|_| [rng.random(), rng.random()]).collect()
    };
    let (p1, p2) = (pts(&mut rng), pts(&mut rng));
    let desc =
        |rng: &mut Pcg64| -> Vec<f64> { (0..40 * 640).map(|_| rng.random::<f64>()).collect() };
    let (d1, d2) = (desc(&mut rng), desc(&mut rng));
    let tri = |p: &[[f64; 2]], t: &[usize], o: &mut [f64]| {
        for l in 0..3 {
            let (a, b) = (p[t[l]], p[t[(l + 1) % 3]]);
            o[l] = (a[0] - b[0]).hypot(a[1] - b[1]);
        }
    };
    let concat = |d: &[f64], t: &[usize], o: &mut [f64]| {
        for (chunk, &i) in o.chunks_exact_mut(640).zip(t) {
            chunk.copy_from_slice(&d[i * 640..(i + 1) * 640]);
        }
    };
    let f1 = FnTupleFeatures::new(3, 3, 40, |t: &[usize], o: &mut [f64]| tri(&p1, t, o));
    let f2 = FnTupleFeatures::new(3, 3, 40, |t: &[usize], o: &mut [f64]| tri(&p2, t, o));
    let g1 = FnTupleFeatures::new(3, 1920, 40, |t: &[usize], o: &mut [f64]| concat(&d1, t, o));
    let g2 = FnTupleFeatures::new(3, 1920, 40, |t: &[usize], o: &mut [f64]| concat(&d2, t, o));
    let params = HigherOrderPotentialParams::default();
    bencher.bench_local(|| {
        HigherOrderPotentialBuilder::new(&f1, &f2, params)
            .weight(0.5)
            .with_potential(0.5, &g1, &g2)
            .build::<f64>()
            .unwrap()
    });
}

/// The same prior given as per-point descriptors
/// (`with_item_potential`): item distances computed once.
#[divan::bench(sample_count = 10)]
fn potential_build_n40_m2000_k300_with_640d_item_prior(bencher: Bencher) {
    let mut rng = Pcg64::seed_from_u64(3);
    let pts = |rng: &mut Pcg64| -> Vec<[f64; 2]> {
        (0..40).map(|_| [rng.random(), rng.random()]).collect()
    };
    let (p1, p2) = (pts(&mut rng), pts(&mut rng));
    let desc =
        |rng: &mut Pcg64| -> Vec<f64> { (0..40 * 640).map(|_| rng.random::<f64>()).collect() };
    let (d1, d2) = (
        DenseItemFeatures::new(desc(&mut rng), 640),
        DenseItemFeatures::new(desc(&mut rng), 640),
    );
    let tri = |p: &[[f64; 2]], t: &[usize], o: &mut [f64]| {
        for l in 0..3 {
            let (a, b) = (p[t[l]], p[t[(l + 1) % 3]]);
            o[l] = (a[0] - b[0]).hypot(a[1] - b[1]);
        }
    };
    let f1 = FnTupleFeatures::new(3, 3, 40, |t: &[usize], o: &mut [f64]| tri(&p1, t, o));
    let f2 = FnTupleFeatures::new(3, 3, 40, |t: &[usize], o: &mut [f64]| tri(&p2, t, o));
    let params = HigherOrderPotentialParams::default();
    bencher.bench_local(|| {
        HigherOrderPotentialBuilder::new(&f1, &f2, params)
            .weight(0.5)
            .with_item_potential(0.5, &d1, &d2)
            .build::<f64>()
            .unwrap()
    });
}
