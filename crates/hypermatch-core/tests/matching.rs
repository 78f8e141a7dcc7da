//! Behaviour of hypermatch-core: assignment against oracles, Sinkhorn sums,
//! recovery of hidden permutations by higher-order power iteration.

use hypermatch_core::{
    FnTupleFeatures, HigherOrderPotentialBuilder, HigherOrderPotentialParams, MatchingProblem,
    Objective, Parallelism, PowerIterationParams, SinkhornParams, SinkhornSlack, hungarian,
    power_iteration, sinkhorn,
};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

// ---------------------------------------------------------------- Hungarian

/// Best total over all injections of the smaller side into the larger.
fn brute_force(cost: &[f64], rows: usize, cols: usize, objective: Objective) -> f64 {
    fn rec(
        cost: &[f64],
        rows: usize,
        cols: usize,
        r: usize,
        used: &mut Vec<bool>,
        acc: f64,
        best: &mut f64,
        max: bool,
    ) {
        if r == rows {
            if (max && acc > *best) || (!max && acc < *best) {
                *best = acc;
            }
            return;
        }
        for c in 0..cols {
            if !used[c] {
                used[c] = true;
                rec(
                    cost,
                    rows,
                    cols,
                    r + 1,
                    used,
                    acc + cost[r * cols + c],
                    best,
                    max,
                );
                used[c] = false;
            }
        }
    }
    let (c, r, k) = if rows <= cols {
        (cost.to_vec(), rows, cols)
    } else {
        let mut t = vec![0.0; rows * cols];
        for i in 0..rows {
            for j in 0..cols {
                t[j * rows + i] = cost[i * cols + j];
            }
        }
        (t, cols, rows)
    };
    let max = objective == Objective::Maximize;
    let mut best = if max {
        f64::NEG_INFINITY
    } else {
        f64::INFINITY
    };
    rec(&c, r, k, 0, &mut vec![false; k], 0.0, &mut best, max);
    best
}

fn check_assignment(
    cost: &[f64],
    rows: usize,
    cols: usize,
    row_to_col: &[Option<usize>],
    total: f64,
) {
    assert_eq!(row_to_col.len(), rows);
    let assigned: Vec<usize> = row_to_col.iter().flatten().copied().collect();
    assert_eq!(assigned.len(), rows.min(cols));
    let mut seen = vec![false; cols];
    for &c in &assigned {
        assert!(!seen[c], "column {c} used twice");
        seen[c] = true;
    }
    let sum: f64 = row_to_col
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.map(|c| cost[i * cols + c]))
        .sum();
    assert!((sum - total).abs() <= 1e-12 * sum.abs().max(1.0));
}

