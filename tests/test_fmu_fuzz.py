"""Fuzz of the bearing FMU through fmpy: random call sequences, each in its own process.

Hypothesis draws (derandomised: the same 200 sequences on every run) sequences of sets (inputs,
parameters, outputs, wrong types, unknown references, non-finite and out-of-range values),
steps (from 1e-320 s to 1e6 s, zero, negative, non-finite, times that overflow, times before the
last step's end), state save/restore, and arbitrary bytes restored as a serialized state. Each
sequence runs in a forked child (a crash, e.g. fmpy calling an instance after fmi2Fatal, ends that
child only), which checks after every call:

* no call returns fmi2Fatal or fmi2Error-from-an-exception (the instance must survive);
* every fmi2OK step leaves every Real output finite;
* every refused (fmi2Discard) step, and every restore of bytes, leaves every output as it was.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import resource
import traceback

import pytest
from fmpy import extract, read_model_description
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .test_fmu_rules import fmu  # noqa: F401 - the module fixture (session build or WLBFMU_TEST_FMU)

#: Sequences per run (the issue's floor for CI) and calls per sequence (short: one fork each).
SEQUENCES = 200
CALLS = 12
#: A child that has not answered in this time is hung [s].
CHILD_TIMEOUT = 60.0
#: Address space of a child [bytes]: a step that tries to take gigabytes fails inside it (the
#: allocation raises, which the FMU must turn into a refused step) instead of swapping the host.
CHILD_MEMORY = 3 * 2**30

_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-320, 1e-9, 0.02, 0.2, 1.0, 2.0, 10.0, 100.0, 2500.0, 8000.0, 1e5, 1e9]),
)
_steps = st.one_of(
    st.sampled_from([1e-320, 1e-30, 1e-9, 1e-4, 1e-3, 2.5e-4, 0.1, 1.0, 100.0, 1e6, 0.0, -1e-3,
                     math.inf, math.nan]),
    st.floats(min_value=1e-12, max_value=10.0),
)
_names = st.sampled_from(["W", "n", "mu_c", "k_s", "m_j", "delta", "excitation_scale", "excitation_period",
                          "saturation_limit", "update_tolerance", "seed", "excitation_on", "xi", "lambda_max",
                          "stable", "regime"])
_op = st.one_of(
    st.tuples(st.just("set"), _names, _values),
    st.tuples(st.just("step"), _steps, st.sampled_from([None, 1e308, 5e-3])),
    st.tuples(st.just("save")), st.tuples(st.just("restore")),
    st.tuples(st.just("restore bytes"), st.one_of(st.binary(max_size=64), st.sampled_from(
        [b"{", b"", b"[]", b"{}", b'{"xi": NaN}', b"[" * 10_000]))),
    st.tuples(st.just("wrong"), st.sampled_from(["getReal", "getInteger", "getBoolean", "setReal"]),
              st.sampled_from(["stable", "regime", "xi", 9999])),
)
_sequence = st.tuples(st.dictionaries(st.sampled_from(["W", "n", "excitation_on", "k_s", "seed"]), _values,
                                      max_size=3),
                      st.lists(_op, min_size=1, max_size=CALLS))


def _run(fmu_path: str, unzip: str, start: dict, ops: list) -> str:
    """One sequence; '' when every check held, else what failed (raised checks are caught)."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu_path)
    var = {v.name: v for v in md.modelVariables}
    reals = [v.valueReference for v in md.modelVariables if v.type == "Real" and v.causality == "output"]
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="fuzz")
    s.instantiate(loggingOn=False)

    def call(f, *args):
        """(ok, result): False on a Discard/Error status; a Fatal status is a failure."""
        try:
            return True, f(*args)
        except FMICallException as exc:
            if "fatal" in str(exc):
                raise AssertionError(f"fmi2Fatal from {getattr(f, '__name__', f)}{args}") from exc
            return False, None

    def set_value(name, value):
        v = var[name]
        if v.type == "Real":
            return call(s.setReal, [v.valueReference], [float(value)])
        if v.type == "Integer":
            iv = int(value) if math.isfinite(value) and abs(value) < 2**31 else 0
            return call(s.setInteger, [v.valueReference], [iv])
        return call(s.setBoolean, [v.valueReference], [bool(value == value and value)])

    def outputs():
        return call(s.getReal, reals)[1]

    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for name, value in start.items():
        set_value(name, value)
    call(s.exitInitializationMode)
    t, saved = 0.0, None
    for op in ops:
        if op[0] == "set":
            set_value(op[1], op[2])
        elif op[0] == "step":
            h, t0 = op[1], t if op[2] is None else op[2]
            before = outputs()
            ok, _ = call(s.doStep, t0, h)
            after = outputs()
            if ok:
                bad = [md.modelVariables[vr].name for vr, x in zip(reals, after, strict=True)
                       if not math.isfinite(x)]
                if bad:
                    return f"doStep({t0!r}, {h!r}) fmi2OK with non-finite {bad}"
                t = t0 + h if math.isfinite(t0 + h) else t
            elif [repr(x) for x in after] != [repr(x) for x in before]:
                return f"doStep({t0!r}, {h!r}) refused but the outputs changed"
        elif op[0] == "save":
            if saved is not None:
                s.freeFMUState(saved)
            saved = s.getFMUState()
        elif op[0] == "restore" and saved is not None:
            call(s.setFMUState, saved)
        elif op[0] == "restore bytes":  # refused with a log, never fmi2Fatal; the state kept
            before = outputs()
            ok, state = call(s.deSerializeFMUstate, op[1])
            if ok:
                call(s.setFMUState, state)
                s.freeFMUState(state)
            if [repr(x) for x in outputs()] != [repr(x) for x in before]:
                return f"restoring the bytes {op[1]!r} changed the outputs"
        elif op[0] == "wrong":
            vr = var[op[2]].valueReference if op[2] in var else op[2]
            f = {"getReal": s.getReal, "getInteger": s.getInteger, "getBoolean": s.getBoolean}.get(op[1])
            if f is not None:
                call(f, [vr])
            else:
                call(s.setReal, [vr], [1.0])
    s.terminate()
    s.freeInstance()
    return ""


