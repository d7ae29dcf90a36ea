"""Wall time of the Fig. 9 stability map: 4 speeds × 16 loads × 17 μ_c on 2 worker processes.

The map runs through :func:`wlbfmu.sweep.run_map` (lines along load, warm starts, μ_c reusing
each film solve) on a 2-process pool. The baseline, in the same run, is point-by-point: every
(speed, load) point solved cold and separately, as ``wlbfmu point`` would, timed one by one on
one core; point-by-point over the whole map would repeat each of those solves for every μ_c, so
its time is Σ t_point × 17 (the 17 repeats of one solve are identical; measuring them would add
about 17× the baseline's minutes without new information).

Run from the repository root::

    python benchmarks/bench_map.py [--workers 2]

The last line is one JSON object with ``seconds`` (the map), ``point_by_point_s`` and ``ratio``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread per process: the 2 workers own the 2 cores
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SPEEDS_RPM = (100.0, 200.0, 400.0, 1000.0)
LOADS_N = tuple(500.0 * k for k in range(1, 17))  # 500 … 8000 N
MUS = tuple(0.025 * k for k in range(17))  # 0 … 0.4
TARGET_S = 60.0


from _options import positive_int  # noqa: E402 - beside this script (run as a file)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--skip-baseline", action="store_true", help="only time the map")
    args = ap.parse_args()

    import numpy as np

    from solver import Bearing, OperatingPoint, solve_point
    from solver.stability import point_modes
    from wlbfmu.sweep import Axis, MapSpec, executor, run_map

    solve_point(Bearing(), OperatingPoint.from_rpm(2500.0, 400.0))  # JIT/cache load outside timing
    spec = MapSpec((Axis("speed", SPEEDS_RPM), Axis("mu", MUS), Axis("load", LOADS_N)))
    t0 = time.perf_counter()
    with executor(args.workers) as pool:
        m = run_map(spec, pool)
    seconds = time.perf_counter() - t0  # includes starting the pool and loading numba in workers
    print(f"Fig. 9 map {len(SPEEDS_RPM)} speeds x {len(LOADS_N)} loads x {len(MUS)} mu_c = "
          f"{m.lambda_max.size} points, {args.workers} workers: {seconds:.1f} s "
          f"(target < {TARGET_S:g} s: {'met' if seconds < TARGET_S else 'NOT met'})")
    print(f"  unstable points: {int((m.lambda_max > 0).sum())}, did not converge: {m.failed}")

    pbp = None
    if not args.skip_baseline:
        b = Bearing()
        times = []
        for n in SPEEDS_RPM:
            for w in LOADS_N:
                t = time.perf_counter()
                p = solve_point(b, OperatingPoint.from_rpm(w, n))
                point_modes(p, b.dynamics, 0.2)
                times.append(time.perf_counter() - t)
        pbp = float(np.sum(times)) * len(MUS)
        print(f"  point-by-point, cold, 1 core: {len(times)} film solves, median "
              f"{np.median(times):.3f} s, sum {np.sum(times):.1f} s; x {len(MUS)} mu_c = {pbp:.0f} s")
        print(f"  map / point-by-point = {seconds / pbp:.4f} ({pbp / seconds:.0f}x faster)")
    print(json.dumps({"seconds": round(seconds, 2),
                      "point_by_point_s": None if pbp is None else round(pbp, 1),
                      "ratio": None if pbp is None else round(seconds / pbp, 5), "target_s": TARGET_S,
                      "workers": args.workers, "points": int(m.lambda_max.size), "failed": m.failed}))


if __name__ == "__main__":
    main()
