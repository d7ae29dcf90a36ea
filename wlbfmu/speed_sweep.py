"""Speed sweeps (the paper's Fig. 16): λ_max, contact load and k_c vs speed at each load,
with the critical and lift-off speeds located; their JSON object, CSV and plot.

Speeds are in r/min at this edge and rad/s in :mod:`solver.sweep`.
"""

from __future__ import annotations

import csv
import itertools
import math
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from solver.constants import FRICTION_RANGE, LOAD_RANGE_N, RAD_S_PER_RPM, SPEED_RANGE_RPM
from solver.errors import InputError, check_finite
from solver.params import Bearing
from solver.sweep import SpeedScan, SpeedScanTask, run_lines, scan_speed

__all__ = ["plot_speed_sweep", "speed_sweep", "speed_sweep_to_csv", "speed_sweep_to_dict"]


def speed_sweep(bearing: Bearing, loads: Sequence[float], speeds_rpm: Sequence[float], mu: float,
                pool: Executor | None = None,
                progress: Callable[[int, int], None] | None = None) -> list[SpeedScan]:
    """λ_max, contact load and k_c vs speed at each load, with critical and lift-off speeds.

    Parameters
    ----------
    bearing : Bearing
    loads : sequence of float
        W [N].
    speeds_rpm : sequence of float
        Rising grid [r/min] that the crossings are bracketed on.
    mu : float
        μ_c [-].
    """
    # Checked here, in the caller's units (the scan checks rad/s, and an empty list of loads
    # returned an empty sweep)
    if not isinstance(bearing, Bearing):
        raise InputError("bearing", type(bearing).__name__, "a Bearing (wlbfmu.load_config)")
    loads = _numbers("loads", loads, LOAD_RANGE_N, "N", lo_open=True, least=1)
    speeds = _numbers("speeds_rpm", speeds_rpm, SPEED_RANGE_RPM, "r/min", least=2)
    if any(b <= a for a, b in itertools.pairwise(speeds)):  # as the solver's scan needs
        raise InputError("speeds_rpm", speeds, "strictly rising speeds in r/min")
    mu = check_finite("mu", mu, *FRICTION_RANGE)
    tasks = [SpeedScanTask(bearing, w, tuple(s * RAD_S_PER_RPM for s in speeds), mu) for w in loads]
    return run_lines(tasks, pool, progress, task=scan_speed)  # type: ignore[arg-type]


def _numbers(name: str, values: Any, valid: tuple[float, float], unit: str, *, least: int,
             lo_open: bool = False) -> list[float]:
    """``values`` as floats, each in ``valid`` [unit], at least ``least`` of them."""
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise InputError(name, values, f"a sequence of numbers in {unit}")
    out = [check_finite(f"{name}[{i}]", v, *valid, lo_open=lo_open, unit=unit) for i, v in enumerate(values)]
    if len(out) < least:
        raise InputError(name, list(values), f"at least {least} value{'s' if least > 1 else ''} in {unit}")
    return out


def _rpm_list(crossings) -> float | list[float] | None:
    v = [c.speed / RAD_S_PER_RPM for c in crossings]
    return None if not v else (v[0] if len(v) == 1 else v)


def speed_sweep_to_dict(scans: list[SpeedScan]) -> dict[str, Any]:
    """The ``sweep speed --json`` object: ``loads``, ``critical_speed_rpm``,
    ``liftoff_speed_rpm`` (one entry per load: a number, a list where several, or null), and the
    curves."""
    def num(x: float) -> float | None:
        return float(x) if math.isfinite(x) else None

    return {
        "loads": [s.load for s in scans],
        "mu": scans[0].friction if scans else None,
        "critical_speed_rpm": [_rpm_list(s.critical) for s in scans],
        "liftoff_speed_rpm": [_rpm_list(s.liftoff) for s in scans],
        "crossings_converged": [all(c.converged for c in (*s.critical, *s.liftoff)) for s in scans],
        "curves": [{
            "load": s.load,
            "speed_rpm": [p.speed / RAD_S_PER_RPM for p in s.points],
            "lambda_max": [num(p.lambda_max[0]) for p in s.points],
            "contact_load": [num(p.contact_load) for p in s.points],
            "contact_fraction": [num(p.contact_fraction) for p in s.points],
            "k_c": [num(p.contact_stiffness) for p in s.points],
            "converged": [p.converged for p in s.points],
            "notes": [list(p.notes) for p in s.points],  # outside the model's assumptions
        } for s in scans],
        "units": {"loads": "N", "critical_speed_rpm": "r/min", "liftoff_speed_rpm": "r/min",
                  "speed_rpm": "r/min", "lambda_max": "1/s", "contact_load": "N", "k_c": "N/m"},
    }


def speed_sweep_to_csv(scans: list[SpeedScan], path: str | Path) -> Path:
    """One row per (load, speed) grid point."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["load_n", "speed_rpm", "lambda_max_1_per_s", "contact_load_n", "contact_fraction",
                    "k_c_n_per_m", "h_min_m", "regime", "converged", "message", "notes"])
        for s in scans:
            for p in s.points:
                w.writerow([s.load, f"{p.speed / RAD_S_PER_RPM:.6g}", f"{p.lambda_max[0]:.6g}",
                            f"{p.contact_load:.6g}", f"{p.contact_fraction:.6g}",
                            f"{p.contact_stiffness:.6g}", f"{p.h_min:.6g}", p.regime, p.converged, p.message,
                            "; ".join(p.notes)])
    return path


def plot_speed_sweep(scans: list[SpeedScan], path: str | Path) -> Path:
    """λ_max, contact load and k_c vs speed (as the paper's Fig. 16), crossings marked."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 8))
    axs = fig.subplots(3, 1, sharex=True)
    for s in scans:
        rpm = np.array([p.speed / RAD_S_PER_RPM for p in s.points])
        lam = np.array([p.lambda_max[0] for p in s.points])
        line, = axs[0].plot(rpm, lam, "o-", ms=3, label=f"W = {s.load:g} N")
        axs[1].plot(rpm, [p.contact_load for p in s.points], "o-", ms=3, color=line.get_color())
        # k_c falls by decades towards lift-off; floor it at 1 N/m for the log axis
        kc = np.maximum([p.contact_stiffness for p in s.points], 1.0)
        axs[2].plot(rpm, kc, "o-", ms=3, color=line.get_color())
        marks = ((axs[0], s.critical, "critical", "--"), (axs[1], s.liftoff, "lift-off", ":"))
        for ax, crossings, what, ls in marks:
            for n in (c.speed / RAD_S_PER_RPM for c in crossings):
                ax.axvline(n, color=line.get_color(), ls=ls, lw=1)
                ax.annotate(f"{what} {n:.0f} r/min", (n, 0.0), fontsize=7, rotation=90, va="bottom",
                            color=line.get_color())
    axs[0].axhline(0.0, color="k", lw=0.8)
    axs[0].set_yscale("symlog", linthresh=10.0)
    axs[0].set_ylabel("λ_max [1/s]")
    axs[1].set_ylabel("contact load [N]")
    axs[2].set_ylabel("k_c [N/m] (floored at 1)")
    axs[2].set_yscale("log")
    axs[2].set_xscale("log")
    axs[2].set_xlabel("speed n [r/min]")
    axs[0].legend(fontsize=8)
    mu = scans[0].friction if scans else float("nan")
    axs[0].set_title(f"speed sweep, μ_c = {mu:g}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path