def _child(conn, fmu_path, unzip, start, ops):
    try:
        resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY, CHILD_MEMORY))
        conn.send(_run(fmu_path, unzip, start, ops))
    except BaseException:  # noqa: BLE001 - report everything to the parent, then leave
        conn.send(traceback.format_exc(limit=4))
    finally:
        conn.close()
        os._exit(0)  # no interpreter teardown in the child: it shares the parent's loaded libraries


@pytest.fixture(scope="module")
def unzipped(fmu, tmp_path_factory):  # noqa: F811
    return extract(fmu, str(tmp_path_factory.mktemp("unzip_fuzz")))


def test_fuzzed_call_sequences_never_crash_or_return_non_finite(fmu, unzipped):  # noqa: F811
    ctx = mp.get_context("fork")
    seen = []

    @settings(max_examples=SEQUENCES, derandomize=True, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(_sequence)
    def check(sequence):
        start, ops = sequence
        parent, child = ctx.Pipe(duplex=False)
        p = ctx.Process(target=_child, args=(child, str(fmu), unzipped, start, ops))
        p.start()
        child.close()
        got = parent.recv() if parent.poll(CHILD_TIMEOUT) else "no answer (hung)"
        p.join(CHILD_TIMEOUT)
        if p.is_alive():
            p.kill()
        seen.append(1)
        assert p.exitcode == 0, f"child died with exit code {p.exitcode}: start {start}, ops {ops}"
        assert got == "", f"{got}\nstart {start}\nops {ops}"

    check()
    assert len(seen) >= SEQUENCES
