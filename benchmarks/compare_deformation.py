"""The bush deformation models side by side at the paper's published operating points.

For ``rigid``, ``winkler`` and ``ifm`` (``bush.deformation``), at:

* the Table 3 point (2500 N, 400 r/min): k_c, k_ξξ, b_ξξ against Table 3;
* the Fig. 13 points (2050 N, 200 r/min, C = 0.05 … 0.25 mm): contact load, k_c, the maximum
  contact pressure and b_ξξ;
* the Fig. 15 points (4050 N, 400 r/min, θ_gro = 4.5, 13.5, 22.5, 31.5°): the maximum contact
  pressure, k_c and λ_max at μ_c = 0.2;
* the rig (preset ``rig``) at 0.2 and 0.3 MPa, 20 … 180 r/min: λ_max at the measured μ_c
  (0.298 and 0.271).

The paper's numbers are quoted in the printed table (its text, Fig. 13 and 15, Table 3). They
are comparisons, not checks: the asperity statistics and hardness are assumptions ([A],
docs/model.md) that a calibration fits. Nothing is tuned here.

Run from the repository root::

    python benchmarks/compare_deformation.py [--models rigid,winkler,ifm] [--no-rig] [--markdown]

A point that does not converge is printed as ``failed`` with its reason. The last line is JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from solver import ConvergenceError, OperatingPoint, solve_point  # noqa: E402
from solver.stability import point_modes  # noqa: E402
from wlbfmu.config import load_config  # noqa: E402

#: The paper's published values (Table 3; Fig. 13 and Fig. 15 as quoted in its text).
TABLE3 = {"k_c": 0.481e9, "k_xx": 0.18e10, "b_xx": 0.268e8}
FIG13_ENDS = {"contact_load": (98.4, 444.0), "k_c": (1.6e9, 6.0e9), "max_pc": (0.12e6, 1.06e6)}
FIG13_BXX = {0.05e-3: 6.57e7, 0.15e-3: 1.98e7}
FIG15_ENDS = {"max_pc": (0.32e6, 1.14e6), "k_c": (2.69e9, 1.49e10)}
CLEARANCES_MM = (0.05, 0.09, 0.13, 0.17, 0.21, 0.25)
GROOVES_DEG = (4.5, 13.5, 22.5, 31.5)
RIG_SPEEDS = (20, 40, 60, 80, 110, 140, 180)
RIG_MU = {0.2: 0.298, 0.3: 0.271}


def _solve(preset: str, overrides: dict, load: float, rpm: float, mu: float | None) -> dict:
    b = load_config(preset=preset, overrides=overrides)
    t0 = time.perf_counter()
    try:
        r = solve_point(b, OperatingPoint.from_rpm(load, rpm))
    except ConvergenceError as exc:
        return {"failed": str(exc).split("\n")[0][:120], "seconds": time.perf_counter() - t0}
    eq = r.equilibrium
    out = {
        "contact_load": eq.contact_load, "k_c": r.contact_stiffness, "max_pc": eq.max_contact_pressure,
        "k_xx": float(r.coefficients.k[0, 0]), "b_xx": float(r.coefficients.b[0, 0]),
        "eps": eq.eccentricity, "seconds": time.perf_counter() - t0,
    }
    if mu is not None:
        out["lambda_max"] = point_modes(r, b.dynamics, mu).lambda_max
    return out


def _fmt(v: float | None, scale: float = 1.0, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v / scale:.{digits}g}"


def run(models: list[str], rig: bool) -> dict:
    res: dict = {"table3": {}, "fig13": {}, "fig15": {}, "rig": {}}
    for m in models:
        d = {"bush.deformation": m}
        res["table3"][m] = _solve("table1", d, 2500.0, 400.0, None)
        res["fig13"][m] = [_solve("table1", {**d, "geometry.clearance": c * 1e-3}, 2050.0, 200.0, None)
                           for c in CLEARANCES_MM]
        res["fig15"][m] = [_solve("table1", {**d, "grooves.width_deg": w}, 4050.0, 400.0, 0.2)
                           for w in GROOVES_DEG]
        if rig:
            res["rig"][m] = {}
            for p_mpa, mu in RIG_MU.items():
                b = load_config(preset="rig")
                load = p_mpa * 1e6 * 2 * b.geometry.radius * b.geometry.length
                res["rig"][m][p_mpa] = [_solve("rig", d, load, n, mu) for n in RIG_SPEEDS]
        print(f"# {m} done", file=sys.stderr, flush=True)
    return res


def markdown(res: dict, models: list[str]) -> str:
    lines = ["Table 3 point (2500 N, 400 r/min)", "",
             "| model | k_c [N/m] | k_ξξ [N/m] | b_ξξ [N·s/m] |", "|---|---|---|---|",
             f"| paper (Table 3) | {TABLE3['k_c']:.3g} | {TABLE3['k_xx']:.3g} | {TABLE3['b_xx']:.3g} |"]
    for m in models:
        r = res["table3"][m]
        lines.append(f"| {m} | " + (" | ".join(_fmt(r.get(k)) for k in ("k_c", "k_xx", "b_xx"))
                                    if "failed" not in r else "failed | | ") + " |")
    lines += ["", "Fig. 13 points (2050 N, 200 r/min): "
              "contact load [N] / k_c [N/m] / max p_c [MPa] / b_ξξ [N·s/m]",
              "", "| model | " + " | ".join(f"C = {c} mm" for c in CLEARANCES_MM) + " |",
              "|---|" + "---|" * len(CLEARANCES_MM)]
    paper = ["98.4 / 1.6e9 / 0.12 / 6.57e7", "", "", "", "", "444 / 6.0e9 / 1.06 / —"]
    paper[2] = "— / — / — / 1.98e7 (C = 0.15)"
    lines.append("| paper | " + " | ".join(paper) + " |")
    for m in models:
        cells = []
        for r in res["fig13"][m]:
            cells.append("failed" if "failed" in r else
                         f"{_fmt(r['contact_load'])} / {_fmt(r['k_c'])} / "
                         f"{_fmt(r['max_pc'], 1e6)} / {_fmt(r['b_xx'])}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", "Fig. 15 points (4050 N, 400 r/min, μ_c = 0.2): max p_c [MPa] / k_c [N/m] / λ_max [1/s]",
              "", "| model | " + " | ".join(f"θ_gro = {w}°" for w in GROOVES_DEG) + " |",
              "|---|" + "---|" * len(GROOVES_DEG),
              "| paper | 0.32 / 2.69e9 / unstable | unstable | unstable | 1.14 / 1.49e10 / unstable |"]
    for m in models:
        cells = []
        for r in res["fig15"][m]:
            cells.append("failed" if "failed" in r else
                         f"{_fmt(r['max_pc'], 1e6)} / {_fmt(r['k_c'])} / {_fmt(r['lambda_max'])}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    if any(res["rig"].values()):
        lines += ["", "Rig (preset rig): λ_max [1/s] at the measured μ_c (paper: noise at low speed, "
                  "gone above a critical speed that rises with the specific pressure)", "",
                  "| model | p [MPa] (μ_c) | " + " | ".join(f"{n} r/min" for n in RIG_SPEEDS) + " |",
                  "|---|---|" + "---|" * len(RIG_SPEEDS)]
        for m in models:
            for p_mpa, rows in res["rig"].get(m, {}).items():
                cells = ["failed" if "failed" in r else _fmt(r["lambda_max"]) for r in rows]
                lines.append(f"| {m} | {p_mpa} ({RIG_MU[p_mpa]}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", default="rigid,winkler,ifm")
    ap.add_argument("--no-rig", action="store_true", help="skip the rig points")
    ap.add_argument("--markdown", action="store_true", help="print the tables as Markdown")
    args = ap.parse_args(argv)
    models = args.models.split(",")
    t0 = time.perf_counter()
    res = run(models, not args.no_rig)
    print(markdown(res, models))
    res["seconds"] = time.perf_counter() - t0
    print(json.dumps(res, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
