"""Start-up and shut-down ramps of the bearing FMU with fmpy: copy this script and adapt it.

    python examples/fmpy_startup.py [--fmu fmus/build/WlbfmuBearing.fmu] [--loads 2025,4050,6000]
                                    [--mu 0.2] [--time 20] [--out startup-out]

For each load, the shaft speed ramps 20 → 1000 r/min over the first half of the run and back
down over the second (log-spaced in time, as a start-up spends long at low speed). fmpy's
``simulate_fmu`` feeds the ramp as an input signal and records λ_max, the stability flag and the
journal's vibration (displacement, velocity, acceleration along the load). The script writes one
PNG with λ_max and the vibration against time (``wlbfmu.demo.plot_ramps``), ``startup.csv``, and
``summary.json`` with the speeds where λ_max changes sign on the way up and on the way down.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from solver.constants import FRICTION_RANGE
from solver.errors import InputError, check_finite
from wlbfmu.demo import plot_ramps

OUTPUTS = ["lambda_max", "stable", "xi", "v_xi", "a_xi", "eccentricity", "friction_torque", "out_of_range"]


def ramp(duration: float, n_lo: float = 20.0, n_hi: float = 1000.0, points: int = 201):
    """Time [s] and speed [rpm]: up (geometric) over the first half, then back down."""
    t = np.linspace(0.0, duration, points)
    half = duration / 2
    up = np.geomspace(n_lo, n_hi, points)
    n = np.where(t <= half, np.interp(t, np.linspace(0, half, points), up),
                 np.interp(duration - t, np.linspace(0, half, points), up))
    return t, n


def crossings(t: np.ndarray, n: np.ndarray, lam: np.ndarray) -> dict:
    """Speeds where λ_max changes sign: falling through 0 (up) and rising through 0 (down)."""
    up = [float(n[i + 1]) for i in np.flatnonzero((lam[:-1] > 0) & (lam[1:] <= 0))]
    down = [float(n[i + 1]) for i in np.flatnonzero((lam[:-1] <= 0) & (lam[1:] > 0))]
    return {"stable_above_rpm": up, "unstable_below_rpm": down}


def _number(name: str, lo: float, hi: float, lo_open: bool = False):
    """An argparse type: a number in [lo, hi] (``lo_open``: above lo), checked by the solver's
    own check; argparse reports a bad one with its option (exit 2)."""
    def parse(text: str) -> float:
        try:
            return check_finite(name, text, lo, hi, lo_open=lo_open)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return parse


_positive = _number("value", 0.0, math.inf, lo_open=True)
_mu = _number("mu_c", *FRICTION_RANGE)  # the FMU's declared range of mu_c


def _loads(text: str) -> list[float]:
    return [_positive(w) for w in text.split(",")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default="fmus/build/WlbfmuBearing.fmu")
    ap.add_argument("--loads", type=_loads, default="2025,4050,6000", help="loads W [N] > 0, comma-separated")
    ap.add_argument("--mu", type=_mu, default=0.2, help="boundary friction coefficient mu_c, in [0, 2]")
    ap.add_argument("--time", type=_positive, default=20.0, help="duration of each up-and-down run [s]")
    ap.add_argument("--step", type=_positive, default=0.01, help="communication step [s]")
    ap.add_argument("--out", default="startup-out")
    args = ap.parse_args(argv)
    if args.step > args.time:
        ap.error(f"--step {args.step:g} s is longer than --time {args.time:g} s")
    if not Path(args.fmu).is_file():
        ap.error(f"--fmu {args.fmu}: no such file (build one with `wlbfmu build`)")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        ap.error(f"--out {out}: a file of that name exists")
    out.mkdir(parents=True, exist_ok=True)
    loads = args.loads

    results, summary = {}, {"fmu": args.fmu, "mu_c": args.mu, "loads": {}}
    for load in loads:
        t, n = ramp(args.time)
        signal = np.array(list(zip(t, np.full(t.size, load), n, strict=True)),
                          dtype=[("time", float), ("W", float), ("n", float)])
        res = simulate_fmu(args.fmu, stop_time=args.time, step_size=args.step, output_interval=args.step,
                           input=signal, output=OUTPUTS, start_values={"mu_c": args.mu})
        if res["time"][-1] < args.time - args.step / 2:
            # fmpy stops at a refused step: a ramp that did not reach its end has no crossings to
            # report (the FMU's log, on stderr, says why)
            print(f"W = {load:g} N: the FMU stopped at t = {res['time'][-1]:g} s of {args.time:g} s",
                  file=sys.stderr)
            return 3
        speed = np.interp(res["time"], t, n)
        results[load] = {"time": res["time"], "speed": speed, **{k: res[k] for k in OUTPUTS}}
        summary["loads"][str(load)] = {
            **crossings(res["time"], speed, res["lambda_max"]),
            "lambda_max_range": [float(res["lambda_max"].min()), float(res["lambda_max"].max())],
            "steps": int(res.size),
            # the FMU clamps inputs outside its table to the edge and says so: those steps'
            # outputs are the edge's, not the inputs'
            "out_of_range_steps": int(np.count_nonzero(res["out_of_range"])),
        }
    with (out / "startup.csv").open("w") as fh:
        fh.write("load_n,t_s,n_rpm," + ",".join(OUTPUTS) + "\n")
        for load, res in results.items():
            for i in range(res["time"].size):
                fh.write(f"{load:g},{res['time'][i]:.6g},{res['speed'][i]:.6g},"
                         + ",".join(f"{float(res[k][i]):.6g}" for k in OUTPUTS) + "\n")
    plot_ramps(results, out / "startup.png", mu=args.mu)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    for load, s in summary["loads"].items():
        clamped = (f" ({s['out_of_range_steps']} of {s['steps']} steps outside the FMU's table: "
                   "clamped to its edge)") if s["out_of_range_steps"] else ""
        print(f"W = {float(load):g} N: stable above {s['stable_above_rpm']} r/min on the way up, "
              f"unstable again below {s['unstable_below_rpm']} r/min on the way down{clamped}")
    print(f"wrote {out / 'startup.png'}, {out / 'startup.csv'}, {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
