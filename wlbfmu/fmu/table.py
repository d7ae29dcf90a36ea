"""Operating-state tables over (W, n): what the FMU interpolates at run time.

``build_table`` solves the steady point (film, contact, equilibrium, coefficients) at every node
of a load × speed grid — lines along load at each speed, warm-started, on any executor — and
``save_table`` writes it as ``.npz`` (plain arrays plus a JSON metadata string; no pickle). The
field order is :data:`wlbfmu.fmu.operating.FIELDS`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from solver.constants import LOAD_RANGE_N, RAD_S_PER_RPM, SPEED_RANGE_RPM
from solver.errors import InputError, check_finite
from solver.params import Bearing
from solver.sweep import Case, Line, PointRecord, run_lines

from ..errors import TableError
from .operating import FIELDS

__all__ = ["OperatingTable", "build_table", "load_table", "save_table", "table_nodes"]

RPM = RAD_S_PER_RPM
TABLE_FORMAT = 1


@dataclass(frozen=True, eq=False)
class OperatingTable:
    """Steady operating state on a (W, ω) grid.

    Attributes
    ----------
    loads : ndarray (nL,)
        [N], rising.
    speeds : ndarray (nS,)
        [rad/s], rising, > 0.
    data : ndarray (nL, nS, len(FIELDS))
        SI values of :data:`FIELDS` (attitude [rad], h_min [m], contact load [N], k_c [N/m],
        k [N/m], b [N·s/m], viscous friction [N]).
    meta : dict
        Configuration, dynamics defaults, geometry needed at run time, build facts.
    """

    loads: np.ndarray
    speeds: np.ndarray
    data: np.ndarray
    meta: dict

    def field(self, name: str) -> np.ndarray:
        """One field as an (nL, nS) array."""
        return self.data[..., FIELDS.index(name)]


#: Most nodes of one operating table, as the most points of a map (wlbfmu.axes.MAX_MAP_POINTS).
MAX_TABLE_NODES = 10**6


#: Smallest spacing of neighbouring table nodes, relative to their value.
NODE_SPACING = 1e-6


def table_nodes(load_range: tuple[float, float, int], speed_range_rpm: tuple[float, float, int]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Load nodes (evenly spaced) [N] and speed nodes (log-spaced) [rad/s]."""
    lo, hi, n = load_range
    check_finite("loads.start", lo, LOAD_RANGE_N[0], LOAD_RANGE_N[1], lo_open=True, unit="N")
    check_finite("loads.stop", hi, lo, LOAD_RANGE_N[1], lo_open=True, unit="N")
    slo, shi, ns = speed_range_rpm
    check_finite("speeds.start", slo, 0.0, SPEED_RANGE_RPM[1], lo_open=True, unit="r/min")
    check_finite("speeds.stop", shi, slo, SPEED_RANGE_RPM[1], lo_open=True, unit="r/min")
    for name, count in (("loads.N", n), ("speeds.N", ns)):
        if int(count) != count or count < 2:
            raise InputError(name, count, "an integer ≥ 2")
    if n * ns > MAX_TABLE_NODES:  # 16 × 1e9 speeds took 15.7 GB before the first solve
        raise InputError("table nodes", n * ns, f"at most {MAX_TABLE_NODES:.0e} (loads.N × speeds.N; "
                         "each is a point solve, ~0.2 s)")
    loads, speeds = np.linspace(lo, hi, int(n)), np.geomspace(slo, shi, int(ns))
    for name, nodes, unit in (("loads", loads, "N"), ("speeds", speeds, "r/min")):
        # Nodes that coincide after rounding (1000:1000.0000000000001:3) built an FMU whose
        # every step there was refused: PCHIP divides by the spacing.
        if np.any(np.diff(nodes) <= NODE_SPACING * np.abs(nodes[1:])):
            raise InputError(name, [float(x) for x in nodes[:4]], f"nodes at least {NODE_SPACING:g} of "
                             f"their value apart [{unit}] (widen START:STOP or lower N)")
    return loads, speeds * RPM


#: The FMU parameters that start at the build configuration's values, and the ``dynamics``
#: fields (configuration keys ``dynamics.<field>``) they come from.
_START_FIELDS = {"mu_c": "friction", "m_j": "journal_mass", "m_b": "bush_mass", "k_s": "support_stiffness",
                 "delta": "damping_ratio"}


def fmu_starts(bearing: Bearing) -> dict[str, float]:
    """The start values of the FMU's dynamics parameters (``interface.DYNAMICS``) for ``bearing``.

    Raises
    ------
    InputError
        A value outside the FMU's declared range, naming the configuration key: the build wrote
        ``start="1e-10" min="1e-09"`` for ``dynamics.bush_mass = 1e-10``, and every step of the
        FMU was refused.
    """
    from .interface import by_name

    variables = by_name()
    out = {}
    for name, field in _START_FIELDS.items():
        value = float(getattr(bearing.dynamics, field))
        v = variables[name]
        if not v.low <= value <= v.high:
            raise InputError(f"dynamics.{field}", value,
                             f"a value inside the FMU's range of {name}, [{v.low:g}, {v.high:g}]")
        out[name] = value
    return out


def _entry(matrix: str, i: int, j: int):
    return lambda rec: getattr(rec, matrix)[i, j]


