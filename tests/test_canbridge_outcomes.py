"""CAN bridge: the outcome of every run (no false all-clear).

- a file that is not a log of its format, an empty log, or a log with no decodable frame of a
  mapped message: one-line error, exit 2;
- a run with intervals in which the bearing was not watched (FMU refused the step, an input
  missing, inputs outside the FMU's table): those intervals with their reasons in the result,
  ``summary.json``, the PNG and ``--json``, and exit status 4;
- truncation reported only where the file's structure says so (a BLF header's file size).
"""

from __future__ import annotations

import json
import random

import numpy as np
import pytest

from wlbfmu.canbridge.api import replay_log
from wlbfmu.canbridge.replay import ReplaySettings
from wlbfmu.cli import main
from wlbfmu.errors import InputError

from .can_helpers import BLF, DBC, MAPS, cli_args, good, msg, rig_db, steady, write_log

#: Exit status of a run in which part of the log was not watched (documented in the README).
EXIT_NOT_WATCHED = 4
#: A not-watched interval's ends are step ends: known to one FMU step.
ONE_STEP = ReplaySettings().step + 1e-9

TEXT_FORMATS = (".asc", ".trc", ".log", ".csv")


@pytest.fixture(scope="module")
def db():
    return rig_db()


def _junk(seed: int = 7, size: int = 4000) -> bytes:
    rng = random.Random(seed)
    return bytes(rng.randrange(256) for _ in range(size))


def _one_line_error(capsys) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert "Traceback" not in cap.err
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("wlbfmu: error:")
    return lines[0]


def _formats():
    out = [*TEXT_FORMATS, ".blf"]
    try:
        import asammdf  # noqa: F401

        out.append(".mf4")
    except ImportError:
        pass
    return out


@pytest.mark.parametrize("kind", ["random", "empty", "LOGG"])
@pytest.mark.parametrize("suffix", _formats())
def test_a_file_that_is_not_a_log_exits_2_in_one_line(bearing_fmu, tmp_path, capsys, suffix, kind):
    payload = {"random": _junk(), "empty": b"", "LOGG": b"LOGG" + _junk()}[kind]
    path = tmp_path / f"{kind}{suffix}"
    path.write_bytes(payload)
    assert main(cli_args(path, bearing_fmu)) == 2
    line = _one_line_error(capsys)
    assert path.name in line
    assert "header says" not in line  # a random header is not evidence of truncation


def test_a_log_with_no_decodable_mapped_frame_exits_2(bearing_fmu, tmp_path, capsys, db):
    frames = [msg(0.01 * k, 0x7AB, bytes(8)) for k in range(50)]  # only unknown IDs
    torque = db.encode_message("ShaftTorque", {"Torque": 1.0})
    frames += [msg(0.5 + 0.01 * k, 0x103, torque) for k in range(20)]
    path = write_log(tmp_path / "foreign.asc", frames)
    assert main(cli_args(path, bearing_fmu)) == 2
    line = _one_line_error(capsys)
    assert "unknown_id 50" in line
    assert "unmapped 20" in line
    with pytest.raises(InputError, match="log"):
        replay_log(path, DBC, bearing_fmu, MAPS)


def test_refused_steps_are_not_watched_and_exit_4(bearing_fmu, tmp_path, capsys, db):
    """Negative speed (the DBC signal scaled by −1): every step refused, the run says so."""
    path = write_log(tmp_path / "neg.asc", steady(db, 2.0))
    maps = ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed*-1"]
    r = replay_log(path, DBC, bearing_fmu, maps)
    (iv,) = r.not_watched
    assert iv["reason"] == "fmu_refused"
    assert iv["start"] == pytest.approx(0.0, abs=ONE_STEP)
    assert iv["end"] == pytest.approx(r.last_t, abs=ONE_STEP)
    assert iv["detail"]  # the FMU's own message
    assert r.unstable_intervals == []
    out = tmp_path / "out"
    args = ["replay", str(path), "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--map", maps[0],
            "--map", maps[1], "--out", str(out), "--json"]
    assert main(args) == EXIT_NOT_WATCHED
    d = json.loads(capsys.readouterr().out)
    assert d["not_watched"][0]["reason"] == "fmu_refused"
    assert d["watched_fully"] is False
    assert json.loads((out / "summary.json").read_text())["not_watched"] == d["not_watched"]
    assert (out / "replay.png").stat().st_size > 1000  # drawn even with no step done