fn matrix_strategy() -> impl Strategy<Value = (usize, usize, Vec<f64>)> {
    (1usize..=8, 1usize..=8).prop_flat_map(|(r, c)| {
        (
            Just(r),
            Just(c),
            // integers make ties frequent, reals make them rare: test both
            prop_oneof![
                prop::collection::vec((0i32..10).prop_map(f64::from), r * c),
                prop::collection::vec(-100.0f64..100.0, r * c),
            ],
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn hungarian_equals_brute_force((rows, cols, cost) in matrix_strategy(), max in any::<bool>()) {
        let objective = if max { Objective::Maximize } else { Objective::Minimize };
        let a = hungarian(&cost, rows, cols, objective).unwrap();
        check_assignment(&cost, rows, cols, &a.row_to_col, a.total);
        let best = brute_force(&cost, rows, cols, objective);
        // sums of at most 8 terms of magnitude <= 100
        prop_assert!((a.total - best).abs() <= 1e-10, "{} vs {}", a.total, best);
    }

    #[test]
    fn hungarian_f32_equals_brute_force((rows, cols, cost) in matrix_strategy()) {
        let c32: Vec<f32> = cost.iter().map(|&x| x as f32).collect();
        let c64: Vec<f64> = c32.iter().map(|&x| f64::from(x)).collect();
        let a = hungarian(&c32, rows, cols, Objective::Minimize).unwrap();
        let best = brute_force(&c64, rows, cols, Objective::Minimize);
        let exact: f64 = a.row_to_col.iter().enumerate()
            .filter_map(|(i, c)| c.map(|c| c64[i * cols + c])).sum();
        // f32 dual updates: optimal up to a few ulps of the cost scale (100) per row
        prop_assert!((exact - best).abs() <= 8.0 * 100.0 * f64::from(f32::EPSILON) * 8.0);
    }

    #[test]
    fn sinkhorn_reaches_target_sums(
        (rows, cols, m) in (1usize..12, 1usize..12).prop_flat_map(|(r, c)| {
            (Just(r), Just(c), prop::collection::vec(0.01f64..10.0, r * c))
        }),
        slack in any::<bool>(),
    ) {
        let params = SinkhornParams {
            max_iterations: 10_000,
            tolerance: 1e-11,
            slack: if slack { SinkhornSlack::Dustbin { weight: 0.1 } } else { SinkhornSlack::None },
        };
        let r = sinkhorn(&m, rows, cols, &params).unwrap();
        prop_assert!(r.converged);
        let col_target = if slack { 1.0 } else { rows as f64 / cols as f64 };
        for i in 0..rows {
            let s: f64 = r.matrix[i * cols..(i + 1) * cols].iter().sum::<f64>()
                + r.unmatched_rows.get(i).copied().unwrap_or(0.0);
            prop_assert!((s - 1.0).abs() < 1e-9, "row {} sums to {}", i, s);
        }
        for j in 0..cols {
            let s: f64 = (0..rows).map(|i| r.matrix[i * cols + j]).sum::<f64>()
                + r.unmatched_cols.get(j).copied().unwrap_or(0.0);
            prop_assert!((s - col_target).abs() < 1e-9, "column {} sums to {}", j, s);
        }
    }
}

#[test]
fn hungarian_agrees_with_lsap_on_larger_matrices() {
    let mut rng = Pcg64::seed_from_u64(42);
    for &(rows, cols) in &[(50, 50), (60, 90), (90, 60), (200, 200), (150, 300)] {
        for max in [false, true] {
            let cost: Vec<f64> = (0..rows * cols)
                .map(|_| rng.random::<f64>() * 1000.0)
                .collect();
            let objective = if max {
                Objective::Maximize
            } else {
                Objective::Minimize
            };
            let ours = hungarian(&cost, rows, cols, objective).unwrap();
            check_assignment(&cost, rows, cols, &ours.row_to_col, ours.total);
            let oracle = lsap::get_assigned_cost(rows, cols, &cost, max).unwrap();
            // totals of up to 300 terms of size 1000: agree to rounding
            assert!(
                (ours.total - oracle).abs() <= 1e-9 * oracle.abs(),
                "{rows}x{cols} max={max}: {} vs {oracle}",
                ours.total
            );
        }
    }
}

// ------------------------------------------------------- point set matching

/// Set 1: `n` points in the unit square. Set 2: set 1 under a similarity
/// transform plus Gaussian noise of standard deviation `sigma` (relative to
/// the unit square), plus `n_outliers` uniform points, randomly permuted.
/// Returns both sets and `truth[i]` = index in set 2 of point `i` of set 1.
fn point_sets(
    n: usize,
    n_outliers: usize,
    sigma: f64,
    seed: u64,
) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<usize>) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let p1: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.random::<f64>(), rng.random::<f64>()])
        .collect();
    let (s, th, tx, ty) = (1.7, 0.9, 3.0, -2.0);
    let (c, sn) = (f64::cos(th), f64::sin(th));
    let mut gauss = || {
        // Box-Muller
        let u: f64 = rng.random::<f64>().max(1e-300);
        let v: f64 = rng.random::<f64>();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    };
    let mut moved: Vec<[f64; 2]> = p1
        .iter()
        .map(|p| {
            let (x, y) = (p[0] + sigma * gauss(), p[1] + sigma * gauss());
            [s * (c * x - sn * y) + tx, s * (sn * x + c * y) + ty]
        })
        .collect();
    for _ in 0..n_outliers {
        let (x, y) = (rng.random::<f64>(), rng.random::<f64>());
        moved.push([s * (c * x - sn * y) + tx, s * (sn * x + c * y) + ty]);
    }
    let n2 = moved.len();
    let mut perm: Vec<usize> = (0..n2).collect();
    for a in (1..n2).rev() {
        let b = rng.random_range(0..=a);
        perm.swap(a, b);
    }
    // perm[k] = original index of the point stored at position k
    let p2: Vec<[f64; 2]> = perm.iter().map(|&o| moved[o]).collect();
    let mut truth = vec![0; n];
    for (k, &o) in perm.iter().enumerate() {
        if o < n {
            truth[o] = k;
        }
    }
    (p1, p2, truth)
}

