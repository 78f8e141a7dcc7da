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

By default eigsh factorises L - sigma M itself (SuperLU with its default
COLAMD column ordering, as a user calling eigsh would get). With
--ordering MMD_AT_PLUS_A the script factorises L - sigma M once per solve with
splu(permc_spec="MMD_AT_PLUS_A"), a symmetric fill-reducing ordering, and
passes the solve to eigsh as OPinv, which isolates ARPACK from SuperLU's
ordering choice (the factorisation is still inside the timed region).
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
    parser.add_argument("--ordering", choices=["default", "MMD_AT_PLUS_A"], default="default")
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
            if args.ordering == "default":
                values, _vectors = sla.eigsh(stiffness, k=args.k, M=m, sigma=sigma, which="LM")
            else:
                lu = sla.splu(sp.csc_matrix(stiffness - sigma * m), permc_spec=args.ordering)
                op_inv = sla.LinearOperator(stiffness.shape, matvec=lu.solve, dtype=float)
                values, _vectors = sla.eigsh(
                    stiffness, k=args.k, M=m, sigma=sigma, which="LM", OPinv=op_inv
                )
            times.append(time.perf_counter() - start)
        values = np.sort(values)
        line = (
            f"{name} ({args.ordering} ordering): n = {stiffness.shape[0]}, k = {args.k}, "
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
