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
