"""Shared fixtures: configurations and solved points reused across test modules."""

from __future__ import annotations

import pytest

from solver import Bearing, FilmProblem, OperatingPoint, solve_equilibrium

from .helpers import TABLE3_LOAD, TABLE3_RPM


@pytest.fixture(scope="session")
def default_bearing() -> Bearing:
    return Bearing()


@pytest.fixture(scope="session")
def default_problem(default_bearing) -> FilmProblem:
    return FilmProblem(default_bearing)


@pytest.fixture(scope="session")
def table3_equilibrium(default_bearing, default_problem):
    """(Equilibrium, FilmState) of the default bearing at W = 2500 N, n = 400 r/min."""
    op = OperatingPoint.from_rpm(TABLE3_LOAD, TABLE3_RPM)
    return solve_equilibrium(default_bearing, op, problem=default_problem)
