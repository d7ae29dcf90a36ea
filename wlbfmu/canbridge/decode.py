"""Classify and decode CAN frames into FMU input values (pure: no files, no buses).

Every frame ends up in exactly one bucket: ``decoded`` (it carried at least one mapped signal) or
one of :data:`SKIP_REASONS`. Nothing good is dropped: a frame whose message is in the DBC but not
mapped is counted as ``unmapped``, not as an error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .mapping import ResolvedMap

__all__ = ["SKIP_REASONS", "Decoded", "FrameDecoder"]

#: Why a frame gave no input values.
SKIP_REASONS = (
    "error_frame",  # an error frame (is_error_frame)
    "remote_frame",  # a remote transmission request: no data
    "unknown_id",  # an arbitration ID the DBC does not define
    "unmapped",  # in the DBC, but no mapped signal in it (or on its multiplexer page): not an error
    "malformed",  # shorter than the DBC's length for that message, or its bytes do not match its DLC
    "decode_error",  # cantools could not decode it, or a mapped signal is not a finite number
    "other_channel",  # on another channel than the one chosen (``channel``)
    "time_reversal",  # its timestamp jumps back before the last accepted frame
    "time_glitch",  # its timestamp alone jumps forward by more than a gap (the next frame comes back)
)


@dataclass(frozen=True)
class Decoded:
    """The outcome for one frame: ``reason`` None and input ``values``, or a skip reason."""

    reason: str | None
    values: dict
    detail: str = ""


class FrameDecoder:
    """Decode frames with a cantools database into FMU inputs.

    A frame matches a message by its ID number *and* kind: an 11-bit frame only a standard
    message, a 29-bit frame only an extended one (``is_extended_frame``); another kind is
    ``unknown_id``. The DBC's frame-ID mask applies (cantools ``get_message_by_frame_id``).
    J1939 messages (cantools ``Message.protocol == "j1939"``, from the DBC's ``VFrameFormat``
    ``J1939PG``) match 29-bit frames on PGN and source address (``cantools.j1939``), whatever
    the priority: a J1939 DBC lists a message at one priority, senders may use another.

    Multiplexed messages decode through cantools' multiplexer support: a frame carries the
    signals of its page, a mapped signal is taken from the frames that carry it, and a frame of
    a page without a mapped signal is ``unmapped``. A page the DBC does not define is a
    ``decode_error``.

    Parameters
    ----------
    db : cantools.database.can.Database
    maps : sequence of ResolvedMap
        From :func:`wlbfmu.canbridge.mapping.resolve_maps`.
    """

    def __init__(self, db, maps: Sequence[ResolvedMap]) -> None:
        self.db = db
        self.maps = list(maps)
        self._by_name: dict[str, list[ResolvedMap]] = {}
        for rm in self.maps:
            self._by_name.setdefault(rm.map.message, []).append(rm)
        self._messages = {(m.frame_id, bool(m.is_extended_frame)): m for m in db.messages}
        self._j1939 = {_pgn_sa(m.frame_id): m for m in db.messages
                       if m.protocol == "j1939" and m.is_extended_frame}

    def _message(self, msg):
        ext = bool(msg.is_extended_id)
        message = self._messages.get((msg.arbitration_id, ext))
        if message is not None:
            return message
        # cantools decode_message(int) ignores frame_id_mask; get_message_by_frame_id honours it
        try:
            message = self.db.get_message_by_frame_id(msg.arbitration_id, force_extended_id=ext)
        except KeyError:
            message = None
        if message is not None and bool(message.is_extended_frame) == ext:
            return message
        if ext and self._j1939:
            return self._j1939.get(_pgn_sa(msg.arbitration_id))
        return None

    def decode(self, msg) -> Decoded:
        """Classify one ``can.Message``."""
        if msg.is_error_frame:
            return Decoded("error_frame", {})
        if msg.is_remote_frame:
            return Decoded("remote_frame", {})
        message = self._message(msg)
        if message is None:
            kind = "29-bit" if msg.is_extended_id else "11-bit"
            return Decoded("unknown_id", {}, f"0x{msg.arbitration_id:X} ({kind})")
        maps = self._by_name.get(message.name)
        if not maps:
            return Decoded("unmapped", {})
        data = bytes(msg.data)
        if not msg.is_fd and len(data) != min(msg.dlc, 8):
            # Classic CAN carries min(DLC, 8) bytes (DLC 9–15 mean 8). Anything else is a damaged
            # record: a CSV of hex bytes read as python-can's base64 gives 12 bytes for DLC 8.
            return Decoded("malformed", {}, f"{message.name}: {len(data)} data bytes for DLC {msg.dlc}")
        if len(data) < message.length:
            return Decoded("malformed", {}, f"{message.name}: {len(data)} bytes, expected {message.length}")
        try:
            signals = message.decode(data, decode_choices=False)
        except Exception as exc:  # noqa: BLE001 - cantools raises several types; each is a bad frame
            return Decoded("decode_error", {}, f"{message.name}: {exc}")
        values = {}
        for rm in maps:
            if rm.map.signal not in signals:  # on another multiplexer page than this frame's
                continue
            raw = signals[rm.map.signal]
            if not isinstance(raw, int | float) or not math.isfinite(raw):
                return Decoded("decode_error", {}, f"{message.name}.{rm.map.signal} = {raw!r}")
            values[rm.map.input] = rm.convert(float(raw))
        if not values:
            return Decoded("unmapped", {}, f"{message.name}: a multiplexer page without a mapped signal")
        return Decoded(None, values)


def _pgn_sa(frame_id: int) -> tuple[int, int]:
    """(PGN, source address) of a 29-bit J1939 frame ID."""
    from cantools.j1939 import frame_id_unpack, pgn_from_frame_id

    return pgn_from_frame_id(frame_id), frame_id_unpack(frame_id).source_address
