"""Water-film coefficients: linearised fast path vs finite differences of the full solve
(docs/model.md §5)."""

from __future__ import annotations

import numpy as np
import pytest

from solver import (
    Bearing,
    Bush,
    FilmProblem,
    Grid,
    OperatingPoint,
    film_coefficients,
    solve_equilibrium,
)

FD_RTOL = 0.02  # docs/model.md §5: both methods agree within 2 % on the reference cases
# A thirtieth of the standard step: the ruptured set stays put for the small cross terms (b_ξκ at
# Table 3, against the linearised value: 6.5 % at 1e-3, 5.4 % at 3e-4, 2.1 % at 1e-4, 9e-6 at
# 3e-5 and at 1e-5 of C, i.e. converged once the rupture boundary no longer moves).
FINE_FD_STEP = 3e-5


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest deviation relative to the largest entry of the matrix (cross terms can be ~0)."""
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_table3_point(table3_equilibrium):
    _, st = table3_equilibrium
    lin = film_coefficients(st, "linear")
    fd = film_coefficients(st, "fd")
    assert lin.method == "linear"
    assert fd.method == "fd"
    np.testing.assert_allclose(lin.k, fd.k, rtol=FD_RTOL)
    # b_ξκ is 0.4 % of b_ξξ here; at the standard step the ruptured set moves and its difference
    # is 6.5 % of itself (0.03 % of the matrix), vanishing once the step is small enough for the
    # rupture boundary to stay put (FINE_FD_STEP). So: the matrix at the standard step, every
    # entry at the fine one.
    assert _max_rel(lin.b, fd.b) < FD_RTOL
    fine = film_coefficients(st, "fd", step=FINE_FD_STEP)
    np.testing.assert_allclose(lin.b, fine.b, rtol=FD_RTOL)


@pytest.mark.parametrize(("load", "rpm"), [(500.0, 1000.0), (2000.0, 100.0)])
def test_hydrodynamic_and_mixed_points(load, rpm):
    b = Bearing()
    _, st = solve_equilibrium(b, OperatingPoint.from_rpm(load, rpm), problem=FilmProblem(b))
    lin = film_coefficients(st, "linear")
    fd = film_coefficients(st, "fd")
    assert _max_rel(lin.k, fd.k) < FD_RTOL
    assert _max_rel(lin.b, fd.b) < FD_RTOL


def test_heavy_mixed_point_converges_with_step():
    """At 8000 N, 100 r/min (52 % of W on the asperities) the film is strongly nonlinear:
    the standard step (1e-3, docs/model.md §5) misses b_κξ by ~19 %; the difference falls with the step, as a
    truncation error must, and is within 2 % at 1e-4."""
    b = Bearing()
    _, st = solve_equilibrium(b, OperatingPoint.from_rpm(8000.0, 100.0), problem=FilmProblem(b))
    lin = film_coefficients(st, "linear")
    coarse = film_coefficients(st, "fd", step=1e-3)
    fine = film_coefficients(st, "fd", step=1e-4)
    assert _max_rel(lin.b, fine.b) < _max_rel(lin.b, coarse.b)
    assert _max_rel(lin.k, fine.k) < FD_RTOL
    assert _max_rel(lin.b, fine.b) < FD_RTOL


def test_bad_method_is_rejected(table3_equilibrium):
    from solver import InputError

    with pytest.raises(InputError, match="method"):
        film_coefficients(table3_equilibrium[1], "spline")


# The first-order prediction leaves an O(dx²) error: relative to the unmoved solution's O(dx),
# a multiple of dx/C (measured at 1e-3 C on 64 × 15: pressure 0.011–0.013, the influence bush's
# non-local deformation 0.042). Bounds with room for it:
PREDICTION_RATIO = 0.1  # at dx = 1e-3 C: a tenth of the error of no prediction
PREDICTION_ORDER = 0.2  # ratio at 1e-4 C over ratio at 1e-3 C; first order gives 0.1


@pytest.mark.parametrize("deformation", ["winkler", "ifm"])
def test_position_prediction_is_first_order(deformation):
    """``FilmState.predicted``, the warm start of the position search, against the film solved
    at x + dx (the reference, from the full nonlinear solve): its error falls with dx², so its
    ratio to the unmoved solution's error falls with dx. The influence bush's non-local
    deformation likewise."""
    b = Bearing(grid=Grid(64, 15), bush=Bush(deformation=deformation))
    _, st = solve_equilibrium(b, OperatingPoint.from_rpm(2500.0, 400.0))
    st.force_jacobian()
    C = b.geometry.clearance
    ratios = []
    for f in (1e-3, 1e-4):
        dx = np.array([1.0, -0.5]) * f * C
        ref = st.problem.solve(st.position + dx, st.speed, p0=st.p, s0=st.shift)
        assert ref.success
        p1, s1 = st.predicted(dx)
        r = [np.linalg.norm(p1 - ref.p) / np.linalg.norm(st.p - ref.p)]
        if deformation == "ifm":
            r.append(np.linalg.norm(s1 - ref.shift) / np.linalg.norm(st.shift - ref.shift))
        else:
            assert s1 is None
        ratios.append(np.array(r))
    assert np.all(ratios[0] <= PREDICTION_RATIO)
    assert np.all(ratios[1] <= PREDICTION_ORDER * ratios[0])
