"""The three bush rows of K (``dynamics.bush_coupling``) on the Fig. 9 maps and the rig.

The film solve does not depend on the coupling: each operating point is solved once, then the
eigen-analysis is repeated for every coupling and μ_c (docs/model.md §7). Printed: the unstable
loads per speed and μ_c for each coupling (Fig. 9: instability only at intermediate loads, the
zone shrinking with speed and gone at 800 r/min; stable at 200 r/min for μ_c < 0.075), and λ_max
on the rig's programme at its measured μ_c (0.298 at 0.2 MPa, 0.271 at 0.3 MPa) where the rig
converges.

Run from the repository root::

    python benchmarks/compare_coupling.py [--loads N] [--no-rig] [--deformation MODEL]

The last line is JSON.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from solver import ConvergenceError, OperatingPoint, solve_point  # noqa: E402
from solver.params import BUSH_COUPLINGS  # noqa: E402
from solver.stability import point_modes  # noqa: E402
from wlbfmu.config import load_config  # noqa: E402

SPEEDS = (200.0, 400.0, 600.0, 800.0)
MUS = (0.05, 0.1, 0.2, 0.3, 0.4)
RIG_SPEEDS = (20, 40, 60, 80, 110, 140, 180)
RIG_MU = {0.2: 0.298, 0.3: 0.271}


from _options import positive_int  # noqa: E402 - beside this script (run as a file)


def _lambda(result, bearing, coupling: str, mu: float) -> float:
    dyn = dataclasses.replace(bearing.dynamics, bush_coupling=coupling)
    return point_modes(result, dyn, mu).lambda_max


def fig9(deformation: str, loads: np.ndarray) -> dict:
    b = load_config(overrides={"bush.deformation": deformation})
    out: dict = {}
    for n in SPEEDS:
        guess = None
        rows = []
        for W in loads:
            try:
                r = solve_point(b, OperatingPoint.from_rpm(float(W), n), guess=guess)
                guess = r
            except ConvergenceError as exc:
                rows.append({"load": float(W), "failed": str(exc)[:100]})
                continue
            rows.append({"load": float(W), "k_c": r.contact_stiffness,
                         **{c: {str(mu): _lambda(r, b, c, mu) for mu in MUS} for c in BUSH_COUPLINGS}})
        out[str(n)] = rows
    return out


def rig(deformation: str) -> dict:
    b = load_config(preset="rig", overrides={"bush.deformation": deformation})
    out: dict = {}
    for p_mpa, mu in RIG_MU.items():
        W = p_mpa * 1e6 * 2 * b.geometry.radius * b.geometry.length
        rows = []
        for n in RIG_SPEEDS:
            try:
                r = solve_point(b, OperatingPoint.from_rpm(W, n))
            except ConvergenceError as exc:
                rows.append({"speed": n, "failed": str(exc)[:100]})
                continue
            rows.append({"speed": n, "k_c": r.contact_stiffness,
                         **{c: _lambda(r, b, c, mu) for c in BUSH_COUPLINGS}})
        out[str(p_mpa)] = rows
    return out


def unstable_ranges(rows: list[dict], coupling: str, mu: float) -> str:
    bad = [r["load"] for r in rows if "failed" not in r and r[coupling][str(mu)] > 0.0]
    failed = sum("failed" in r for r in rows)
    text = "none" if not bad else ", ".join(f"{w:.0f}" for w in bad)
    return text + (f" ({failed} failed)" if failed else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--loads", type=positive_int, default=8, help="loads from 500 to 8000 N (default 8)")
    ap.add_argument("--no-rig", action="store_true")
    ap.add_argument("--deformation", default=None, help="bush.deformation (default: the preset's)")
    args = ap.parse_args(argv)
    deformation = args.deformation or load_config().bush.deformation
    t0 = time.perf_counter()
    loads = np.linspace(500.0, 8000.0, args.loads)
    maps = fig9(deformation, loads)
    print(f"Fig. 9 analogue, bush.deformation = {deformation}: loads [N] with λ_max > 0")
    print("| speed [r/min] | μ_c | " + " | ".join(BUSH_COUPLINGS) + " |")
    print("|---|---|" + "---|" * len(BUSH_COUPLINGS))
    for n, rows in maps.items():
        for mu in MUS:
            print(f"| {float(n):.0f} | {mu} | "
                  + " | ".join(unstable_ranges(rows, c, mu) for c in BUSH_COUPLINGS) + " |")
    res = {"deformation": deformation, "fig9": maps}
    if not args.no_rig:
        res["rig"] = rig(deformation)
        print("\nRig programme: λ_max [1/s] at the measured μ_c")
        print("| p [MPa] | coupling | " + " | ".join(f"{n}" for n in RIG_SPEEDS) + " |")
        print("|---|---|" + "---|" * len(RIG_SPEEDS))
        for p, rows in res["rig"].items():
            for c in BUSH_COUPLINGS:
                print(f"| {p} | {c} | " + " | ".join("failed" if "failed" in r else f"{r[c]:.3g}"
                                                    for r in rows) + " |")
    res["seconds"] = time.perf_counter() - t0
    print(json.dumps(res, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
