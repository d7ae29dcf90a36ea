"""Stability maps over operating conditions and configuration keys: define, solve, write, plot.

A map is one to three :class:`wlbfmu.axes.Axis` over a base configuration. It is solved as
:class:`solver.sweep.Line` chains: along the load axis (else the speed axis) neighbouring points
warm-start each other, and μ_c never costs a film solve (it only enters K). Lines run on any
``concurrent.futures`` executor (:func:`wlbfmu.executors.executor`). Internally everything is SI.
"""

from __future__ import annotations

import csv
import itertools
import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from solver.constants import (
    DEFAULT_LOAD_N,
    DEFAULT_SPEED_RPM,
    RAD_S_PER_RPM,
)
from solver.errors import InputError
from solver.params import Bearing
from solver.sweep import Case, Line, run_lines

from .axes import MAX_MAP_POINTS, OPERATING_UNITS, Axis, check_operating
from .config import load_config

__all__ = ["MapSpec", "StabilityMap", "map_to_csv", "plot_map", "run_map"]


@dataclass(frozen=True)
class MapSpec:
    """What a map computes: axes (outermost first: at, y, x) over a base configuration.

    Attributes
    ----------
    axes : tuple of Axis
        One to three axes, distinct keys. The last is x.
    preset, config : str or None
        Base configuration (see :func:`wlbfmu.config.load_config`).
    overrides : tuple of str
        ``KEY=VALUE`` applied before the swept keys (a ``{key: value}`` dict is taken too).
    load : float
        W [N] where load is not swept.
    speed : float
        n [r/min] where speed is not swept.
    mu : float or None
        μ_c where it is not swept (``None``: the configuration's ``friction.mu``).
    """

    axes: tuple[Axis, ...]
    preset: str | None = None
    config: str | None = None
    overrides: tuple[str, ...] = ()
    load: float = DEFAULT_LOAD_N
    speed: float = DEFAULT_SPEED_RPM
    mu: float | None = None

    def __post_init__(self) -> None:
        overrides = self.overrides
        if isinstance(overrides, str):  # one KEY=VALUE, as load_config takes it
            overrides = (overrides,)
        elif isinstance(overrides, dict):  # {key: value}, as load_config takes it too
            overrides = tuple(f"{k}={v}" for k, v in overrides.items())
        object.__setattr__(self, "overrides", tuple(overrides))
        # in the units given here (the solve checks rad/s); kept as the floats checked (a load
        # given as "2500" reached the plot's number formats as a string)
        for key in ("load", "speed", "mu"):
            if key != "mu" or self.mu is not None:  # mu None: the configuration's friction.mu
                object.__setattr__(self, key, check_operating(key, getattr(self, key)))
        if not all(isinstance(a, Axis) for a in self.axes):
            raise InputError("axes", [type(a).__name__ for a in self.axes],
                             "Axis objects (wlbfmu.parse_axis('load:500:8000:16'))")
        keys = [a.key for a in self.axes]
        if not 1 <= len(keys) <= 3 or len(set(keys)) != len(keys):
            raise InputError("axes", keys, "one to three distinct keys")
        points = math.prod(len(a.values) for a in self.axes)
        if points > MAX_MAP_POINTS:
            raise InputError("map points", points, f"at most {MAX_MAP_POINTS:.0e} (the product of "
                             "the axes' N; each is a point solve, ~0.2 s)")

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)


@dataclass(frozen=True, eq=False)
class StabilityMap:
    """A solved map: arrays over the grid of ``spec.axes`` (index order = axes order).

    Attributes
    ----------
    spec : MapSpec
    lambda_max : ndarray
        [1/s].
    frequency : ndarray
        [Hz] of the least-stable mode.
    contact_load, contact_fraction, contact_stiffness, h_min : ndarray
        [N], [-], [N/m], [m].
    converged : ndarray of bool
    messages : dict
        Grid index → the solver's message, for every point that failed.
    notes : dict
        Grid index → the notes of every converged point outside the model's assumptions
        (:attr:`solver.results.Equilibrium.notes`): computed, but not a prediction.
    """

    spec: MapSpec
    lambda_max: np.ndarray
    frequency: np.ndarray
    contact_load: np.ndarray
    contact_fraction: np.ndarray
    contact_stiffness: np.ndarray
    h_min: np.ndarray
    converged: np.ndarray
    messages: dict[tuple[int, ...], str]
    notes: dict[tuple[int, ...], tuple[str, ...]] = field(default_factory=dict)

    @property
    def failed(self) -> int:
        """Number of grid points that did not converge."""
        return int((~self.converged).sum())