/// Interior angles at the three vertices of the ordered triangle (i, j, k):
/// invariant under similarity transforms (Duchenne et al. 2011).
fn angles(p: &[[f64; 2]], t: &[usize], out: &mut [f64]) {
    for l in 0..3 {
        let a = p[t[l]];
        let b = p[t[(l + 1) % 3]];
        let c = p[t[(l + 2) % 3]];
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
        let cross = u[0] * v[1] - u[1] * v[0];
        let dot = u[0] * v[0] + u[1] * v[1];
        out[l] = cross.abs().atan2(dot);
    }
}

fn mean_distance(p: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    let mut c = 0.0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            s += (p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]);
            c += 1.0;
        }
    }
    s / c
}

/// Fraction of the points of set 1 matched to their true partner.
fn accuracy(problem: &MatchingProblem<f64>, truth: &[usize], parallelism: Parallelism) -> f64 {
    let params = PowerIterationParams {
        parallelism,
        ..PowerIterationParams::default()
    };
    let r = power_iteration(problem, &params);
    let a = hungarian(&r.assignment, r.n1, r.n2, Objective::Maximize).unwrap();
    let correct = a
        .row_to_col
        .iter()
        .zip(truth)
        .filter(|(c, t)| **c == Some(**t))
        .count();
    correct as f64 / truth.len() as f64
}

