"""FMU states and communication points through fmpy: what is refused, and that the instance lives on.

pythonfmu 0.7 reports fmi2DeSerializeFMUstate and fmi2SetFMUstate as fmi2OK unless Python raises,
and a raise is fmi2Fatal: fmpy then crashes on the next call. A refused state therefore shows as
an fmi2Error log line with the instance unchanged. The sequences that feed the FMU bad states run
in a forked child, so that a regression kills the child and not the test session. The FMU is the
one of tests/test_fmu_rules.py (the session build, or ``WLBFMU_TEST_FMU``).
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import os
import traceback

import pytest

from .test_fmu import Slave
from .test_fmu_rules import OUTPUTS, _step, fmu, unzipped  # noqa: F401 - module fixtures

pytestmark = pytest.mark.slow  # builds and drives an FMU, like the other FMU modules

#: A child that has not answered in this time is hung [s].
CHILD_TIMEOUT = 60.0
#: Calls with the same corrupt bytes: the third one crashed fmpy before the fix.
REPEATS = 3
#: Bytes that are no serialized state of the FMU, some not even JSON.
CORRUPT = (b"{", b"", b"\xff\xfe\x00", b"[1, 2", b"null", b"[]", b"{}", b'"state"', b"1e999",
           b"[" * 100_000, b'{"xi": 1}' + b" " * 10)
STEP = 1e-3  # s


def _child(conn, target, args):
    try:
        conn.send(target(*args))
    except BaseException:  # noqa: BLE001 - report everything to the parent, then leave
        conn.send(traceback.format_exc(limit=6))
    finally:
        conn.close()
        os._exit(0)  # no interpreter teardown in the child: it shares the parent's loaded libraries


def _in_child(target, *args) -> dict:
    """``target(*args)`` in a forked child: its result, or the test fails with why it did not return."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(child, target, args))
    p.start()
    child.close()
    try:
        got = parent.recv() if parent.poll(CHILD_TIMEOUT) else "no answer (hung)"
    except EOFError:  # the child died before it answered
        got = None
    p.join(CHILD_TIMEOUT)
    if p.is_alive():
        p.kill()
    assert p.exitcode == 0, f"the child died (exit code {p.exitcode}): the FMU took its importer down"
    assert isinstance(got, dict), got
    return got


def _errors(slave: Slave, since: int = 0) -> list[str]:
    return [msg for status, msg in slave.log[since:] if status == 3]


def _started(fmu_path, unzip, name: str) -> tuple[Slave, bytes, list]:
    """An instance stepped to 2 ms; the serialized state at 1 ms and the outputs at 2 ms."""
    s = Slave(fmu_path, unzip, name).start()
    assert _step(s, 0.0, STEP)
    blob = s.fmu.serializeFMUstate(s.fmu.getFMUState())
    assert _step(s, STEP, STEP)
    return s, blob, s.get(*OUTPUTS)


# --- corrupt bytes: refused, never fatal, the instance keeps its state ----------------------------


def _corrupt_bytes(fmu_path, unzip):
    s, blob, at_2ms = _started(fmu_path, unzip, "corrupt")
    good = s.fmu.deSerializeFMUstate(blob)
    s.fmu.setFMUState(good)  # back at 1 ms: the state the corrupt restores must leave alone
    before = s.get(*OUTPUTS)
    rounds = []
    for data in CORRUPT:
        for _ in range(REPEATS):
            n = len(s.log)
            state = s.fmu.deSerializeFMUstate(data)  # fmpy raises on any status above fmi2Warning
            s.fmu.setFMUState(state)
            s.fmu.freeFMUState(state)
            rounds.append((data[:12], s.get(*OUTPUTS) == before, _errors(s, n)))
    stepped = _step(s, STEP, STEP)
    after = s.get(*OUTPUTS)
    s.fmu.setFMUState(good)  # a valid state is still restored after all that
    again = _step(s, STEP, STEP) and s.get(*OUTPUTS)
    s.close()
    return {"rounds": rounds, "stepped": stepped, "after": after, "at_2ms": at_2ms, "again": again}


def test_corrupt_bytes_are_refused_and_the_instance_keeps_its_state(fmu, unzipped):  # noqa: F811
    got = _in_child(_corrupt_bytes, str(fmu), unzipped)
    assert len(got["rounds"]) == len(CORRUPT) * REPEATS
    for data, unchanged, errors in got["rounds"]:
        assert unchanged, f"{data!r}: the outputs changed"
        assert len(errors) == 1, (data, errors)
        assert "fmi2SetFMUstate refused" in errors[0], errors[0]
        assert "expected" in errors[0], errors[0]
    assert "not JSON" in got["rounds"][0][2][0]  # b"{": says what is wrong with the bytes
    # the 1 ms state was kept: its step lands exactly where the first run was at 2 ms
    assert got["stepped"]
    assert got["after"] == got["at_2ms"]
    assert got["again"] == got["at_2ms"]


# --- states that parse but are not the FMU's -------------------------------------------------------


