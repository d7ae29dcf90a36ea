"""Convergence of the rig's operating range: every point solved alone, both bush models.

The grid of the rig preset: specific pressure 0.05–0.35 MPa (7 values, W = p · 2 R_B L) ×
5–250 r/min (10 speeds, the rig programme's 20, 40, 60, 80, 110, 140, 180 r/min among them).
Every point is one :func:`solver.solve_point` with no guess (no warm start from a neighbour:
what ``wlbfmu point`` does); the :class:`solver.FilmProblem` is reused per model (its build is
per configuration, not per point) after one untimed solve to warm the JIT.

For each model it prints every point's time and outcome, then how many converged, the median
and the slowest point. Points whose equilibrium fails are listed with the residual they reached.

Run from the repository root::

    python benchmarks/bench_convergence.py [--models winkler ifm] [--preset rig] [--quick]

``--quick`` walks the programme steps and the grid corners only. The last line is one JSON
object (``<model>_converged``, ``<model>_points``, ``<model>_median_s``, ``<model>_slowest_s``,
``<model>_slowest_point``, ``<model>_failed``).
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

#: Specific pressures [MPa] and speeds [r/min] of the rig grid (the rig's range: 0.05–0.35 MPa ×
#: 5–250 r/min, at least 7 × 10, the programme's steps included).
PRESSURES_MPA = (0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35)
SPEEDS_RPM = (5.0, 20.0, 40.0, 60.0, 80.0, 110.0, 140.0, 180.0, 215.0, 250.0)
#: The rig programme: 0.2 and 0.3 MPa at these speeds.
PROGRAMME_MPA = (0.20, 0.30)
PROGRAMME_RPM = (20.0, 40.0, 60.0, 80.0, 110.0, 140.0, 180.0)


def grid_points(quick: bool) -> list[tuple[float, float]]:
    """(p [MPa], n [r/min]) of the walk: the full grid, or the programme plus the corners."""
    if not quick:
        return [(p, n) for p in PRESSURES_MPA for n in SPEEDS_RPM]
    pts = [(p, n) for p in PROGRAMME_MPA for n in PROGRAMME_RPM]
    pts += [(p, n) for p in (PRESSURES_MPA[0], PRESSURES_MPA[-1]) for n in (SPEEDS_RPM[0], SPEEDS_RPM[-1])]
    return pts


def walk(model: str, preset: str, points: list[tuple[float, float]]) -> dict:
    """Solve every point alone; return the per-point records and the summary."""
    from solver import BearingError, FilmProblem, OperatingPoint, solve_point
    from wlbfmu.config import load_config

    bearing = load_config(preset=preset, overrides={"bush.deformation": model})
    problem = FilmProblem(bearing)
    area = 2.0 * bearing.geometry.radius * bearing.geometry.length
    solve_point(bearing, OperatingPoint.from_rpm(points[0][0] * 1e6 * area, points[0][1]), problem=problem)
    records = []
    for p_mpa, rpm in points:
        op = OperatingPoint.from_rpm(p_mpa * 1e6 * area, rpm)
        t0 = time.perf_counter()
        try:
            r = solve_point(bearing, op, problem=problem)
            rec = {"p_mpa": p_mpa, "rpm": rpm, "ok": True, "eps": r.equilibrium.eccentricity,
                   "contact_fraction": r.equilibrium.contact_fraction,
                   "iterations": r.equilibrium.iterations}
        except BearingError as exc:
            rec = {"p_mpa": p_mpa, "rpm": rpm, "ok": False, "error": str(exc)[:160]}
        rec["seconds"] = time.perf_counter() - t0
        records.append(rec)
        status = (f"e/C {rec['eps']:.3f}  W_c/W {rec['contact_fraction']:.3f}  {rec['iterations']} its"
                  if rec["ok"] else "FAILED " + rec["error"])
        print(f"{model:8s} {p_mpa:5.2f} MPa {rpm:6.0f} r/min  {rec['seconds']:7.2f} s  {status}", flush=True)
    times = [r["seconds"] for r in records]
    slow = max(records, key=lambda r: r["seconds"])
    return {
        "records": records,
        "converged": sum(r["ok"] for r in records),
        "points": len(records),
        "median_s": statistics.median(times),
        "slowest_s": slow["seconds"],
        "slowest_point": [slow["p_mpa"], slow["rpm"]],
        "failed": [[r["p_mpa"], r["rpm"]] for r in records if not r["ok"]],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--models", nargs="+", default=["winkler", "ifm"])
    ap.add_argument("--preset", default="rig")
    ap.add_argument("--quick", action="store_true", help="programme steps and grid corners only")
    args = ap.parse_args(argv)
    points = grid_points(args.quick)
    out: dict = {"preset": args.preset, "quick": args.quick}
    for model in args.models:
        res = walk(model, args.preset, points)
        print(f"{model}: {res['converged']}/{res['points']} converged, median {res['median_s']:.2f} s, "
              f"slowest {res['slowest_s']:.2f} s at {res['slowest_point'][0]} MPa, "
              f"{res['slowest_point'][1]:g} r/min", flush=True)
        for key in ("converged", "points", "median_s", "slowest_s", "slowest_point", "failed"):
            out[f"{model}_{key}"] = res[key]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
