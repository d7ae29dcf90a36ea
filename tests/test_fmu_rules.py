"""The bearing FMU under the FMI 2.0 rules a co-simulation master relies on.

No step of any length returns a non-finite value under fmi2OK; a state that cannot be advanced
is refused and kept; a step that does not move time is a no-op; wrong calls never kill the
instance. The FMU is the session build of tests/conftest.py (``bearing_fmu``), or the FMU named
by the environment variable ``WLBFMU_TEST_FMU`` (to run these checks against another build).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.fmi1 import FMICallException

from .test_fmu import Slave

#: The divergent corner of the test table (8 kN, 10 r/min: below the table, evaluated at its
#: edge, λ_max ≈ +8e3 1/s; the test asserts λ_max > 0) and Table 3's stable point.
UNSTABLE = {"W": 8000.0, "n": 10.0}
STABLE = {"W": 2500.0, "n": 400.0}
#: Step lengths from sub-denormal to 11.6 days [s].
STEPS = (1e-310, 1e-300, 1e-30, 1e-12, 1e-9, 3.7e-4, 1e-3, 0.1, 1.0, 100.0, 1000.0, 1e6)
OUTPUTS = ("xi", "kappa", "zeta", "v_xi", "v_kappa", "v_zeta", "a_xi", "a_kappa", "a_zeta", "q",
           "lambda_max", "frequency", "friction_force")


@pytest.fixture(scope="module")
def fmu(request):
    path = os.environ.get("WLBFMU_TEST_FMU")
    return path if path else str(request.getfixturevalue("bearing_fmu"))


@pytest.fixture(scope="module")
def unzipped(fmu, tmp_path_factory):
    return extract(fmu, str(tmp_path_factory.mktemp("unzip_rules")))


@pytest.fixture
def slave(fmu, unzipped):
    s = Slave(fmu, unzipped, "rules")
    yield s
    s.close()


def _step(slave: Slave, t: float, h: float) -> bool:
    """doStep; True on fmi2OK, False on fmi2Discard (anything else raises)."""
    try:
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    except FMICallException as exc:
        if "discard" not in str(exc):
            raise
        return False
    return True


# --- item: no non-finite value under fmi2OK, whatever the step length ----------------------------


def test_long_steps_at_an_unstable_point_stay_finite_and_say_saturated(fmu):
    """5 s steps at 8 kN, 50 r/min, μ_c = 2 (λ_max ≈ +4 1/s with the passive bush row: e^20 per
    step), then a stable point: finite throughout, and saturated while unstable."""
    signal = np.array([(0.0, 8000.0, 50.0), (20.0, 8000.0, 50.0), (20.0, 2500.0, 400.0),
                       (30.0, 2500.0, 400.0)], dtype=[("time", float), ("W", float), ("n", float)])
    res = simulate_fmu(fmu, stop_time=30.0, output_interval=5.0, input=signal, start_values={"mu_c": 2.0},
                       output=["xi", "v_xi", "a_xi", "lambda_max", "saturated"])
    for name in ("xi", "v_xi", "a_xi", "lambda_max"):
        assert np.isfinite(res[name]).all(), name
    unstable = (res["time"] > 0.0) & (res["time"] <= 20.0)
    assert (res["lambda_max"][unstable] > 0).all()
    assert res["saturated"][unstable].all()


@pytest.mark.parametrize("excitation_on", [True, False])
@pytest.mark.parametrize("point", [UNSTABLE, STABLE], ids=["unstable", "stable"])
def test_every_step_length_gives_finite_outputs(slave, point, excitation_on):
    slave.start(excitation_on=excitation_on)
    slave.set(**point)
    t = 5e-3
    for h in STEPS:
        assert _step(slave, t, h), f"h = {h:g} s refused"
        values = slave.get(*OUTPUTS)
        bad = [n for n, v in zip(OUTPUTS, values, strict=True) if not math.isfinite(v)]
        assert not bad, f"h = {h:g} s: non-finite {bad} under fmi2OK"
        t += h
    limit = slave.get("saturation_limit") or 1e-4  # 0: the clearance of the build (0.1 mm or less)
    assert max(abs(v) for v in slave.get("xi", "kappa", "zeta")) <= limit * (1 + 1e-12)


def test_a_step_that_cannot_be_taken_is_refused_and_the_state_kept(slave):
    """t + h overflows to inf: fmi2Discard with an error log, state untouched, the next step works."""
    slave.start()
    assert _step(slave, 0.0, 1e-3)
    before = slave.get(*OUTPUTS)
    assert not _step(slave, 1e308, 1e308)
    assert any(status == 3 and "step" in msg for status, msg in slave.log)
    assert slave.get(*OUTPUTS) == before
    assert _step(slave, 1e-3, 1e-3)


# --- item: a step that does not move time ----------------------------------------------------------


@pytest.mark.parametrize("h", [1e-30, 1e-20, 5e-324])
def test_a_step_that_does_not_move_time_is_a_no_op(slave, h):
    """At t = 5 ms, t + h == t: fmi2OK and the state unchanged (excitation on)."""
    slave.start()
    t = 0.0
    for _ in range(5):
        assert _step(slave, t, 1e-3)
        t += 1e-3
    assert t + h == t
    before = slave.get(*OUTPUTS)
    assert _step(slave, t, h)
    assert slave.get(*OUTPUTS) == before
    assert _step(slave, t, 1e-3)


# --- item: wrong-type and unknown value references ------------------------------------------------
# pythonfmu 0.7 turns any Python exception into fmi2Fatal and has no other way for Python code to
# return fmi2Error from get/set (its C layer returns fmi2OK unless an exception escapes). So a wrong
# call is answered with fmi2OK, an fmi2Error log line naming the variable and the rule, and nothing
# changed; the instance lives on (the alternative, Fatal, ends the simulation).


def _errors(slave: Slave) -> list[str]:
    return [msg for status, msg in slave.log if status == 3]


def test_get_real_of_a_boolean_is_logged_and_the_instance_survives(slave):
    slave.start()
    assert _step(slave, 0.0, 1e-3)
    value = slave.fmu.getReal([slave.vr["stable"]])[0]
    assert value == float(slave.get("stable"))  # the Boolean's value, as cofmupy reads it
    assert any("stable" in m and "Boolean" in m for m in _errors(slave))
    assert _step(slave, 1e-3, 1e-3)


def test_unknown_value_references_are_logged_not_fatal(slave):
    slave.start()
    assert slave.fmu.getReal([9999]) == [0.0]
    slave.fmu.setReal([9999], [1.0])
    slave.fmu.getInteger([9999])
    slave.fmu.getBoolean([9999])
    assert sum("9999" in m for m in _errors(slave)) >= 4
    assert _step(slave, 0.0, 1e-3)
    assert math.isfinite(slave.get("xi"))


def test_set_real_of_a_boolean_is_refused(slave):
    slave.start()
    slave.fmu.setReal([slave.vr["stable"]], [0.0])
    assert slave.get("stable") is True or slave.get("stable") == 1
    assert any("stable" in m for m in _errors(slave))
    assert _step(slave, 0.0, 1e-3)


# --- item: the FMI 2.0 state machine ----------------------------------------------------------------


def test_do_step_before_initialisation_is_refused(slave):
    assert not _step(slave, 0.0, 1e-3)
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    assert not _step(slave, 0.0, 1e-3)
    assert sum("doStep" in m and "exitInitializationMode" in m for m in _errors(slave)) == 2
    slave.fmu.exitInitializationMode()
    assert _step(slave, 0.0, 1e-3)


@pytest.mark.parametrize(("name", "value"), [("k_s", 1e9), ("seed", 3), ("excitation_period", 1.0)])
def test_fixed_parameters_cannot_change_after_initialisation(slave, name, value):
    slave.start()
    before = slave.get(name)
    slave.set(**{name: value})
    assert slave.get(name) == before
    assert any(name in m and "fixed" in m for m in _errors(slave))


def test_fixed_parameters_can_be_set_during_initialisation(slave):
    slave.start(k_s=1e9, seed=3)
    assert slave.get("k_s") == 1e9
    assert slave.get("seed") == 3


def test_outputs_cannot_be_set(slave):
    slave.start()
    assert _step(slave, 0.0, 1e-3)
    before = slave.get("xi")
    slave.set(xi=1.0)
    assert slave.get("xi") == before
    assert any("xi" in m and "output" in m for m in _errors(slave))


# --- item: exact rollback with the operating point held ---------------------------------------------


def test_rollback_is_exact_with_an_update_tolerance(slave):
    """update_tolerance = 0.02 (the CAN bridge's): the held operating point is part of the state."""
    slave.start(update_tolerance=0.02)
    rng = np.random.default_rng(13)
    loads = 4000.0 * (1 + 0.015 * rng.standard_normal(40))  # noise of the order of the tolerance
    t = 0.0
    for w in loads[:10]:
        slave.set(W=w, n=100.0)
        assert _step(slave, t, 1e-3)
        t += 1e-3
    state = slave.fmu.getFMUState()
    blob = slave.fmu.serializeFMUstate(state)

    def run(t):
        out = []
        for w in loads[10:]:
            slave.set(W=w, n=100.0)
            assert _step(slave, t, 1e-3)
            t += 1e-3
            out.append(slave.get("xi", "lambda_max", "a_zeta"))
        return out

    first = run(t)
    slave.fmu.setFMUState(state)
    assert run(t) == first
    slave.fmu.setFMUState(slave.fmu.deSerializeFMUstate(blob))
    assert run(t) == first
    slave.fmu.freeFMUState(state)


# --- item: outputs in initialisation mode ------------------------------------------------------------


def test_outputs_follow_the_inputs_in_initialisation_mode(slave):
    """λ_max read in initialisation mode is computed at the inputs just set (as after exit)."""
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    slave.set(W=4050.0, n=100.0, excitation_on=False)
    during = slave.get("lambda_max")
    slave.fmu.exitInitializationMode()
    assert slave.get("lambda_max") == during
    slave.set(W=2500.0, n=400.0)
    assert _step(slave, 0.0, 1e-3)
    assert slave.get("lambda_max") != during


@pytest.mark.parametrize(("name", "value"), [("mu_c", -1.0), ("k_s", 0.0)])
def test_outputs_not_computable_in_initialisation_mode_say_so(slave, name, value):
    """A parameter outside its range set in initialisation mode: the outputs cannot be computed,
    and are still the start values (the build's default point, stable). ``stable`` then read
    true at inputs where the FMU, given a valid parameter, says unstable: it reads false, with an
    fmi2Error log, and the first step is refused as before."""
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    assert slave.get("stable")  # the start values: the build's default point
    # unstable with the passive bush row (λ_max ≈ +4 1/s) had the parameter been valid; nothing is
    # read before the bad value, so no output has been computed at these inputs
    slave.set(**{"W": 8000.0, "n": 50.0, "mu_c": 2.0, name: value})
    slave.fmu.exitInitializationMode()
    assert not slave.get("stable")
    assert any(status == 3 and "not computed" in msg and name in msg for status, msg in slave.log)
    assert not _step(slave, 0.0, 1e-3)


# --- items found by driving the FMU as importers do -------------------------------------------------


def test_out_of_range_is_not_hidden_by_the_update_tolerance(slave):
    """With update_tolerance 0.05 a load 2.5 % beyond the table's top (8000 N) kept the held
    in-table point: out_of_range read false and no warning came, the run looking watched."""
    slave.start(update_tolerance=0.05)
    slave.set(W=7900.0, n=400.0)
    assert _step(slave, 0.0, 1e-3)
    assert not slave.get("out_of_range")
    slave.set(W=8100.0)  # within 5 % of 7900 N, outside the table
    assert _step(slave, 1e-3, 1e-3)
    assert slave.get("out_of_range")
    slave.set(W=7950.0)  # back inside, within 5 % of 8100 N
    assert _step(slave, 2e-3, 1e-3)
    assert not slave.get("out_of_range")


def test_seed_outside_its_range_is_refused_by_name(slave):
    """seed = −1 (declared minimum 0) passed, then every step failed with numpy's "expected
    non-negative integer", naming neither the variable nor its range."""
    slave.start(seed=-1)
    assert not _step(slave, 0.0, 1e-3)
    assert any("seed = -1" in m and "[0, 2147483647]" in m for m in _errors(slave))


@pytest.mark.parametrize("period", [0.00105, 0.33333])
def test_an_excitation_period_between_two_samples_is_refused_by_name(slave, period):
    """Inside the declared range, but not a whole number of 0.1 ms samples: every step was
    refused with "rate·duration = 10.5 must be a whole number", not naming the parameter."""
    slave.start(excitation_period=period)
    assert not _step(slave, 0.0, 1e-3)
    assert any("excitation_period" in m and "0.1 ms" in m for m in _errors(slave))


def test_a_state_saved_with_a_nan_input_is_restored(slave):
    """The FMU's own state, saved while W held NaN (set by the importer; its steps are refused),
    was refused on restore, and the master could not go on from it."""
    slave.start()
    slave.set(W=2500.0, n=400.0)
    assert _step(slave, 0.0, 1e-3)
    slave.set(W=math.nan)
    state = slave.fmu.getFMUState()
    assert not _step(slave, 1e-3, 1e-3)  # NaN is refused at the step
    before = len(_errors(slave))
    slave.fmu.setFMUState(state)
    assert not any("refused" in m and "SetFMUstate" in m for m in _errors(slave)[before:])
    slave.set(W=2500.0)
    assert _step(slave, 1e-3, 1e-3)


def test_a_state_saved_in_initialisation_mode_restores_in_step_mode(slave):
    """The natural "initial state" checkpoint: restored after exitInitializationMode it put the
    instance back into initialisation mode, where every doStep is refused and FMI gives the
    master no legal call out."""
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    slave.set(W=2500.0, n=400.0)
    state = slave.fmu.getFMUState()
    slave.fmu.exitInitializationMode()
    assert _step(slave, 0.0, 1e-3)
    first = slave.get("xi", "v_zeta")
    slave.fmu.setFMUState(state)
    assert _step(slave, 0.0, 1e-3)
    assert slave.get("xi", "v_zeta") == first


def test_extreme_parameters_give_no_numpy_warnings(slave):
    """Masses of 1e-9 kg against k_s = 1e15 N/m: long steps overflow and are refused with a log
    line; NumPy's RuntimeWarnings went to the importer's stderr besides."""
    import warnings

    slave.start(m_j=1e-9, m_b=1e-9, k_s=1e15, delta=0.0, mu_c=2.0)
    slave.set(W=4050.0, n=50.0)  # unstable there (λ_max ≈ +7 1/s)
    t = 0.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for h in (1e-3, 1.0, 1e6, 1e9, 1e12):
            if _step(slave, t, h):
                t += h
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)]


def test_outputs_after_initialisation_show_q_at_the_start(slave):
    """The first step is driven from q(t0); the outputs before it read q = 0 and a = 0. The
    reference is the record itself (seed 0, 2 s, the defaults) built by the run time's own class."""
    from wlbfmu.fmu.numerics import Excitation

    slave.start()
    q0 = Excitation(seed=0, duration=2.0).q[0]
    assert q0 != 0.0  # the premise
    assert slave.get("q") == pytest.approx(q0, rel=1e-12)
    assert slave.get("a_xi") != 0.0  # the excitation's force at rest: acc_q · q0
