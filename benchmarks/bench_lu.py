"""Sparse direct solvers side by side on the film's Reynolds Jacobian.

The film Newton factorises one sparse matrix per step (five-point stencil, ruptured rows held);
on the Winkler bush that is most of a point's time. This times, on the matrices of a real solve
(Table 3 point, W = 2500 N, n = 400 r/min, default grid, mirrored: 160 × 20 unknowns), in one
run and interleaved so that the machine's load falls on every candidate alike:

* SciPy's SuperLU (``splu``) with the ordering the solver uses (``MMD_AT_PLUS_A``) and COLAMD;
* SuiteSparse KLU (``PyKLU``), if installed;
* Intel MKL PARDISO (``pypardiso``), if installed.

KLU and PARDISO are not dependencies of the project: install them by hand to measure
(``pip install pyklu pypardiso``); a candidate that is not importable is reported as such.
Figures: medians over ``--repeat`` factorisations, and solves of one and four right-hand sides
(the coefficient step solves four), with each candidate's ratio to ``splu``/MMD in the same run,
and the relative difference of its solution from SuperLU's. Threads pinned to 1.

Run from the repository root::

    python benchmarks/bench_lu.py [--repeat N]

The last line is JSON: ``{"candidates": {name: {"factor_s": …, "solve1_s": …, "solve4_s": …,
"factor_ratio": …, "max_rel_diff": …} | {"unavailable": reason}}, "n": …, "nnz": …}``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import numpy as np  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _options import positive_int  # noqa: E402 - beside this script (run as a file)

from solver import Bearing, FilmProblem, OperatingPoint, solve_point  # noqa: E402


def _matrix():
    bearing = Bearing()
    problem = FilmProblem(bearing)
    op = OperatingPoint.from_rpm(2500.0, 400.0)
    r = solve_point(bearing, op, problem=problem)
    st = problem.solve(r.equilibrium.position, op.speed)
    return st.jac.tocsc()


def _candidates(A) -> dict[str, Callable | str]:
    """name → factorise(A) returning an object with ``solve(b)``, or the reason it is missing."""
    out: dict[str, Callable | str] = {
        "splu_mmd": lambda: spla.splu(A, permc_spec="MMD_AT_PLUS_A"),
        "splu_colamd": lambda: spla.splu(A, permc_spec="COLAMD"),
    }
    try:
        import PyKLU

        out["klu"] = lambda: PyKLU.Klu(A)
    except ImportError as exc:
        out["klu"] = f"not installed ({exc})"
    try:
        from pypardiso import PyPardisoSolver

        Ar = A.tocsr()

        class _Pardiso:
            def __init__(self):
                self.s = PyPardisoSolver(mtype=11)  # real non-symmetric
                self.s.factorize(Ar)

            def solve(self, b):
                return self.s.solve(Ar, b)

        out["pardiso"] = _Pardiso
    except ImportError as exc:
        out["pardiso"] = f"not installed ({exc})"
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=positive_int, default=31)
    args = ap.parse_args(argv)
    A = _matrix()
    rng = np.random.default_rng(0)
    b4 = rng.standard_normal((A.shape[0], 4))
    cands = _candidates(A)
    ready = {k: v for k, v in cands.items() if callable(v)}
    ref = ready["splu_mmd"]().solve(b4)
    times: dict[str, dict[str, list[float]]] = {
        k: {"factor": [], "solve1": [], "solve4": []} for k in ready}
    for _ in range(args.repeat):
        for name, fac in ready.items():  # interleaved: the load of the moment hits every candidate
            t0 = time.perf_counter()
            lu = fac()
            t1 = time.perf_counter()
            lu.solve(b4[:, 0].copy())
            t2 = time.perf_counter()
            lu.solve(b4.copy())
            t3 = time.perf_counter()
            times[name]["factor"].append(t1 - t0)
            times[name]["solve1"].append(t2 - t1)
            times[name]["solve4"].append(t3 - t2)
    base = statistics.median(times["splu_mmd"]["factor"])
    result: dict[str, dict] = {}
    print(f"matrix {A.shape[0]} × {A.shape[1]}, {A.nnz} non-zeros; medians of {args.repeat}, one thread")
    print(f"{'solver':<14}{'factor [ms]':>13}{'× splu':>8}{'solve 1 [ms]':>14}"
          f"{'solve 4 [ms]':>14}{'max rel diff':>14}")
    for name, v in cands.items():
        if not callable(v):
            result[name] = {"unavailable": v}
            print(f"{name:<14}{v}")
            continue
        x = ready[name]().solve(b4.copy())
        diff = float(np.abs(np.asarray(x) - ref).max() / np.abs(ref).max())
        med = {k: statistics.median(t) for k, t in times[name].items()}
        result[name] = {"factor_s": med["factor"], "solve1_s": med["solve1"], "solve4_s": med["solve4"],
                        "factor_ratio": med["factor"] / base, "max_rel_diff": diff}
        print(f"{name:<14}{1e3 * med['factor']:>13.2f}{med['factor'] / base:>8.2f}"
              f"{1e3 * med['solve1']:>14.3f}{1e3 * med['solve4']:>14.3f}{diff:>14.1e}")
    print(json.dumps({"candidates": result, "n": A.shape[0], "nnz": int(A.nnz), "repeat": args.repeat}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
