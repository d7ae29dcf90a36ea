"""The operating table at run time: the steady state at (W, n) by PCHIP in (W, ln ω).

Copied into every FMU (as ``<module>_operating.py``, beside the run time) and imported by
:mod:`wlbfmu.fmu.runtime`: it imports nothing but the standard library, NumPy and its sibling
:mod:`wlbfmu.fmu.numerics`. The table itself is built with the solver by
:func:`wlbfmu.fmu.table.build_table`.
"""

from __future__ import annotations

import importlib
import json
import math
from dataclasses import dataclass

import numpy as np

# ``wlbfmu.fmu.numerics`` here, ``<module>_numerics`` inside an FMU (see wlbfmu.fmu.runtime)
_numerics = importlib.import_module(__name__.rpartition("operating")[0] + "numerics")
pchip_evaluate = _numerics.pchip_evaluate
pchip_slopes = _numerics.pchip_slopes

__all__ = ["FIELDS", "LOG_FIELDS", "OperatingState", "RuntimeTable"]

#: Table fields, in the order of the table's last axis.
FIELDS = (
    "eccentricity", "attitude", "h_min", "contact_load", "contact_fraction", "k_c",
    "k_xx", "k_xk", "k_kx", "k_kk", "b_xx", "b_xk", "b_kx", "b_kk", "viscous_friction",
)
#: Fields interpolated as log1p(x / scale): they span decades towards lift-off and are ≥ 0.
LOG_FIELDS = {"contact_load": 1e-3, "contact_fraction": 1e-9, "k_c": 1.0}


@dataclass
class OperatingState:
    """Interpolated steady state at (W, n), SI."""

    values: dict
    load: float
    speed: float
    clamped: bool


class RuntimeTable:
    """The (W, n) table of the steady solver, interpolated by PCHIP in (W, ln ω).

    The FMU's run-time view of the table that :class:`wlbfmu.fmu.table.OperatingTable` builds and
    saves (one name each: that one is built by the solver, this one is read without it).

    Parameters
    ----------
    loads : ndarray (nL,)
        W nodes [N], rising.
    speeds : ndarray (nS,)
        ω nodes [rad/s], rising, > 0.
    data : ndarray (nL, nS, len(FIELDS))
    meta : dict
        Build metadata (configuration, units, defaults of the dynamics).
    """

    def __init__(self, loads, speeds, data, meta) -> None:
        self.loads = np.asarray(loads, float)
        self.speeds = np.asarray(speeds, float)
        self.meta = dict(meta)
        raw = np.array(data, float)
        if raw.shape != (self.loads.size, self.speeds.size, len(FIELDS)):
            raise ValueError(f"table data has shape {raw.shape}, expected "
                             f"({self.loads.size}, {self.speeds.size}, {len(FIELDS)})")
        if not np.isfinite(raw).all():
            raise ValueError("table data has non-finite entries")
        self._u = np.log(self.speeds)
        self._t = raw.copy()
        for name, scale in LOG_FIELDS.items():
            j = FIELDS.index(name)
            self._t[..., j] = np.log1p(np.maximum(raw[..., j], 0.0) / scale)
        self._dload = pchip_slopes(self.loads, self._t)  # (nL, nS, F)

    @classmethod
    def from_npz(cls, path) -> RuntimeTable:
        """Read a table written by ``wlbfmu.fmu.table.save_table`` (no pickle)."""
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            fields = tuple(meta.get("fields", FIELDS))
            if fields != FIELDS:
                raise ValueError(f"table fields {fields} do not match the runtime's {FIELDS}")
            return cls(z["loads"], z["speeds"], z["data"], meta)

    @property
    def coupling(self) -> str:
        """The bush row of K of the build configuration (tables older than the option: eq31)."""
        return str(self.meta.get("dynamics", {}).get("bush_coupling", "eq31"))

    @property
    def load_range(self) -> tuple[float, float]:
        return float(self.loads[0]), float(self.loads[-1])

    @property
    def speed_range(self) -> tuple[float, float]:
        return float(self.speeds[0]), float(self.speeds[-1])

    def contains(self, load: float, speed: float) -> bool:
        """Whether (W [N], ω [rad/s]) lies inside the table (not clamped to its edge)."""
        return bool(self.loads[0] <= load <= self.loads[-1] and self.speeds[0] <= speed <= self.speeds[-1])

    def evaluate(self, load: float, speed: float) -> OperatingState:
        """Interpolated state at (W [N], ω [rad/s]); outside the table, at the nearest edge."""
        w = min(max(load, self.loads[0]), self.loads[-1])
        s = min(max(speed, self.speeds[0]), self.speeds[-1])
        clamped = (w != load) or (s != speed)
        along = pchip_evaluate(self.loads, self._t, self._dload, w)  # (nS, F)
        t = pchip_evaluate(self._u, along, pchip_slopes(self._u, along), math.log(s))
        values = {}
        for j, name in enumerate(FIELDS):
            v = float(t[j])
            if name in LOG_FIELDS:
                v = LOG_FIELDS[name] * math.expm1(v)
            values[name] = v
        return OperatingState(values, w, s, clamped)

