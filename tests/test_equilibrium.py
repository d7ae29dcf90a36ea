"""Equilibrium over the operating range, warm starts, regimes, bad input."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from solver import (
    Bearing,
    Bush,
    EquilibriumConvergenceError,
    Grid,
    Grooves,
    InputError,
    OperatingPoint,
    Tolerances,
    solve_equilibrium,
    solve_point,
)

FORCE_TOL = 1e-4  # docs/model.md §1


@pytest.mark.parametrize(("load", "rpm"), [(500.0, 2000.0), (8000.0, 2000.0), (500.0, 10.0),
                                           (8000.0, 10.0), (4050.0, 400.0)])
def test_range_of_the_issue_converges(default_problem, load, rpm):
    """W = 500–8,000 N at n = 10–2,000 r/min on the default bearing (the paper's Table 1 range)."""
    eq, _ = solve_equilibrium(default_problem.bearing, OperatingPoint.from_rpm(load, rpm),
                              problem=default_problem)
    assert eq.success
    assert eq.residual <= FORCE_TOL
    assert eq.film.success
    assert eq.film.residual <= default_problem.bearing.tolerances.reynolds


def test_regimes_follow_speed(default_problem):
    """Light load at high speed is hydrodynamic; at zero speed the asperities carry W."""
    b = default_problem.bearing
    fast, _ = solve_equilibrium(b, OperatingPoint.from_rpm(500.0, 2000.0), problem=default_problem)
    slow, _ = solve_equilibrium(b, OperatingPoint.from_rpm(2000.0, 0.0), problem=default_problem)
    assert fast.regime == "hydrodynamic"
    assert fast.eccentricity < 1.0
    assert slow.regime == "boundary"
    assert slow.contact_load == pytest.approx(2000.0, rel=FORCE_TOL)
    assert slow.eccentricity > 1.0  # the bush deforms under the contact
    assert slow.h_min < slow.film.h.max()


def test_contact_share_falls_with_speed(default_problem):
    b = default_problem.bearing
    fractions = [solve_equilibrium(b, OperatingPoint.from_rpm(4050.0, n), problem=default_problem)[0]
                 .contact_fraction for n in (10.0, 100.0, 400.0, 2000.0)]
    assert all(a > b for a, b in itertools.pairwise(fractions))


def test_warm_start_needs_fewer_iterations(default_problem):
    b = default_problem.bearing
    cold = solve_point(b, OperatingPoint.from_rpm(2500.0, 400.0), problem=default_problem)
    warm = solve_point(b, OperatingPoint.from_rpm(2600.0, 400.0), guess=cold, problem=default_problem)
    fresh = solve_point(b, OperatingPoint.from_rpm(2600.0, 400.0), problem=default_problem)
    assert warm.equilibrium.reynolds_iterations < fresh.equilibrium.reynolds_iterations
    assert warm.equilibrium.eccentricity == pytest.approx(fresh.equilibrium.eccentricity, rel=1e-4)


def test_point_result_fields(default_problem):
    r = solve_point(default_problem.bearing, OperatingPoint.from_rpm(2500.0, 400.0), problem=default_problem)
    e = r.equilibrium
    assert r.success
    assert e.film.h.shape == (160, 41)
    assert e.film.p_h.shape == e.film.p_c.shape == e.film.h.shape
    assert math.isclose(e.h_min, float(e.film.h.min()))
    assert e.max_contact_pressure == pytest.approx(float(e.film.p_c.max()))
    assert r.coefficients.k.shape == (2, 2)
    assert r.contact_stiffness > 0
    assert r.seconds > 0
    assert e.iterations >= 1
    assert e.reynolds_iterations >= e.iterations


@pytest.mark.parametrize(("overrides", "load", "rpm"), [
    # a coarse grid, the local bush (found by a scan of that bush's heavy points, 5–8 kN ×
    # 10–2000 r/min: since the upwind content of floored faces it is the first whose direct
    # attempt fails; 8 kN at 398.76 r/min before it, and 7.5 kN at 632 r/min before that)
    ({"grid": Grid(64, 15), "bush": Bush(deformation="winkler")}, 8000.0, 632.13),
])
def test_failed_cold_start_is_rescued_by_load_continuation(overrides, load, rpm):
    """Heavy mixed points where the Newton path from the cold start meets a film solve that does
    not converge; the continuation in load inside ``solve_equilibrium`` (adaptive steps from
    half of W) reaches the balance. If the direct attempt ever converges at one of them, that
    point no longer tests the fallback: choose another."""
    from solver.equilibrium import _solve_from
    from solver.reynolds import FilmProblem

    b = Bearing(**overrides)
    op = OperatingPoint.from_rpm(load, rpm)
    pr = FilmProblem(b)
    with pytest.raises(EquilibriumConvergenceError):
        _solve_from(b, op, None, pr)
    eq, st = solve_equilibrium(b, op, problem=pr)
    assert eq.success
    assert eq.residual <= FORCE_TOL
    assert st.success


@pytest.mark.slow
def test_widest_grooves_of_fig15_converge():
    """Fig. 15's 31.5° grooves at 4050 N, 400 r/min, a paper point whose cold start has failed
    on some versions of the balance search (the continuation in load then reaches it)."""
    b = Bearing(grooves=Grooves(width=math.radians(31.5)))
    eq, st = solve_equilibrium(b, OperatingPoint.from_rpm(4050.0, 400.0))
    assert eq.success
    assert eq.residual <= FORCE_TOL
    assert st.success


def test_failure_raises_typed_error_with_what_it_reached():
    b = Bearing(tolerances=Tolerances(max_equilibrium_iterations=1))
    with pytest.raises(EquilibriumConvergenceError) as info:
        solve_equilibrium(b, OperatingPoint.from_rpm(2500.0, 400.0))
    reached = info.value.reached
    assert reached is not None
    assert not reached.success
    assert reached.residual == pytest.approx(info.value.residual)
    assert reached.residual > FORCE_TOL


@pytest.mark.parametrize(("load", "speed", "name"), [(-1.0, 10.0, "load"), (float("nan"), 10.0, "load"),
                                                     (100.0, float("nan"), "speed"), (0.0, 1.0, "load")])
def test_bad_operating_point(load, speed, name):
    with pytest.raises(InputError) as info:
        OperatingPoint(load, speed)
    assert info.value.name == name
    assert name in str(info.value)


def test_inputs_are_not_mutated(default_problem):
    x = np.array([0.5e-4, 0.1e-4])
    keep = x.copy()
    default_problem.solve(x, 40.0)
    np.testing.assert_array_equal(x, keep)


def test_dry_contact_start_carries_the_load():
    """The soft-bush start: with p_h = 0 (zero speed) the asperities alone carry W there.

    Checked through the film solve at zero speed (no Couette source, so p_h = 0 exactly and the
    contact force is the bush's own), to the start's position tolerance DRY_XTOL × C times the
    contact stiffness k_c at that position.
    """
    from solver.reynolds import FilmProblem
    from solver.start import DRY_XTOL, dry_contact_guess
    from wlbfmu.config import load_config

    bearing = load_config(preset="rig", overrides={"bush.deformation": "winkler"})
    problem = FilmProblem(bearing)
    load = 0.2e6 * 2.0 * bearing.geometry.radius * bearing.geometry.length
    x, _ = dry_contact_guess(problem, load)
    st = problem.solve(x, 0.0)
    assert st.success
    assert not np.any(st.p)
    slack = st.contact_stiffness() * DRY_XTOL * bearing.geometry.clearance
    assert abs(-st.contact_force[0] - load) <= slack
    assert x[0] > bearing.geometry.clearance  # the rubber bush deforms far beyond C


class _StallingFilm:
    """A film problem whose solve converges only up to ``limit`` rad/s (a stand-in for the
    rig's film, which a speed continuation could carry only to ~0.4 rad/s of 11.5)."""

    def __init__(self, limit: float) -> None:
        self.limit = limit
        self.speeds: list[float] = []

    def solve(self, x, speed, p0=None, s0=None, max_iterations=None):
        from types import SimpleNamespace

        self.speeds.append(speed)
        return SimpleNamespace(success=speed <= self.limit, speed=speed, iterations=1, p=None,
                               shift=None)


@pytest.mark.parametrize("limit", [0.0, 0.4, 11.5, 12.0])
def test_speed_continuation_never_passes_a_slower_film_as_converged(limit):
    """The continuation returns a converged film only at the speed it was asked for: a stage
    that cannot go on returns unconverged (before this, the last converged stage came back with
    success True at 0.38 rad/s for 11.52 rad/s, and the rig's 110 r/min point was solved as 3.6)."""
    from solver.equilibrium import _film_with_speed_continuation

    target = 11.5
    pr = _StallingFilm(limit)
    st, its = _film_with_speed_continuation(pr, np.zeros(2), target, None)
    assert its == len(pr.speeds)
    assert max(pr.speeds) <= target
    if limit >= target:
        assert st.success
        assert st.speed == target
    else:
        assert not st.success


def test_balance_search_that_cannot_lower_the_residual_stops(monkeypatch):
    """A Newton step of the balance whose halvings all fail to lower the force residual is a
    stall; BALANCE_STALLS of them in a row end the attempt as failed, long before the iteration
    limit (60). Before this rule the rig at 500 N, 1000 r/min took every such step for more than
    10 minutes. Here the residual is held constant, so every line search is exhausted."""
    import solver.equilibrium as eqm
    from solver import FilmProblem

    b = Bearing(grid=Grid(64, 15), bush=Bush(deformation="winkler"))
    op = OperatingPoint.from_rpm(2500.0, 400.0)
    monkeypatch.setattr(eqm, "_residual", lambda st, load: np.array([0.5 * load, 0.0]))
    with pytest.raises(EquilibriumConvergenceError, match="stalled") as info:
        eqm._solve_from(b, op, None, FilmProblem(b))
    assert info.value.iterations == eqm.BALANCE_STALLS < b.tolerances.max_equilibrium_iterations
    assert not info.value.reached.success
