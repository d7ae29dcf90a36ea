"""Long steps of the FMU run time: whole excitation periods in closed form, bounded memory.

The reference is the same first-order-hold discretisation stepped one sample at a time (an
independent loop over the definition z⁺ = Φ z + Γ0 u_k + Γ1 (u_{k+1} − u_k)); the FMU's memory
is measured in a child process (peak resident set, ``resource.getrusage``).
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from solver import Dynamics
from solver.response import forcing_direction, state_space
from solver.stability import system_matrices
from wlbfmu.fmu import runtime as rt

from .test_fmu_runtime import B_T3, K_T3, KC_T3

#: Closed-form periods vs sample-by-sample stepping: the same products reassociated; measured
#: 1e-13 of the state's peak over 2.5 periods of a stable Table 3 system.
PERIOD_RTOL = 1e-9
#: Peak-memory growth allowed for one long step [MB]: one record period of propagator powers
#: (2 s at 10 kHz: 20 000 × 36 floats, 5.8 MB) plus its input matrix and NumPy temporaries. The
#: step-by-step batching this replaces took 461 MB for 100 s and 4.2 GB for 1000 s.
MEMORY_MB = 100.0


def _runtime(duration: float) -> rt.BearingRuntime:
    M, C, K = system_matrices(K_T3, B_T3, KC_T3, 0.0, Dynamics(), 0.3)
    A, b = state_space(M, C, K, forcing_direction(KC_T3, 0.0, 0.3))
    r = rt.BearingRuntime.__new__(rt.BearingRuntime)
    acc, acc_q = A[3:].copy(), b[3:].copy()
    r._op = SimpleNamespace(A=A, b=b, lambda_max=-1.0, acc=acc, acc_q=acc_q)
    r._clear_cache()
    r._key = None
    r.excitation = rt.Excitation(seed=4, duration=duration)
    r.z = np.zeros(6)
    return r


def test_whole_periods_in_closed_form_equal_stepping_sample_by_sample():
    r = _runtime(0.01)  # 100 samples per period
    n = r.excitation.n
    m = 2 * n + 37
    r.z = np.array([1e-6, -2e-6, 5e-7, 1e-3, 0.0, -1e-3])
    z0 = r.z.copy()
    q_end = r._on_grid(13, m, 1.0)
    Phi, G0, G1 = rt.discretise(r._op.A, r._op.b, 1.0 / r.excitation.rate)
    u = r.excitation.samples(13, m + 1)
    z = z0.copy()
    for k in range(m):
        z = Phi @ z + G0 * u[k] + G1 * (u[k + 1] - u[k])
    scale = np.abs(z).max()
    np.testing.assert_allclose(r.z, z, rtol=0, atol=PERIOD_RTOL * scale)
    assert q_end == pytest.approx(u[-1], rel=1e-15)


def test_an_off_grid_long_step_equals_the_split_steps():
    """A step off the sample grid: head piece, whole samples, tail piece = many small steps."""
    a, b = _runtime(0.01), _runtime(0.01)
    t0, H = 3.3e-5, 0.0314159
    a.advance(t0, H, 1.0)
    steps = np.linspace(t0, t0 + H, 8)
    for s0, s1 in itertools.pairwise(steps):
        b.advance(s0, s1 - s0, 1.0)
    np.testing.assert_allclose(a.z, b.z, rtol=0, atol=PERIOD_RTOL * np.abs(b.z).max())


def test_steps_of_1_3_samples_split_at_the_one_sample_inside():
    """100 steps of 0.13 ms (1.3 samples of 0.1 ms) = 130 samples on the grid. A step such as
    [1.3, 2.6] samples holds one sample (2) strictly inside, where q(t) has a kink; it was taken
    as one linear piece, 3.7 % of the bush velocity's peak off over the run."""
    a, b = _runtime(0.01), _runtime(0.01)
    h = 1.3 / a.excitation.rate
    for k in range(100):
        a.advance(k * h, h, 1.0)
    b._on_grid(0, 130, 1.0)  # checked against sample-by-sample stepping above
    np.testing.assert_allclose(a.z, b.z, rtol=0, atol=PERIOD_RTOL * np.abs(b.z).max())