def test_a_missing_input_is_an_interval_not_watched(bearing_fmu, db):
    """W stops for 2 s while n goes on: not watched from input_timeout after W's last frame."""
    frames = []
    for k in range(300):  # 6 s at 50 Hz
        t = 0.02 * k
        speed, load = good(db, t)
        frames.append(speed)
        if not 2.0 <= t < 4.0:
            frames.append(load)
    s = ReplaySettings()
    r = replay_log(frames, DBC, bearing_fmu, MAPS, settings=s)
    (iv,) = r.not_watched
    assert iv["reason"] == "missing_input"
    assert "W" in iv["detail"]
    last_w = 1.98 + 1e-4
    assert iv["start"] == pytest.approx(last_w + s.input_timeout, abs=ONE_STEP)
    assert iv["end"] == pytest.approx(4.0, abs=ONE_STEP)
    assert not r.watched[(r.t > iv["start"] + ONE_STEP) & (r.t < iv["end"])].any()
    assert r.watched[r.t < 2.0].all()


def test_inputs_outside_the_table_are_not_watched(bearing_fmu, db):
    frames = steady(db, 1.0, load=5000.0)
    r = replay_log(frames, DBC, bearing_fmu, ["W=BearingLoad.LoadCmd*3", "n=ShaftSpeed.Speed"])
    (iv,) = r.not_watched
    assert iv["reason"] == "out_of_table"
    assert not r.watched.any()
    assert r.unstable_intervals == []  # clamped outputs are no verdict


def test_a_clean_log_is_watched_fully_and_exits_0(bearing_fmu, tmp_path, capsys, db):
    path = write_log(tmp_path / "clean.asc", steady(db, 2.0))
    assert main(cli_args(path, bearing_fmu, "--json")) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["not_watched"] == []
    assert d["watched_fully"] is True


def test_the_shipped_log_reports_its_bus_off_gap_as_not_watched(bearing_fmu, capsys):
    """The rig log's injected 1.5 s bus-off (95.25–96.75 s): inputs missing, exit 4.

    The other not-watched intervals are at the programme's 20 r/min holds: the test FMU's table
    starts at 20 r/min (conftest.FMU_SPEEDS) and the rig's sensor noise dips below it."""
    assert main(cli_args(BLF, bearing_fmu, "--json")) == EXIT_NOT_WATCHED
    d = json.loads(capsys.readouterr().out)
    (iv,) = [iv for iv in d["not_watched"] if iv["reason"] == "missing_input"]
    others = [iv for iv in d["not_watched"] if iv["reason"] != "missing_input"]
    assert {o["reason"] for o in others} <= {"out_of_table"}
    speeds = [float(o["detail"].split("n = ")[1].split()[0]) for o in others]
    assert all(19.0 < n < 20.0 for n in speeds)
    s = ReplaySettings()
    assert iv["start"] == pytest.approx(95.25 + s.input_timeout, abs=0.03)
    assert iv["end"] == pytest.approx(96.75, abs=0.03)


