"""``wlbfmu simulate``: forced response to the asperity excitation (the paper's Fig. 8)."""

from __future__ import annotations

import argparse
from typing import Any

from solver.constants import DEFAULT_LOAD_N, DEFAULT_SPEED_RPM

from ._common import as_options, bearing_from, fmt, output_folder, print_json


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "simulate", parents=parents, help="time response of ξ, κ, ζ to the asperity excitation",
        description="Solve the point, generate q(t) from the FRA PSD (seeded) and integrate the "
                    "3-DOF system (exact discretisation; --method rk4 for the check). Writes "
                    "response.csv and response.png (velocity and acceleration of ξ, κ, ζ).",
    )
    p.add_argument("--load", type=float, default=DEFAULT_LOAD_N, metavar="N",
                   help=f"load W [N] (default {DEFAULT_LOAD_N:g})")
    p.add_argument("--speed", type=float, default=DEFAULT_SPEED_RPM, metavar="RPM",
                   help=f"speed n [r/min] (default {DEFAULT_SPEED_RPM:g})")
    p.add_argument("--mu", type=float, metavar="MU", help="μ_c (default: the configuration's friction.mu)")
    p.add_argument("--time", type=float, default=2.0, metavar="S", help="simulated time [s] (default 2)")
    p.add_argument("--dt", type=float, default=1e-6, metavar="S", help="time step [s] (default 1e-6)")
    p.add_argument("--method", choices=("exact", "rk4"), default="exact", help="integrator (default exact)")
    p.add_argument("--seed", type=int, default=0, help="seed of the excitation phases (default 0)")
    p.add_argument("--rate", type=float, default=10e3, metavar="HZ",
                   help="rate of the written samples [Hz] (default 10000)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for response.csv and response.png")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of text")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Simulate and write the histories."""

    from wlbfmu.errors import InputError
    from wlbfmu.response import plot_response, point_response, response_to_csv

    bearing = bearing_from(args)
    out = output_folder(args.out)
    try:
        pr = point_response(args.load, args.speed, bearing, args.mu, duration=args.time, dt=args.dt,
                            method=args.method, seed=args.seed, output_rate=args.rate)
    except InputError as exc:  # the library's names, in this command's options
        raise as_options(exc, _FLAGS) from None
    csv_path = response_to_csv(pr, out / "response.csv")
    png = plot_response(pr, out / "response.png")
    r = pr.response
    d = {
        "load": pr.point.load, "speed_rpm": args.speed, "mu": pr.mu, "lambda_max": r.lambda_max,
        "stable": bool(r.lambda_max <= 0), "method": r.method, "dt": r.dt, "steps": r.steps,
        "success": r.success, "message": r.message, "q_rms": pr.excitation.rms,
        "rms_velocity": _rms(r.velocity),
        "rms_acceleration": _rms(r.acceleration),
        "csv": str(csv_path), "png": str(png),
        "units": {"load": "N", "speed_rpm": "r/min", "lambda_max": "1/s", "dt": "s", "q_rms": "m",
                  "rms_velocity": "m/s", "rms_acceleration": "m/s^2"},
    }
    if args.json:
        print_json(d)
    else:
        verdict = "stable" if d["stable"] else "UNSTABLE: the linear response grows"
        print(f"response at W = {fmt(d['load'])} N, n = {fmt(args.speed)} r/min, μ_c = {pr.mu:g}: "
              f"λ_max = {r.lambda_max:.4g} 1/s ({verdict})")
        print(f"  {r.method}, Δt = {r.dt:g} s, {r.steps} steps; q rms {pr.excitation.rms * 1e6:.3g} um")
        for name, v, a in zip(("xi", "kappa", "zeta"), d["rms_velocity"], d["rms_acceleration"], strict=True):
            print(f"  {name:<5} rms velocity {v:.3e} m/s, rms acceleration {a:.3e} m/s^2")
        if r.message:
            print(f"  integrator: {r.message}")
        print(f"  wrote {csv_path}")
        print(f"  wrote {png}")
    if not r.success:
        from . import EXIT_CONVERGENCE, _fail

        # The files and the summary are written (the run up to where it stopped); the status
        # needs its line on stderr, as every failed run has.
        return _fail(f"the response did not complete: {r.message}", EXIT_CONVERGENCE)
    return 0


#: Library parameter names -> the options that set them (library errors name the parameter).
_FLAGS = {"load": "--load", "speed": "--speed", "mu": "--mu", "dt": "--dt", "duration": "--time",
          "excitation.duration": "--time", "output_rate": "--rate", "excitation.seed": "--seed",
          "method": "--method", "every": "--rate"}


def _rms(x) -> list[float]:
    """Column RMS of finite histories, scaled by the column's peak first: an unstable run's
    last samples reach 1e200, whose squares overflow to inf (and inf is not JSON)."""
    import numpy as np

    peak = np.max(np.abs(x), axis=0) if len(x) else np.zeros(x.shape[1])
    safe = np.where(peak > 0.0, peak, 1.0)
    return [float(v) for v in peak * np.sqrt(np.mean((x / safe) ** 2, axis=0))] if len(x) else \
        [0.0] * x.shape[1]
