"""Two bearing FMUs of different model names load and step side by side in one process."""

from __future__ import annotations

import math

from fmpy import extract

from .test_fmu import Slave


def test_a_renamed_fmu_runs_beside_the_default_one(fmu_table, bearing_fmu, tmp_path):
    from wlbfmu.fmu.builder import build_fmu

    other = build_fmu(fmu_table, tmp_path, name="RigBearing").fmu
    a = Slave(bearing_fmu, extract(str(bearing_fmu), str(tmp_path / "a")), "default").start()
    b = Slave(other, extract(str(other), str(tmp_path / "b")), "rig").start(mu_c=0.4)
    try:
        assert b.md.coSimulation.modelIdentifier == "RigBearing"
        for s in (a, b):
            s.set(W=7000.0, n=100.0)
            s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
            assert math.isfinite(s.get("xi"))
        assert a.get("mu_c") != b.get("mu_c")
        assert a.get("lambda_max") != b.get("lambda_max")  # each its own module and parameters
    finally:
        a.close()
        b.close()


def test_module_names_are_unique_to_each_model_name():
    """``Bearing`` was given the default FMU's own module, ``BearingImpl`` its ``_impl`` module,
    and ``Foo`` and ``WlbfmuFoo`` one module: the second FMU of such a pair failed to load."""
    from wlbfmu.fmu.builder import DEFAULT_NAME, RUNTIME_MODULES, _module_name

    names = [DEFAULT_NAME, "Bearing", "BearingImpl", "BearingRuntime", "Foo", "WlbfmuFoo", "FooImpl", "FOo"]
    modules = {}
    for name in names:
        m = _module_name(name)
        for mod in (m, f"{m}_impl", *(f"{m}_{part}" for part in RUNTIME_MODULES)):
            assert mod not in modules, (name, modules.get(mod))
            modules[mod] = name


def test_an_fmu_named_bearing_runs_beside_the_default_one(fmu_table, bearing_fmu, tmp_path):
    from wlbfmu.fmu.builder import build_fmu

    other = build_fmu(fmu_table, tmp_path, name="Bearing").fmu
    a = Slave(bearing_fmu, extract(str(bearing_fmu), str(tmp_path / "a")), "default").start()
    b = Slave(other, extract(str(other), str(tmp_path / "b")), "bearing").start(mu_c=0.4)
    try:
        for s in (a, b):
            s.set(W=7000.0, n=100.0)
            s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
            assert math.isfinite(s.get("xi"))
        assert a.get("lambda_max") != b.get("lambda_max")
    finally:
        a.close()
        b.close()