fn third_order_problem(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> MatchingProblem<f64> {
    let f1 = FnTupleFeatures::new(3, 3, p1.len(), |t: &[usize], o: &mut [f64]| {
        angles(p1, t, o);
    });
    let f2 = FnTupleFeatures::new(3, 3, p2.len(), |t: &[usize], o: &mut [f64]| {
        angles(p2, t, o);
    });
    let params = HigherOrderPotentialParams {
        n_sampled_tuples: 50 * p1.len(),
        k_nearest: 100,
        seed: 5,
        ..HigherOrderPotentialParams::default()
    };
    let pot = HigherOrderPotentialBuilder::new(&f1, &f2, params)
        .build::<f64>()
        .unwrap();
    assert!(pot.set2_enumerated);
    MatchingProblem::from_tensor(pot.tensor)
}

fn pairwise_problem(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> MatchingProblem<f64> {
    let (m1, m2) = (mean_distance(p1), mean_distance(p2));
    let dist = |p: &[[f64; 2]], m: f64, t: &[usize], o: &mut [f64]| {
        o[0] = (p[t[0]][0] - p[t[1]][0]).hypot(p[t[0]][1] - p[t[1]][1]) / m;
    };
    let f1 = FnTupleFeatures::new(2, 1, p1.len(), |t: &[usize], o: &mut [f64]| {
        dist(p1, m1, t, o);
    });
    let f2 = FnTupleFeatures::new(2, 1, p2.len(), |t: &[usize], o: &mut [f64]| {
        dist(p2, m2, t, o);
    });
    let params = HigherOrderPotentialParams {
        n_sampled_tuples: 50 * p1.len(),
        k_nearest: 100,
        seed: 5,
        ..HigherOrderPotentialParams::default()
    };
    let pot = HigherOrderPotentialBuilder::new(&f1, &f2, params)
        .build::<f64>()
        .unwrap();
    MatchingProblem::from_tensor(pot.tensor)
}

#[test]
fn third_order_recovers_hidden_permutation_at_moderate_noise() {
    // noise 1% of the point spread, 6 outliers among 36 points of set 2
    for seed in 0..3 {
        let (p1, p2, truth) = point_sets(30, 6, 0.01, seed);
        let acc = accuracy(&third_order_problem(&p1, &p2), &truth, Parallelism::Rayon);
        assert!(acc >= 0.95, "seed {seed}: accuracy {acc}");
    }
}

#[test]
fn third_order_beats_pairwise_at_high_noise() {
    // noise 3%: triangle angles keep more information than distance ratios
    let (mut third, mut pair) = (0.0, 0.0);
    for seed in 0..3 {
        let (p1, p2, truth) = point_sets(30, 6, 0.03, seed);
        let a3 = accuracy(&third_order_problem(&p1, &p2), &truth, Parallelism::Rayon);
        let a2 = accuracy(&pairwise_problem(&p1, &p2), &truth, Parallelism::Rayon);
        assert!(a3 >= a2, "seed {seed}: third order {a3}, pairwise {a2}");
        third += a3;
        pair += a2;
    }
    // measured with these seeds: 0.84 vs 0.68 mean accuracy
    assert!(
        third / 3.0 >= pair / 3.0 + 0.1,
        "third order {third}, pairwise {pair}"
    );
}

#[test]
fn parallel_and_serial_power_iteration_agree() {
    let (p1, p2, _) = point_sets(30, 6, 0.02, 9);
    let problem = third_order_problem(&p1, &p2);
    assert!(
        problem.terms()[0].1.nnz() > 100_000,
        "needs several parallel chunks"
    );
    let run = |parallelism| {
        power_iteration(
            &problem,
            &PowerIterationParams {
                parallelism,
                tolerance: 0.0,
                max_iterations: 30,
                ..PowerIterationParams::default()
            },
        )
    };
    let (s, p) = (run(Parallelism::Serial), run(Parallelism::Rayon));
    assert_eq!(s.iterations, p.iterations);
    for (a, b) in s.assignment.iter().zip(&p.assignment) {
        // 30 iterations of sums reordered: rounding only
        assert!((a - b).abs() <= 1e-10 * a.abs().max(1e-3), "{a} vs {b}");
    }
    for (a, b) in s.scores.iter().zip(&p.scores) {
        assert!((a - b).abs() <= 1e-10 * a.abs());
    }
}

#[test]
fn mixed_order_problem_with_unary_term() {
    // a unary term favouring the truth on a few points helps at high noise
    let (p1, p2, truth) = point_sets(30, 6, 0.05, 1);
    let third = third_order_problem(&p1, &p2);
    let base = accuracy(&third, &truth, Parallelism::Rayon);
    let n2 = p2.len();
    let mut b = hypermatch_core::SparseTensorBuilder::new(1, 30, n2).unwrap();
    for (i, &t) in truth.iter().enumerate() {
        b.push(&[(i, t)], 1.0).unwrap();
    }
    let (w, tensor) = third.terms()[0].clone();
    let mixed = MatchingProblem::new(30, n2)
        .unwrap()
        .with_term(w, tensor)
        .unwrap()
        .with_term(1e-3, b.build(hypermatch_core::DuplicatePolicy::Max))
        .unwrap();
    let helped = accuracy(&mixed, &truth, Parallelism::Rayon);
    assert!(helped > base, "{helped} vs {base}");
}
