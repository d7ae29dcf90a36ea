"""Shared fixtures: configurations and solved points reused across test modules.

Two tiers: ``python -m pytest -q`` runs the fast tier (tests not marked ``slow``);
``python -m pytest -q --runslow`` runs everything, as CI does (the README's test command).
"""

from __future__ import annotations

import math

import pytest

from solver import Bearing, FilmProblem, OperatingPoint, solve_equilibrium

from .helpers import TABLE3_LOAD, TABLE3_RPM


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--runslow", action="store_true", default=False,
                     help="run the slow tier too (what CI runs): mesh convergence, FE, builds, fuzz")


# Modules that build or drive an FMU (a table build, fmpy, pythonfmu, a co-simulation), or walk
# whole grids of operating points: the slow tier as a whole. One list, so that the fast tier's
# content is decided in one place.
SLOW_MODULES = (
    "test_canbridge", "test_canbridge_bus", "test_canbridge_dbc", "test_canbridge_filter",
    "test_canbridge_live", "test_canbridge_order", "test_canbridge_outcomes", "test_canbridge_startup",
    "test_examples", "test_findings", "test_fmu", "test_fmu_description", "test_fmu_fuzz",
    "test_fmu_instances", "test_fmu_names", "test_fmu_offnode", "test_fmu_osp", "test_fmu_rules",
    "test_fmu_stepping", "test_rig_log",
)
# Single tests over ~3 s in the fast tier's run, by node id prefix.
SLOW_TESTS = (
    "tests/test_ifm_film.py::test_thin_layer_is_a_constrained_winkler_layer",
    "tests/test_ifm_film.py::test_linearised_coefficients_match_finite_differences",
    "tests/test_cli.py::test_demo_quick_writes_the_report",
    "tests/test_equilibrium.py::test_range_of_the_issue_converges",
    "tests/test_equilibrium.py::test_contact_share_falls_with_speed",
    "tests/test_sweep.py::test_dask_local_cluster_gives_the_identical_map",
    "tests/test_sweep.py::test_line_equals_point_by_point",
    "tests/test_sweep.py::test_process_pool_gives_the_identical_map",
    "tests/test_calibrate.py::test_synthetic_fit_recovers_a_known_parameter",
    "tests/test_calibrate.py::test_cli_quick_file_end_to_end",
)


def _is_slow(item: pytest.Item) -> bool:
    module = item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1].removesuffix(".py")
    return (item.get_closest_marker("slow") is not None or module in SLOW_MODULES
            or item.nodeid.startswith(SLOW_TESTS))


@pytest.hookimpl(tryfirst=True)  # before pytest's own -m filtering sees the markers
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the slow tier; deselect it unless --runslow (or an explicit -m expression) asks."""
    for it in items:
        if _is_slow(it) and it.get_closest_marker("slow") is None:
            it.add_marker(pytest.mark.slow)
    if config.getoption("--runslow") or config.getoption("markexpr"):
        return
    slow = [it for it in items if it.get_closest_marker("slow") is not None]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [it for it in items if it.get_closest_marker("slow") is None]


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


# --- the bearing FMU: one coarse build per session ------------------------------------------

#: Grid and table of the test FMU: coarse so the session build takes seconds. The tests compare
#: the FMU with the library on this same configuration, so resolution does not enter them.
FMU_OVERRIDES = ("grid.n_theta=64", "grid.n_axial=15")
FMU_LOADS = (1000.0, 8000.0, 8)  # N: start, stop, count
FMU_SPEEDS = (20.0, 2000.0, 10)  # r/min: start, stop, count (log-spaced)


@pytest.fixture(scope="session")
def fmu_bearing() -> Bearing:
    from wlbfmu import load_config

    return load_config(overrides=list(FMU_OVERRIDES))


@pytest.fixture(scope="session")
def fmu_table(fmu_bearing):
    from wlbfmu.fmu.table import build_table, table_nodes

    loads, speeds = table_nodes(FMU_LOADS, FMU_SPEEDS)
    return build_table(fmu_bearing, loads, speeds)


@pytest.fixture(scope="session")
def fmu_build(fmu_table, tmp_path_factory):
    from wlbfmu.fmu.builder import build_fmu
    from wlbfmu.fmu.table import save_table

    out = tmp_path_factory.mktemp("fmu")
    save_table(fmu_table, out / "table.npz")
    return build_fmu(fmu_table, out)


@pytest.fixture(scope="session")
def bearing_fmu(fmu_build):
    """Path of the built test FMU (model WlbfmuBearing)."""
    return fmu_build.fmu


@pytest.fixture(scope="session")
def bearing_fmu_reference(fmu_build):
    """The FMU run time's own outputs at W = 2500 N, n = 400 r/min with default parameters."""
    from wlbfmu.fmu.runtime import BearingRuntime, RuntimeTable

    rt = BearingRuntime(RuntimeTable.from_npz(fmu_build.fmu.parent / "table.npz"))
    d = rt.table.meta["dynamics"]
    op = rt.prepare(2500.0, 400.0 * math.pi / 30, d["m_j"], d["m_b"], d["k_s"], d["delta"], d["mu_c"])
    return {"lambda_max": op.lambda_max, "eccentricity": op.state.values["eccentricity"]}
