"""The bearing FMU's model description says what the FMU does: ranges, initial, dependencies.

Each declaration is checked against behaviour: a value just past a declared ``min``/``max`` is
refused by the step, one at the bound is taken; an output declared to depend on W and n changes
when they are set (no step), one declared independent does not.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException

from .test_fmu import Slave
from .test_fmu_rules import fmu  # noqa: F401 - the module fixture (session build or WLBFMU_TEST_FMU)

#: Relative step past a bound that must be refused (well above round-off of the bound itself).
PAST = 1e-9


@pytest.fixture(scope="module")
def description(fmu):  # noqa: F811
    with zipfile.ZipFile(fmu) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.fixture(scope="module")
def unzipped(fmu, tmp_path_factory):  # noqa: F811
    return extract(fmu, str(tmp_path_factory.mktemp("unzip_description")))


def _variables(root):
    return list(root.iter("ScalarVariable"))


def test_inputs_and_parameters_declare_their_ranges(description):
    for sv in _variables(description):
        if sv.get("causality") in ("input", "parameter"):
            kind = next(iter(sv))
            if kind.tag == "Boolean":
                continue
            assert kind.get("min") is not None, sv.get("name")
            assert kind.get("max") is not None, sv.get("name")
            lo, hi, start = float(kind.get("min")), float(kind.get("max")), float(kind.get("start"))
            assert lo <= start <= hi, sv.get("name")


def _ranged(root):
    out = []
    for sv in _variables(root):
        kind = next(iter(sv))
        if sv.get("causality") in ("input", "parameter") and kind.tag == "Real" and kind.get("min"):
            out.append((sv.get("name"), float(kind.get("min")), float(kind.get("max"))))
    return out


def _steps(slave: Slave) -> bool:
    """doStep; True on fmi2OK, False on fmi2Discard (anything else raises)."""
    try:
        slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    except FMICallException as exc:
        if "discard" not in str(exc):
            raise
        return False
    return True


def test_the_declared_ranges_are_the_enforced_ones(fmu, unzipped, description):  # noqa: F811
    s = Slave(fmu, unzipped, "ranges")
    try:
        for name, lo, hi in _ranged(description):
            for value, ok in ((hi, True), (hi + PAST * max(abs(hi), 1.0), False),
                              (lo, True), (lo - PAST * max(abs(lo), 1.0), False)):
                s.fmu.reset()
                s.start(**{name: value})
                assert _steps(s) is ok, f"{name} = {value!r}: declared [{lo!r}, {hi!r}]"
    finally:
        s.close()


def test_outputs_are_calculated_with_their_real_dependencies(description):
    svs = _variables(description)
    index = {sv.get("name"): str(i + 1) for i, sv in enumerate(svs)}
    outputs = [sv for sv in svs if sv.get("causality") == "output"]
    assert all(sv.get("initial") == "calculated" and next(iter(sv)).get("start") is None for sv in outputs)
    structure = description.find("ModelStructure")
    deps = {u.get("index"): u.get("dependencies") for u in structure.find("Outputs")}
    assert set(deps) == {index[sv.get("name")] for sv in outputs}
    wn = f"{index['W']} {index['n']}"
    for name in ("lambda_max", "frequency", "eccentricity", "k_c", "friction_torque", "a_xi", "stable"):
        assert deps[index[name]] == wn, name
    for name in ("xi", "v_xi", "q", "saturated"):
        assert deps[index[name]] == "", name
    initial = {u.get("index") for u in structure.find("InitialUnknowns")}
    assert initial == set(deps)


def test_declared_feedthrough_is_what_the_fmu_does(fmu, unzipped):  # noqa: F811
    """After a step, set W and n and read without stepping: λ_max, a_ξ move; ξ, v_ξ, q do not."""
    s = Slave(fmu, unzipped, "feedthrough").start()
    try:
        s.set(W=2500.0, n=400.0)
        assert _steps(s)
        before = dict(zip(("lambda_max", "a_xi", "xi", "v_xi", "q"),
                          s.get("lambda_max", "a_xi", "xi", "v_xi", "q"), strict=True))
        s.set(W=6000.0, n=60.0)
        after = dict(zip(before, s.get(*before), strict=True))
        assert after["lambda_max"] != before["lambda_max"]
        assert after["a_xi"] != before["a_xi"]
        assert (after["xi"], after["v_xi"], after["q"]) == (before["xi"], before["v_xi"], before["q"])
    finally:
        s.close()
