"""CAN bridge on live buses: interface errors (one line, exit 2, every bus closed), the FMU closed
on every path of ``monitor_bus``."""

from __future__ import annotations

import gc
import logging

import can
import pytest

from wlbfmu.canbridge import api
from wlbfmu.cli import main
from wlbfmu.errors import InputError
from wlbfmu.fmu.runner import FmuRunner

from .can_helpers import BLF, DBC


def _one_line(capsys, caplog) -> str:
    gc.collect()  # a bus left open warns from __del__ ("... was not properly shut down")
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert not [r for r in caplog.records if "not properly shut down" in r.getMessage()]
    return lines[0]


def _monitor(fmu, *extra):
    return ["monitor", "--dbc", str(DBC), "--fmu", str(fmu), "--duration", "0.2", *extra]


@pytest.mark.parametrize("interface", ["nosuch", "socketcan", "udp_multicast"])
def test_monitor_on_a_missing_interface_is_one_line_exit_2(bearing_fmu, capsys, caplog, interface):
    channel = {"nosuch": "x", "socketcan": "nosuchcan9", "udp_multicast": "not-an-address"}[interface]
    caplog.set_level(logging.WARNING)
    code = main(_monitor(bearing_fmu, "--interface", interface, "--channel", channel))
    if code == 0:
        pytest.skip(f"{interface}:{channel} exists here")
    assert code == 2
    line = _one_line(capsys, caplog)
    assert interface in line
    assert "--interface" in line


@pytest.mark.parametrize("publish", ["nosuch:x", "socketcan:vcan0"])
def test_monitor_publish_on_a_missing_interface_closes_the_input_bus(bearing_fmu, capsys, caplog, publish):
    caplog.set_level(logging.WARNING)
    args = _monitor(bearing_fmu, "--interface", "virtual", "--channel", "in-pub-err", "--publish", publish)
    code = main(args)
    if code == 0:
        pytest.skip(f"{publish} exists here")
    assert code == 2
    line = _one_line(capsys, caplog)
    assert publish.split(":")[0] in line
    assert "--publish" in line


def test_replay_publish_on_a_missing_interface_is_one_line_exit_2(bearing_fmu, capsys, caplog):
    caplog.set_level(logging.WARNING)
    code = main(["replay", str(BLF), "--dbc", str(DBC), "--fmu", str(bearing_fmu), "--publish", "nosuch:x"])
    assert code == 2
    assert "--publish" in _one_line(capsys, caplog)


def test_open_bus_names_the_parameter_not_the_option():
    with pytest.raises(InputError, match=r"^publish = 'nosuch:x'"):
        api.open_bus("nosuch", "x", name="publish")


class _BrokenBus:
    def recv(self, timeout=None):
        raise can.CanOperationError("the adapter went away")


def test_monitor_bus_closes_the_fmu_when_the_bus_fails(bearing_fmu, monkeypatch):
    closed = []
    original = FmuRunner.close

    def close(self):
        closed.append(True)
        original(self)

    monkeypatch.setattr(FmuRunner, "close", close)
    with pytest.raises(can.CanOperationError):
        api.monitor_bus(_BrokenBus(), DBC, bearing_fmu, ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed"])
    assert closed
