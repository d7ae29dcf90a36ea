"""CAN bridge: replay, virtual-bus round trip, log formats, robustness, socketcan.

The FMU is the session's test FMU (``bearing_fmu``: Table 1 bearing on a coarse grid, table
1–8 kN × 20–2000 r/min). The shipped rig log drives it with W from ``BearingLoad.LoadCmd``
(5.12 / 7.68 kN) and n from ``ShaftSpeed.Speed``: the rig's loads on the simulation bearing, which
crosses its critical speed inside the programme (the rig bearing itself, on its [A] data, is
unstable everywhere: tests/test_findings.py).
"""

from __future__ import annotations

import json
import math
import threading
import time

import can
import cantools
import numpy as np
import pytest

from wlbfmu.canbridge.api import DEFAULT_PARAMS, replay_log
from wlbfmu.canbridge.api import monitor_bus as monitor
from wlbfmu.canbridge.replay import ReplaySettings
from wlbfmu.canbridge.result import intervals
from wlbfmu.cli import main
from wlbfmu.errors import MappingError
from wlbfmu.fmu.runner import OUTPUTS, FmuRunner, output_index

from .can_helpers import BLF, DBC, MAPS, rig_make_log

#: Steps can shift by one when a format stores timestamps more coarsely (TRC/CSV: µs).
ONE_STEP = ReplaySettings().step + 1e-9
#: Exit status of a run with intervals not watched (wlbfmu.cli._can).
EXIT_NOT_WATCHED = 4


ml = rig_make_log()


@pytest.fixture(scope="module")
def frames():
    return list(can.LogReader(str(BLF)))


@pytest.fixture(scope="module")
def shipped(bearing_fmu):
    """The shipped log replayed end to end."""
    return replay_log(BLF, DBC, bearing_fmu, MAPS)


# --- test 1: end to end ------------------------------------------------------------------------


def test_replay_matches_the_fmu_run_directly(shipped, bearing_fmu):
    """The same held-input profile fed to the FMU directly gives the same λ_max and intervals."""
    r = shipped
    assert r.t.size > 5_000  # 141 s at 0.02 s
    h = ReplaySettings().step
    i = output_index("lambda_max")
    with FmuRunner(bearing_fmu, DEFAULT_PARAMS) as fmu:
        lam = np.array([fmu.step(k * h, h, w, n)[i] for k, (w, n) in enumerate(zip(r.load, r.speed,
                                                                                     strict=True))])
    np.testing.assert_array_equal(lam, r.outputs["lambda_max"])
    # the verdict comes from watched steps only (the 20 r/min holds dip below the test table)
    assert intervals(r.t, (lam > 0) & r.watched, h) == r.unstable_intervals
    # the programme: unstable at the low-speed steps of each pressure, stable at the high ones
    raw = intervals(r.t, lam > 0, h)
    assert len(raw) == 2
    (a0, b0), (a1, b1) = raw
    assert a0 == pytest.approx(0.0, abs=0.02)
    assert b0 < 68.0 < a1 < b1 < ml.DURATION_S
    assert (b1 - a1) > (b0 - a0)  # the higher load stays unstable to a higher speed (docs/model.md §11)


def test_injected_frames_are_counted_by_reason(shipped):
    c = shipped.counts
    inj = ml.INJECTED
    assert c["error_frame"] == inj["error_frames"]["count"]
    assert c["remote_frame"] == inj["remote_frames"]["count"]
    assert c["unknown_id"] == inj["unknown_ids"]["count"]
    assert c["malformed"] == inj["short_frames"]["count"]
    assert c["read"] == c["decoded"] + sum(c[k] for k in ("error_frame", "remote_frame", "unknown_id",
                                                           "malformed", "unmapped", "decode_error",
                                                           "time_reversal"))
    (gap,) = shipped.gaps
    start, end = inj["bus_off"]["start_s"], inj["bus_off"]["end_s"]
    assert gap[0] == pytest.approx(start, abs=0.02)
    assert gap[1] == pytest.approx(end, abs=0.02)


