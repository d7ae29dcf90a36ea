"""Both presets' operating ranges converge point by point, for both bush models (docs/model.md §1).

Every point is solved alone (no guess from a neighbour, as ``wlbfmu point`` does), over the
whole grid of each preset's range:

- ``rig``: specific pressure 0.05–0.35 MPa (W = p · 2 R_B L, 7 values) × 5–250 r/min
  (10 speeds), the rig programme's steps (0.2 and 0.3 MPa at 20–180 r/min) among them;
- ``table1``: 500–8000 N (16 loads, linear) × 10–2000 r/min (24 speeds, log-spaced), the grid
  of the FMU's default table.

One test per load row, so that a failure names its row; the row's speeds are walked inside.
``benchmarks/bench_convergence.py`` and ``benchmarks/bench_grid_table1.py`` time the same walks.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver import FilmProblem, OperatingPoint, solve_point
from wlbfmu.config import load_config

# The load balance the equilibrium is asked for (solver.params.Tolerances.force, docs/model.md §1).
FORCE_TOL = 1e-4

RIG_PRESSURES_MPA = (0.05, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35)
RIG_SPEEDS_RPM = (5.0, 20.0, 40.0, 60.0, 80.0, 110.0, 140.0, 180.0, 215.0, 250.0)
TABLE1_LOADS_N = tuple(np.linspace(500.0, 8000.0, 16))
TABLE1_SPEEDS_RPM = tuple(np.geomspace(10.0, 2000.0, 24))
MODELS = ("winkler", "ifm")


@pytest.fixture(scope="module")
def problems():
    """One discretisation per (preset, model), built on first use (the influence operator is
    per configuration, not per point)."""
    cache: dict[tuple[str, str], tuple] = {}

    def get(preset: str, model: str):
        if (preset, model) not in cache:
            bearing = load_config(preset=preset, overrides={"bush.deformation": model})
            cache[preset, model] = (bearing, FilmProblem(bearing))
        return cache[preset, model]

    return get


def _check_point(bearing, problem, load: float, rpm: float) -> None:
    """One point alone: the load balanced from no guess, with a converged film."""
    r = solve_point(bearing, OperatingPoint.from_rpm(load, rpm), problem=problem)
    eq = r.equilibrium
    where = f"W = {load:.1f} N, n = {rpm:.2f} r/min"
    assert eq.success, where
    assert eq.film.success, where
    assert eq.film.residual <= bearing.tolerances.reynolds, where
    # Force balance recomputed from the returned film, not the solver's own residual.
    total = eq.film.film_force + eq.film.contact_force + np.array([load, 0.0])
    assert np.linalg.norm(total) / load <= FORCE_TOL, where
    assert np.all(eq.film.p_h >= 0.0), where
    # The film returned is the film at this speed and position: solved again there, from its own
    # pressure, it converges and carries the same force (a film converged at another speed
    # would not; a speed continuation once returned one, 3.6 r/min for the rig's 110).
    again = problem.solve(eq.position, OperatingPoint.from_rpm(load, rpm).speed,
                          p0=eq.film.p_h[:, :problem.grid.rows], s0=eq.film.shift)
    assert again.success, where
    assert np.linalg.norm(again.film_force - eq.film.film_force) / load <= FORCE_TOL, where
    assert np.all(np.isfinite(r.coefficients.k)), where
    assert np.all(np.isfinite(r.coefficients.b)), where


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("p_mpa", RIG_PRESSURES_MPA)
def test_rig_row_converges_point_by_point(problems, model, p_mpa):
    bearing, problem = problems("rig", model)
    load = p_mpa * 1e6 * 2.0 * bearing.geometry.radius * bearing.geometry.length
    for rpm in RIG_SPEEDS_RPM:
        _check_point(bearing, problem, load, rpm)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("load", TABLE1_LOADS_N, ids=[f"{w:.0f}N" for w in TABLE1_LOADS_N])
def test_table1_row_converges_point_by_point(problems, model, load):
    bearing, problem = problems("table1", model)
    for rpm in TABLE1_SPEEDS_RPM:
        _check_point(bearing, problem, load, rpm)
