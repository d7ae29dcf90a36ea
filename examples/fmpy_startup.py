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
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default="fmus/build/WlbfmuBearing.fmu")
    ap.add_argument("--loads", default="2025,4050,6000", help="loads W [N], comma-separated")
    ap.add_argument("--mu", type=float, default=0.2, help="boundary friction coefficient mu_c")
    ap.add_argument("--time", type=float, default=20.0, help="duration of each up-and-down run [s]")
    ap.add_argument("--step", type=float, default=0.01, help="communication step [s]")
    ap.add_argument("--out", default="startup-out")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    loads = [float(w) for w in args.loads.split(",")]

    results, summary = {}, {"fmu": args.fmu, "mu_c": args.mu, "loads": {}}
    for load in loads:
        t, n = ramp(args.time)
        signal = np.array(list(zip(t, np.full(t.size, load), n, strict=True)),
                          dtype=[("time", float), ("W", float), ("n", float)])
        res = simulate_fmu(args.fmu, stop_time=args.time, step_size=args.step, output_interval=args.step,
                           input=signal, output=OUTPUTS, start_values={"mu_c": args.mu})
        speed = np.interp(res["time"], t, n)
        results[load] = {"time": res["time"], "speed": speed, **{k: res[k] for k in OUTPUTS}}
        summary["loads"][str(load)] = {
            **crossings(res["time"], speed, res["lambda_max"]),
            "lambda_max_range": [float(res["lambda_max"].min()), float(res["lambda_max"].max())],
            "steps": int(res.size),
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
        print(f"W = {float(load):g} N: stable above {s['stable_above_rpm']} r/min on the way up, "
              f"unstable again below {s['unstable_below_rpm']} r/min on the way down")
    print(f"wrote {out / 'startup.png'}, {out / 'startup.csv'}, {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