#: Each table field from a solved point, by name (the row follows FIELDS, whatever its order).
_FROM_RECORD = {
    "eccentricity": lambda r: r.eccentricity, "attitude": lambda r: r.attitude, "h_min": lambda r: r.h_min,
    "contact_load": lambda r: r.contact_load, "contact_fraction": lambda r: r.contact_fraction,
    "k_c": lambda r: r.contact_stiffness, "viscous_friction": lambda r: r.viscous_friction,
    **{f"{m}_{a}{b}": _entry(m, i, j) for m in "kb" for i, a in enumerate("xk") for j, b in enumerate("xk")},
}


def _row(rec: PointRecord) -> list[float]:
    return [float(_FROM_RECORD[name](rec)) for name in FIELDS]


def build_table(bearing: Bearing, loads: Sequence[float], speeds: Sequence[float],
                pool: Executor | None = None, progress: Callable[[int, int], None] | None = None,
                config: dict[str, Any] | None = None) -> OperatingTable:
    """Solve every (W, ω) node.

    Parameters
    ----------
    bearing : Bearing
    loads : sequence of float
        Rising loads [N].
    speeds : sequence of float
        Rising speeds [rad/s].
    pool : Executor, optional
    progress : callable(done, total), optional
    config : dict, optional
        The resolved configuration (``config_to_dict``) to record in the metadata.

    Raises
    ------
    TableError
        Some nodes did not converge (all of them are listed); a table with holes is not built.
    """
    fmu_starts(bearing)  # before the solve: a start outside the FMU's range would be refused there
    loads = np.asarray(loads, float)
    speeds = np.asarray(speeds, float)
    lines = [Line(tuple(Case(bearing, float(w), float(s)) for w in loads), (), j)
             for j, s in enumerate(speeds)]
    t0 = time.perf_counter()
    results = run_lines(lines, pool, progress)
    records = {(i, j): rec for j, recs in enumerate(results) for i, rec in enumerate(recs)}
    _repair(records, bearing, loads, speeds, pool)
    seconds = time.perf_counter() - t0
    data = np.empty((loads.size, speeds.size, len(FIELDS)))
    failed = []
    for (i, j), rec in sorted(records.items()):
        if not rec.converged:
            failed.append(f"W = {loads[i]:g} N, n = {speeds[j] / RPM:g} r/min: {rec.message}")
        data[i, j] = _row(rec)
    if failed:
        raise TableError(f"{len(failed)} of {data.shape[0] * data.shape[1]} table nodes did not converge; "
                         "narrow the ranges or refine tolerances: " + "; ".join(failed))
    d, g = bearing.dynamics, bearing.geometry
    meta = {
        "format": TABLE_FORMAT,
        "fields": list(FIELDS),
        "units": {"loads": "N", "speeds": "rad/s", "eccentricity": "-", "attitude": "rad", "h_min": "m",
                  "contact_load": "N", "contact_fraction": "-", "k_c": "N/m", "k": "N/m", "b": "N*s/m",
                  "viscous_friction": "N"},
        "dynamics": {**fmu_starts(bearing), "bush_coupling": d.bush_coupling},
        "geometry": {"radius": g.radius, "clearance": g.clearance, "length": g.length},
        "regime": {"hydrodynamic": bearing.regime.hydrodynamic, "boundary": bearing.regime.boundary},
        "config": config or {},
        "build_seconds": seconds,
        "nodes": int(loads.size * speeds.size),
    }
    return OperatingTable(loads, speeds, data, meta)


def _repair(records: dict, bearing: Bearing, loads: np.ndarray, speeds: np.ndarray,
            pool: Executor | None) -> None:
    """Second chance for nodes that failed along their load line: continuation across speed.

    Each failed node is re-solved warm-started from a converged neighbour at the next lower (else
    higher) speed, at the same load: the first pass runs along load at fixed speed and starts cold
    at the lowest load, which a soft bush (the rig preset) cannot always take. Nodes still failing
    stay flagged.
    """
    lines = []
    for (i, j), rec in records.items():
        if rec.converged:
            continue
        for jj in (j - 1, j + 1):
            if 0 <= jj < speeds.size and records[(i, jj)].converged:
                cases = (Case(bearing, float(loads[i]), float(speeds[jj])),
                         Case(bearing, float(loads[i]), float(speeds[j])))
                lines.append(Line(cases, (), (i, j)))
                break
    for line, recs in zip(lines, run_lines(lines, pool), strict=True):
        if recs[-1].converged:
            records[line.tag] = recs[-1]


def save_table(table: OperatingTable, path: str | Path) -> Path:
    """Write ``.npz``: ``loads``, ``speeds``, ``data`` and ``meta`` (a JSON string); no pickle."""
    path = Path(path)
    np.savez_compressed(path, loads=table.loads, speeds=table.speeds, data=table.data,
                        meta=np.array(json.dumps(table.meta)))
    return path


def load_table(path: str | Path) -> OperatingTable:
    """Read a table written by :func:`save_table` (``allow_pickle=False``)."""
    try:
        with np.load(Path(path), allow_pickle=False) as z:
            return OperatingTable(z["loads"], z["speeds"], z["data"], json.loads(str(z["meta"])))
    except (OSError, KeyError, ValueError) as exc:
        raise TableError(f"{path}: not a wlbfmu table ({exc})") from None