def test_replay_writes_mf4_results(bearing_fmu, tmp_path, capsys):
    asammdf = pytest.importorskip("asammdf", reason="MF4 needs the mf4 extra")
    args = ["replay", str(BLF), "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--out", str(tmp_path), "--mf4",
            "--json", *(x for m in MAPS for x in ("--map", m))]
    assert main(args) == EXIT_NOT_WATCHED  # the log's bus-off gap was not watched
    json.loads(capsys.readouterr().out)
    csv_rows = (tmp_path / "replay.csv").read_text().splitlines()
    mdf = asammdf.MDF(str(tmp_path / "replay.mf4"))
    lam = mdf.get("lambda_max")
    assert lam.unit == "1/s"
    assert lam.samples.size == len(csv_rows) - 1
    first = [float(v) for v in csv_rows[1].split(",")]
    column = csv_rows[0].split(",").index("lambda_max")
    assert lam.samples[0] == pytest.approx(first[column], rel=1e-5)  # CSV keeps 6 significant digits
    assert lam.timestamps[0] == pytest.approx(first[0], abs=1e-6)
    # every channel carries the unit the FMU itself declares (its modelDescription.xml)
    declared = _declared_outputs(bearing_fmu)
    assert {name: mdf.get(name).unit for name in ("W", "n", *OUTPUTS)} == {
        name: declared[name][1] for name in ("W", "n", *OUTPUTS)}


def test_cli_replay_json_and_files(bearing_fmu, tmp_path, capsys):
    args = ["replay", str(BLF), "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--out", str(tmp_path),
            "--json", *(x for m in MAPS for x in ("--map", m))]
    assert main(args) == EXIT_NOT_WATCHED  # the log's bus-off gap was not watched
    d = json.loads(capsys.readouterr().out)
    for key in ("unstable_intervals", "unknown_id", "malformed", "error_frame", "remote_frame", "frames",
                "not_watched"):
        assert key in d
    assert d["malformed"] == 2
    assert len(d["unstable_intervals"]) >= 2
    assert (tmp_path / "replay.png").stat().st_size > 1000
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["unstable_intervals"] == d["unstable_intervals"]
    header = (tmp_path / "replay.csv").read_text().splitlines()[0].split(",")
    # every output the FMU declares, Real ones first, then Boolean, then Integer
    declared = _declared_outputs(bearing_fmu)
    by_type = [n for kind in ("Real", "Boolean", "Integer") for n, (k, _) in declared.items()
               if k == kind and n not in ("W", "n")]
    assert header == ["t_s", "W_n", "n_rpm", *by_type]


def _declared_outputs(fmu) -> dict[str, tuple[str, str]]:
    """{name: (type, unit or "")} of the FMU's inputs W, n and its outputs, read from its
    modelDescription.xml (value-reference order)."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    return {v.name: (v.type, v.unit or "") for v in md.modelVariables
            if v.causality == "output" or v.name in ("W", "n")}


# --- test 2: virtual bus round trip --------------------------------------------------------------


def test_virtual_bus_round_trip(bearing_fmu, frames):
    """A publisher thread plays 30 s of the log, monitor listens and publishes BearingStatus, a
    third bus receives and decodes it: λ_max as in the replay of the same frames."""
    part = [f for f in frames if f.timestamp - frames[0].timestamp < 30.0]
    ref_sink = _Collector()
    replay_log(iter(part), DBC, bearing_fmu, MAPS, publish=ref_sink)
    db = cantools.database.load_file(str(DBC))
    status = db.get_message_by_name("BearingStatus")
    pub = can.Bus(interface="virtual", channel="rig-rt", preserve_timestamps=True)
    listen = can.Bus(interface="virtual", channel="rig-rt")
    out = can.Bus(interface="virtual", channel="results-rt")
    sink = can.Bus(interface="virtual", channel="results-rt")
    stop = threading.Event()
    received = []
    box = {}

    def run_monitor():
        box["result"] = monitor(listen, DBC, bearing_fmu, MAPS, publish=out, stop=stop)

    def collect():
        while True:
            m = sink.recv(timeout=0.5)
            if m is None:
                if stop.is_set():
                    return
                continue
            received.append(m)

    threads = [threading.Thread(target=run_monitor), threading.Thread(target=collect)]
    for th in threads:
        th.start()
    try:
        for f in part:
            pub.send(f)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not _consumed(listen):
            time.sleep(0.05)
    finally:
        time.sleep(0.3)
        stop.set()
        for th in threads:
            th.join(timeout=30)
        for b in (pub, listen, out, sink):
            b.shutdown()
    res = box["result"]
    assert res.counts["read"] == len(part)
    lam = [status.decode(m.data)["LambdaMax"] for m in received if m.arbitration_id == status.frame_id]
    ref_lam = [status.decode(m.data)["LambdaMax"] for m in ref_sink.sent]
    assert len(lam) == len(ref_lam) > 100
    np.testing.assert_allclose(lam, ref_lam, atol=0.005)  # DBC resolution 0.01 1/s


class _Collector:
    """A stand-in bus that keeps what it is sent."""

    def __init__(self) -> None:
        self.sent = []

    def send(self, msg) -> None:
        self.sent.append(msg)


def _consumed(bus) -> bool:
    """The virtual bus's receive queue is empty: monitor has taken every frame sent."""
    return bus.queue.empty()


