"""Short-bearing (Ocvirk) limit, docs/model.md §12 (Friswell et al., Dynamics of Rotating Machines, 2010).

Smooth, rigid, ungrooved bearing with L/D = 1/8. The closed form is half-Sommerfeld; the solver
uses Reynolds (Swift–Stieber) cavitation, which docs/model.md §12 puts within ~2–4 % in load and ~5 % in
K, B at this L/D for ε = 0.3–0.7 (independent FDM).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import FilmProblem, OperatingPoint, solve_equilibrium

from .helpers import ocvirk, omega, short_bearing

LOAD_TOL = 0.05  # finite L/D = 1/8 vs the short-bearing limit: ~2–4 % (docs/model.md §12)
ATTITUDE_TOL_DEG = 2.0  # the same finite-length and cavitation difference, in attitude
INVARIANT_TOL = 0.10  # trace and determinant of K and B: ~5 % expected at L/D = 1/8 (docs/model.md §12)
RPM = 400.0


@pytest.fixture(scope="module")
def problem():
    return FilmProblem(short_bearing())


@pytest.mark.parametrize("eps", [0.3, 0.5, 0.7])
def test_load_attitude_and_coefficients(problem, eps):
    b = problem.bearing
    g = b.geometry
    w = omega(RPM)
    st = problem.solve(np.array([eps * g.clearance, 0.0]), w)
    assert st.success
    W = float(np.linalg.norm(st.film_force))
    W_ref, att_ref, K_ref, B_ref = ocvirk(eps, g.radius, g.length, g.clearance, b.lubricant.viscosity, w)
    assert W == pytest.approx(W_ref, rel=LOAD_TOL)
    # attitude: angle from the load direction (−F) to the displacement (+ξ here)
    load_dir = -st.film_force / W
    att = math.degrees(math.atan2(-load_dir[1], load_dir[0]))
    assert att == pytest.approx(att_ref, abs=ATTITUDE_TOL_DEG)
    k, bb = st.coefficients()
    K = k * g.clearance / W
    B = bb * g.clearance * w / W
    assert np.trace(K) == pytest.approx(np.trace(K_ref), rel=INVARIANT_TOL)
    assert np.linalg.det(K) == pytest.approx(np.linalg.det(K_ref), rel=INVARIANT_TOL)
    assert np.trace(B) == pytest.approx(np.trace(B_ref), rel=INVARIANT_TOL)
    assert np.linalg.det(B) == pytest.approx(np.linalg.det(B_ref), rel=INVARIANT_TOL)


def test_equilibrium_finds_the_ocvirk_eccentricity(problem):
    """Inverse problem: given the Ocvirk load at ε = 0.5, the equilibrium lands near ε = 0.5."""
    b = problem.bearing
    g = b.geometry
    w = omega(RPM)
    W_ref, att_ref, _, _ = ocvirk(0.5, g.radius, g.length, g.clearance, b.lubricant.viscosity, w)
    eq, _ = solve_equilibrium(b, OperatingPoint(W_ref, w), problem=problem)
    assert eq.success
    assert eq.regime == "hydrodynamic"  # smooth surface: no contact at all
    # load within 5 % ⇒ ε within a few per cent (dW/dε ~ W/ε(1−ε²) at ε = 0.5)
    assert eq.eccentricity == pytest.approx(0.5, rel=0.05)
    assert math.degrees(eq.attitude) == pytest.approx(att_ref, abs=ATTITUDE_TOL_DEG)
