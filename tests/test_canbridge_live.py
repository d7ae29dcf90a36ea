"""CAN bridge on live buses across processes: ``udp_multicast`` fed from a second process, the
monitor's own published frames not read back, a warning when no frame comes."""

from __future__ import annotations

import logging
import subprocess
import sys
import textwrap

import can
import pytest

pytest.importorskip("msgpack", reason="python-can's udp_multicast needs msgpack")

from wlbfmu.canbridge.api import monitor_bus

from .can_helpers import DBC, MAPS, ROOT

#: Every udp_multicast group shares its port: the tests of this module run one after another in
#: one worker when the suite runs in parallel (pytest-xdist, ``--dist loadgroup``).
pytestmark = pytest.mark.xdist_group("udp_multicast")

#: Groups and a port of their own, so other runs on this machine (default port 43113) stay apart.
GROUP_IN, GROUP_OUT, PORT = "239.74.163.21", "239.74.163.22", 43213
FRAMES = 150  # per message, at 100 Hz: 1.5 s of rig data

#: Rig frames from a second process onto a udp_multicast group. argv: group, port ("default":
#: python-can's, as the CLI uses), seconds to wait before the first frame, then SPEED:COUNT pairs:
#: COUNT ShaftSpeed + BearingLoad (5 kN) frame pairs at SPEED [r/min], one pair every 10 ms.
SENDER = textwrap.dedent(f"""
    import sys, time
    import can, cantools
    db = cantools.database.load_file({str(DBC)!r})
    group, port, wait = sys.argv[1], sys.argv[2], float(sys.argv[3])
    ports = {{}} if port == "default" else {{"port": int(port)}}
    bus = can.Bus(interface="udp_multicast", channel=group, **ports)
    time.sleep(wait)
    speeds = [float(s) for pair in sys.argv[4:] for s, n in [pair.split(":")] for _ in range(int(n))]
    for speed in speeds:
        t = time.time()
        for name, values in (("ShaftSpeed", {{"Speed": speed, "Direction": 0}}),
                             ("BearingLoad", {{"LoadingPressure": 0.2, "LoadCmd": 5000}})):
            m = db.get_message_by_name(name)
            bus.send(can.Message(timestamp=t, arbitration_id=m.frame_id, data=m.encode(values),
                                 is_extended_id=False))
        time.sleep(0.01)
    bus.shutdown()
""")


def _udp(group):
    try:
        return can.Bus(interface="udp_multicast", channel=group, port=PORT)
    except OSError as exc:
        pytest.skip(f"no IPv4 multicast here: {exc}")


def _monitor_from_a_second_process(fmu, publish_group):
    """The sender starts once the monitor is in its receive loop (its first status call): frames
    sent while the FMU loads would pile up in the socket's receive buffer and overflow it."""
    listen, out = _udp(GROUP_IN), _udp(publish_group)
    box = {}

    def start_sender(_rep):
        if "sender" not in box:
            # 0.5 s: the monitor is in its receive loop already; the group is joined
            box["sender"] = subprocess.Popen([sys.executable, "-c", SENDER, GROUP_IN, str(PORT), "0.5",
                                              f"120:{FRAMES}"], cwd=ROOT)

    try:
        result = monitor_bus(listen, DBC, fmu, MAPS, publish=out, duration=6.0, status=start_sender)
    finally:
        if "sender" in box:
            box["sender"].wait(timeout=30)
        listen.shutdown()
        out.shutdown()
    assert box["sender"].returncode == 0
    return result


def test_udp_multicast_monitor_fed_from_a_second_process(bearing_fmu):
    r = _monitor_from_a_second_process(bearing_fmu, GROUP_OUT)
    assert r.counts["read"] == r.counts["decoded"] == 2 * FRAMES  # loopback multicast: nothing lost
    assert r.counts["unmapped"] == 0  # the BearingStatus frames published on GROUP_OUT, same port
    assert r.published > 10
    assert r.t.size > 50


def test_own_published_frames_on_the_input_group_are_not_inputs(bearing_fmu):
    r = _monitor_from_a_second_process(bearing_fmu, GROUP_IN)
    assert r.counts["read"] == r.counts["decoded"] == 2 * FRAMES
    assert r.counts["unmapped"] == 0
    assert r.summary()["result_frames_ignored"] > 0


def test_a_silent_bus_is_warned_about(bearing_fmu, caplog):
    caplog.set_level(logging.WARNING)
    bus = can.Bus(interface="virtual", channel="silent-monitor")
    try:
        r = monitor_bus(bus, DBC, bearing_fmu, MAPS, duration=0.8, warn_after=0.3)
    finally:
        bus.shutdown()
    (warning,) = [rec for rec in caplog.records if "no frame" in rec.getMessage()]
    assert "in-process" in warning.getMessage()
    (iv,) = r.not_watched
    assert iv["reason"] == "missing_input"
    assert iv["end"] - iv["start"] == pytest.approx(0.8, abs=0.3)  # wall time, no bus time exists


