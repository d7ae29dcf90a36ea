"""CAN logs as other tools write them: Vector CANalyzer (.asc), PEAK (.trc), SocketCAN candump
(.log), CSV, gzipped BLF, and logs of two buses.

Each case was read wrongly before (a verdict from mixed or damaged data, frames lost or
counted twice, a clean file called truncated, an unhelpful refusal). Each log is written here
line by line as the tool writes it (the formats of Vector's, PEAK's and can-utils'
documentation), from the frames of :func:`tests.can_helpers.steady`.
"""

from __future__ import annotations

import gzip
import json

import can
import pytest

from wlbfmu.canbridge.api import replay_log
from wlbfmu.cli import main
from wlbfmu.errors import InputError

from .can_helpers import DBC, MAPS, cli_args, rig_db, steady

#: Absolute time of the logs' first frame [s] (a Unix time, as loggers write).
EPOCH = 1_700_000_000.0
SECONDS = 1.0


@pytest.fixture(scope="module")
def frames():
    """1 s of both mapped messages at 50 Hz (5000 N, 100 r/min)."""
    return steady(rig_db(), SECONDS, t0=EPOCH)


def _hex(m: can.Message) -> str:
    return " ".join(f"{b:02X}" for b in m.data)


def _asc(frames, channel_of=lambda m: 1, extra=lambda i, m: [], header="base hex  timestamps absolute",
         encoding="utf-8") -> bytes:
    """A CANalyzer .asc: header, trigger block, one ``Rx`` line per frame (``extra`` adds lines)."""
    lines = ["date Tue Nov 14 10:13:20.000 pm 2023", header, "internal events logged", "// version 13.0.0",
             "Begin Triggerblock Tue Nov 14 10:13:20.000 pm 2023", "   0.000000 Start of measurement"]
    for i, m in enumerate(frames):
        t = m.timestamp - EPOCH
        lines += extra(i, m)
        lines.append(f"{t:11.6f} {channel_of(m)}  {m.arbitration_id:X}             Rx   d {len(m.data)} "
                     f"{_hex(m)}  Length = 240015 BitCount = 124 ID = {m.arbitration_id}")
    return ("\n".join([*lines, "End TriggerBlock"]) + "\n").encode(encoding)


def _candump(frames_on) -> str:
    """A ``candump -l`` log of (frame, interface number) pairs."""
    return "".join(f"({m.timestamp:.6f}) can{k} {m.arbitration_id:03X}#{m.data.hex().upper()}\n"
                   for m, k in frames_on)


@pytest.fixture
def replay(bearing_fmu):
    """``replay(path, *extra)``: (exit status, the ``--json`` summary) of ``wlbfmu replay``."""
    import contextlib
    import io

    def run(path, *extra) -> tuple[int, dict]:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(cli_args(path, bearing_fmu, "--json", *extra))
        return code, (json.loads(out.getvalue()) if out.getvalue() else {})

    return run


# --- two buses in one log --------------------------------------------------------------------------


def _two_buses(frames):
    """Channel 1 as logged; channel 2 carries the same IDs with other values (another bus)."""
    db = rig_db()
    other = steady(db, SECONDS, t0=EPOCH + 0.005, speed=20.0, load=8000.0)
    return sorted([(m, 1) for m in frames] + [(m, 2) for m in other], key=lambda x: x[0].timestamp)


@pytest.mark.parametrize("fmt", [".asc", ".log"])
def test_a_log_of_two_buses_is_refused_unless_one_is_chosen(replay, bearing_fmu, frames, tmp_path, capsys,
                                                           fmt):
    """Both buses' values were mixed into one input, and a verdict was given on the mixture."""
    both = _two_buses(frames)
    path = tmp_path / f"two{fmt}"
    if fmt == ".asc":
        lookup = {id(m): ch for m, ch in both}
        path.write_bytes(_asc([m for m, _ in both], channel_of=lambda m: lookup[id(m)]))
        first = "0"  # python-can counts an .asc's channels from 0
    else:
        path.write_text(_candump((m, ch - 1) for m, ch in both))
        first = "can0"
    assert main(cli_args(path, bearing_fmu)) == 2
    err = capsys.readouterr().err
    assert "--source-channel" in err
    assert "channels" in err
    code, d = replay(path, "--source-channel", first)
    assert code == 0
    assert d["frames"]["decoded"] == len(frames)
    assert d["frames"]["other_channel"] == len(frames)
    only = tmp_path / f"one{fmt}"  # the chosen bus alone gives the same λ_max
    if fmt == ".asc":
        only.write_bytes(_asc(frames))
    else:
        only.write_text(_candump((m, 0) for m in frames))
    assert replay(only)[1]["lambda_max_range"] == d["lambda_max_range"]


# --- Vector .asc -------------------------------------------------------------------------------------


def test_asc_with_relative_timestamps_is_refused(bearing_fmu, frames, tmp_path):
    """python-can reads 'timestamps relative' as absolute: 2/3 of the frames were skipped as
    going back in time, and a finer --step gave "stable, the whole log was watched"."""
    path = tmp_path / "relative.asc"
    path.write_bytes(_asc(frames, header="base hex  timestamps relative"))
    with pytest.raises(InputError, match="timestamps relative"):
        replay_log(path, DBC, bearing_fmu, MAPS)


