"""One steady operating point: equilibrium, film coefficients and contact stiffness."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from solver.constants import FRICTION_RANGE, LOAD_RANGE_N, RAD_S_PER_RPM, SPEED_RANGE_RPM
from solver.errors import check_finite, check_type
from solver.params import Bearing, OperatingPoint
from solver.results import PointResult

if TYPE_CHECKING:
    from solver.stability import Modes

__all__ = [
    "POINT_UNITS", "modes_to_dict", "operating_point", "operating_point_modes", "point_to_dict",
]

#: Unit of every numeric entry of :func:`point_to_dict` ("-" = dimensionless).
POINT_UNITS = {
    "load": "N",
    "speed_rpm": "r/min",
    "eccentricity": "-",
    "attitude_deg": "deg",
    "h_min": "m",
    "contact_load": "N",
    "contact_fraction": "-",
    "max_contact_pressure": "Pa",
    "max_film_pressure": "Pa",
    "film_force": "N",
    "k": "N/m",
    "b": "N*s/m",
    "k_c": "N/m",
    "viscous_friction": "N",
    "iterations": "-",
    "reynolds_iterations": "-",
    "residual": "-",
    "seconds": "s",
    "mu": "-",
    "eigenvalues": "1/s",
    "lambda_max": "1/s",
    "frequency_hz": "Hz",
}


def operating_point(
    load_N: float,
    speed_rpm: float,
    bearing: Bearing | None = None,
    guess: PointResult | None = None,
) -> PointResult:
    """Solve one steady operating point.

    Parameters
    ----------
    load_N : float
        External radial load W [N], > 0.
    speed_rpm : float
        Journal speed n [r/min], positive in the sense of rotation (θ from ξ towards κ).
    bearing : Bearing, optional
        Configuration (default: ``Bearing()``, the ``table1`` preset); see :func:`load_config`.
    guess : PointResult, optional
        A nearby solution to start the equilibrium search from (continuation along a sweep).

    Returns
    -------
    PointResult

    Raises
    ------
    InputError
        ``load`` or ``speed`` out of range, or an invalid bearing.
    ConvergenceError
        The film or equilibrium solve did not converge.
    """
    load = check_finite("load", load_N, *LOAD_RANGE_N, lo_open=True, unit="N")
    rpm = check_finite("speed", speed_rpm, *SPEED_RANGE_RPM, unit="r/min")
    if bearing is not None:
        check_type("bearing", bearing, Bearing, "a Bearing (wlbfmu.load_config(preset=...))")
    from solver import solve_point  # the numerical core (numba) loads on first use

    op = OperatingPoint.from_rpm(load, rpm)
    return solve_point(bearing if bearing is not None else Bearing(), op, guess)


def operating_point_modes(result: PointResult, bearing: Bearing | None = None,
                          mu: float | None = None) -> Modes:
    """Eigen-analysis of a point from :func:`operating_point`, given its bearing configuration,
    at μ_c = ``mu`` (default: the bearing's ``friction.mu``), with ``mu`` checked.

    The user-facing face of :func:`solver.stability.point_modes`, which takes the configuration's
    ``dynamics`` block and an unchecked friction coefficient.

    Parameters
    ----------
    result : PointResult
    bearing : Bearing, optional
        Supplies masses, k_s and δ (default ``Bearing()``).
    mu : float, optional
        Boundary friction coefficient μ_c [-], in [0, 2].
    """
    from solver.stability import point_modes as _modes

    check_type("result", result, PointResult, "a PointResult (wlbfmu.operating_point)")
    if bearing is not None:
        check_type("bearing", bearing, Bearing, "a Bearing (wlbfmu.load_config(preset=...))")
    dyn = (bearing if bearing is not None else Bearing()).dynamics
    return _modes(result, dyn, None if mu is None else check_finite("mu", mu, *FRICTION_RANGE))


def modes_to_dict(modes: Modes, mu: float) -> dict[str, Any]:
    """``mu``, ``eigenvalues`` as ``[[re, im], ...]`` [1/s], ``lambda_max`` [1/s],
    ``frequency_hz`` and ``stable``."""
    return {
        "mu": _num(mu),
        "eigenvalues": [[_num(t.real), _num(t.imag)] for t in modes.eigenvalues],
        "lambda_max": _num(modes.lambda_max),
        "frequency_hz": _num(modes.frequency),
        "stable": bool(modes.stable),
    }


def _num(x: Any) -> float | None:
    """A JSON-ready float (``None`` for NaN or infinity)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _matrix(m: Any) -> list[list[float | None]]:
    return [[_num(v) for v in row] for row in m]


def point_to_dict(result: PointResult, modes: Modes | None = None, mu: float | None = None
                  ) -> dict[str, Any]:
    """Flatten a point result into JSON-ready values (SI, attitude in degrees).

    Parameters
    ----------
    result : PointResult
    modes : Modes, optional
        Its eigen-analysis (:func:`operating_point_modes`), adding the keys of :func:`modes_to_dict`.
    mu : float, optional
        The μ_c ``modes`` was computed at.

    Returns
    -------
    dict
        Keys of :data:`POINT_UNITS` plus ``regime``, ``converged``, ``notes`` (where the result
        lies outside the model's assumptions: :attr:`solver.results.Equilibrium.notes`),
        ``stable`` (with ``modes``) and ``units`` (the unit of each numeric key). 2×2 matrices
        are ``[[ξξ, ξκ], [κξ, κκ]]``; ``film_force`` is ``[ξ, κ]``.
        Non-finite numbers become ``None``.
    """
    check_type("result", result, PointResult, "a PointResult (wlbfmu.operating_point)")
    eq = result.equilibrium
    d = {
        "load": _num(result.load),
        "speed_rpm": _num(result.speed / RAD_S_PER_RPM),
        "eccentricity": _num(eq.eccentricity),
        "attitude_deg": _num(math.degrees(eq.attitude)),
        "h_min": _num(eq.h_min),
        "contact_load": _num(eq.contact_load),
        "contact_fraction": _num(eq.contact_fraction),
        "max_contact_pressure": _num(eq.max_contact_pressure),
        "max_film_pressure": _num(eq.max_film_pressure),
        "film_force": [_num(v) for v in eq.film.film_force],
        "k": _matrix(result.coefficients.k),
        "b": _matrix(result.coefficients.b),
        "k_c": _num(result.contact_stiffness),
        "viscous_friction": _num(result.viscous_friction),
        "regime": str(eq.regime),
        "converged": bool(result.success),
        "iterations": int(eq.iterations),
        "reynolds_iterations": int(eq.reynolds_iterations),
        "residual": _num(eq.residual),
        "seconds": _num(result.seconds),
        "notes": list(eq.notes),
    }
    if modes is not None:
        d.update(modes_to_dict(modes, math.nan if mu is None else mu))
    units = {k: u for k, u in POINT_UNITS.items() if k in d}
    d["units"] = units
    return d
