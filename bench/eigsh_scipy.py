#!/usr/bin/env python3
"""Time scipy.sparse.linalg.eigsh (ARPACK, shift-invert with SuperLU) on the
matrices of the Rust spectrum benchmark, for docs/benchmarks.md.

Usage:
    cargo run -p shape-features --example export_spectrum_matrices -- DIR
    python3 bench/eigsh_scipy.py DIR [--repeats 5]

For each mesh in DIR (files <mesh>_L.mtx, <mesh>_M.mtx and, if present, the
Rust solver's <mesh>_eigenvalues.txt) this solves L phi = lambda M phi for the
k = 100 smallest eigenvalues with eigsh(L, k, M, sigma, which='LM'), using the
same shift as the Rust solver (sigma = -1 / area, area = sum of the masses),
prints the median wall time over the repeats and the largest relative
eigenvalue difference to the Rust result.
"""

import argparse
import pathlib
import statistics
import time

import numpy as np
import scipy
import scipy.io
import scipy.sparse as sp
import scipy.sparse.linalg as sla

MESHES = ["torus_125x100", "icosphere_5"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", type=pathlib.Path)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--k", type=int, default=100)
    args = parser.parse_args()
    print(f"scipy {scipy.__version__}, numpy {np.__version__}")
    for name in MESHES:
        stiffness = sp.csc_matrix(scipy.io.mmread(args.dir / f"{name}_L.mtx"))
        mass = np.asarray(scipy.io.mmread(args.dir / f"{name}_M.mtx")).ravel()
        sigma = -1.0 / mass.sum()
        m = sp.diags(mass, format="csc")
        times = []
        values = None
        for _ in range(args.repeats):
            start = time.perf_counter()
            values, _vectors = sla.eigsh(stiffness, k=args.k, M=m, sigma=sigma, which="LM")
            times.append(time.perf_counter() - start)
        values = np.sort(values)
        line = (
            f"{name}: n = {stiffness.shape[0]}, k = {args.k}, "
            f"median {statistics.median(times):.3f} s over {args.repeats} runs "
            f"(min {min(times):.3f} s, max {max(times):.3f} s)"
        )
        ours = args.dir / f"{name}_eigenvalues.txt"
        if ours.exists():
            rust = np.loadtxt(ours)[: args.k]
            scale = np.maximum(np.abs(values), 1e-3 * values[-1])
            line += f"; max relative difference to the Rust eigenvalues {np.max(np.abs(rust - values) / scale):.1e}"
        print(line)


if __name__ == "__main__":
    main()
