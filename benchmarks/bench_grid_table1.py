"""Every point of the table1 preset's operating range through ``solve_point`` alone.

16 loads, linear from 500 to 8000 N, × 24 speeds, log-spaced from 10 to 2000 r/min (the FMU
table's grid). Each point is solved cold: no warm start from a neighbour, as ``wlbfmu point``
does. This is done for each bush deformation model. Printed: how many points converged, the
failures with their messages, and the median and slowest point.

Run from the repository root::

    python benchmarks/bench_grid_table1.py [--models winkler,ifm] [--loads 16] [--speeds 24]

The last line is JSON: ``{"winkler": {"points": …, "converged": …, "failed": [...],
"median_s": …, "max_s": …, "slowest": [W, n]}, …}``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _options import positive_int  # noqa: E402 - beside this script (run as a file)

from solver import ConvergenceError, OperatingPoint, solve_point  # noqa: E402
from wlbfmu.config import load_config  # noqa: E402


def walk(model: str, loads: np.ndarray, speeds: np.ndarray) -> dict:
    b = load_config(overrides={"bush.deformation": model})
    solve_point(b, OperatingPoint.from_rpm(2500.0, 400.0))  # JIT and influence operator, untimed
    times: list[tuple[float, float, float]] = []
    failed = []
    for W in loads:
        for n in speeds:
            t0 = time.perf_counter()
            try:
                solve_point(b, OperatingPoint.from_rpm(float(W), float(n)))
            except ConvergenceError as exc:
                failed.append({"load": float(W), "speed_rpm": float(n), "error": str(exc)[:160]})
            times.append((time.perf_counter() - t0, float(W), float(n)))
    slow = max(times)
    return {"points": len(times), "converged": len(times) - len(failed), "failed": failed,
            "median_s": statistics.median(t for t, _, _ in times), "max_s": slow[0],
            "slowest": [slow[1], slow[2]]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", default="winkler,ifm")
    ap.add_argument("--loads", type=positive_int, default=16)
    ap.add_argument("--speeds", type=positive_int, default=24)
    args = ap.parse_args(argv)
    loads = np.linspace(500.0, 8000.0, args.loads)
    speeds = np.geomspace(10.0, 2000.0, args.speeds)
    out = {}
    for model in args.models.split(","):
        r = walk(model, loads, speeds)
        out[model] = r
        print(f"{model}: {r['converged']}/{r['points']} converged; median {r['median_s']:.3f} s, "
              f"slowest {r['max_s']:.2f} s at {r['slowest'][0]:.0f} N, {r['slowest'][1]:.1f} r/min",
              flush=True)
        for f in r["failed"]:
            print(f"  failed {f['load']:.0f} N, {f['speed_rpm']:.1f} r/min: {f['error']}")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
