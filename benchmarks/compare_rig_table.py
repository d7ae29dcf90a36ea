"""The demo's rig FMU table against the solver at the rig programme's holds.

``wlbfmu demo`` replays the rig log through a rig FMU (preset ``rig``) on a coarse table,
``wlbfmu.demo.RIG_TABLE``. This compares that table's λ_max, as the FMU run time computes it
(the smooth fields interpolated, Eq. 31's eigenproblem solved at the point), with an independent
``solve_point`` + ``point_modes`` at the holds of the log's programme: 0.2 and 0.3 MPa (on load
nodes) × 20, 40, 60, 80, 110, 140, 180 r/min (between speed nodes), μ_c of the table's build.
Sub-tables of every k-th speed node (when they keep both ends) show what a coarser table costs.

    python benchmarks/compare_rig_table.py --fmu wlbfmu-demo/WlbfmuRig.fmu

The table is read from the FMU (``resources/wlbfmu_table.npz``) or from ``--table PATH.npz``
(``wlbfmu.fmu.table.save_table``).
Printed per table: the speed nodes, then per hold the solver's and the table's λ_max; then the
median and worst |Δλ_max| and how many holds agree in sign. The last line is JSON.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import statistics
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from solver import FilmProblem, OperatingPoint, solve_point  # noqa: E402
from solver.stability import point_modes  # noqa: E402
from wlbfmu.fmu.runtime import BearingRuntime, RuntimeTable  # noqa: E402

#: The rig programme's holds (examples/rig/make_log.py): specific pressure [MPa] × speed [r/min].
PRESSURES_MPA = (0.2, 0.3)
SPEEDS_RPM = (20.0, 40.0, 60.0, 80.0, 110.0, 140.0, 180.0)
RPM = math.pi / 30.0


from _options import existing_file  # noqa: E402 - beside this script (run as a file)


def _table(args) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """(loads [N], speeds [rad/s], data, meta) of the table in the FMU or the ``.npz``."""
    if args.table is not None:
        raw = args.table.read_bytes()
    else:
        with zipfile.ZipFile(args.fmu) as z:
            raw = z.read("resources/wlbfmu_table.npz")
    with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
        return npz["loads"], npz["speeds"], npz["data"], json.loads(str(npz["meta"]))


def reference(bearing, area: float, mu: float) -> list[dict]:
    """Solver λ_max at every hold (each point alone, one film problem)."""
    problem = FilmProblem(bearing)
    out = []
    for p in PRESSURES_MPA:
        for n in SPEEDS_RPM:
            t0 = time.perf_counter()
            r = solve_point(bearing, OperatingPoint.from_rpm(p * 1e6 * area, n), problem=problem)
            lam = float(point_modes(r, bearing.dynamics, mu).lambda_max)
            out.append({"p_mpa": p, "rpm": n, "lambda_max": lam, "seconds": time.perf_counter() - t0})
            print(f"solver {p:.2f} MPa {n:5.0f} r/min  λ_max {lam:+.4f} 1/s  ({out[-1]['seconds']:.1f} s)",
                  flush=True)
    return out


def compare(table: tuple, idx: list[int], ref: list[dict], area: float) -> dict:
    """λ_max of the sub-table on speed nodes ``idx`` at every hold, against ``ref``."""
    loads, speeds, data, meta = table
    d = meta["dynamics"]
    sub = RuntimeTable(loads, speeds[idx], data[:, idx], meta)
    rt = BearingRuntime(sub)
    rows = []
    for r in ref:
        op = rt.prepare(r["p_mpa"] * 1e6 * area, r["rpm"] * RPM, d["m_j"], d["m_b"], d["k_s"], d["delta"],
                        d["mu_c"])
        rows.append({**r, "table": float(op.lambda_max)})
    err = [abs(x["table"] - x["lambda_max"]) for x in rows]
    return {"speed_nodes_rpm": [round(float(s) / RPM, 2) for s in sub.speeds], "rows": rows,
            "median_abs_diff": statistics.median(err), "max_abs_diff": max(err),
            "sign_agree": sum((x["table"] > 0) == (x["lambda_max"] > 0) for x in rows), "holds": len(rows)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--fmu", type=existing_file, help="the demo's rig FMU (WlbfmuRig.fmu)")
    src.add_argument("--table", type=existing_file, help="a table saved by wlbfmu.fmu.table.save_table")
    args = ap.parse_args()
    from wlbfmu.config import load_config

    table = _table(args)
    loads, speeds, _, meta = table
    bearing = load_config("rig", overrides=meta.get("config") or {})  # the build's configuration
    g = meta["geometry"]
    area = 2.0 * g["radius"] * g["length"]
    ref = reference(bearing, area, meta["dynamics"]["mu_c"])
    n = speeds.size
    results = {}
    for k in (1, 2, 3):
        idx = list(range(0, n, k))
        if idx[-1] != n - 1:  # a sub-table must keep the range
            continue
        res = results[f"every_{k}"] = compare(table, idx, ref, area)
        print(f"\nspeed nodes {res['speed_nodes_rpm']} ({loads.size} × {len(idx)} table)")
        for x in res["rows"]:
            print(f"  {x['p_mpa']:.2f} MPa {x['rpm']:5.0f} r/min  solver {x['lambda_max']:+.4f}  "
                  f"table {x['table']:+.4f} 1/s")
        print(f"  |Δλ_max| median {res['median_abs_diff']:.3g}, worst {res['max_abs_diff']:.3g} 1/s; "
              f"sign agrees at {res['sign_agree']}/{res['holds']} holds")
    print(json.dumps({k: {kk: v[kk] for kk in ("speed_nodes_rpm", "median_abs_diff", "max_abs_diff",
                                                "sign_agree", "holds")} for k, v in results.items()}))


if __name__ == "__main__":
    main()
