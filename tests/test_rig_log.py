"""The rig CAN example: examples/rig/rig.dbc and the logs that examples/rig/make_log.py writes.

Timestamps, as python-can 4.x reads them back: BLFReader gives absolute Unix time (the file header
stores the start, truncated to 1 ms, as a UTC SYSTEMTIME; each object an offset in ns from it).
ASCReader gives *relative* seconds by default (the file's numbers, relative to the first frame),
and with ``relative_timestamp=False`` adds the ``Begin Triggerblock`` date (ms precision) parsed as
naive *local* time. make_log.py puts the first frame exactly on EPOCH and writes that date in UTC,
so BLF = EPOCH + ASC-relative everywhere and ASC-absolute = BLF where the local zone is UTC.
"""

from __future__ import annotations

import subprocess
import sys
import time
import zlib
from pathlib import Path

import can
import cantools
import numpy as np
import pytest

from .can_helpers import BLF, DBC, MAKE_LOG, rig_make_log

ASC_NAME = "rig_log.asc"  # not committed (2.2 MB, over the 2 MB limit): generated per session

SPEED_SIGMAS = 5.0  # decoded speed within this many σ of the programme in the holds
SPEED_LSB_RPM = 0.05  # Speed scale: encoding rounds to the LSB, so allow half of it on top
RAMP_MARGIN_S = 0.01  # keep this far from the ends of a hold (the corners of the programme)
NOISE_STD_REL = 0.05  # the sample σ of the speed noise (~1e4 samples) matches the stated σ to 5 %
SPAN_TOL_S = 0.0105  # first/last frame within one 100 Hz period (+ jitter) of 0 / DURATION_S
TIME_MATCH_S = 1e-4  # ASC vs BLF timestamps (ASC stores µs, BLF ns; both are written µs-quantised)
SPECIAL_TIME_TOL_S = 2e-6  # injected frames at their stated times: 1 µs quantum + float64 at 1.7e9 s
GAP_EXCESS_S = 0.021  # the bus-off gap as seen in the log: ≤ one 100 Hz period (+ jitter) each side
TORQUE_RANGE_NM = (4.0, 41.0)  # the brief's "5–40 N·m" friction torque, with room for 3σ noise
TEMP_RANGE_C = (19.0, 22.0)  # ~20 °C plus a slow drift, in 0.5 °C LSBs
PRESSURE_RANGE_MPA = (0.19, 0.31)  # 0.2–0.3 MPa with 5σ (0.01 MPa) of noise