# --- test 3: every log format ---------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".csv", ".log", ".trc", ".mf4"])
def test_every_log_format_gives_the_same_results(bearing_fmu, frames, tmp_path, suffix):
    if suffix == ".mf4":
        pytest.importorskip("asammdf", reason="MF4 needs the mf4 extra")
    part = [f for f in frames if f.timestamp - frames[0].timestamp < 40.0]
    path = tmp_path / f"part{suffix}"
    with can.Logger(str(path)) as writer:
        for f in part:
            writer.on_message_received(f)
    ref = replay_log(iter(part), DBC, bearing_fmu, MAPS)
    got = replay_log(path, DBC, bearing_fmu, MAPS)
    # python-can's TRCWriter does not log remote frames ("not implemented"): they are not in the file
    lost = ref.counts["remote_frame"] if suffix == ".trc" else 0
    assert got.counts["read"] == ref.counts["read"] - lost
    assert got.counts["remote_frame"] == ref.counts["remote_frame"] - lost
    assert got.counts["decoded"] == ref.counts["decoded"]
    assert abs(got.t.size - ref.t.size) <= 1
    assert len(got.unstable_intervals) == len(ref.unstable_intervals) >= 1
    for (a, b), (c, d) in zip(got.unstable_intervals, ref.unstable_intervals, strict=True):
        assert abs(a - c) <= ONE_STEP
        assert abs(b - d) <= ONE_STEP


# --- test 4: robustness -----------------------------------------------------------------------------


def _msg(t, arb, data, **kw):
    return can.Message(timestamp=t, arbitration_id=arb, data=bytes(data), is_extended_id=False, **kw)


def _good(db, t, speed=100.0, load=5000.0):
    return [_msg(t, 0x101, db.encode_message("ShaftSpeed", {"Speed": speed, "Direction": 0})),
            _msg(t + 1e-4, 0x102, db.encode_message("BearingLoad", {"LoadingPressure": 0.2,
                                                                    "LoadCmd": load}))]


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


def test_timestamps_jumping_back_are_skipped_and_counted(bearing_fmu, db):
    frames = [f for k in range(50) for f in _good(db, 1000.0 + 0.02 * k)]
    back = _good(db, 999.0, speed=20.0)[0]
    jumped = [*frames[:40], back, *frames[40:]]
    ref = replay_log(iter(frames), DBC, bearing_fmu, MAPS)
    got = replay_log(iter(jumped), DBC, bearing_fmu, MAPS)
    assert got.counts["time_reversal"] == 1
    np.testing.assert_array_equal(got.outputs["lambda_max"], ref.outputs["lambda_max"])


def test_gaps_are_recorded_and_stepped_through(bearing_fmu, db):
    frames = [f for k in range(20) for f in _good(db, 0.05 * k)]
    frames += [f for k in range(20) for f in _good(db, 5.0 + 0.05 * k)]
    r = replay_log(iter(frames), DBC, bearing_fmu, MAPS)
    assert len(r.gaps) == 1
    assert r.gaps[0][1] - r.gaps[0][0] == pytest.approx(4.05, abs=0.01)
    assert r.t[-1] == pytest.approx(5.95, abs=ONE_STEP)  # the FMU kept stepping on the held inputs