def test_a_master_that_sums_its_time_stays_on_the_sample_grid():
    """t += h from 1000 s drifts off the 0.1 ms grid by more than GRID_SNAP samples: every step
    then took the off-grid path and built a propagator of its own. Within the communication
    point's own tolerance (GRID_SNAP_REL of the time) it is the fused on-grid step, and the state
    is the one of a master that computes t = t0 + k·h."""
    summed, exact = _runtime(2.0), _runtime(2.0)
    t0, h, steps = 1000.0, 1e-3, 20_000
    t = t0
    for k in range(steps):
        summed.step(t, h, 1.0, math.inf)
        exact.step(t0 + k * h, h, 1.0, math.inf)
        t += h
    assert abs(t * 1e4 - round(t * 1e4)) > rt.GRID_SNAP  # the premise: off the grid by GRID_SNAP
    assert len(summed._step_cache) == len(exact._step_cache)  # no propagator per step
    np.testing.assert_allclose(summed.z, exact.z, rtol=0, atol=PERIOD_RTOL * np.abs(exact.z).max())


def test_memoised_fused_steps_are_the_recomputed_ones_bit_for_bit():
    """The forced part of a fused step is memoised per start sample: three record periods of 1 ms
    steps give the same bits as recomputing it at every step (what a rollback relies on), and
    agree with the unfused path (head/whole samples/tail, then the outputs) to round-off."""
    memo, fresh, plain = _runtime(0.05), _runtime(0.05), _runtime(0.05)  # 500 samples per period
    bound, steps, h = 1.0, 150, 1e-3
    got, ref = [], []
    for k in range(steps):
        t = k * h
        out, q, _ = memo.step(t, (k + 1) * h - t, 1.0, bound)
        out2, q2, _ = fresh.step(t, (k + 1) * h - t, 1.0, bound)
        fresh._fused[10][2].clear()  # forget the forced part: recomputed at the next visit
        q3, _ = plain.advance(t, (k + 1) * h - t, 1.0, bound)
        got.append([*out, q])
        ref.append([*out2, q2])
        assert plain.outputs(q3) == pytest.approx(out, rel=1e-9, abs=1e-9 * max(map(abs, out)))
    np.testing.assert_array_equal(np.array(got), np.array(ref))
    assert len(memo._fused[10][2]) == memo.excitation.n // 10  # each start of the period once


CHILD = r"""
import json, resource, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, steps = sys.argv[1], [float(x) for x in sys.argv[2:]]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="memory")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.setReal([vr["W"], vr["n"]], [2500.0, 400.0])
s.exitInitializationMode()
s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t, out = 1e-3, []
for h in steps:
    s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    t += h
    out.append(s.getReal([vr["xi"], vr["v_xi"], vr["q"]]))
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
s.terminate()
s.freeInstance()
print(json.dumps({"grew_mb": (after - before) / 1024.0, "out": out}))
"""


@pytest.mark.parametrize("steps", [(100.0, 1000.0), (1e6,)], ids=["100s-1000s", "1e6s"])
def test_a_long_step_with_excitation_runs_in_bounded_memory(bearing_fmu, steps):
    """The child ends the instance as the FMI protocol asks (fmi2Terminate, fmi2FreeInstance):
    what it measures is the step's memory. Exiting with the instance alive once aborted at exit
    in a clean-clone CI run (none in 180 runs since; README, known issues)."""
    proc = subprocess.run([sys.executable, "-c", CHILD, str(bearing_fmu), *map(repr, steps)],
                          capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["grew_mb"] < MEMORY_MB, res
    assert all(math.isfinite(v) for row in res["out"] for v in row)
