"""CAN bridge on DBCs as they come: ID kinds, multiplexed messages, J1939, non-strict loading and
unit spellings. The DBCs are cantools Database objects or DBC text written here."""

from __future__ import annotations

import numpy as np
import pytest

can = pytest.importorskip("can")
cantools = pytest.importorskip("cantools")

from cantools.database import Database, Message, Signal  # noqa: E402
from cantools.database.conversion import BaseConversion  # noqa: E402

from wlbfmu.canbridge.api import replay_log  # noqa: E402

from .can_helpers import msg  # noqa: E402


def _sig(name, start, unit, scale=1.0, **kw):
    conversion = BaseConversion.factory(scale=scale)
    return Signal(name, start=start, length=16, unit=unit, conversion=conversion, **kw)


def _plain(name, frame_id, extended=False, **kw):
    return Message(frame_id=frame_id, name=name, length=8, is_extended_frame=extended,
                   signals=[_sig("Speed", 0, "rpm", 0.1), _sig("Load", 16, "N")], **kw)


def _frames(message, seconds=1.0, period=0.02, speed=100.0, load=5000.0, extended=None, arb=None):
    ext = message.is_extended_frame if extended is None else extended
    data = message.encode({"Speed": speed, "Load": load})
    return [msg(period * k, message.frame_id if arb is None else arb, data, extended=ext)
            for k in range(round(seconds / period))]


# --- ID kinds ------------------------------------------------------------------------------------


def test_an_extended_frame_is_not_decoded_with_a_standard_message_of_that_number(bearing_fmu):
    std = _plain("Std", 0x100)
    db = Database(messages=[std])
    frames = sorted([*_frames(std), *_frames(std, speed=500.0, extended=True)], key=lambda m: m.timestamp)
    r = replay_log(frames, db, bearing_fmu, ["W=Std.Load", "n=Std.Speed"])
    assert r.counts["unknown_id"] == len(frames) // 2
    assert r.counts["decoded"] == len(frames) // 2
    np.testing.assert_array_equal(r.speed, 100.0)


def test_standard_and_extended_messages_of_one_number_are_told_apart(bearing_fmu):
    std, ext = _plain("Std", 0x100), _plain("Ext", 0x100, extended=True)
    db = Database(messages=[std, ext])
    frames = sorted([*_frames(std), *_frames(ext, speed=500.0)], key=lambda m: m.timestamp)
    r = replay_log(frames, db, bearing_fmu, ["W=Std.Load", "n=Std.Speed"])
    assert r.counts["unmapped"] == len(frames) // 2  # the extended message, in the DBC, not mapped
    np.testing.assert_array_equal(r.speed, 100.0)
    r = replay_log(frames, db, bearing_fmu, ["W=Ext.Load", "n=Ext.Speed"])
    np.testing.assert_array_equal(r.speed, 500.0)

