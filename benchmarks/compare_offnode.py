"""λ_max of the FMU run time between table nodes against the solver, on the default build table.

The FMU interpolates the smooth steady fields (film coefficients, k_c, attitude) and solves the
eigenproblem of Eq. 31 at every operating point (``wlbfmu.fmu.runtime``); the reference is an
independent ``solve_point`` plus ``point_modes`` at the same (W, n) and configuration. Points: the
speed sweeps at 2025 and 4050 N over 30–40 r/min, (2025 N, 13.4 r/min), and 50 seeded points
uniform in W and ln n over the table. Table: ``wlbfmu build``'s default, 500–8000 N × 10–2000
r/min, 16 × 24 nodes, default bearing (``--table`` reuses a saved one).

Printed per point: W, n, the FMU's and the solver's λ_max; then how many of the points are within
1 1/s + 5 % (the typical tolerance of ``tests/test_fmu_offnode.py``), the worst difference and
any sign disagreement where the solver's |λ_max| exceeds 1 1/s. Run from the repository root::

    python benchmarks/compare_offnode.py [--table PATH] [--workers 2]

The last line is JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from solver import OperatingPoint, solve_point  # noqa: E402
from solver.stability import point_modes  # noqa: E402
from wlbfmu.config import load_config  # noqa: E402
from wlbfmu.executors import executor  # noqa: E402
from wlbfmu.fmu.runtime import BearingRuntime, RuntimeTable  # noqa: E402
from wlbfmu.fmu.table import build_table, save_table, table_nodes  # noqa: E402

LOADS, SPEEDS = (500.0, 8000.0, 16), (10.0, 2000.0, 24)  # N, r/min: ``wlbfmu build``'s default
SEED, RANDOM_POINTS = 20261215, 50
ATOL, RTOL, SIGN_BAND = 1.0, 0.05, 1.0  # 1/s, -, 1/s: as tests/test_fmu_offnode.py


from _options import existing_file, positive_int  # noqa: E402 - beside this script (run as a file)


def points() -> list[tuple[float, float]]:
    """(W [N], n [r/min]): the named sweeps, then the seeded random points."""
    named = [(2025.0, 13.4)] + [(w, float(r)) for w in (2025.0, 4050.0) for r in np.linspace(30, 40, 11)]
    rng = np.random.default_rng(SEED)
    lo, hi = LOADS[:2]
    slo, shi = SPEEDS[:2]
    return named + [(float(rng.uniform(lo, hi)), math.exp(rng.uniform(math.log(slo), math.log(shi))))
                    for _ in range(RANDOM_POINTS)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", type=existing_file, help="a table saved by save_table (skips the build)")
    ap.add_argument("--workers", type=positive_int, default=2)
    args = ap.parse_args()
    bearing = load_config()
    path = args.table
    if path is None:
        path = Path("fmus/build/compare_offnode_table.npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        with executor(args.workers) as pool:
            save_table(build_table(bearing, *table_nodes(LOADS, SPEEDS), pool), path)
    rt = BearingRuntime(RuntimeTable.from_npz(path))
    d = rt.table.meta["dynamics"]
    params = (d["m_j"], d["m_b"], d["k_s"], d["delta"], d["mu_c"])
    rows = []
    for load, rpm in points():
        got = rt.prepare(load, rpm * math.pi / 30, *params).lambda_max
        point = solve_point(bearing, OperatingPoint.from_rpm(load, rpm))
        ref = point_modes(point, bearing.dynamics).lambda_max
        rows.append((load, rpm, got, ref))
        print(f"W = {load:7.1f} N, n = {rpm:7.2f} r/min: FMU {got:9.4f}, solver {ref:9.4f} 1/s")
    err = [abs(g - r) for _, _, g, r in rows]
    within = sum(e <= ATOL + RTOL * abs(r) for e, (_, _, _, r) in zip(err, rows, strict=True))
    worst = int(np.argmax(err))
    signs = [(w, n) for w, n, g, r in rows if abs(r) > SIGN_BAND and (g > 0) != (r > 0)]
    print(f"{within} of {len(rows)} within {ATOL:g} 1/s + {RTOL:.0%}; worst {err[worst]:.3g} 1/s at "
          f"W = {rows[worst][0]:.0f} N, n = {rows[worst][1]:.1f} r/min; sign disagreements: {len(signs)}")
    print(json.dumps({"points": len(rows), "within": within, "worst": round(err[worst], 4),
                      "worst_at": [round(rows[worst][0], 1), round(rows[worst][1], 2)],
                      "median": round(float(np.median(err)), 4), "sign_disagreements": signs}))


if __name__ == "__main__":
    main()
