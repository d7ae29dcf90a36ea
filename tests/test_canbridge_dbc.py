"""CAN bridge on DBCs as they come: ID kinds, multiplexed messages, J1939, non-strict loading and
unit spellings. The DBCs are cantools Database objects or DBC text written here."""

from __future__ import annotations

import cantools
import numpy as np
import pytest
from cantools.database import Database, Message, Signal
from cantools.database.conversion import BaseConversion

from wlbfmu.canbridge.api import replay_log
from wlbfmu.cli import main
from wlbfmu.errors import InputError

from .can_helpers import msg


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


# --- multiplexing ----------------------------------------------------------------------------------


def _mux_db():
    page = Signal("Page", start=0, length=8, is_multiplexer=True)
    load = _sig("Load", 8, "N", multiplexer_ids=[1], multiplexer_signal="Page")
    speed = _sig("Speed", 8, "rpm", 0.1, multiplexer_ids=[2], multiplexer_signal="Page")
    temp = _sig("Temp", 8, "degC", 0.1, multiplexer_ids=[3], multiplexer_signal="Page")
    shaft = Message(frame_id=0x300, name="Shaft", length=8, signals=[page, load, speed, temp])
    return Database(messages=[shaft])


def _mux_frames(m, seconds=1.0, period=0.01):
    out = []
    for k in range(round(seconds / period)):
        page = 1 + k % 3
        values = {1: {"Load": 5000}, 2: {"Speed": 150.0}, 3: {"Temp": 20.0}}[page]
        out.append(msg(period * k, 0x300, m.encode({"Page": page, **values})))
    return out


def test_w_and_n_on_different_multiplexer_pages_are_both_decoded(bearing_fmu):
    db = _mux_db()
    frames = _mux_frames(db.get_message_by_name("Shaft"))
    r = replay_log(frames, db, bearing_fmu, ["W=Shaft.Load", "n=Shaft.Speed"])
    pages = [f.data[0] for f in frames]
    assert r.counts["decoded"] == pages.count(1) + pages.count(2)
    assert r.counts["unmapped"] == pages.count(3)  # the temperature page: no mapped signal
    assert r.counts["decode_error"] == 0
    assert r.t.size > 40
    np.testing.assert_array_equal(r.load, 5000.0)
    np.testing.assert_allclose(r.speed, 150.0)


def test_one_mapped_page_leaves_the_other_pages_unmapped(bearing_fmu):
    db = _mux_db()
    shaft = db.get_message_by_name("Shaft")
    plain = _plain("Other", 0x101)
    db = Database(messages=[shaft, plain])
    frames = sorted([*_mux_frames(shaft), *_frames(plain, period=0.01)], key=lambda m: m.timestamp)
    r = replay_log(frames, db, bearing_fmu, ["W=Other.Load", "n=Shaft.Speed"])
    pages = [f.data[0] for f in frames if f.arbitration_id == 0x300]
    assert r.counts["unmapped"] == pages.count(1) + pages.count(3)
    assert r.counts["decode_error"] == 0


def test_an_unknown_multiplexer_page_is_a_decode_error(bearing_fmu):
    db = _mux_db()
    frames = _mux_frames(db.get_message_by_name("Shaft"))
    frames.insert(10, msg(frames[10].timestamp - 1e-4, 0x300, bytes([9, 0, 0, 0, 0, 0, 0, 0])))
    r = replay_log(frames, db, bearing_fmu, ["W=Shaft.Load", "n=Shaft.Speed"])
    assert r.counts["decode_error"] == 1


# --- strict loading and unit spellings -------------------------------------------------------------

OVERLAPPING_DBC = """VERSION ""

BU_: Rig

BO_ 257 ShaftSpeed: 8 Rig
 SG_ Speed : 0|16@1+ (0.05,0) [0|3000] "U/min" Rig

BO_ 258 BearingLoad: 8 Rig
 SG_ LoadCmd : 16|16@1+ (1,0) [0|65535] "N" Rig

BO_ 259 ShaftTorque: 8 Rig
 SG_ Torque : 0|16@1- (0.1,0) [-3276.8|3276.7] "N.m" Rig
 SG_ TorqueLow : 0|8@1+ (1,0) [0|255] "" Rig
"""


