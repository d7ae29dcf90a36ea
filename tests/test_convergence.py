"""The rig's operating range converges point by point, for both bush models (docs/model.md §1).

Every point is solved alone (no guess from a neighbour, as ``wlbfmu point`` does). The walk
covers the rig programme (0.2 and 0.3 MPa at 20–180 r/min) and the corners of the range
0.05–0.35 MPa × 5–250 r/min; ``benchmarks/bench_convergence.py`` walks the whole 7 × 10 grid.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver import FilmProblem, OperatingPoint, solve_point
from wlbfmu.config import load_config

# The load balance the equilibrium is asked for (solver.params.Tolerances.force, docs/model.md §1).
FORCE_TOL = 1e-4

PROGRAMME = [(p, n) for p in (0.2, 0.3) for n in (20.0, 40.0, 60.0, 80.0, 110.0, 140.0, 180.0)]
CORNERS = [(p, n) for p in (0.05, 0.35) for n in (5.0, 250.0)]


@pytest.fixture(scope="module", params=["winkler", "ifm"])
def rig(request):
    bearing = load_config(preset="rig", overrides={"bush.deformation": request.param})
    return bearing, FilmProblem(bearing)


@pytest.mark.slow
@pytest.mark.parametrize(("p_mpa", "rpm"), PROGRAMME + CORNERS)
def test_rig_point_converges_alone(rig, p_mpa, rpm):
    """Each point balances the load, from no guess, with a converged film."""
    bearing, problem = rig
    load = p_mpa * 1e6 * 2.0 * bearing.geometry.radius * bearing.geometry.length
    r = solve_point(bearing, OperatingPoint.from_rpm(load, rpm), problem=problem)
    eq = r.equilibrium
    assert eq.success
    assert eq.film.success
    assert eq.film.residual <= bearing.tolerances.reynolds
    # Force balance recomputed from the returned film, not the solver's own residual.
    total = eq.film.film_force + eq.film.contact_force + np.array([load, 0.0])
    assert np.linalg.norm(total) / load <= FORCE_TOL
    assert np.all(eq.film.p_h >= 0.0)
    assert np.all(np.isfinite(r.coefficients.k))
    assert np.all(np.isfinite(r.coefficients.b))
