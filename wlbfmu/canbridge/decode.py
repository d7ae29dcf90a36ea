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
    "unmapped",  # in the DBC, but none of its signals is mapped (not an error)
    "malformed",  # shorter than the DBC's length for that message
    "decode_error",  # cantools could not decode it, or a mapped signal is not a finite number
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

    Parameters
    ----------
    db : cantools.database.can.Database
    maps : sequence of ResolvedMap
        From :func:`wlbfmu.canbridge.mapping.resolve_maps`.
    """

    def __init__(self, db, maps: Sequence[ResolvedMap]) -> None:
        self.db = db
        self.maps = list(maps)
        self._by_id: dict[int, list[ResolvedMap]] = {}
        for rm in self.maps:
            self._by_id.setdefault(rm.frame_id, []).append(rm)
        self._messages = {m.frame_id: m for m in db.messages}

    def decode(self, msg) -> Decoded:
        """Classify one ``can.Message``."""
        if msg.is_error_frame:
            return Decoded("error_frame", {})
        if msg.is_remote_frame:
            return Decoded("remote_frame", {})
        message = self._messages.get(msg.arbitration_id)
        if message is None:
            # cantools decode_message(int) ignores frame_id_mask; get_message_by_frame_id honours it
            try:
                message = self.db.get_message_by_frame_id(msg.arbitration_id)
            except KeyError:
                return Decoded("unknown_id", {}, f"0x{msg.arbitration_id:X}")
        maps = self._by_id.get(message.frame_id)
        if not maps:
            return Decoded("unmapped", {})
        data = bytes(msg.data)
        if len(data) < message.length:
            return Decoded("malformed", {}, f"{message.name}: {len(data)} bytes, expected {message.length}")
        try:
            signals = message.decode(data, decode_choices=False)
        except Exception as exc:  # noqa: BLE001 - cantools raises several types; each is a bad frame
            return Decoded("decode_error", {}, f"{message.name}: {exc}")
        values = {}
        for rm in maps:
            raw = signals.get(rm.map.signal)
            if not isinstance(raw, int | float) or not math.isfinite(raw):
                return Decoded("decode_error", {}, f"{message.name}.{rm.map.signal} = {raw!r}")
            values[rm.map.input] = rm.convert(float(raw))
        return Decoded(None, values)