def _bearing(spec: MapSpec, settings: dict[str, float]) -> Bearing:
    # A whole number as an integer literal: an integer key (grooves.count) refuses "4.0", and a
    # real-valued key takes "4" as 4.0.
    extra = [f"{k}={int(v) if float(v).is_integer() else repr(float(v))}" for k, v in settings.items()]
    return load_config(spec.preset, spec.config, [*spec.overrides, *extra])


def _lines(spec: MapSpec) -> tuple[list[Line], int | None]:
    """Lines of the map, tagged with their grid indices; and the index of the μ axis."""
    keys = [a.key for a in spec.axes]
    mu_axis = keys.index("mu") if "mu" in keys else None
    chain = next((keys.index(k) for k in ("load", "speed") if k in keys), None)
    outer = [i for i in range(len(keys)) if i not in (mu_axis, chain)]
    frictions = spec.axes[mu_axis].values if mu_axis is not None else (
        (spec.mu,) if spec.mu is not None else ())
    lines = []
    bearings: dict[tuple, Bearing] = {}
    for outer_idx in itertools.product(*(range(len(spec.axes[i].values)) for i in outer)):
        settings = {keys[i]: spec.axes[i].values[j] for i, j in zip(outer, outer_idx, strict=True)}
        config_settings = {k: v for k, v in settings.items() if k not in OPERATING_UNITS}
        cache_key = tuple(sorted(config_settings.items()))
        if cache_key not in bearings:
            bearings[cache_key] = _bearing(spec, config_settings)
        bearing = bearings[cache_key]
        chain_values = spec.axes[chain].values if chain is not None else (None,)
        order = np.argsort(chain_values) if chain is not None else [0]
        cases, tags = [], []
        for j in order:
            local = dict(settings)
            if chain is not None:
                local[keys[chain]] = chain_values[j]
            load = local.get("load", spec.load)
            speed = local.get("speed", spec.speed) * RAD_S_PER_RPM
            cases.append(Case(bearing, float(load), float(speed)))
            index = [0] * len(keys)
            for i, jj in zip(outer, outer_idx, strict=True):
                index[i] = jj
            if chain is not None:
                index[chain] = int(j)
            tags.append(tuple(index))
        lines.append(Line(tuple(cases), tuple(frictions), tuple(tags)))
    return lines, mu_axis


def run_map(spec: MapSpec, pool: Executor | None = None,
            progress: Callable[[int, int], None] | None = None) -> StabilityMap:
    """Solve a map.

    Parameters
    ----------
    spec : MapSpec
    pool : concurrent.futures.Executor, optional
        Where lines run (``None``: this process); see :func:`executor`.
    progress : callable(done, total), optional
        Called as lines finish.

    Returns
    -------
    StabilityMap
        Points that failed to converge are NaN, ``converged`` False, with their message.
    """
    lines, mu_axis = _lines(spec)
    shape = spec.shape
    arrays = {name: np.full(shape, np.nan) for name in
              ("lambda_max", "frequency", "contact_load", "contact_fraction", "contact_stiffness", "h_min")}
    converged = np.zeros(shape, bool)
    messages: dict[tuple[int, ...], str] = {}
    notes: dict[tuple[int, ...], tuple[str, ...]] = {}
    results = run_lines(lines, pool, progress)
    for line, records in zip(lines, results, strict=True):
        for tag, rec in zip(line.tag, records, strict=True):
            for m in range(rec.frictions.size):
                index = list(tag)
                if mu_axis is not None:
                    index[mu_axis] = m
                ix = tuple(index)
                arrays["lambda_max"][ix] = rec.lambda_max[m]
                arrays["frequency"][ix] = rec.frequency[m]
                arrays["contact_load"][ix] = rec.contact_load
                arrays["contact_fraction"][ix] = rec.contact_fraction
                arrays["contact_stiffness"][ix] = rec.contact_stiffness
                arrays["h_min"][ix] = rec.h_min
                converged[ix] = rec.converged
                if not rec.converged:
                    messages[ix] = rec.message
                elif rec.notes:
                    notes[ix] = rec.notes
    return StabilityMap(spec, converged=converged, messages=messages, notes=notes, **arrays)


_CSV_FIELDS = (
    ("lambda_max", "lambda_max_1_per_s"), ("frequency", "frequency_hz"),
    ("contact_load", "contact_load_n"), ("contact_fraction", "contact_fraction"),
    ("contact_stiffness", "k_c_n_per_m"), ("h_min", "h_min_m"),
)


def _column(axis: Axis) -> str:
    unit = {"N": "n", "r/min": "rpm", "-": "", "m": "m", "deg": "deg"}.get(axis.unit, axis.unit)
    return f"{axis.key}_{unit}".rstrip("_") if unit else axis.key


