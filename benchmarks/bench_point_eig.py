"""One operating point with eigen-analysis vs the steady solve alone (same run, same process).

At W = 2500 N, n = 400 r/min on the default bearing, one thread: median over ``--repeat`` warm
calls of ``solve_point`` (steps 1–4) and of ``solve_point`` + ``point_modes`` (steps 1–5), and the
eigen-analysis alone. Run from the repository root::

    python benchmarks/bench_point_eig.py [--repeat 15]

The last line is one JSON object (``point_s``, ``point_eig_s``, ``eig_s``, ``ratio``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


from _options import positive_int  # noqa: E402 - beside this script (run as a file)


def _median(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=positive_int, default=15)
    args = ap.parse_args()

    from solver import Bearing, OperatingPoint, solve_point
    from solver.stability import point_modes

    b, op = Bearing(), OperatingPoint.from_rpm(2500.0, 400.0)
    p = solve_point(b, op)  # JIT warm-up
    point = _median(lambda: solve_point(b, op), args.repeat)
    both = _median(lambda: point_modes(solve_point(b, op), b.dynamics, 0.2), args.repeat)
    eig = _median(lambda: point_modes(p, b.dynamics, 0.2), 200)
    print(f"steady point (steps 1-4): median {point:.3f} s over {args.repeat}")
    print(f"point + eigen-analysis (steps 1-5): median {both:.3f} s ({both / point:.3f} x the steady solve)")
    print(f"eigen-analysis alone: median {eig * 1e6:.0f} us over 200")
    print(json.dumps({"point_s": round(point, 4), "point_eig_s": round(both, 4), "eig_s": eig,
                      "ratio": round(both / point, 4)}))


if __name__ == "__main__":
    main()