#: {case: (what the log must name, the edit of the state at 1 ms as a JSON object)}.
EDITS = {
    "xi NaN": ("'xi'", lambda d: {**d, "xi": math.nan}),
    "lambda_max inf": ("'lambda_max'", lambda d: {**d, "lambda_max": math.inf}),
    "z NaN": ("'_z'", lambda d: {**d, "_z": [math.nan] * 6}),
    "z short": ("'_z'", lambda d: {**d, "_z": d["_z"][:5]}),
    "held short": ("'_held'", lambda d: {**d, "_held": d["_held"][:3]}),
    # m_j = 0 kg: outside its range, the eigen-analysis of the held point would divide by it
    "held mass 0": ("'_held'", lambda d: {**d, "_held": [*d["_held"][:2], 0.0, *d["_held"][3:]]}),
    "W a string": ("'W'", lambda d: {**d, "W": "2500"}),
    "stable a number": ("'stable'", lambda d: {**d, "stable": 1}),
    "seed a float": ("'seed'", lambda d: {**d, "seed": 2.5}),
    "seed beyond int32": ("'seed'", lambda d: {**d, "seed": 2**40}),
    "mode unknown": ("'_mode'", lambda d: {**d, "_mode": "running"}),
    "time NaN": ("'_time'", lambda d: {**d, "_time": math.nan}),
    "unknown key": ("'_runtime'", lambda d: {**d, "_runtime": None}),
    "missing key": ("'_z'", lambda d: {k: v for k, v in d.items() if k != "_z"}),
    "a list": ("JSON object", lambda d: [d]),
}


def _edited_state(fmu_path, unzip, label):
    s, blob, before = _started(fmu_path, unzip, "edited")
    data = json.dumps(EDITS[label][1](json.loads(blob))).encode()  # NaN, Infinity: as the repro wrote
    n = len(s.log)
    s.fmu.setFMUState(s.fmu.deSerializeFMUstate(data))
    got = {"unchanged": s.get(*OUTPUTS) == before, "outputs": s.get(*OUTPUTS), "errors": _errors(s, n)}
    got["next"] = _step(s, 2 * STEP, STEP)  # from the time of the state kept
    s.close()
    return got


@pytest.mark.parametrize("label", list(EDITS))
def test_a_state_that_is_not_the_fmus_is_refused(fmu, unzipped, label):  # noqa: F811
    key = EDITS[label][0]
    got = _in_child(_edited_state, str(fmu), unzipped, label)
    assert got["unchanged"]
    assert all(math.isfinite(x) for x in got["outputs"])
    assert len(got["errors"]) == 1, got["errors"]
    assert "fmi2SetFMUstate refused" in got["errors"][0]
    assert key in got["errors"][0], got["errors"][0]
    assert "expected" in got["errors"][0], got["errors"][0]
    assert got["next"]


# --- doStep after fmi2Terminate ---------------------------------------------------------------------


def test_do_step_after_terminate_is_refused(fmu, unzipped):  # noqa: F811
    s = Slave(fmu, unzipped, "terminated").start()
    try:
        assert _step(s, 0.0, STEP)
        before = s.get(*OUTPUTS)
        s.fmu.terminate()
        assert not _step(s, STEP, STEP)  # fmi2Discard (pythonfmu 0.7's only refusal of a step)
        assert any("fmi2Terminate" in m for m in _errors(s)), s.log
        assert s.get(*OUTPUTS) == before
        s.fmu.setFMUState(s.fmu.getFMUState())  # a restore does not undo fmi2Terminate
        assert not _step(s, STEP, STEP)
    finally:
        s.fmu.freeInstance()


# --- the communication point follows the FMU's time ----------------------------------------------


@pytest.fixture
def slave(fmu, unzipped):  # noqa: F811
    s = Slave(fmu, unzipped, "time")
    yield s
    s.close()


def test_a_step_back_in_time_is_refused_unless_a_state_is_restored(slave):
    slave.start()
    t = 0.0
    for _ in range(3):
        assert _step(slave, t, STEP)
        t += STEP
    saved = slave.fmu.getFMUState()
    before = slave.get(*OUTPUTS)
    assert not _step(slave, t - STEP, STEP)  # the last step again, without a restore
    assert any("before the FMU's time" in m and "restore" in m for m in _errors(slave)), slave.log
    assert slave.get(*OUTPUTS) == before
    assert _step(slave, math.nextafter(t, 0.0), STEP)  # an ulp early is round-off: taken
    first = slave.get(*OUTPUTS)
    slave.fmu.setFMUState(saved)
    assert _step(slave, t, STEP)  # from the restored state's time
    assert slave.get(*OUTPUTS) == first
    assert _step(slave, t + 0.5, STEP)  # ahead: taken (a master moves on after a refused step)
    slave.fmu.freeFMUState(saved)


def test_a_step_before_the_start_time_is_refused(slave):
    slave.fmu.setupExperiment(startTime=1.0)
    slave.fmu.enterInitializationMode()
    slave.fmu.exitInitializationMode()
    assert not _step(slave, 0.0, STEP)
    assert any("before the FMU's time, 1.0 s" in m for m in _errors(slave)), slave.log
    assert _step(slave, 1.0, STEP)


def _after_a_refused_restore(fmu_path, unzip):
    s, blob, _ = _started(fmu_path, unzip, "refused")  # the state at 1 ms; the FMU is at 2 ms
    d = json.loads(blob)
    d["xi"] = math.nan
    s.fmu.setFMUState(s.fmu.deSerializeFMUstate(json.dumps(d).encode()))
    n = len(s.log)
    got = {"back": _step(s, STEP, STEP),  # where the master believes the FMU is
           "ahead": _step(s, 3 * STEP, STEP)}  # ahead: taken otherwise, not after a refused restore
    got["errors"] = _errors(s, n)
    got["here"] = _step(s, 2 * STEP, STEP)  # the time of the state kept
    got["then_ahead"] = _step(s, 10 * STEP, STEP)  # a good step ends the caution
    s.close()
    return got


def test_after_a_refused_restore_the_next_step_must_start_at_the_state_kept(fmu, unzipped):  # noqa: F811
    got = _in_child(_after_a_refused_restore, str(fmu), unzipped)
    assert not got["back"]
    assert not got["ahead"]
    assert len(got["errors"]) == 2, got
    assert all("fmi2SetFMUstate was refused" in m for m in got["errors"]), got
    assert got["here"]
    assert got["then_ahead"]