def test_a_text_log_cut_mid_line_is_not_called_truncated(bearing_fmu, tmp_path, db):
    """Only a BLF header states the file's size; a text log that stops being readable is a
    read error after the frames read, and the rest of the file is unknown (not watched)."""
    path = write_log(tmp_path / "tail.asc", steady(db, 10.0))  # ≈ 60 kB: several read buffers
    text = path.read_bytes()
    path.write_bytes(text[: len(text) // 2] + _junk(3, 200))
    r = replay_log(path, DBC, bearing_fmu, MAPS)
    assert r.truncated is None
    assert r.read_error is not None
    assert r.counts["decoded"] > 0
    assert np.isfinite(r.outputs["lambda_max"]).all()


# --- nothing evaluated, a broken FMU file, a long silence ------------------------------------------


@pytest.mark.parametrize("kind", ["two frames", "one timestamp"])
def test_a_log_shorter_than_one_step_has_nothing_watched_and_exits_4(bearing_fmu, tmp_path, capsys, db, kind):
    """Zero FMU steps is no evidence of stability: not "watched fully", exit 4, a reason."""
    if kind == "two frames":  # both inputs 0.1 ms apart, then the log ends
        frames = good(db, 0.0)
    else:  # 150 frames, every one at t = 0
        frames = [msg(0.0, f.arbitration_id, f.data) for f in steady(db, 1.5)]
    path = write_log(tmp_path / "short.asc", frames)
    r = replay_log(path, DBC, bearing_fmu, MAPS)
    assert r.t.size == 0
    assert r.watched_fully is False
    (iv,) = r.not_watched
    assert iv["reason"] == "no_step"
    assert "nothing was evaluated" in iv["detail"]
    assert main(cli_args(path, bearing_fmu, "--json")) == EXIT_NOT_WATCHED
    d = json.loads(capsys.readouterr().out)
    assert d["watched_fully"] is False
    assert d["watched_steps"] == 0
    assert [iv["reason"] for iv in d["not_watched"]] == ["no_step"]
    assert main(cli_args(path, bearing_fmu)) == EXIT_NOT_WATCHED
    verdict = capsys.readouterr().out.strip().splitlines()[-1]
    assert "NOTHING was watched" in verdict
    assert "stable" not in verdict


def test_a_run_with_no_step_watched_says_nothing_was_watched(bearing_fmu, tmp_path, capsys, db):
    """Every step refused (negative speed): the verdict must not read "stable wherever watched"."""
    path = write_log(tmp_path / "neg.asc", steady(db, 1.0))
    args = ["replay", str(path), "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--map",
            "W=BearingLoad.LoadCmd", "--map", "n=ShaftSpeed.Speed*-1"]
    assert main(args) == EXIT_NOT_WATCHED
    verdict = capsys.readouterr().out.strip().splitlines()[-1]
    assert verdict == f"  verdict: NOTHING was watched: no verdict (exit {EXIT_NOT_WATCHED})"
    assert main(cli_args(path, bearing_fmu)) == 0  # the same log, watched: the usual verdict
    assert "stable wherever watched (the whole log was watched)" in capsys.readouterr().out


def _without_table(src, dst, cut: bool):
    """A copy of the FMU ``src`` whose operating table is cut in half (``cut``) or left out."""
    import zipfile

    member = "resources/wlbfmu_table.npz"  # where `wlbfmu build` puts it (the runner reads it there)
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        assert member in zin.namelist()  # the premise
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == member:
                if not cut:
                    continue
                data = data[: len(data) // 2]
            zout.writestr(info, data)
    return dst


@pytest.mark.parametrize("cut", [True, False], ids=["truncated", "missing"])
def test_an_fmu_with_a_bad_table_is_an_input_error_before_any_work(bearing_fmu, tmp_path, capsys, db,
                                                                   monkeypatch, cut):
    """A truncated table gave a BadZipFile traceback (exit 1); a missing one let the FMU refuse
    every step (exit 4). Both are a bad FMU file: one line, exit 2, before the FMU is loaded."""
    import wlbfmu.canbridge.api as api

    fmu = _without_table(bearing_fmu, tmp_path / "bad.fmu", cut)
    log = write_log(tmp_path / "clean.asc", steady(db, 0.5))

    def never(*_a, **_k):
        raise AssertionError("the FMU was loaded")

    monkeypatch.setattr(api, "FmuRunner", never)
    assert main(cli_args(log, fmu)) == 2
    line = _one_line_error(capsys)
    assert "--fmu" in line
    assert "bad.fmu" in line
    assert "wlbfmu_table.npz" in line
    assert ("BadZipFile" in line) if cut else ("has none" in line)
    with pytest.raises(InputError) as err:
        replay_log(log, DBC, fmu, MAPS)
    assert err.value.name == "fmu"


def test_a_long_silence_is_one_not_watched_step(bearing_fmu, db):
    """2 s of frames, then two frames 10⁵ s later: the silence was stepped at 0.02 s (5·10⁶
    steps). Past input_timeout it is now one FMU step, reported not watched to its end."""
    s = ReplaySettings()
    frames = [*steady(db, 2.0), *good(db, 1e5)]
    r = replay_log(frames, DBC, bearing_fmu, MAPS, settings=s)
    # the frames' 2 s and the silence's first input_timeout (still watched) at 0.02 s, then one
    # step for the rest of the silence and one for the last frame's
    assert r.t.size <= round((2.0 + s.input_timeout) / s.step) + 3
    (iv,) = r.not_watched
    assert iv["reason"] == "missing_input"
    last = 1.98 + 1e-4  # BearingLoad's last frame before the silence
    assert iv["start"] == pytest.approx(last + s.input_timeout, abs=ONE_STEP)
    assert iv["end"] == pytest.approx(1e5, abs=ONE_STEP)
    assert r.t[-1] == pytest.approx(1e5, abs=ONE_STEP)
    assert r.watched[r.t < 2.0].all()
    assert not r.watched[r.t > last + s.input_timeout + ONE_STEP].any()
    assert len(r.gaps) == 1
    assert np.isfinite(r.outputs["lambda_max"]).all()


def test_one_long_fmu_step_equals_the_short_steps_it_replaces(bearing_fmu):
    """The premise of the silence's single step: on held inputs the FMU's step is exact at any
    length, so 150 steps of 0.02 s and one of 3 s end in the same state."""
    from wlbfmu.canbridge.api import DEFAULT_PARAMS
    from wlbfmu.fmu.runner import FmuRunner, output_index

    h, m = ReplaySettings().step, 150
    motion = [output_index(n) for n in ("xi", "kappa", "zeta", "v_xi", "v_kappa", "v_zeta")]
    with FmuRunner(bearing_fmu, DEFAULT_PARAMS) as a, FmuRunner(bearing_fmu, DEFAULT_PARAMS) as b:
        for k in range(10):  # the same start: 10 steps
            a.step(k * h, h, 5000.0, 100.0)
            b.step(k * h, h, 5000.0, 100.0)
        for k in range(10, 10 + m):
            short = a.step(k * h, h, 5000.0, 100.0)
        long = b.step(10 * h, m * h, 5000.0, 100.0)
    x_short = np.array([short[i] for i in motion])
    x_long = np.array([long[i] for i in motion])
    assert np.abs(x_short).max() > 0  # the excitation drives it: a real comparison
    np.testing.assert_allclose(x_long, x_short, rtol=1e-6, atol=1e-9 * np.abs(x_short).max())


def test_the_tail_after_the_last_whole_step_is_stepped(bearing_fmu, tmp_path, capsys, db):
    """With ``--step 5`` on a 9 s log the last 4 s (after the last whole step) are evaluated too.

    Before, a tail shorter than one step was never stepped, yet the log was reported watched to
    its end: here the tail is the low-speed part, where the test FMU is unstable (λ_max > 0 at
    20 r/min and 5000 N, stable at 400 r/min: checked on the whole-step replay below).
    """
    frames = steady(db, 5.0, speed=400.0) + steady(db, 4.0, t0=5.0, speed=20.0)
    path = write_log(tmp_path / "tail.asc", frames)
    fine = replay_log(path, DBC, bearing_fmu, MAPS)  # the premise, at the default 0.02 s step
    lam = fine.outputs["lambda_max"]
    assert (lam[fine.t < 4.9] < 0).all()
    assert (lam[fine.t > 5.5] > 0).all()
    last = frames[-1].timestamp
    r = replay_log(path, DBC, bearing_fmu, MAPS, settings=ReplaySettings(step=5.0))
    start = 1e-4  # the FMU starts at the second input's first frame (``good``)
    assert r.t.tolist() == pytest.approx([start + 5.0, last])  # one whole step, then the tail
    assert r.watched.all()
    assert r.watched_fully
    assert r.outputs["lambda_max"][-1] > 0
    # the tail's own start, not its end minus one step
    assert r.unstable_intervals == [[pytest.approx(start + 5.0), pytest.approx(last)]]
    assert main(cli_args(path, bearing_fmu, "--step", "5", "--json")) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["log_seconds"] == pytest.approx(last)
    assert len(d["unstable_intervals"]) == 1
