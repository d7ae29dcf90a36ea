"""CAN bridge on live buses across processes: ``udp_multicast`` fed from a second process, the
monitor's own published frames not read back, a warning when no frame comes."""

from __future__ import annotations

import logging
import subprocess
import sys
import textwrap

import pytest

can = pytest.importorskip("can")
cantools = pytest.importorskip("cantools")
pytest.importorskip("msgpack", reason="python-can's udp_multicast needs msgpack")

from wlbfmu.canbridge.api import monitor_bus  # noqa: E402

from .can_helpers import DBC, MAPS, ROOT  # noqa: E402

#: Groups and a port of their own, so other runs on this machine (default port 43113) stay apart.
GROUP_IN, GROUP_OUT, PORT = "239.74.163.21", "239.74.163.22", 43213
FRAMES = 150  # per message, at 100 Hz: 1.5 s of rig data

SENDER = textwrap.dedent(f"""
    import sys, time
    import can, cantools
    db = cantools.database.load_file({str(DBC)!r})
    bus = can.Bus(interface="udp_multicast", channel=sys.argv[1], port={PORT})
    time.sleep(0.5)  # the monitor has joined the group before this process was started
    for k in range({FRAMES}):
        t = time.time()
        for name, values in (("ShaftSpeed", {{"Speed": 120.0, "Direction": 0}}),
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
    listen, out = _udp(GROUP_IN), _udp(publish_group)
    sender = subprocess.Popen([sys.executable, "-c", SENDER, GROUP_IN], cwd=ROOT)
    try:
        result = monitor_bus(listen, DBC, fmu, MAPS, publish=out, duration=4.0)
    finally:
        sender.wait(timeout=30)
        listen.shutdown()
        out.shutdown()
    assert sender.returncode == 0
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
