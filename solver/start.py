"""Starting positions of the equilibrium search (:mod:`solver.equilibrium`).

- :func:`ocvirk_guess`: the short-bearing (Ocvirk) position, capped at ε = 0.95 (docs/model.md §12);
- :func:`dry_contact_guess`: the position at which the dry bearing's asperity contact alone
  carries the load, the start for a soft bush (the rig's rubber: e/C ≈ 1.3–4.9), where the
  short-bearing start is many Newton steps away.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg as spla
from scipy.optimize import brentq

from .errors import EquilibriumConvergenceError
from .params import Bearing, OperatingPoint
from .reynolds import FilmProblem

__all__ = ["dry_contact_guess", "ocvirk_guess"]

EPS_MIN = 1e-6  # smallest eccentricity ratio of the short-bearing start's root search
# Dry-contact start (soft bushes): position to DRY_XTOL × C, the influence bush's non-local shift
# to DRY_TOL × σ (a start only; the film solve converges it), searched up to e/C = 50.
DRY_XTOL = 1e-3
DRY_TOL = 1e-3
DRY_MAX_NEWTON = 20
DRY_MAX_ECCENTRICITY = 50.0


def ocvirk_guess(bearing: Bearing, op: OperatingPoint) -> np.ndarray:
    """Starting position from the short-bearing (Ocvirk) load capacity (docs/model.md §12).

    ε is capped at 0.95 (the finite, grooved, rough bearing differs; this is only a start).
    The attitude angle follows the sense of rotation: positive speed turns the journal in +θ,
    and the thinnest film then lies ahead of the load line, at φ > 0.
    """
    g = bearing.geometry
    if op.speed == 0.0:
        return np.array([0.9 * g.clearance, 0.0])

    def load(eps: float) -> float:
        return _ocvirk_load(bearing, op.speed, eps)

    if load(0.95) < op.load:
        eps = 0.95
    elif load(EPS_MIN) >= op.load:
        # A load so light (below ~1e-4 N on Table 1) that even ε = EPS_MIN carries it: the
        # short-bearing load is linear in ε there.
        eps = EPS_MIN * op.load / load(EPS_MIN)
    else:
        eps = brentq(lambda e: load(e) - op.load, EPS_MIN, 0.95)
    phi = math.atan2(math.pi * math.sqrt(1 - eps**2), 4 * eps)
    phi = phi if op.speed > 0 else -phi
    return eps * g.clearance * np.array([math.cos(phi), math.sin(phi)])


def _ocvirk_load(bearing: Bearing, speed: float, eps: float) -> float:
    """Short-bearing (Ocvirk) load capacity at eccentricity ratio ``eps`` [N]."""
    g = bearing.geometry
    a = math.pi**2 * (1 - eps**2) + 16 * eps**2
    return (bearing.lubricant.viscosity * abs(speed) * g.radius * g.length**3 * eps * math.sqrt(a)
            / (4 * g.clearance**2 * (1 - eps**2) ** 2))


def _dry_contact(pr: FilmProblem, x: np.ndarray, s: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Asperity contact force [N] of the dry bearing (p_h = 0) at journal position ``x`` [m].

    Winkler bush: node by node. Influence bush: Newton on the non-local shift,
    s − N p_c(h(s)) = 0, with GMRES on I − N D (D = f dp_c/dh, FFT products only).
    Returns the force and the shift (None for Winkler).
    """
    hr = pr.rigid_film(x)
    zero = np.zeros_like(hr)
    if pr.influence is None:
        return pr.contact_force(pr._local(hr, zero)[0]), None
    shape = hr.shape
    s = np.zeros(shape) if s is None else s.copy()
    for _ in range(DRY_MAX_NEWTON):
        h, pc, dpc, _ = pr._local(hr + s, zero)
        psi = s - pr.nonlocal_deformation(pc)
        if float(np.abs(psi).max()) <= DRY_TOL * pr.sigma:
            break
        d = dpc / (1.0 - pr.alpha * dpc)
        def matvec(v: np.ndarray, d: np.ndarray = d) -> np.ndarray:
            return v - pr.nonlocal_deformation(d * v.reshape(shape)).ravel()

        op = spla.LinearOperator((psi.size, psi.size), matvec=matvec, dtype=float)
        ds, _ = spla.gmres(op, -psi.ravel(), rtol=1e-3, atol=0.0, restart=40, maxiter=4)
        s = s + ds.reshape(shape)
    return pr.contact_force(h), s


def dry_contact_guess(pr: FilmProblem, load: float, beyond: float | None = None,
                      ) -> tuple[np.ndarray, np.ndarray | None] | None:
    """Journal position at which the asperity contact of the dry bearing alone carries ``load``.

    On the load line (attitude 0): the start for a soft bush, where the film carries a small
    part of the load at a journal position far beyond the clearance (e/C ≈ 3 on the rig), which
    the short-bearing start, capped at ε = 0.95, is many Newton steps away from.

    Parameters
    ----------
    pr : FilmProblem
    load : float
        W [N].
    beyond : float, optional
        Only a position beyond this eccentricity [m] is wanted: if the dry contact there already
        carries the load, return None after that one evaluation (the contact force grows with
        e along the load line, so the position lies inside). On a stiff bush that is every
        point: one dry contact instead of the eight or so of the search; on a soft one the
        search is the same as without ``beyond`` (one evaluation more).

    Returns
    -------
    (position, shift) or None
        position : ndarray (2,) [m]; shift : the influence bush's non-local deformation there
        (a start for the film solve), or None for the Winkler bush.
    """
    C = pr.bearing.geometry.clearance
    sigma = pr.bearing.surface.roughness
    state = {"s": None}

    def excess(e: float) -> float:
        f, state["s"] = _dry_contact(pr, np.array([e, 0.0]), state["s"])
        return -f[0] - load

    lo = max(0.0, C - 3.0 * sigma)
    hi = C + 2.0 * sigma
    # The search below is the same with or without ``beyond`` (its result does not depend on it).
    if beyond is not None and excess(beyond) >= 0.0:
        return None
    state["s"] = None
    while excess(hi) < 0.0:
        lo, hi = hi, C + 2.0 * (hi - C)
        if hi > DRY_MAX_ECCENTRICITY * C:
            raise EquilibriumConvergenceError(
                f"dry contact start at W={load:g} N: no position up to e/C = {DRY_MAX_ECCENTRICITY:g} "
                "carries the load", 0, math.inf, None)
    if excess(lo) >= 0.0:
        return np.array([lo, 0.0]), state["s"]
    e = brentq(excess, lo, hi, xtol=DRY_XTOL * C)
    excess(e)
    return np.array([e, 0.0]), state["s"]