def test_input_filter_is_a_first_order_lag(bearing_fmu, db):
    """A speed step 100 → 200 r/min: after one time constant the held input is 1 − 1/e of the way."""
    tau = ReplaySettings().filter
    frames = [f for k in range(50) for f in _good(db, 0.01 * k, speed=100.0)]
    frames += [f for k in range(50, 200) for f in _good(db, 0.01 * k, speed=200.0)]
    r = replay_log(iter(frames), DBC, bearing_fmu, MAPS)
    i = np.searchsorted(r.t, 0.5 + tau)  # held value over the step ending one τ after the change
    # each sample counts as held since the previous one, so the lag is known to one sample period:
    # 100 r/min · e⁻¹ · (1 − e^(−0.01/τ)) ≈ 3.5 r/min
    assert r.speed[i] == pytest.approx(100.0 + 100.0 * (1 - math.exp(-1)), abs=4.0)
    off = replay_log(iter(frames), DBC, bearing_fmu, MAPS, settings=ReplaySettings(filter=0.0))
    assert off.speed[i] == 200.0


def test_signal_that_fails_to_decode_is_counted(bearing_fmu, tmp_path):
    """A float signal carrying NaN decodes to a non-number: decode_error, the rest goes on."""
    text = DBC.read_text() + '\nBO_ 773 Spare: 8 RigPLC\n SG_ SpeedF : 0|32@1- (1,0) [0|0] "rpm" Wlbfmu\n'
    text += "\nSIG_VALTYPE_ 773 SpeedF : 1;\n"
    dbc = tmp_path / "float.dbc"
    dbc.write_text(text)
    fdb = cantools.database.load_file(str(dbc))
    nan = np.array([np.nan], "<f4").tobytes() + bytes(4)
    frames = [*_good(fdb, 0.0), _msg(0.005, 773, nan), *_good(fdb, 0.02), _msg(0.03, 773, nan)]
    frames += [f for k in range(2, 30) for f in _good(fdb, 0.02 * k)]
    r = replay_log(iter(frames), dbc, bearing_fmu, ["W=BearingLoad.LoadCmd", "n=Spare.SpeedF"])
    assert r.counts["decode_error"] == 2
    r2 = replay_log(iter(frames), dbc, bearing_fmu, MAPS)
    assert r2.counts["unmapped"] == 2  # same frames, not mapped: not an error


def test_truncated_log_keeps_what_was_read(bearing_fmu, tmp_path, shipped):
    cut = tmp_path / "cut.blf"
    data = BLF.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    r = replay_log(cut, DBC, bearing_fmu, MAPS)
    assert r.truncated is not None
    assert "truncated" in r.truncated
    assert 0 < r.counts["read"] < shipped.counts["read"]
    n = r.t.size
    np.testing.assert_array_equal(r.outputs["lambda_max"][: n - 1], shipped.outputs["lambda_max"][: n - 1])


def test_corrupt_log_is_a_clear_error(bearing_fmu, tmp_path, capsys):
    bad = tmp_path / "bad.blf"
    bad.write_bytes(b"not a log" * 50)
    assert main(["replay", str(bad), "--dbc", str(DBC), "--fmu", str(bearing_fmu)]) == 2
    err = capsys.readouterr().err
    assert "bad.blf" in err
    assert "Traceback" not in err


