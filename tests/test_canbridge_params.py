"""CAN bridge: ``--param NAME=VALUE`` is typed and range-checked against the FMU's declaration
(wlbfmu.fmu.interface.VARIABLES) before any work.

Before: ``mu_c=abc`` and ``seed=1.5`` stopped with a ValueError traceback (exit 1), ``excitation_on=ture``
read as False, ``seed=99999999999`` wrapped to a 32-bit integer, and ``mu_c=5`` passed start-up
and had every FMU step refused (exit 4). Each is now one ``wlbfmu: error:`` line, exit 2, naming
the parameter, the value and the valid range. The FMU path in the CLI tests does not exist: the
error must come before the FMU is opened (else it would name ``--fmu``).
"""

from __future__ import annotations

import pickle

import pytest

from wlbfmu.canbridge.api import DEFAULT_PARAMS, fmu_params, prepare
from wlbfmu.canbridge.params import parse_params
from wlbfmu.cli import main
from wlbfmu.errors import InputError
from wlbfmu.fmu.interface import by_name

from .can_helpers import DBC, MAPS, good, rig_db, write_log

#: (--param text, the valid range the message must state); the ranges are the declared ones (a
#: test below checks them against the declaration, so a changed range fails here, not silently).
BAD = [
    ("mu_c=abc", "a finite number in [0, 2]"),
    ("mu_c=", "a finite number in [0, 2]"),
    ("mu_c=5", "a finite number in [0, 2]"),
    ("mu_c=nan", "a finite number in [0, 2]"),
    ("update_tolerance=1", "a finite number in [0, 0.1]"),
    ("m_j=0", "a finite number in [1e-09, 1e+09] kg"),
    ("seed=1.5", "an integer in [0, 2147483647]"),
    ("seed=-1", "an integer in [0, 2147483647]"),
    ("seed=99999999999", "an integer in [0, 2147483647]"),
    ("excitation_on=ture", "true or false"),
]


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    db = rig_db()
    frames = [f for k in range(5) for f in good(db, 0.02 * k)]
    return write_log(tmp_path_factory.mktemp("p") / "l.asc", frames)


@pytest.mark.parametrize(("item", "expected"), BAD)
def test_a_bad_param_is_one_line_exit_2_naming_it_before_any_work(log, tmp_path, capsys, item, expected):
    name, _, value = item.partition("=")
    args = ["replay", str(log), "--dbc", str(DBC), "--fmu", str(tmp_path / "absent.fmu"),
            *(x for m in MAPS for x in ("--map", m)), "--param", item]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = err.strip().splitlines()
    assert line == f"wlbfmu: error: --param {name} = {value!r} is invalid: expected {expected}" + (
        " (also 1/0, yes/no, on/off)" if expected == "true or false" else "")


def test_the_stated_ranges_are_the_declared_ones():
    v = by_name()
    assert (v["mu_c"].low, v["mu_c"].high) == (0.0, 2.0)
    assert (v["update_tolerance"].low, v["update_tolerance"].high) == (0.0, 0.1)
    assert (v["m_j"].low, v["m_j"].high, v["m_j"].unit) == (1e-9, 1e9, "kg")
    assert (v["seed"].low, v["seed"].high) == (0, 2**31 - 1)


def test_good_params_come_out_typed_and_the_range_ends_pass():
    got = parse_params({"mu_c": " 0.298 ", "seed": "2147483647", "excitation_on": "Off", "m_j": 1e-9,
                        "update_tolerance": "0.1", "delta": 0, "k_s": "5.18e9"})
    assert got == {"mu_c": 0.298, "seed": 2147483647, "excitation_on": False, "m_j": 1e-9,
                   "update_tolerance": 0.1, "delta": 0.0, "k_s": 5.18e9}
    assert type(got["seed"]) is int
    assert type(got["excitation_on"]) is bool
    assert type(got["delta"]) is float
    assert parse_params({"excitation_on": "TRUE", "seed": 7.0}) == {"excitation_on": True, "seed": 7}
    assert fmu_params(None) == DEFAULT_PARAMS  # the bridge's default passes its own check


@pytest.mark.parametrize(("params", "name"), [
    ({"mu_c": True}, "params.mu_c"),
    ({"seed": 2.5}, "params.seed"),
    ({"excitation_on": 2}, "params.excitation_on"),
    ({"saturation_limit": float("inf")}, "params.saturation_limit"),
])
def test_library_values_are_checked_too(params, name):
    with pytest.raises(InputError) as err:
        parse_params(params)
    assert err.value.name == name
    back = pickle.loads(pickle.dumps(err.value))  # reaches a caller in another process as itself
    assert (type(back), back.name, back.value) == (InputError, name, err.value.value)
    assert str(back) == str(err.value)


def test_an_undeclared_name_is_left_to_the_fmu():
    """The FMU itself says it has no such parameter, and lists the ones it has."""
    assert parse_params({"nosuch": "1"}) == {"nosuch": "1"}


def test_prepare_checks_params_before_the_fmu(tmp_path):
    expected = r"params\.mu_c = '5' is invalid: expected a finite number in \[0, 2\]"
    with pytest.raises(InputError, match=expected):
        prepare(DBC, MAPS, tmp_path / "absent.fmu", {"mu_c": "5"}, publish=False)
