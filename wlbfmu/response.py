"""Time response of one operating point to the asperity excitation (docs/model.md §8–§9; Fig. 8)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from solver.constants import FRICTION_RANGE, RAD_S_PER_RPM
from solver.errors import InputError, check_finite
from solver.params import Bearing

if TYPE_CHECKING:
    from solver.excitation import Excitation
    from solver.response import Response
    from solver.results import PointResult

__all__ = ["PointResponse", "plot_response", "point_response", "response_to_csv"]

DOF = ("xi", "kappa", "zeta")


@dataclass(frozen=True, eq=False)
class PointResponse:
    """A point, its excitation and its forced response.

    Attributes
    ----------
    point : PointResult
    mu : float
        μ_c [-].
    excitation : Excitation
        q(t) [m].
    response : Response
        Displacement [m], velocity [m/s], acceleration [m/s²] of (ξ, κ, ζ).
    """

    point: PointResult
    mu: float
    excitation: Excitation
    response: Response


def point_response(load_N: float, speed_rpm: float, bearing: Bearing | None = None, mu: float | None = None,
                   duration: float = 2.0, dt: float = 1e-6, method: str = "exact", seed: int = 0,
                   output_rate: float = 10e3) -> PointResponse:
    """Solve a point and its response to q(t) from the FRA PSD.

    Parameters
    ----------
    load_N, speed_rpm : float
        W [N], n [r/min].
    bearing : Bearing, optional
    mu : float, optional
        μ_c [-] (default: the bearing's ``dynamics.friction``).
    duration : float
        Simulated time [s] (the excitation record has this length; Table 2 uses 2 s).
    dt : float
        Integration step [s] (1 µs as the paper; the exact path is exact at any step).
    method : {"exact", "rk4"}
    seed : int
        Seed of the excitation phases (the same seed reproduces a run exactly).
    output_rate : float
        Rate of the stored samples [Hz] (decimation of the 1/dt steps).
    """
    from solver.excitation import MAX_DURATION_S, ExcitationSpec, asperity_excitation
    from solver.response import forcing_direction, simulate
    from solver.stability import system_matrices
    from wlbfmu.point import operating_point

    bearing = bearing if bearing is not None else Bearing()
    mu_c = bearing.dynamics.friction if mu is None else check_finite("mu", mu, *FRICTION_RANGE)
    check_finite("output_rate", output_rate, 0.0, 1e9, lo_open=True, unit="Hz")
    dt = check_finite("dt", dt, 0.0, 1e-2, lo_open=True, unit="s")
    # Checked against each other before the point solve, in these names (the march checked them
    # after it, as "every" and "excitation.duration", with a bound pointing the wrong way).
    duration = check_finite("duration", duration, 0.0, MAX_DURATION_S, lo_open=True, unit="s")
    if dt > duration:
        raise InputError("dt", dt, f"a step no longer than the duration, {duration:g} s")
    if output_rate * duration < 1.0:
        raise InputError("output_rate", output_rate, f"a rate ≥ 1/duration = {1.0 / duration:g} Hz (a "
                         "sample after t = 0)")
    point = operating_point(load_N, speed_rpm, bearing)
    exc = asperity_excitation(ExcitationSpec(duration=duration, seed=seed))
    c = point.coefficients
    kc, phi = point.contact_stiffness, point.equilibrium.attitude
    M, C, K = system_matrices(c.k, c.b, kc, phi, bearing.dynamics, mu_c)
    every = max(1, round(1.0 / (output_rate * dt)))
    force = forcing_direction(kc, phi, mu_c, bearing.dynamics.bush_coupling)
    resp = simulate(M, C, K, force, exc.q_closed, exc.spec.rate, dt=dt, method=method, every=every,
                    duration=duration)
    return PointResponse(point, mu_c, exc, resp)


def response_to_csv(pr: PointResponse, path: str | Path) -> Path:
    """CSV of t [s], q [m] and x, v, a of ξ, κ, ζ [m, m/s, m/s²] at the stored samples."""
    r = pr.response
    path = Path(path)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "q_m", *(f"x_{d}_m" for d in DOF), *(f"v_{d}_m_per_s" for d in DOF),
                    *(f"a_{d}_m_per_s2" for d in DOF)])
        for i in range(r.t.size):
            w.writerow([f"{r.t[i]:.7g}", f"{r.q[i]:.6e}", *(f"{v:.6e}" for v in r.displacement[i]),
                        *(f"{v:.6e}" for v in r.velocity[i]), *(f"{v:.6e}" for v in r.acceleration[i])])
    return path


def plot_response(pr: PointResponse, path: str | Path) -> Path:
    """Velocity and acceleration of ξ, κ, ζ vs time (as the paper's Fig. 8)."""
    import numpy as np

    # A run that overflowed ends near 1e300, where the log axis's own exp overflows as it
    # scales and draws (a RuntimeWarning on the user's terminal; the figure is unaffected).
    with np.errstate(over="ignore"):
        return _draw_response(pr, path)


def _draw_response(pr: PointResponse, path: str | Path) -> Path:
    import numpy as np
    from matplotlib.figure import Figure

    r = pr.response
    fig = Figure(figsize=(10, 7))
    axs = fig.subplots(3, 2, sharex=True)
    # The linear response of an unstable point grows as exp(λ_max t) (docs/model.md §9): show |v|, |a|
    # on a log axis, where the growth is a straight envelope of slope λ_max.
    grows = r.lambda_max > 0
    for j, name in enumerate(("ξ", "κ", "ζ")):
        for col, hist, sym, unit in ((0, r.velocity, "v", "m/s"), (1, r.acceleration, "a", "m/s²")):
            y = np.abs(hist[:, j]) if grows else hist[:, j]
            axs[j, col].plot(r.t, y, lw=0.5, color=f"C{col}")
            axs[j, col].set_ylabel(f"|{sym}_{name}| [{unit}]" if grows else f"{sym}_{name} [{unit}]")
            if grows:
                axs[j, col].set_yscale("log")
    for ax in axs[-1]:
        ax.set_xlabel("t [s]")
    p = pr.point
    verdict = "unstable" if r.lambda_max > 0 else "stable"
    fig.suptitle(f"W = {p.load:g} N, n = {p.speed / RAD_S_PER_RPM:g} r/min, μ_c = {pr.mu:g}: "
                 f"λ_max = {r.lambda_max:.4g} 1/s ({verdict}); q rms {pr.excitation.rms * 1e6:.3g} µm, "
                 f"{r.method}, Δt = {r.dt:g} s", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path
