"""Journal position at which film and contact forces balance the load (MODEL.md §1 step 2).

Newton's method on the journal centre (e_ξ, e_κ), in Cartesian coordinates (no singularity at
ε = 0, and ε ≥ 1 is allowed once the bush deforms and the asperities touch). The Jacobian is the
exact derivative of film + contact force from the linearised film (the same solve that gives
the water-film coefficients), so the iteration converges quadratically near the solution; steps
are limited to a fraction of C and backtracked when the force residual grows.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from scipy.optimize import brentq

from .errors import EquilibriumConvergenceError
from .params import Bearing, OperatingPoint
from .results import Equilibrium
from .reynolds import FilmProblem, FilmState

logger = logging.getLogger(__name__)

__all__ = ["ocvirk_guess", "solve_equilibrium"]

MAX_STEP = 0.25  # largest Newton step, in units of C
MAX_BACKTRACK = 6


def ocvirk_guess(bearing: Bearing, op: OperatingPoint) -> np.ndarray:
    """Starting position from the short-bearing (Ocvirk) load capacity (MODEL.md §12).

    ε is capped at 0.95 (the finite, grooved, rough bearing differs; this is only a start).
    The attitude angle follows the sense of rotation: positive speed turns the journal in +θ,
    and the thinnest film then lies ahead of the load line, at φ > 0.
    """
    g = bearing.geometry
    omega = abs(op.speed)
    if omega == 0.0:
        return np.array([0.9 * g.clearance, 0.0])

    def load(eps: float) -> float:
        a = math.pi**2 * (1 - eps**2) + 16 * eps**2
        return (bearing.lubricant.viscosity * omega * g.radius * g.length**3 * eps * math.sqrt(a)
                / (4 * g.clearance**2 * (1 - eps**2) ** 2))

    eps = 0.95 if load(0.95) < op.load else brentq(lambda e: load(e) - op.load, 1e-6, 0.95)
    phi = math.atan2(math.pi * math.sqrt(1 - eps**2), 4 * eps)
    phi = phi if op.speed > 0 else -phi
    return eps * g.clearance * np.array([math.cos(phi), math.sin(phi)])


def _residual(st: FilmState, load: float) -> np.ndarray:
    return st.film_force + st.contact_force + np.array([load, 0.0])


def solve_equilibrium(bearing: Bearing, op: OperatingPoint, guess: Equilibrium | None = None,
                      problem: FilmProblem | None = None) -> tuple[Equilibrium, FilmState]:
    """Find the journal position where film + contact forces balance the load W.

    Parameters
    ----------
    bearing : Bearing
    op : OperatingPoint
    guess : Equilibrium, optional
        A nearby solution (warm start: its position and, on the same grid, its pressure).
    problem : FilmProblem, optional
        Reuse a discretisation of ``bearing``.

    Returns
    -------
    Equilibrium, FilmState
        The record and the final film state (for coefficients).

    Raises
    ------
    EquilibriumConvergenceError
        With the last :class:`Equilibrium` (``success=False``) as ``reached``.
    """
    pr = problem if problem is not None else FilmProblem(bearing)
    C = bearing.geometry.clearance
    W = op.load
    tol = bearing.tolerances.force
    p0 = None
    if guess is not None:
        x = np.array(guess.position, dtype=float)
        ph = guess.film.p_h
        if ph.shape[0] == pr.grid.n_theta and ph.shape[1] == pr.grid.y.size:
            p0 = ph[:, :pr.grid.rows]
    else:
        x = ocvirk_guess(bearing, op)
    total_film_its = 0
    st = pr.solve(x, op.speed, p0=p0)
    total_film_its += st.iterations
    if not st.success and p0 is not None:
        logger.debug("equilibrium at W=%g N, speed=%g rad/s: warm-started film solve failed, "
                     "solving from the cold start", W, op.speed)
        st = pr.solve(x, op.speed)
        total_film_its += st.iterations
    r = _residual(st, W)
    res = float(np.linalg.norm(r)) / W
    it = 0
    maxit = bearing.tolerances.max_equilibrium_iterations
    while st.success and res > tol and it < maxit:
        it += 1
        jac = st.force_jacobian()
        try:
            dx = -np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            dx = np.full(2, np.nan)
        if not np.all(np.isfinite(dx)):
            # No stiffness yet (e.g. zero speed, journal clear of the bush): move along the
            # unbalanced force, towards where the bearing pushes back.
            logger.debug("equilibrium at W=%g N, speed=%g rad/s, iteration %d: singular force "
                         "Jacobian, stepping along the unbalanced force", W, op.speed, it)
            dx = r / np.linalg.norm(r) * MAX_STEP * C
        n = float(np.linalg.norm(dx))
        if n > MAX_STEP * C:
            dx *= MAX_STEP * C / n
        for _ in range(MAX_BACKTRACK + 1):
            trial = pr.solve(x + dx, op.speed, p0=st.p)
            total_film_its += trial.iterations
            if not trial.success:
                trial = pr.solve(x + dx, op.speed)
                total_film_its += trial.iterations
            r_t = _residual(trial, W)
            res_t = float(np.linalg.norm(r_t)) / W
            if trial.success and res_t < res:
                break
            dx *= 0.5
        logger.debug("equilibrium it %d: e/C = (%.4f, %.4f), residual %.3g -> %.3g, film %s (%d its, %.2g)",
                     it, *((x + dx) / C), res, res_t, trial.success, trial.iterations, trial.residual)
        if not trial.success:
            st = trial
            break
        x, st, r, res = x + dx, trial, r_t, res_t
    eq = _record(bearing, op, st, it, total_film_its, res, bool(st.success and res <= tol))
    if not eq.success:
        why = "film solve failed" if not st.success else "load balance not reached"
        raise EquilibriumConvergenceError(
            f"equilibrium at W={W:g} N, speed={op.speed:g} rad/s: {why}", it, res, eq)
    return eq, st


def _record(bearing: Bearing, op: OperatingPoint, st: FilmState, it: int, film_its: int,
            res: float, success: bool) -> Equilibrium:
    C = bearing.geometry.clearance
    x = st.position
    fc = st.contact_force
    contact = float(np.linalg.norm(fc))
    frac = contact / op.load
    sol = st.solution()
    return Equilibrium(
        position=x.copy(), eccentricity=float(np.hypot(*x) / C), attitude=float(math.atan2(x[1], x[0])),
        film=sol, h_min=float(sol.h.min()), contact_load=contact, contact_fraction=frac,
        max_contact_pressure=float(sol.p_c.max()), max_film_pressure=float(sol.p_h.max()),
        regime=bearing.regime.classify(frac), iterations=it, reynolds_iterations=film_its,
        residual=res, success=success,
    )