def map_to_csv(result: StabilityMap, path: str | Path) -> Path:
    """Write one row per grid point (axes columns first, units in the headers)."""
    path = Path(path)
    axes = result.spec.axes
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([*(_column(a) for a in axes), *(c for _, c in _CSV_FIELDS), "converged", "message",
                    "notes"])
        for ix in itertools.product(*(range(n) for n in result.spec.shape)):
            row: list[Any] = [axes[i].values[j] for i, j in enumerate(ix)]
            row += [f"{getattr(result, name)[ix]:.6g}" for name, _ in _CSV_FIELDS]
            row += [bool(result.converged[ix]), result.messages.get(ix, ""),
                    "; ".join(result.notes.get(ix, ()))]
            w.writerow(row)
    return path


def plot_map(result: StabilityMap, folder: str | Path) -> list[Path]:
    """λ_max contour per panel (one per value of the outermost axis when there are three),
    with the λ_max = 0 boundary drawn and failed points marked (as the paper's Fig. 9)."""
    from matplotlib.colors import SymLogNorm
    from matplotlib.figure import Figure

    folder = Path(folder)
    axes = result.spec.axes
    if len(axes) == 1:
        return [_plot_line_map(result, folder)]
    panels = range(len(axes[0].values)) if len(axes) == 3 else [None]
    xa, ya = axes[-1], axes[-2]
    out = []
    for p in panels:
        sel = (p,) if p is not None else ()
        lam = result.lambda_max[sel]
        ok = result.converged[sel]
        fig = Figure(figsize=(6, 4.5))
        ax = fig.subplots()
        X, Y = np.meshgrid(xa.values, ya.values)
        if np.isfinite(lam).sum() >= 4 and len(xa.values) > 1 and len(ya.values) > 1:
            cs = ax.contourf(X, Y, lam, levels=_symlog_levels(lam), cmap="RdBu_r",
                             norm=SymLogNorm(LINTHRESH, vmin=-_span(lam), vmax=_span(lam)))
            fig.colorbar(cs, ax=ax, label="λ_max [1/s] (symmetric log scale)")
            if np.nanmin(lam) < 0 < np.nanmax(lam):
                ax.contour(X, Y, lam, levels=[0.0], colors="k", linewidths=2)
        else:
            sc = ax.scatter(X, Y, c=lam, cmap="RdBu_r")
            fig.colorbar(sc, ax=ax, label="λ_max [1/s]")
        if (~ok).any():
            ax.plot(X[~ok], Y[~ok], "x", color="magenta", ms=8, mew=2, label="did not converge")
            ax.legend(loc="best")
        ax.set_xlabel(xa.label)
        ax.set_ylabel(ya.label)
        fixed = _fixed_text(result.spec)
        if p is not None:
            fixed = f"{axes[0].key} = {axes[0].values[p]:g} {axes[0].unit}" + (f", {fixed}" if fixed else "")
        title = "λ_max: red unstable, blue stable, black line λ_max = 0" + (f"\n{fixed}" if fixed else "")
        ax.set_title(title, fontsize=9)
        name = f"map_{axes[0].key}_{axes[0].values[p]:g}.png" if p is not None else "map.png"
        path = folder / name.replace("/", "_")
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        out.append(path)
    return out


def _fixed_text(spec: MapSpec) -> str:
    """The operating values held fixed in a map, for its title."""
    keys = {a.key for a in spec.axes}
    parts = []
    if "load" not in keys:
        parts.append(f"W = {spec.load:g} N")
    if "speed" not in keys:
        parts.append(f"n = {spec.speed:g} r/min")
    if "mu" not in keys:
        parts.append(f"μ_c = {spec.mu:g}" if spec.mu is not None else "μ_c from friction.mu")
    if spec.overrides:
        parts.append(", ".join(spec.overrides))
    return ", ".join(parts)


#: λ_max spans decades (−72 1/s bush mode to +10³ 1/s divergence): colour it on a symmetric log
#: scale, linear within ±LINTHRESH [1/s].
LINTHRESH = 10.0


def _span(lam: np.ndarray) -> float:
    return max(float(np.nanmax(np.abs(lam))), 2 * LINTHRESH)


def _symlog_levels(lam: np.ndarray) -> np.ndarray:
    pos = np.geomspace(LINTHRESH, _span(lam), 8)
    return np.concatenate([-pos[::-1], np.linspace(-LINTHRESH, LINTHRESH, 5)[1:-1], pos])


def _plot_line_map(result: StabilityMap, folder: Path) -> Path:
    from matplotlib.figure import Figure

    a = result.spec.axes[0]
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.plot(a.values, result.lambda_max, "o-")
    ax.axhline(0.0, color="k", lw=1)
    ax.set_xlabel(a.label)
    ax.set_ylabel("λ_max [1/s]")
    path = folder / "map.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path