ml = rig_make_log()


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="module")
def blf_frames():
    return list(can.LogReader(str(BLF)))


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> Path:
    """A fresh run of make_log.py (its .blf is compared with the committed one; its .asc is used)."""
    out = tmp_path_factory.mktemp("rig_log")
    proc = subprocess.run([sys.executable, str(MAKE_LOG), "--out", str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope="module")
def asc_path(generated) -> Path:
    return generated / ASC_NAME


@pytest.fixture(scope="module")
def asc_frames(asc_path):
    return list(can.LogReader(str(asc_path)))  # ASCReader: relative timestamps (the default)


def _kinds(frames, db):
    """Split frames: error, remote, unknown id, short (known id, fewer bytes than the DBC), good."""
    known = {(m.frame_id, m.is_extended_frame): m for m in db.messages}
    out = {"error": [], "remote": [], "unknown": [], "short": [], "good": []}
    for f in frames:
        if f.is_error_frame:
            out["error"].append(f)
        elif (f.arbitration_id, f.is_extended_id) not in known:
            out["unknown"].append(f)
        elif f.is_remote_frame:
            out["remote"].append(f)
        elif len(f.data) < known[(f.arbitration_id, f.is_extended_id)].length:
            out["short"].append(f)
        else:
            out["good"].append(f)
    return out


# --- (i) the DBC ----------------------------------------------------------------------------------
# name: (frame id, sender, {signal: (start, length, signed, scale, offset, unit)})
DBC_SPEC = {
    "ShaftSpeed": (0x101, "RigPLC", {"Speed": (0, 16, False, 0.05, 0, "rpm"),
                                     "Direction": (16, 1, False, 1, 0, None)}),
    "BearingLoad": (0x102, "RigPLC", {"LoadingPressure": (0, 16, False, 0.0001, 0, "MPa"),
                                      "LoadCmd": (16, 16, False, 1, 0, "N")}),
    "ShaftTorque": (0x103, "RigPLC", {"Torque": (0, 16, True, 0.1, 0, "N.m")}),
    "WaterTemp": (0x104, "RigPLC", {"Temperature": (0, 8, False, 0.5, -20, "degC")}),
    "BearingStatus": (0x200, "Wlbfmu", {"LambdaMax": (0, 24, True, 0.01, 0, "1/s"),
                                        "Stable": (24, 1, False, 1, 0, None),
                                        "Frequency": (32, 16, False, 0.1, 0, "Hz"),
                                        "VibrationRms": (48, 16, False, 0.001, 0, "mm/s")}),
}


def test_dbc_messages_and_signals(db) -> None:
    assert {m.name for m in db.messages} == set(DBC_SPEC)
    for name, (fid, sender, signals) in DBC_SPEC.items():
        m = db.get_message_by_name(name)
        assert (m.frame_id, m.length, m.senders, m.is_extended_frame) == (fid, 8, [sender], False), name
        assert {s.name for s in m.signals} == set(signals), name
        for sname, (start, length, signed, scale, offset, unit) in signals.items():
            s = m.get_signal_by_name(sname)
            assert (s.start, s.length, s.is_signed) == (start, length, signed), sname
            assert s.byte_order == "little_endian", sname
            assert (s.scale, s.offset, s.unit) == pytest.approx((scale, offset, unit)), sname
            assert s.comment, f"{sname} has no CM_"
    speed = db.get_message_by_name("ShaftSpeed").get_signal_by_name("Speed")
    assert (speed.minimum, speed.maximum) == (0, 3000)
    pressure = db.get_message_by_name("BearingLoad").get_signal_by_name("LoadingPressure")
    assert (pressure.minimum, pressure.maximum) == pytest.approx((0.0, 6.5535))
    direction = db.get_message_by_name("ShaftSpeed").get_signal_by_name("Direction")
    assert {k: str(v).lower() for k, v in direction.choices.items()} == {0: "ahead", 1: "astern"}
    status = db.get_message_by_name("BearingStatus")
    values = {"LambdaMax": -12.34, "Stable": 1, "Frequency": 55.5, "VibrationRms": 1.234}
    assert status.decode(status.encode(values)) == pytest.approx(values)


def test_programme_follows_the_paper() -> None:
    assert ml.load_from_pressure(0.2) == pytest.approx(5120.0)
    assert ml.load_from_pressure(0.3) == pytest.approx(7680.0)
    steps = [n for *_, n in ml.HOLDS]
    assert steps == [20, 40, 60, 80, 110, 140, 180] * 2
    assert [p for *_, p, _ in ml.HOLDS] == [0.2] * 7 + [0.3] * 7
    assert all(b - a == pytest.approx(8.0) for a, b, *_ in ml.HOLDS)
    assert ml.DURATION_S == pytest.approx(2 * (7 * 8 + 6 * 2) + 2 + 3)
    p, n = ml.programme(np.array([9.0, 69.0, 71.5]))  # mid-ramp 20→40, 180→20, pressure ramp
    assert n == pytest.approx([30.0, 100.0, 20.0])
    assert p == pytest.approx([0.2, 0.2, 0.25])


# --- (ii)-(iv) the BLF log ---------------------------------------------------------------------------
def test_blf_time_order_and_span(blf_frames) -> None:
    t = np.array([f.timestamp for f in blf_frames]) - ml.EPOCH
    assert np.all(np.diff(t) >= 0.0)
    assert 0.0 <= t[0] <= SPAN_TOL_S
    assert 0.0 <= ml.DURATION_S - t[-1] <= SPAN_TOL_S


def test_speed_follows_programme(blf_frames, db) -> None:
    msg = db.get_message_by_frame_id(0x101)  # not db.decode_message(int): it ignores frame_id_mask
    good = [f for f in _kinds(blf_frames, db)["good"] if f.arbitration_id == 0x101]
    t = np.array([f.timestamp for f in good]) - ml.EPOCH
    speed = np.array([msg.decode(f.data)["Speed"] for f in good])
    in_hold = np.zeros(t.size, dtype=bool)
    for a, b, *_ in ml.HOLDS:
        in_hold |= (t >= a + RAMP_MARGIN_S) & (t <= b - RAMP_MARGIN_S)
    assert in_hold.sum() > 10_000
    residual = speed[in_hold] - ml.programme(t[in_hold])[1]
    assert np.max(np.abs(residual)) <= SPEED_SIGMAS * ml.SPEED_NOISE_RPM + SPEED_LSB_RPM / 2
    assert np.std(residual) == pytest.approx(ml.SPEED_NOISE_RPM, rel=NOISE_STD_REL)


def test_other_signals_are_plausible(blf_frames, db) -> None:
    good = _kinds(blf_frames, db)["good"]
    by_id: dict[int, list] = {}
    for f in good:
        decoded = db.get_message_by_frame_id(f.arbitration_id).decode(f.data)
        by_id.setdefault(f.arbitration_id, []).append(decoded)
    load_cmd = {d["LoadCmd"] for d in by_id[0x102]}
    assert {5120, 7680} <= load_cmd
    assert (min(load_cmd), max(load_cmd)) == (5120, 7680)
    torque = np.array([d["Torque"] for d in by_id[0x103]])
    assert TORQUE_RANGE_NM[0] < torque.min()
    assert torque.max() < TORQUE_RANGE_NM[1]
    temp = np.array([d["Temperature"] for d in by_id[0x104]])
    assert TEMP_RANGE_C[0] <= temp.min()
    assert temp.max() <= TEMP_RANGE_C[1]
    pressure = np.array([d["LoadingPressure"] for d in by_id[0x102]])
    assert PRESSURE_RANGE_MPA[0] < pressure.min()
    assert pressure.max() < PRESSURE_RANGE_MPA[1]


def test_injected_specials(blf_frames, db) -> None:
    kinds = _kinds(blf_frames, db)
    inj = ml.INJECTED
    for kind, key in (("error", "error_frames"), ("remote", "remote_frames"),
                      ("unknown", "unknown_ids"), ("short", "short_frames")):
        frames = kinds[kind]
        assert len(frames) == inj[key]["count"], kind
        t = np.array([f.timestamp for f in frames]) - ml.EPOCH
        np.testing.assert_allclose(t, inj[key]["times_s"], atol=SPECIAL_TIME_TOL_S, rtol=0, err_msg=kind)
    assert [f.arbitration_id for f in kinds["unknown"]] == list(inj["unknown_ids"]["ids"])
    assert [f.is_extended_id for f in kinds["unknown"]] == list(inj["unknown_ids"]["extended"])
    assert any(f.is_extended_id for f in kinds["unknown"])
    assert all(f.arbitration_id == 0x101 for f in kinds["remote"] + kinds["short"])
    assert all(f.dlc == inj["short_frames"]["dlc"] == len(f.data) for f in kinds["short"])

    t = np.array([f.timestamp for f in blf_frames]) - ml.EPOCH
    start, end = inj["bus_off"]["start_s"], inj["bus_off"]["end_s"]
    assert not np.any((t >= start) & (t < end))
    gaps = np.diff(t)
    i = int(np.argmax(gaps))
    assert t[i] < start
    assert t[i + 1] >= end
    assert inj["bus_off"]["duration_s"] <= gaps[i] <= inj["bus_off"]["duration_s"] + GAP_EXCESS_S


# --- (v) ASC and BLF agree ---------------------------------------------------------------------------
def _assert_same_frames(asc, blf, offset: float) -> None:
    assert len(asc) == len(blf)
    dt = np.array([a.timestamp - (b.timestamp - offset) for a, b in zip(asc, blf, strict=True)])
    assert np.max(np.abs(dt)) <= TIME_MATCH_S
    for a, b in zip(asc, blf, strict=True):
        assert (a.is_error_frame, a.is_remote_frame) == (b.is_error_frame, b.is_remote_frame), b
        if a.is_error_frame:  # ASCReader leaves python-can's default is_extended_id=True on these
            continue
        assert (a.arbitration_id, a.is_extended_id, a.dlc, bytes(a.data), a.channel) == \
               (b.arbitration_id, b.is_extended_id, b.dlc, bytes(b.data), b.channel), b


def test_asc_and_blf_hold_the_same_frames(asc_frames, blf_frames) -> None:
    assert asc_frames[0].timestamp == 0.0  # relative to the first frame
    assert blf_frames[0].timestamp == ml.EPOCH  # absolute; the first frame is at EPOCH
    _assert_same_frames(asc_frames, blf_frames, offset=blf_frames[0].timestamp)


@pytest.mark.skipif(not hasattr(time, "tzset"), reason="needs time.tzset (POSIX)")
def test_asc_absolute_timestamps_in_utc(blf_frames, asc_path, monkeypatch) -> None:
    """ASCReader(relative_timestamp=False) parses the trigger-block date as local time."""
    head = asc_path.read_text().splitlines()[:4]
    assert head[0] == f"date {ml.asc_date(ml.EPOCH)}"
    assert head[3] == f"Begin Triggerblock {ml.asc_date(ml.EPOCH)}"
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    try:
        asc_abs = list(can.ASCReader(str(asc_path), relative_timestamp=False))
    finally:
        monkeypatch.undo()
        time.tzset()
    _assert_same_frames(asc_abs, blf_frames, offset=0.0)


# --- (vi) reproducible -----------------------------------------------------------------------------
def _blf_payload(path: Path) -> bytes:
    """Header (less its file-size field) + decompressed containers of a BLF: to tell a zlib build
    difference from a content one."""
    raw = path.read_bytes()
    out, pos = [raw[:16], raw[24:144]], 144
    while pos < len(raw):
        size = int.from_bytes(raw[pos + 8:pos + 12], "little")
        out.append(zlib.decompress(raw[pos + 32:pos + size]))
        pos += size + size % 4
    return b"".join(out)


def test_make_log_reproduces_the_files(generated: Path) -> None:
    new_blf = generated / BLF.name
    if new_blf.read_bytes() != BLF.read_bytes():
        same = _blf_payload(new_blf) == _blf_payload(BLF)
        pytest.fail("rig_log.blf differs from a fresh run: "
                    + ("only in the zlib stream (another zlib build)" if same else "in its content"))
    assert (generated / ASC_NAME).stat().st_size > 0
