"""Swept axes: a key and its values, in the units a person types.

``load`` [N], ``speed`` [r/min], ``mu`` (alias ``friction.mu``, ``dynamics.friction``) [-], or
any configuration key of :func:`wlbfmu.config.config_keys` in that key's unit
(``surface.roughness`` [m], ``grooves.width_deg`` [deg] ...), parsed from the command line's
``KEY:START:STOP:N`` and ``KEY=V1,V2,...``. Used by :mod:`wlbfmu.maps`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.constants import FRICTION_RANGE, LOAD_RANGE_N, SPEED_RANGE_RPM
from solver.errors import InputError, check_finite

from .config import key_unit

__all__ = ["MAX_MAP_POINTS", "OPERATING_UNITS", "Axis", "check_operating", "parse_axis", "parse_values"]

#: Most points of one map (each a point solve of ~0.2 s: 1e6 are about two days on one core).
#: A larger request is a typo, and its arrays alone ran out of memory with a traceback.
MAX_MAP_POINTS = 10**6

_MU_KEYS = frozenset({"mu", "friction.mu", "dynamics.friction"})
#: The operating keys (swept like configuration keys, but not in the configuration) and their units.
OPERATING_UNITS = {"load": "N", "speed": "r/min", "mu": "-"}
#: Their ranges (lowest, highest, lowest excluded), those of a point solve in these units; a
#: configuration key's range is checked by :func:`wlbfmu.config.load_config`.
_RANGES = {"load": (*LOAD_RANGE_N, True), "speed": (*SPEED_RANGE_RPM, False), "mu": (*FRICTION_RANGE, False)}


def check_operating(key: str, value) -> float:
    """``value`` of the operating key ``key`` (``load`` [N], ``speed`` [r/min], ``mu``) as a
    float, checked in that unit against the point solve's range (InputError naming ``key``)."""
    lo, hi, lo_open = _RANGES[key]
    unit = OPERATING_UNITS[key]
    return check_finite(key, value, lo, hi, lo_open=lo_open, unit="" if unit == "-" else unit)


def _canonical(key: str) -> str:
    key = key.strip()
    if key in _MU_KEYS:
        return "mu"
    if key in ("load", "speed"):
        return key
    key_unit(key)  # raises ConfigError naming an unknown key, with close matches
    return key


@dataclass(frozen=True)
class Axis:
    """A swept key and its values in the key's user unit.

    Attributes
    ----------
    key : str
        ``load``, ``speed``, ``mu`` or a configuration key.
    values : tuple of float
    """

    key: str
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.key, str):
            raise InputError("axis key", self.key, "a string: load, speed, mu or a configuration key")
        object.__setattr__(self, "key", _canonical(self.key))
        values = self.values
        if isinstance(values, str) or not hasattr(values, "__iter__"):
            raise InputError(self.key, values, "a sequence of numbers (a list, tuple or array)")
        values = list(np.ravel(values)) if isinstance(values, np.ndarray) else list(values)
        if not values:
            raise InputError(self.key, self.values, "at least one value")
        # Each value as a float, checked in this axis' unit before any solve: a map solved its
        # other points first and then lost them all to one speed beyond the range, named in rad/s.
        operating = self.key in _RANGES
        object.__setattr__(self, "values", tuple(
            check_operating(self.key, v) if operating else check_finite(self.key, v) for v in values))

    @property
    def unit(self) -> str:
        """The unit of ``values`` ("-" dimensionless)."""
        if self.key in OPERATING_UNITS:
            return OPERATING_UNITS[self.key]
        return key_unit(self.key)

    @property
    def label(self) -> str:
        """``key [unit]`` for axes and headers."""
        return f"{self.key} [{self.unit}]"


def parse_axis(text: str) -> Axis:
    """``KEY:START:STOP:N`` (N evenly spaced values, ends included) to an :class:`Axis`.

    Raises
    ------
    InputError
        Malformed text (says what was expected and what came).
    """
    if not isinstance(text, str):
        raise InputError("axis", text, "a string KEY:START:STOP:N, e.g. load:500:8000:16")
    parts = text.split(":")
    if len(parts) != 4:
        raise InputError("axis", text, "KEY:START:STOP:N, e.g. load:500:8000:16")
    key, start, stop, n = parts
    try:
        lo, hi, count = float(start), float(stop), int(n)
    except ValueError:
        raise InputError("axis", text, "numbers START, STOP and an integer N in KEY:START:STOP:N") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):  # linspace would fill the axis with NaN
        raise InputError("axis", text, "finite START and STOP in KEY:START:STOP:N")
    if count < 1 or (count == 1 and lo != hi):
        raise InputError(f"{key}: N", count, "N ≥ 2 (or N = 1 with START = STOP)")
    if count > MAX_MAP_POINTS:
        raise InputError(f"{key}: N", count, f"at most {MAX_MAP_POINTS:.0e} values")
    return Axis(key, tuple(float(v) for v in np.linspace(lo, hi, count)))


def parse_values(text: str) -> Axis:
    """``KEY=V1,V2,...`` to an :class:`Axis`."""
    if not isinstance(text, str):
        raise InputError("values", text, "a string KEY=V1,V2,..., e.g. speed=50,100,200")
    key, sep, rest = text.partition("=")
    if not sep or not key.strip():
        raise InputError("values", text, "KEY=V1,V2,..., e.g. speed=50,100,200")
    try:
        values = tuple(float(v) for v in rest.split(",") if v.strip())
    except ValueError:
        raise InputError(key.strip(), rest, "comma-separated numbers") from None
    return Axis(key, values)
