"""The example shaft-line FMU's state calls refuse what is not one of its states (pure Python,
no build): pythonfmu 0.7 turns a raise there into fmi2Fatal, after which fmpy crashes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "fmus" / "wlbfmu_shaftline.py"


@pytest.fixture(scope="module")
def shaftline():
    spec = importlib.util.spec_from_file_location("wlbfmu_shaftline_under_test", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


OWN = {"n": 0.0, "W": 1000.0, "_x": [0.0, 0.0, 0.0, 0.0], "_phase": 0.0}


@pytest.mark.parametrize(("state", "named"), [
    ([1, 2], "JSON object"),
    ({"n": 0.0}, "keys"),
    ({**OWN, "n": float("nan")}, "'n'"),
    ({**OWN, "W": True}, "'W'"),
    ({**OWN, "_x": [0.0, 0.0, 0.0]}, "'_x'"),
])
def test_a_state_of_another_shape_is_refused(shaftline, state, named: str) -> None:
    assert named in shaftline._state_problem(state, OWN)


def test_its_own_state_passes(shaftline) -> None:
    assert shaftline._state_problem(dict(OWN), OWN) == ""


@pytest.mark.parametrize("data", [b"{", b"", b"\xff\xfe"])
def test_bytes_that_do_not_parse_never_raise(shaftline, data: bytes) -> None:
    state = shaftline.WlbfmuShaftline._fmu_state_from_bytes(data)
    assert "not JSON" in shaftline._state_problem(state, OWN)
