"""Mesh convergence of the default bearing and what a finer grid costs.

For each grid (the first is the reference of the time ratios, the last the reference of the
differences; default 160 × 41 and 320 × 81):

1. the four points of ``tests/test_mesh.py`` (2500 N at 400 r/min, 1000 N at 1000, 500 N at
   2000, 8000 N at 100): film force |F| and k_ξξ, and their difference to the last grid [%];
2. the Fig. 16 speed scans (μ_c = 0.2, 2025 and 4050 N, 20 speeds 10–2000 r/min as in
   ``examples/paper_figures.py``): critical and lift-off speeds, difference to the last grid [%]
   (``--no-scan`` skips them);
3. the warm time per point (problem reused, no warm start of the solution): median of
   ``--repeat`` solves at the Table 3 point and at 2025 N, 20 r/min (mixed, near the critical
   speed), and its ratio to the first grid, measured in the same run.

Run from the repository root::

    python benchmarks/bench_mesh.py [--grids 160x41 320x81] [--no-scan] [--repeat 5] [--bush ifm]

``--bush`` sets ``bush.deformation`` (default: the configuration's default).

The last line is one JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

POINTS = [(2500.0, 400.0), (1000.0, 1000.0), (500.0, 2000.0), (8000.0, 100.0)]
TIMED = [(2500.0, 400.0), (2025.0, 20.0)]
SCAN_LOADS = (2025.0, 4050.0)
SCAN_MU = 0.2
RPM = 2.0 * 3.141592653589793 / 60.0


from _options import positive_int  # noqa: E402 - beside this script (run as a file)


def _grid(text: str):
    from solver import Grid

    nt, na = (int(x) for x in text.lower().split("x"))
    return Grid(nt, na)


def _pct(a: float, b: float) -> float | None:
    if a is None or b is None:
        return None
    return 100.0 * (a / b - 1.0)


def _grid_name(text: str) -> str:
    """``NTHETAxNAXIAL`` checked as a grid (argparse reports a bad one: exit 2)."""
    try:
        _grid(text)
    except Exception as exc:  # noqa: BLE001 - a malformed name or an InputError of the grid's ranges
        raise argparse.ArgumentTypeError(f"expected NTHETAxNAXIAL, e.g. 160x41, got {text!r} ({exc})"
                                         ) from None
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", nargs="+", type=_grid_name, default=["160x41", "320x81"],
                    help="NTHETAxNAXIAL, e.g. 160x41 (default 160x41 320x81)")
    ap.add_argument("--no-scan", action="store_true")
    ap.add_argument("--repeat", type=positive_int, default=5)
    ap.add_argument("--bush", default="winkler", choices=("winkler", "ifm", "rigid"),
                    help="bush.deformation (winkler, ifm, rigid); default winkler, the bush "
                         "tests/test_mesh.py pins and docs/validation.md §3 reports")
    args = ap.parse_args(argv)

    import numpy as np

    from solver import Bearing, Bush, FilmProblem, OperatingPoint, solve_point
    from solver.sweep import SpeedScanTask, scan_speed

    bush = Bush(deformation=args.bush)
    out: dict = {"grids": args.grids, "bush": bush.deformation, "points": {}, "scans": {},
                 "warm_median_s": {}}
    for name in args.grids:
        bearing = Bearing(grid=_grid(name), bush=bush)
        pr = FilmProblem(bearing)
        for W, n in POINTS:
            r = solve_point(bearing, OperatingPoint.from_rpm(W, n), problem=pr)
            out["points"].setdefault(f"{W:.0f} N {n:.0f} rpm", {})[name] = {
                "film_force_n": float(np.linalg.norm(r.equilibrium.film.film_force)),
                "k_xx_n_per_m": float(r.coefficients.k[0, 0]),
            }
        times = []
        for W, n in TIMED:
            op = OperatingPoint.from_rpm(W, n)
            solve_point(bearing, op, problem=pr)  # compile and cache
            ts = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                solve_point(bearing, op, problem=pr)
                ts.append(time.perf_counter() - t)
            times.append(statistics.median(ts))
        out["warm_median_s"][name] = times
        print(f"{name}: warm point {times[0]:.3f} s (Table 3), {times[1]:.3f} s (2025 N, 20 r/min)",
              flush=True)
        if not args.no_scan:
            speeds = tuple(float(s) * RPM for s in np.geomspace(10.0, 2000.0, 20))
            for W in SCAN_LOADS:
                s = scan_speed(SpeedScanTask(bearing, W, speeds, SCAN_MU))
                out["scans"].setdefault(f"{W:.0f} N", {})[name] = {
                    "critical_rpm": [c.speed / RPM for c in s.critical],
                    "liftoff_rpm": [c.speed / RPM for c in s.liftoff],
                    "converged": all(c.converged for c in (*s.critical, *s.liftoff)),
                }
    ref, base = args.grids[-1], args.grids[0]
    print(f"\ndifferences to {ref}:")
    for key, by in out["points"].items():
        for name in args.grids[:-1]:
            dF = _pct(by[name]["film_force_n"], by[ref]["film_force_n"])
            dk = _pct(by[name]["k_xx_n_per_m"], by[ref]["k_xx_n_per_m"])
            by[name]["d_film_force_pct"], by[name]["d_k_xx_pct"] = dF, dk
            print(f"  {key:>18} {name:>8}: F {by[name]['film_force_n']:.6g} N ({dF:+.2f} %), "
                  f"k_xx {by[name]['k_xx_n_per_m']:.5g} N/m ({dk:+.2f} %)")
    for key, by in out["scans"].items():
        for name in args.grids:
            row = by[name]
            one = {k: (v[0] if len(v) == 1 else None) for k, v in row.items() if k.endswith("rpm")}
            d = {k: _pct(one[k], by[ref][k][0] if len(by[ref][k]) == 1 else None) for k in one}
            row["d_pct"] = d
            print(f"  {key:>6} {name:>8}: critical {row['critical_rpm']} r/min, lift-off "
                  f"{row['liftoff_rpm']} r/min, vs {ref}: {d}")
    out["time_ratio_to_first"] = {n: [t / b for t, b in zip(v, out["warm_median_s"][base], strict=True)]
                                  for n, v in out["warm_median_s"].items()}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