def test_asc_transmit_requests_are_not_frames(replay, frames, tmp_path):
    """A ``TxRq`` line precedes each frame the logging node sends; only the ``Tx`` is on the bus."""
    def txrq(i, m):
        return [f"{m.timestamp - EPOCH - 1e-4:11.6f} 1  {m.arbitration_id:X}             TxRq d 8 {_hex(m)}"]

    path = tmp_path / "txrq.asc"
    path.write_bytes(_asc(frames, extra=txrq))
    code, d = replay(path)
    assert code == 0
    assert d["frames"]["read"] == len(frames)


def test_asc_with_cp1252_comment_keeps_every_frame(replay, frames, tmp_path):
    """A ``°C`` written in cp1252 (German Windows) stopped python-can's reading there."""
    def comment(i, m):
        return ["// Prüfstand: Wassertemperatur 21 °C"] if i == len(frames) // 2 else []

    path = tmp_path / "cp1252.asc"
    path.write_bytes(_asc(frames, extra=comment, encoding="cp1252"))
    code, d = replay(path)
    assert code == 0
    assert d["frames"]["read"] == len(frames)
    assert d["read_error"] is None


# --- PEAK .trc, candump, CSV, BLF.gz -----------------------------------------------------------------


def _trc(frames, version: str, connection: str = "pcan_usb") -> str:
    days = (EPOCH + 2209161600.0) / 86400.0  # PEAK's start time: days since 1899-12-30
    head = [f";$FILEVERSION={version}", f";$STARTTIME={days:.10f}", ";", f";   Connection {connection}",
            ";" + "-" * 79]
    body = [f"{i + 1:>6}) {(m.timestamp - EPOCH) * 1000:11.1f}  Rx  {m.arbitration_id:>12X}  {len(m.data)}  "
            f"{_hex(m)}" for i, m in enumerate(frames)]
    return "\r\n".join(head + body) + "\r\n"


def test_trc_with_cp1252_header_is_read(replay, frames, tmp_path):
    """PCAN-View writes the connection's own name into the header: it was a UnicodeDecodeError."""
    path = tmp_path / "cp1252.trc"
    path.write_bytes(_trc(frames, "1.1", connection="Prüfstand_Kanal1@pcan_usb").encode("cp1252"))
    code, d = replay(path)
    assert code == 0
    assert d["frames"]["read"] == len(frames)


def test_trc_of_a_version_python_can_does_not_read_is_named(bearing_fmu, frames, tmp_path, capsys):
    """TRC 1.2: it was "ValueError: invalid literal for int() with base 10: 'Rx'"."""
    path = tmp_path / "v12.trc"
    path.write_text(_trc(frames, "1.2"))
    assert main(cli_args(path, bearing_fmu)) == 2
    err = capsys.readouterr().err
    assert "1.2" in err
    assert "2.1" in err  # the versions it does read


def test_candump_error_frames_of_every_class_are_error_frames(replay, frames, tmp_path):
    """linux/can/error.h: the ID's CAN_ERR_FLAG marks an error frame, its low bits the class.
    python-can took every class but the bus error (0x80) for a 29-bit data frame."""
    # controller, protocol, no ACK, bus-off, bus error, restarted
    classes = (0x004, 0x008, 0x020, 0x040, 0x080, 0x100)
    errors = [f"({EPOCH + SECONDS + 1e-3 * k:.6f}) can0 {0x20000000 | c:08X}#0000000000000000\n"
              for k, c in enumerate(classes)]
    path = tmp_path / "errors.log"
    path.write_text(_candump((m, 0) for m in frames) + "".join(errors))
    code, d = replay(path)
    assert code == 0
    assert d["frames"]["error_frame"] == len(classes)
    assert d["frames"]["unknown_id"] == 0


def _python_can_csv(frames, data=lambda m: __import__("base64").b64encode(bytes(m.data)).decode()) -> str:
    rows = ["timestamp,arbitration_id,extended,remote,error,dlc,data"]
    rows += [f"{m.timestamp:.6f},0x{m.arbitration_id:08X},0,0,0,{len(m.data)},{data(m)}" for m in frames]
    return "\n".join(rows) + "\n"


def test_csv_with_a_blank_last_line_is_read_to_its_end(replay, frames, tmp_path):
    path = tmp_path / "blank.csv"
    path.write_text(_python_can_csv(frames) + "\n")
    code, d = replay(path)
    assert code == 0
    assert d["read_error"] is None


def test_csv_with_hex_data_is_not_decoded_as_base64(bearing_fmu, frames, tmp_path, capsys):
    """python-can's CSV holds base64; a tool's hex bytes under the same header decode to 12 bytes
    for DLC 8, which gave a verdict on garbage values. Classic CAN carries min(DLC, 8) bytes."""
    path = tmp_path / "hex.csv"
    path.write_text(_python_can_csv(frames, data=lambda m: m.data.hex().upper()))
    assert main(cli_args(path, bearing_fmu)) == 2
    assert "malformed" in capsys.readouterr().err


def test_an_intact_gzipped_blf_is_not_truncated(replay, frames, tmp_path):
    """The BLF header's size is of the uncompressed file; it was compared with the .gz's."""
    plain = tmp_path / "log.blf"
    with can.BLFWriter(str(plain)) as w:
        for m in frames:
            w.on_message_received(m)
    packed = tmp_path / "log.blf.gz"
    packed.write_bytes(gzip.compress(plain.read_bytes()))
    code, d = replay(packed)
    assert code == 0
    assert d["truncated"] is None
    assert d["frames"]["read"] == len(frames)
