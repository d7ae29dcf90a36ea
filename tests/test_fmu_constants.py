"""The FMU's own copies of the model's limits and unit factors equal ``solver.constants``.

The FMU runs without the numerical core: its variable table (``wlbfmu/fmu/interface.py``), its
run time (``wlbfmu/fmu/runtime.py``) and the slave (``fmus/wlbfmu_bearing.py``) are copied into
the archive with NumPy as their only dependency, so they cannot import ``solver.constants``.
They keep copies, and this test is what keeps the copies equal to the one source.
"""

from __future__ import annotations

import ast
from pathlib import Path

from solver import constants
from wlbfmu.fmu import interface, runtime
from wlbfmu.fmu import table as build_table

SLAVE = Path(__file__).resolve().parents[1] / "fmus" / "wlbfmu_bearing.py"


def _variable(name: str) -> interface.Variable:
    return next(v for v in interface.VARIABLES if v.name == name)


def test_the_variable_table_declares_the_solver_ranges_and_defaults():
    w, n, mu = _variable("W"), _variable("n"), _variable("mu_c")
    assert (w.low, w.high) == constants.LOAD_RANGE_N
    assert w.start == constants.DEFAULT_LOAD_N
    # The FMU takes n ≥ 0 (the table's speeds are positive) up to from_rpm's own check.
    assert (n.low, n.high) == (0.0, constants.SPEED_CHECK_RPM[1])
    assert n.start == constants.DEFAULT_SPEED_RPM
    assert (mu.low, mu.high) == constants.FRICTION_RANGE


def test_the_run_time_and_the_table_builder_use_the_same_rpm_factor():
    assert runtime.RPM == constants.RAD_S_PER_RPM
    assert build_table.RPM == constants.RAD_S_PER_RPM


def test_the_slave_checks_the_inputs_against_the_declared_ranges():
    """The slave's literal bounds (it is copied into the FMU alone) are the table's."""
    src = SLAVE.read_text()
    tree = ast.parse(src)
    rpm = next(node for node in ast.walk(tree) if isinstance(node, ast.Assign)
               and any(isinstance(t, ast.Name) and t.id == "RPM" for t in node.targets))
    assert ast.unparse(rpm.value) == "math.pi / 30.0"
    bounds = {}  # name → (lo, hi) of every chained check ``lo <= name <= hi`` in the slave
    for node in ast.walk(tree):
        if (isinstance(node, ast.Compare) and len(node.comparators) == 2
                and isinstance(node.comparators[0], ast.Name)):
            lo, hi = node.left, node.comparators[1]
            if isinstance(lo, ast.Constant) and isinstance(hi, ast.Constant):
                bounds[node.comparators[0].id] = (lo.value, hi.value)
    w, n = _variable("W"), _variable("n")
    assert bounds["w"] == (w.low, w.high)
    assert bounds["n"] == (n.low, n.high)