# --- the live view ---------------------------------------------------------------------------------

#: The CLI's udp_multicast uses python-can's default port; a group of this test's own.
LIVE_GROUP = "239.74.163.31"
#: 3 s at 100 Hz: 40 r/min (unstable at 5 kN), then 150 r/min (stable).
LIVE_PROFILE = ("40:150", "150:150")


def test_monitor_shows_status_lines_while_it_runs(bearing_fmu):
    """A non-TTY run: plain status lines on stderr every --status-every while the monitor runs,
    and a line for each alarm event of the final summary."""
    import json
    import threading
    import time

    _udp(LIVE_GROUP).shutdown()  # skip early without multicast
    cmd = [sys.executable, "-m", "wlbfmu", "monitor", "--interface", "udp_multicast", "--channel", LIVE_GROUP,
           "--dbc", str(DBC), "--fmu", str(bearing_fmu), *(x for m in MAPS for x in ("--map", m)),
           "--duration", "6", "--status-every", "0.5", "--json"]
    mon = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: list[tuple[float, str]] = []
    first = threading.Event()

    def read():
        for line in mon.stderr:
            lines.append((time.monotonic(), line.rstrip()))
            if "lambda_max" in line:
                first.set()

    reader = threading.Thread(target=read)
    reader.start()
    try:
        assert first.wait(120), lines  # the monitor is listening
        sender = subprocess.run([sys.executable, "-c", SENDER, LIVE_GROUP, "default", "0", *LIVE_PROFILE],
                                cwd=ROOT, timeout=60)
        assert sender.returncode == 0
        out, _ = mon.communicate(timeout=60)
    finally:
        if mon.poll() is None:
            mon.kill()
        reader.join(timeout=10)
    ended = time.monotonic()
    summary = json.loads(out)
    status = [(t, s) for t, s in lines if s.startswith("bus t")]
    assert len(status) >= 5
    running = [s for t, s in status if t < ended - 0.5 and " 0 decoded" not in s]
    assert running, status  # decoded frames were shown before the monitor ended
    alarm_lines = [s for _, s in lines if s.startswith("alarm ")]
    assert len(alarm_lines) == len(summary["alarms"])
    assert summary["frames"]["decoded"] > 0


def test_quiet_turns_the_live_view_off(bearing_fmu, capsys):
    from wlbfmu.cli import main

    main(["monitor", "--interface", "virtual", "--channel", "quiet-view", "--dbc", str(DBC), "--fmu",
          str(bearing_fmu), "--duration", "0.6", "--status-every", "0.1", "--quiet"])
    assert "bus t" not in capsys.readouterr().err
    main(["monitor", "--interface", "virtual", "--channel", "quiet-view", "--dbc", str(DBC), "--fmu",
          str(bearing_fmu), "--duration", "0.6", "--status-every", "0.1"])
    assert "bus t" in capsys.readouterr().err


def test_on_a_terminal_the_status_block_refreshes_in_place():
    import io

    from wlbfmu.cli._live import LiveView

    class Tty(io.StringIO):
        def isatty(self):
            return True

    class Rep:
        def __init__(self):
            self.alarms = [{"t": 1.0, "event": "on", "lambda_max": 2.0}]

        def snapshot(self):
            return {"t": 1.5, "W": 5000.0, "n": 40.0, "lambda_max": 2.0, "watched": True, "reason": None,
                    "alarm": True, "alarms": 1, "counts": {"read": 10, "decoded": 9, "unknown_id": 1},
                    "not_watched_s": 0.0, "steps": 50}

    out = Tty()
    view = LiveView(0.5, stream=out)
    view(Rep())
    view(Rep())
    text = out.getvalue()
    assert text.count("alarm ON at bus time 1.00 s") == 1  # each event once
    assert text.count("\x1b[6F\x1b[J") == 1  # the second block overwrote the first
    assert "UNSTABLE" in text
    assert "unknown_id 1" in text


def test_sigterm_ends_the_monitor_and_writes_the_results(bearing_fmu, tmp_path):
    """A monitor run as a service is stopped with SIGTERM: like Ctrl-C it must end cleanly and
    write its results (it wrote nothing and exited 143). A silent bus: nothing watched, exit 4."""
    import json
    import signal

    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "wlbfmu", "monitor", "--interface", "virtual", "--channel", "sigterm",
           "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--status-every", "0.2", "--out", str(out), "--json"]
    mon = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in mon.stderr:  # the first status line: the monitor is in its receive loop
            if line.startswith("bus t"):
                break
        mon.send_signal(signal.SIGTERM)
        stdout, stderr = mon.communicate(timeout=60)
    finally:
        if mon.poll() is None:
            mon.kill()
    assert mon.returncode == 4, stderr  # the run's own status: nothing was watched
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["watched_fully"] is False
    assert [iv["reason"] for iv in summary["not_watched"]] == ["missing_input"]
    assert json.loads(stdout)["summary"] == str(out / "summary.json")
