"""The FMU runner and the replay's writers derive from the FMU's one variable table
(``wlbfmu.fmu.interface.VARIABLES``): every output is recorded, written to CSV and MF4 under the
table's unit, and nothing the table does not have.

The FMU-built side (the units a built FMU declares against what the MF4 file says) is in
``tests/test_canbridge.py::test_replay_writes_mf4_results``.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from wlbfmu.fmu import interface
from wlbfmu.fmu.runner import FLAGS, OUTPUTS, columns, output_index

#: Steps in the made-up result written below (any small number).
STEPS = 4
TYPES = ("Real", "Boolean", "Integer")


def _table_outputs() -> list[interface.Variable]:
    return [v for v in interface.VARIABLES if v.causality == "output"]


def test_the_runner_records_every_output_of_the_table_once():
    table = _table_outputs()
    assert sorted(OUTPUTS) == sorted(v.name for v in table)  # all of them, none twice
    # grouped by type (one fmpy call per type), value-reference order within a type
    expected = [v.name for kind in TYPES for v in table if v.type == kind]
    assert list(OUTPUTS) == expected
    assert {v.type for v in table} <= set(TYPES)  # a new type would need a get call of its own
    assert FLAGS == tuple(v.name for v in table if v.type == "Boolean")
    assert OUTPUTS[output_index("lambda_max")] == "lambda_max"


def _rows() -> list[list]:
    """STEPS rows of values as FmuRunner.step returns them (floats, then 0/1, then ints)."""
    kinds = interface.by_name()
    value = {"Real": lambda k, i: 0.5 * k + i, "Boolean": lambda k, i: (k + i) % 2,
             "Integer": lambda k, i: (k + i) % 3}
    return [[value[kinds[n].type](k, i) for i, n in enumerate(OUTPUTS)] for k in range(STEPS)]


def test_columns_are_typed_as_the_table_declares():
    cols = columns(_rows())
    kinds = interface.by_name()
    want = {"Real": np.floating, "Boolean": np.bool_, "Integer": np.integer}
    assert list(cols) == list(OUTPUTS)
    for name, col in cols.items():
        assert col.shape == (STEPS,)
        assert np.issubdtype(col.dtype, want[kinds[name].type]), name
    assert cols["regime"].tolist() == [(k + output_index("regime")) % 3 for k in range(STEPS)]


def _result() -> SimpleNamespace:
    t = np.arange(1, STEPS + 1) * 0.02
    return SimpleNamespace(t=t, load=np.full(STEPS, 5120.0), speed=np.full(STEPS, 100.0),
                           outputs=columns(_rows()))


def test_csv_columns_are_the_table_outputs(tmp_path):
    from wlbfmu.canbridge.outputs import write_csv

    path = write_csv(_result(), tmp_path / "replay.csv")
    rows = path.read_text().splitlines()
    assert rows[0].split(",") == ["t_s", "W_n", "n_rpm", *(v.name for kind in TYPES for v in _table_outputs()
                                                          if v.type == kind)]
    assert len(rows) == 1 + STEPS


def test_mf4_units_are_the_table_units(tmp_path):
    asammdf = pytest.importorskip("asammdf", reason="MF4 needs the mf4 extra")
    from wlbfmu.canbridge.outputs import write_mf4

    mdf = asammdf.MDF(str(write_mf4(_result(), tmp_path / "replay.mf4")))
    table = interface.by_name()
    names = ("W", "n", *(v.name for v in _table_outputs()))
    assert {n: mdf.get(n).unit for n in names} == {n: table[n].unit or "" for n in names}
    # spot checks against the table's own rows (a unit dictionary of the writer's would drift)
    assert mdf.get("lambda_max").unit == "1/s"
    assert mdf.get("friction_torque").unit == "N.m"
    assert mdf.get("eccentricity").unit == ""


def test_the_summary_names_the_table_unit_of_lambda_max():
    from collections import Counter

    from wlbfmu.canbridge.result import ReplayResult

    r = ReplayResult(np.zeros(0), np.zeros(0), np.zeros(0), columns([]), Counter(), [], [], [], 0.0)
    assert r.summary()["units"]["lambda_max"] == interface.by_name()["lambda_max"].unit


def test_the_can_inputs_are_the_table_inputs():
    """The bridge maps signals onto the FMU's inputs in the units its conversions are written for
    (speed to r/min, load to newtons: wlbfmu.canbridge.mapping)."""
    from wlbfmu.canbridge.mapping import INPUT_UNITS

    assert INPUT_UNITS == {v.name: v.unit for v in interface.VARIABLES if v.causality == "input"}
    assert INPUT_UNITS == {"W": "N", "n": "rpm"}
