"""One operating point: equilibrium, water-film coefficients and contact stiffness."""

from __future__ import annotations

import time

from .coefficients import film_coefficients
from .equilibrium import solve_equilibrium
from .errors import check_type
from .params import Bearing, OperatingPoint
from .results import PointResult
from .reynolds import FilmProblem

__all__ = ["solve_point"]


def solve_point(bearing: Bearing, op: OperatingPoint, guess: PointResult | None = None,
                problem: FilmProblem | None = None) -> PointResult:
    """Solve one operating point (docs/model.md §1 steps 1–4).

    Parameters
    ----------
    bearing : Bearing
    op : OperatingPoint
    guess : PointResult, optional
        A neighbouring point's result to warm-start from.
    problem : FilmProblem, optional
        Discretisation of ``bearing`` to reuse (sweeps).

    Returns
    -------
    PointResult

    Raises
    ------
    EquilibriumConvergenceError
        When no balance was found.
    """
    check_type("bearing", bearing, Bearing, "a Bearing")
    check_type("op", op, OperatingPoint, "an OperatingPoint (OperatingPoint.from_rpm(load, rpm))")
    if guess is not None:
        check_type("guess", guess, PointResult, "a PointResult or None")
    t0 = time.perf_counter()
    pr = problem if problem is not None else FilmProblem(bearing)
    eq, st = solve_equilibrium(bearing, op, None if guess is None else guess.equilibrium, pr)
    coeffs = film_coefficients(st, "linear")
    kc = st.contact_stiffness()
    return PointResult(load=op.load, speed=op.speed, equilibrium=eq, coefficients=coeffs,
                       contact_stiffness=kc, seconds=time.perf_counter() - t0,
                       viscous_friction=st.viscous_friction())
