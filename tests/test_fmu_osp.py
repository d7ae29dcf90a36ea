"""The bearing FMU run in OSP's libcosim (Open Simulation Platform co-simulation master) via libcosimpy.

Skipped where libcosimpy is not installed. The fixtures ``bearing_fmu`` (path to the built FMU) and
``bearing_fmu_reference`` (its outputs at W = 2500 N, n = 400 r/min) come from tests/conftest.py.
"""

from __future__ import annotations

import math

import pytest

from .helpers import TABLE3_LOAD, TABLE3_RPM
from .osp_helpers import run_in_libcosim

libcosimpy = pytest.importorskip("libcosimpy")

STEP_S = 1e-3  # s, communication step
N_STEPS = 20
OUTPUTS = ["lambda_max", "eccentricity", "xi"]


def test_bearing_fmu_steps_in_libcosim(bearing_fmu, bearing_fmu_reference):
    """20 steps of 1 ms at W = 2500 N, n = 400 r/min: finite outputs, λ_max as the reference."""
    series = run_in_libcosim(
        bearing_fmu, {"W": TABLE3_LOAD, "n": TABLE3_RPM}, STEP_S, N_STEPS * STEP_S, OUTPUTS
    )
    assert sorted(series) == sorted(OUTPUTS)
    for name in OUTPUTS:
        assert len(series[name]) == N_STEPS, name
        assert all(math.isfinite(v) for v in series[name]), name
    # same FMU, same inputs: the final λ_max is the reference's to rounding
    assert series["lambda_max"][-1] == pytest.approx(bearing_fmu_reference["lambda_max"], rel=1e-9)


@pytest.mark.parametrize(
    ("step_s", "stop_s", "match"),
    [
        (0.0, 1e-2, "step_s"),
        (-1e-3, 1e-2, "step_s"),
        (1e-10, 1e-2, "step_s"),  # rounds to 0 ns, which libcosim cannot step
        (1e-3, 0.5e-3, "stop_s"),
        (1e-3, 2.5e-3, "stop_s"),  # not a whole number of steps
    ],
)
def test_run_in_libcosim_rejects_bad_times(tmp_path, step_s, stop_s, match):
    """Times are checked before any FMU is loaded (the file need not exist)."""
    with pytest.raises(ValueError, match=match):
        run_in_libcosim(tmp_path / "absent.fmu", {}, step_s, stop_s, ["lambda_max"])


@pytest.mark.parametrize(
    ("inputs", "outputs", "match"),
    [
        ({"W": TABLE3_LOAD, "no_such_input": 1.0}, ["lambda_max"], "inputs: 'no_such_input'"),
        ({"W": TABLE3_LOAD, "n": TABLE3_RPM}, ["no_such_output"], "outputs: 'no_such_output'"),
    ],
)
def test_run_in_libcosim_rejects_unknown_names(bearing_fmu, inputs, outputs, match):
    with pytest.raises(ValueError, match=match):
        run_in_libcosim(bearing_fmu, inputs, STEP_S, N_STEPS * STEP_S, outputs)