def test_mapped_signal_missing_from_the_dbc_fails_before_any_work(tmp_path):
    """The FMU path does not even exist: the mapping is checked first."""
    with pytest.raises(MappingError, match=r"ShaftSpeed\.Sped .*has Speed, Direction"):
        replay_log(BLF, DBC, tmp_path / "absent.fmu", ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Sped"])
    with pytest.raises(MappingError, match="ShaftSped"):
        replay_log(BLF, DBC, tmp_path / "absent.fmu", ["W=BearingLoad.LoadCmd", "n=ShaftSped.Speed"])


def test_cli_mapping_error_is_one_line(capsys, tmp_path):
    args = ["replay", str(BLF), "--dbc", str(DBC), "--fmu", str(tmp_path / "x.fmu"), "--map", "W=Nope.X",
            "--map", "n=ShaftSpeed.Speed"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "Nope" in err[0]


def test_value_outside_the_fmu_range_is_flagged_not_fatal(bearing_fmu, db):
    frames = [f for k in range(40) for f in _good(db, 0.02 * k, load=5000.0)]
    r = replay_log(iter(frames), DBC, bearing_fmu, ["W=BearingLoad.LoadCmd*3", "n=ShaftSpeed.Speed"])
    assert r.summary()["out_of_range_steps"] == r.t.size > 0
    assert np.isfinite(r.outputs["lambda_max"]).all()


def test_unit_conversion_from_pressure_uses_the_fmu_bearing_area(bearing_fmu, db):
    """W = p · 2 R_B L with the FMU's own bearing (Table 1: R = 45 mm, L = 90 mm)."""
    frames = [f for k in range(10) for f in _good(db, 0.02 * k)]
    r = replay_log(iter(frames), DBC, bearing_fmu, ["W=BearingLoad.LoadingPressure", "n=ShaftSpeed.Speed"])
    assert r.load[-1] == pytest.approx(0.2e6 * 2 * 0.045 * 0.09, rel=1e-3)


# --- test 5: socketcan -------------------------------------------------------------------------------


def test_socketcan_skips_cleanly_without_kernel_can(bearing_fmu):
    try:
        bus = can.Bus(interface="socketcan", channel="vcan0")
    except (OSError, can.CanError, ImportError) as exc:
        pytest.skip(f"no socketcan here: {exc}")
    try:
        r = monitor(bus, DBC, bearing_fmu, MAPS, duration=0.2)
        assert r.counts["read"] >= 0
    finally:
        bus.shutdown()


def test_monitor_cli_without_the_interface_is_a_clear_error(capsys, bearing_fmu):
    code = main(["monitor", "--interface", "socketcan", "--channel", "nosuchcan9", "--dbc", str(DBC),
                 "--fmu", str(bearing_fmu), "--duration", "0.1"])
    if code == 0:
        pytest.skip("a socketcan channel of that name exists here")
    assert code == 2
    assert "nosuchcan9" in capsys.readouterr().err


def test_mapping_parse_errors_say_what_was_expected():
    from wlbfmu.canbridge.mapping import parse_map

    with pytest.raises(MappingError, match=r"INPUT=Message\.Signal"):
        parse_map("W:BearingLoad")
    with pytest.raises(MappingError, match="not an FMU input"):
        parse_map("torque=ShaftTorque.Torque")
    assert parse_map("n=Shaft.Rad*9.5493").scale == pytest.approx(9.5493)
    assert math.isclose(parse_map("W=A.B*2*3-5").offset, -5.0)


def test_realtime_pacing_follows_the_log_clock(bearing_fmu, frames):
    """--realtime --speed-factor 10: 2 s of log take at least 0.2 s of wall time."""
    part = [f for f in frames if f.timestamp - frames[0].timestamp < 2.0]
    t0 = time.perf_counter()
    r = replay_log(iter(part), DBC, bearing_fmu, MAPS, pace=10.0)
    wall = time.perf_counter() - t0
    log_span = part[-1].timestamp - part[0].timestamp
    assert wall >= log_span / 10.0
    assert r.counts["read"] == len(part)


def test_a_fast_realtime_replay_shows_every_alarm_line(bearing_fmu, tmp_path, capsys):
    """The live view printed alarm events only when it was next called (at most every 0.5 s of
    wall time); a replay that ends sooner lost the last ones. 3 s of log at 1000× real time, the
    alarm coming on in the last second (20 r/min at 5000 N: unstable in the test FMU)."""
    from .can_helpers import cli_args, rig_db, steady, write_log

    db = rig_db()
    frames = steady(db, 2.0, speed=400.0) + steady(db, 1.0, t0=2.0, speed=20.0)
    path = write_log(tmp_path / "fast.asc", frames)
    code = main(cli_args(path, bearing_fmu, "--realtime", "--speed-factor", "1000", "--json"))
    assert code == 0
    cap = capsys.readouterr()
    alarms = json.loads(cap.out)["alarms"]
    assert [a["event"] for a in alarms] == ["on"]  # the premise
    assert len([line for line in cap.err.splitlines() if line.startswith("alarm ")]) == len(alarms)


def test_speed_factor_without_realtime_is_refused(bearing_fmu, capsys):
    """It was ignored without a word (the replay ran as fast as it could)."""
    code = main(["replay", str(BLF), "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--speed-factor", "10"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--speed-factor" in err
    assert "--realtime" in err


def test_missing_fmu_is_an_input_error(capsys, tmp_path):
    code = main(["replay", str(BLF), "--dbc", str(DBC), "--fmu", str(tmp_path / "none.fmu")])
    assert code == 2
    err = capsys.readouterr().err
    assert "--fmu" in err
    assert "wlbfmu build" in err
