"""Signal → FMU-input mappings: ``INPUT=Message.Signal[*scale][+offset]`` (pure, no I/O).

Without an explicit scale or offset a mapping converts by the DBC signal's unit to the input's
unit: speed from rpm (also spelled RPM, r/min, 1/min, U/min, rev/min, min-1), rad/s, or Hz, r/s
(revolutions per second) to rpm; load from N or kN, or
from a loading pressure (Pa, kPa, MPa, bar) through W = p · 2 R_B L with the bearing's projected
area (docs/model.md §10). With an explicit ``*scale`` and/or ``+offset`` the value is
``physical · scale + offset`` and no unit conversion is applied.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..errors import MappingError
from ..fmu.interface import VARIABLES

__all__ = ["DEFAULT_MAPS", "INPUT_UNITS", "ResolvedMap", "SignalMap", "parse_map", "resolve_maps"]

#: The FMU's inputs and their units, from its variable table (``W`` [N], ``n`` [rpm]); the
#: conversions below are written for these units.
INPUT_UNITS = {v.name: v.unit for v in VARIABLES if v.causality == "input"}
#: Mappings used when none are given (the rig DBC of examples/rig/).
DEFAULT_MAPS = ("W=BearingLoad.LoadingPressure", "n=ShaftSpeed.Speed")

#: Speed unit spellings (lower case) → rpm. ``U/min`` is the German "Umdrehungen pro Minute".
_RPM = ("rpm", "r/min", "1/min", "u/min", "rev/min", "revs/min", "min-1", "min^-1", "1/mn")
_SPEED = {**dict.fromkeys(_RPM, 1.0), "rad/s": 30.0 / math.pi, "hz": 60.0, "rps": 60.0, "r/s": 60.0,
          "rev/s": 60.0}
_FORCE = {"n": 1.0, "kn": 1e3}
_PRESSURE = {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "bar": 1e5}
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_UNSIGNED = r"(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_MAP = re.compile(
    r"^\s*(\w+)\s*=\s*([A-Za-z_]\w*)\.([A-Za-z_]\w*)\s*"  # INPUT=Message.Signal
    rf"((?:\*\s*{_NUMBER}\s*)*)"  # *scale factors
    rf"([-+]\s*{_UNSIGNED})?\s*$"  # +offset or -offset
)


@dataclass(frozen=True)
class SignalMap:
    """One mapping as written.

    Attributes
    ----------
    input : str
        FMU input, ``W`` or ``n``.
    message, signal : str
        DBC message and signal names.
    scale, offset : float or None
        Explicit ``*scale`` (product of all factors) and ``+offset``; None when not given.
    """

    input: str
    message: str
    signal: str
    scale: float | None = None
    offset: float | None = None


def parse_map(text: str) -> SignalMap:
    """Parse ``INPUT=Message.Signal[*scale][+offset]``.

    Raises
    ------
    MappingError
        Malformed text or an unknown input (says what was expected and what came).
    """
    m = _MAP.match(text)
    if m is None:
        raise MappingError(f"mapping {text!r} is not INPUT=Message.Signal[*scale][+offset] "
                           "(e.g. W=BearingLoad.LoadingPressure or n=Shaft.SpeedRad*9.5493)")
    name, message, signal, factors, off = m.groups()
    if name not in INPUT_UNITS:
        raise MappingError(f"mapping {text!r}: input {name!r} is not an FMU input; expected one of "
                           f"{', '.join(INPUT_UNITS)}")
    scale = None
    if factors.strip():
        scale = math.prod(float(f) for f in re.findall(_NUMBER, factors.replace(" ", "")))
    offset = float(off.replace(" ", "")) if off else None
    return SignalMap(name, message, signal, scale, offset)


@dataclass(frozen=True)
class ResolvedMap:
    """A mapping checked against the DBC, with its conversion.

    Attributes
    ----------
    map : SignalMap
    frame_id : int
    unit : str
        The DBC signal's unit ("" when it has none).
    convert : callable
        physical value → input value (in ``INPUT_UNITS[map.input]``).
    how : str
        The conversion in words, for people.
    """

    map: SignalMap
    frame_id: int
    unit: str
    convert: Callable[[float], float]
    how: str


def _linear(scale: float, offset: float) -> Callable[[float], float]:
    return lambda v: v * scale + offset


def resolve_maps(maps: Sequence[SignalMap], db, area: float | None = None) -> list[ResolvedMap]:
    """Check every mapping against the DBC and choose its conversion (before any work is done).

    Parameters
    ----------
    maps : sequence of SignalMap
    db : cantools.database.can.Database
    area : float, optional
        Projected bearing area 2 R_B L [m²], for load from pressure.

    Raises
    ------
    MappingError
        A message or signal the DBC lacks (with close names), a duplicated input, or a unit that
        cannot be converted without an explicit scale.
    """
    out, seen = [], set()
    names = [m.name for m in db.messages]
    for sm in maps:
        if sm.input in seen:
            raise MappingError(f"input {sm.input!r} is mapped twice")
        seen.add(sm.input)
        try:
            msg = db.get_message_by_name(sm.message)
        except KeyError:
            close = difflib.get_close_matches(sm.message, names, n=3)
            hint = f"; did you mean {' or '.join(close)}?" if close else f"; it has {', '.join(names)}"
            raise MappingError(f"message {sm.message!r} (for {sm.input}) is not in the DBC{hint}") from None
        signals = [s.name for s in msg.signals]
        if sm.signal not in signals:
            raise MappingError(f"signal {sm.message}.{sm.signal} (for {sm.input}) is not in the DBC; "
                               f"{sm.message} has {', '.join(signals)}")
        unit = msg.get_signal_by_name(sm.signal).unit or ""
        if sm.scale is not None or sm.offset is not None:
            scale, offset = sm.scale if sm.scale is not None else 1.0, sm.offset or 0.0
            how = f"{sm.message}.{sm.signal} [{unit or 'no unit'}] x {scale:g} + {offset:g}"
            out.append(ResolvedMap(sm, msg.frame_id, unit, _linear(scale, offset), how))
            continue
        out.append(ResolvedMap(sm, msg.frame_id, unit, *_by_unit(sm, unit, area)))
    return out


def _by_unit(sm: SignalMap, unit: str, area: float | None) -> tuple[Callable[[float], float], str]:
    u = unit.strip().lower()
    src = f"{sm.message}.{sm.signal} [{unit}]"
    if sm.input == "n" and u in _SPEED:
        f = _SPEED[u]
        return _linear(f, 0.0), f"{src} x {f:g} -> rpm"
    if sm.input == "W" and u in _FORCE:
        f = _FORCE[u]
        return _linear(f, 0.0), f"{src} x {f:g} -> N"
    if sm.input == "W" and u in _PRESSURE:
        if area is None:
            raise MappingError(f"{src}: load from a pressure needs the bearing area 2 R_B L (from the FMU)")
        f = _PRESSURE[u] * area
        return _linear(f, 0.0), f"{src}: W = p x 2 R_B L = p x {f:g} N/{unit}"
    raise MappingError(f"{src} for input {sm.input} [{INPUT_UNITS[sm.input]}]: cannot convert from unit "
                       f"{unit!r}; give an explicit scale, e.g. {sm.input}={sm.message}.{sm.signal}*1.0")
