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
