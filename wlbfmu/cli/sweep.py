"""``wlbfmu sweep speed``: λ_max, contact load and k_c vs speed, critical and lift-off speeds."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import bearing_from, executor_options, output_folder, print_json, progress_bar

#: Most speeds of one sweep (each a point solve at every load).
MAX_SWEEP_POINTS = 10**4


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register ``sweep`` and its ``speed`` subcommand."""
    p = sub.add_parser("sweep", help="one-dimensional sweeps (speed)",
                       description="One-dimensional sweeps with located crossings.")
    kinds = p.add_subparsers(dest="kind", metavar="KIND", required=True)
    s = kinds.add_parser(
        "speed", parents=[*parents, executor_options()],
        help="λ_max, contact load and k_c vs speed, with the critical and lift-off speeds",
        description="At each load: λ_max, contact load and k_c on a log-spaced speed grid (the "
                    "paper's Fig. 16); the critical speed (λ_max falls through 0) and the lift-off "
                    "speed (contact fraction falls through the hydrodynamic threshold) are located "
                    "by root bracketing between grid points.",
    )
    s.add_argument("--from", dest="start", type=float, default=10.0, metavar="RPM",
                   help="lowest speed [r/min] (default 10)")
    s.add_argument("--to", dest="stop", type=float, default=2000.0, metavar="RPM",
                   help="highest speed [r/min] (default 2000)")
    s.add_argument("--points", type=int, default=20, metavar="N",
                   help="log-spaced grid points (default 20)")
    s.add_argument("--load", default="2025,4050", metavar="N1,N2,...",
                   help="loads W [N], comma-separated (default 2025,4050 as Fig. 16)")
    s.add_argument("--mu", type=float, metavar="MU",
                   help="μ_c (default: the configuration's friction.mu)")
    s.add_argument("--out", metavar="DIR", help="folder for speed_sweep.csv and speed_sweep.png")
    s.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    s.set_defaults(run=run)


def _loads(text: str) -> list[float]:
    from solver.constants import LOAD_RANGE_N
    from solver.errors import check_finite
    from wlbfmu.errors import InputError

    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError("--load", text, "comma-separated loads in newtons, e.g. 2025,4050") from None
    if not values:
        raise InputError("--load", text, "at least one load [N]")
    return [check_finite("load", v, *LOAD_RANGE_N, lo_open=True, unit="N") for v in values]


def run(args: argparse.Namespace) -> int:
    """Run the sweep and print the crossings."""
    import math

    import numpy as np

    from solver.constants import FRICTION_RANGE, RAD_S_PER_RPM, SPEED_RANGE_RPM
    from solver.errors import check_finite
    from wlbfmu.errors import InputError
    from wlbfmu.sweep import (
        executor,
        plot_speed_sweep,
        speed_sweep,
        speed_sweep_to_csv,
        speed_sweep_to_dict,
    )

    loads = _loads(args.load)
    lo = check_finite("--from", args.start, 0.0, SPEED_RANGE_RPM[1], lo_open=True, unit="r/min")
    hi = check_finite("--to", args.stop, lo, SPEED_RANGE_RPM[1], lo_open=True, unit="r/min")
    if not 2 <= args.points <= MAX_SWEEP_POINTS:  # 1e8 points took 1.6 GB in 10 s
        raise InputError("--points", args.points, f"an integer in [2, {MAX_SWEEP_POINTS}]")
    bearing = bearing_from(args)
    mu = bearing.dynamics.friction if args.mu is None else check_finite("mu", args.mu, *FRICTION_RANGE)
    speeds = np.geomspace(lo, hi, args.points)
    out = output_folder(args.out) if args.out else None  # before the work, so that none is lost
    with executor(args.workers, args.scheduler) as pool:
        scans = speed_sweep(bearing, loads, speeds, mu, pool, progress_bar("sweep"))
    d = speed_sweep_to_dict(scans)
    if not any(p.converged for s in scans for p in s.points):
        from solver.errors import ConvergenceError

        # Nothing to plot or to read a crossing from: a failed run (exit 3), not an empty sweep.
        first = next((p.message for s in scans for p in s.points if p.message), "")
        raise ConvergenceError(f"speed sweep: no point converged ({first})", 0, math.nan)
    if out is not None:
        d["csv"] = str(speed_sweep_to_csv(scans, out / "speed_sweep.csv"))
        d["png"] = str(plot_speed_sweep(scans, out / "speed_sweep.png"))
    if args.json:
        print_json(d)
        return 0
    print(f"speed sweep {lo:g}-{hi:g} r/min ({args.points} log-spaced points), μ_c = {mu:g}")
    for s in scans:
        def show(crossings: Any) -> str:
            if not crossings:
                return "none in range"
            # An unconverged crossing is its bracket's midpoint: shown, and flagged as such.
            return ", ".join(f"{c.speed / RAD_S_PER_RPM:.1f} r/min"
                             + ("" if c.converged else " (NOT converged: the bracket's midpoint)")
                             for c in crossings)
        failed = sum(not p.converged for p in s.points)
        print(f"  W = {s.load:g} N: critical speed {show(s.critical)}; lift-off speed {show(s.liftoff)}"
              + (f"; {failed} points did not converge" if failed else ""))
    for key in ("csv", "png"):
        if key in d:
            print(f"  wrote {d[key]}")
    return 0