def test_a_dbc_with_overlapping_signals_needs_no_dbc_strict(bearing_fmu, tmp_path, capsys):
    """cantools' strict loading refuses overlapping signals (as in opendbc's vw_mqb.dbc). Such a
    message cannot be decoded (cantools: "unpacking failed"), but the others of the DBC can."""
    dbc = tmp_path / "overlap.dbc"
    dbc.write_text(OVERLAPPING_DBC)
    with pytest.raises(cantools.database.UnsupportedDatabaseFormatError):
        cantools.database.load_file(str(dbc))  # the premise: cantools refuses it strictly
    from .can_helpers import good, rig_db, write_log

    log = write_log(tmp_path / "l.asc", [f for k in range(50) for f in good(rig_db(), 0.02 * k)])
    base = ["replay", str(log), "--dbc", str(dbc), "--fmu", str(bearing_fmu), "--map",
            "W=BearingLoad.LoadCmd", "--map", "n=ShaftSpeed.Speed", "--json"]
    assert main(base) == 2
    err = capsys.readouterr().err
    assert "--no-dbc-strict" in err
    assert len(err.strip().splitlines()) == 1
    assert main([*base, "--no-dbc-strict"]) == 0
    assert main([*base, "--dbc-strict"]) == 2
    with pytest.raises(InputError, match="dbc_strict=False"):
        replay_log(log, dbc, bearing_fmu, ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed"])
    r = replay_log(log, dbc, bearing_fmu, ["W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed"], dbc_strict=False)
    assert r.speed[-1] == pytest.approx(100.0)  # "U/min" read as r/min


SPEED_UNITS = ["rpm", "RPM", "r/min", "U/min", "u/min", "1/min", "rev/min", "min-1", "min^-1"]


@pytest.mark.parametrize("unit", SPEED_UNITS)
def test_speed_unit_spellings_convert_as_rpm(unit):
    from wlbfmu.canbridge.mapping import parse_map, resolve_maps

    m = Message(frame_id=0x101, name="Shaft", length=8, signals=[_sig("N", 0, unit)])
    (rm,) = resolve_maps([parse_map("n=Shaft.N")], Database(messages=[m]))
    assert rm.convert(123.0) == 123.0


# --- J1939 -----------------------------------------------------------------------------------------


def test_j1939_messages_match_on_pgn_and_source_address(bearing_fmu):
    """A J1939 DBC message at priority 7 takes frames of its PGN and source address at any
    priority (the priority is arbitration, not identity); another source address does not."""
    from cantools.j1939 import frame_id_pack

    dbc_id = frame_id_pack(7, 0, 0, 0xFE, 0xF1, 0x21)  # PGN 0xFEF1 (PDU2), source address 0x21
    j = _plain("Shaft1939", dbc_id, extended=True, protocol="j1939")
    db = Database(messages=[j])
    at6 = frame_id_pack(6, 0, 0, 0xFE, 0xF1, 0x21)
    other_sa = frame_id_pack(7, 0, 0, 0xFE, 0xF1, 0x22)
    frames = sorted([*_frames(j, arb=at6), *_frames(j, speed=500.0, arb=other_sa)], key=lambda m: m.timestamp)
    r = replay_log(frames, db, bearing_fmu, ["W=Shaft1939.Load", "n=Shaft1939.Speed"])
    assert r.counts["decoded"] == len(frames) // 2
    assert r.counts["unknown_id"] == len(frames) // 2
    np.testing.assert_allclose(r.speed, 100.0)


def test_a_plain_extended_message_needs_its_exact_id_not_j1939(bearing_fmu):
    from cantools.j1939 import frame_id_pack

    m = _plain("Ext", frame_id_pack(7, 0, 0, 0xFE, 0xF1, 0x21), extended=True)  # no J1939 protocol
    at6 = frame_id_pack(6, 0, 0, 0xFE, 0xF1, 0x21)
    frames = [*_frames(m, seconds=0.2), *_frames(m, seconds=0.2, arb=at6)]
    frames.sort(key=lambda f: f.timestamp)
    r = replay_log(frames, Database(messages=[m]), bearing_fmu, ["W=Ext.Load", "n=Ext.Speed"])
    assert r.counts["unknown_id"] == len(frames) // 2


#: The rig's messages with ShaftTorque moved onto ShaftSpeed's frame ID 0x101 (its overlapping
#: signal dropped, so that strict loading refuses nothing else).
SHARED_ID_DBC = OVERLAPPING_DBC.replace(
    'BO_ 259 ShaftTorque: 8 Rig\n SG_ Torque : 0|16@1- (0.1,0) [-3276.8|3276.7] "N.m" Rig\n'
    ' SG_ TorqueLow : 0|8@1+ (1,0) [0|255] "" Rig\n',
    'BO_ 257 ShaftTorque: 8 Rig\n SG_ Torque : 0|16@1- (0.1,0) [-3276.8|3276.7] "N.m" Rig\n')


def test_a_frame_id_shared_by_two_messages_is_named(bearing_fmu, tmp_path, capsys, caplog):
    """Two messages of one frame ID (ShaftSpeed and ShaftTorque on 0x101): cantools only logs
    "Overwriting message ...", and the mapped ShaftSpeed then never decodes. Strict: one line
    naming the ID and both messages, exit 2; --no-dbc-strict: a warning naming them."""
    import logging

    from .can_helpers import good, rig_db, write_log

    assert "BO_ 259" not in SHARED_ID_DBC  # the premise: the replacement took place
    dbc = tmp_path / "shared.dbc"
    dbc.write_text(SHARED_ID_DBC)
    log = write_log(tmp_path / "l.asc", [f for k in range(50) for f in good(rig_db(), 0.02 * k)])
    base = ["replay", str(log), "--dbc", str(dbc), "--fmu", str(bearing_fmu), "--map",
            "W=BearingLoad.LoadCmd", "--map", "n=ShaftSpeed.Speed", "--json"]
    with caplog.at_level(logging.WARNING):
        assert main(base) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "0x101" in line
    assert "ShaftSpeed and ShaftTorque" in line
    assert "--no-dbc-strict" in line
    assert not [r for r in caplog.records if "Overwriting" in r.getMessage()]  # cantools' raw line
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        assert main([*base, "--no-dbc-strict"]) == 4  # ShaftSpeed's frames decode as ShaftTorque: no n
    (warning,) = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert "0x101" in warning
    assert "ShaftSpeed and ShaftTorque" in warning
