"""Stability maps and speed sweeps over operating conditions and configuration keys.

An axis is a key and its values, in the units a person types: ``load`` [N], ``speed`` [r/min],
``mu`` (alias ``friction.mu``, ``dynamics.friction``) [-], or any configuration key of
:func:`wlbfmu.config.config_keys` in that key's unit (``surface.roughness`` [m],
``grooves.width_deg`` [deg] ...). Internally everything is SI.

A map is solved as :class:`solver.sweep.Line` chains: along the load axis (else the speed axis)
neighbouring points warm-start each other, and μ_c never costs a film solve (it only enters K).
Lines run on any ``concurrent.futures`` executor; :func:`executor` makes a local process pool or
connects to a Dask scheduler.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import logging
import math
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from solver.errors import InputError
from solver.params import Bearing
from solver.sweep import Case, Line, SpeedScan, SpeedScanTask, run_lines, scan_speed

from .config import key_unit, load_config
from .errors import MissingDependencyError

logger = logging.getLogger(__name__)

__all__ = [
    "Axis", "MapSpec", "StabilityMap", "executor", "map_to_csv", "parse_axis", "parse_values",
    "plot_map", "plot_speed_sweep", "run_map", "speed_sweep", "speed_sweep_to_csv", "speed_sweep_to_dict",
]

RPM = math.pi / 30.0  # rad/s per r/min
_MU_KEYS = frozenset({"mu", "friction.mu", "dynamics.friction"})
_OPERATING = {"load": "N", "speed": "r/min", "mu": "-"}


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
        object.__setattr__(self, "key", _canonical(self.key))
        if not self.values:
            raise InputError(self.key, self.values, "at least one value")
        for v in self.values:
            if not math.isfinite(v):
                raise InputError(self.key, v, "finite values")

    @property
    def unit(self) -> str:
        """The unit of ``values`` ("-" dimensionless)."""
        if self.key in _OPERATING:
            return _OPERATING[self.key]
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
    parts = text.split(":")
    if len(parts) != 4:
        raise InputError("axis", text, "KEY:START:STOP:N, e.g. load:500:8000:16")
    key, start, stop, n = parts
    try:
        lo, hi, count = float(start), float(stop), int(n)
    except ValueError:
        raise InputError("axis", text, "numbers START, STOP and an integer N in KEY:START:STOP:N") from None
    if count < 1 or (count == 1 and lo != hi):
        raise InputError(f"{key}: N", count, "N ≥ 2 (or N = 1 with START = STOP)")
    return Axis(key, tuple(float(v) for v in np.linspace(lo, hi, count)))


def parse_values(text: str) -> Axis:
    """``KEY=V1,V2,...`` to an :class:`Axis`."""
    key, sep, rest = text.partition("=")
    if not sep or not key.strip():
        raise InputError("values", text, "KEY=V1,V2,..., e.g. speed=50,100,200")
    try:
        values = tuple(float(v) for v in rest.split(",") if v.strip())
    except ValueError:
        raise InputError(key.strip(), rest, "comma-separated numbers") from None
    return Axis(key, values)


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
        ``KEY=VALUE`` applied before the swept keys.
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
    load: float = 2500.0
    speed: float = 400.0
    mu: float | None = None

    def __post_init__(self) -> None:
        keys = [a.key for a in self.axes]
        if not 1 <= len(keys) <= 3 or len(set(keys)) != len(keys):
            raise InputError("axes", keys, "one to three distinct keys")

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

    @property
    def failed(self) -> int:
        """Number of grid points that did not converge."""
        return int((~self.converged).sum())


def _bearing(spec: MapSpec, settings: dict[str, float]) -> Bearing:
    extra = [f"{k}={v!r}" for k, v in settings.items()]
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
        config_settings = {k: v for k, v in settings.items() if k not in _OPERATING}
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
            speed = local.get("speed", spec.speed) * RPM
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
    return StabilityMap(spec, converged=converged, messages=messages, **arrays)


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
        w.writerow([*(_column(a) for a in axes), *(c for _, c in _CSV_FIELDS), "converged", "message"])
        for ix in itertools.product(*(range(n) for n in result.spec.shape)):
            row: list[Any] = [axes[i].values[j] for i, j in enumerate(ix)]
            row += [f"{getattr(result, name)[ix]:.6g}" for name, _ in _CSV_FIELDS]
            row += [bool(result.converged[ix]), result.messages.get(ix, "")]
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


@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None) -> Iterator[Executor | None]:
    """The executor a sweep runs on.

    Parameters
    ----------
    workers : int
        Local processes (1: run in this process, no pool).
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://HOST:PORT``); needs the ``dask`` extra.

    Yields
    ------
    concurrent.futures.Executor or None
    """
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise MissingDependencyError("distributed", "dask", "a Dask scheduler") from None
        with Client(scheduler) as client:
            logger.info("running on the Dask scheduler at %s", scheduler)
            yield client.get_executor()
        return
    if int(workers) < 1:
        raise InputError("workers", workers, "an integer ≥ 1")
    if int(workers) == 1:
        yield None
        return
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=int(workers)) as pool:
        logger.info("running on %d local worker processes", int(workers))
        yield pool


# --- speed sweeps (Fig. 16) ------------------------------------------------------------


def speed_sweep(bearing: Bearing, loads: Sequence[float], speeds_rpm: Sequence[float], mu: float,
                pool: Executor | None = None,
                progress: Callable[[int, int], None] | None = None) -> list[SpeedScan]:
    """λ_max, contact load and k_c vs speed at each load, with critical and lift-off speeds.

    Parameters
    ----------
    bearing : Bearing
    loads : sequence of float
        W [N].
    speeds_rpm : sequence of float
        Rising grid [r/min] that the crossings are bracketed on.
    mu : float
        μ_c [-].
    """
    tasks = [SpeedScanTask(bearing, float(w), tuple(float(s) * RPM for s in speeds_rpm), float(mu))
             for w in loads]
    return run_lines(tasks, pool, progress, task=scan_speed)  # type: ignore[arg-type]


def _rpm_list(crossings) -> float | list[float] | None:
    v = [c.speed / RPM for c in crossings]
    return None if not v else (v[0] if len(v) == 1 else v)


def speed_sweep_to_dict(scans: list[SpeedScan]) -> dict[str, Any]:
    """The ``sweep speed --json`` object: ``loads``, ``critical_speed_rpm``,
    ``liftoff_speed_rpm`` (one entry per load: a number, a list where several, or null), and the
    curves."""
    def num(x: float) -> float | None:
        return float(x) if math.isfinite(x) else None

    return {
        "loads": [s.load for s in scans],
        "mu": scans[0].friction if scans else None,
        "critical_speed_rpm": [_rpm_list(s.critical) for s in scans],
        "liftoff_speed_rpm": [_rpm_list(s.liftoff) for s in scans],
        "crossings_converged": [all(c.converged for c in (*s.critical, *s.liftoff)) for s in scans],
        "curves": [{
            "load": s.load,
            "speed_rpm": [p.speed / RPM for p in s.points],
            "lambda_max": [num(p.lambda_max[0]) for p in s.points],
            "contact_load": [num(p.contact_load) for p in s.points],
            "contact_fraction": [num(p.contact_fraction) for p in s.points],
            "k_c": [num(p.contact_stiffness) for p in s.points],
            "converged": [p.converged for p in s.points],
        } for s in scans],
        "units": {"loads": "N", "critical_speed_rpm": "r/min", "liftoff_speed_rpm": "r/min",
                  "speed_rpm": "r/min", "lambda_max": "1/s", "contact_load": "N", "k_c": "N/m"},
    }


def speed_sweep_to_csv(scans: list[SpeedScan], path: str | Path) -> Path:
    """One row per (load, speed) grid point."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["load_n", "speed_rpm", "lambda_max_1_per_s", "contact_load_n", "contact_fraction",
                    "k_c_n_per_m", "h_min_m", "regime", "converged", "message"])
        for s in scans:
            for p in s.points:
                w.writerow([s.load, f"{p.speed / RPM:.6g}", f"{p.lambda_max[0]:.6g}", f"{p.contact_load:.6g}",
                            f"{p.contact_fraction:.6g}", f"{p.contact_stiffness:.6g}", f"{p.h_min:.6g}",
                            p.regime, p.converged, p.message])
    return path


def plot_speed_sweep(scans: list[SpeedScan], path: str | Path) -> Path:
    """λ_max, contact load and k_c vs speed (as the paper's Fig. 16), crossings marked."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 8))
    axs = fig.subplots(3, 1, sharex=True)
    for s in scans:
        rpm = np.array([p.speed / RPM for p in s.points])
        lam = np.array([p.lambda_max[0] for p in s.points])
        line, = axs[0].plot(rpm, lam, "o-", ms=3, label=f"W = {s.load:g} N")
        axs[1].plot(rpm, [p.contact_load for p in s.points], "o-", ms=3, color=line.get_color())
        # k_c falls by decades towards lift-off; floor it at 1 N/m for the log axis
        kc = np.maximum([p.contact_stiffness for p in s.points], 1.0)
        axs[2].plot(rpm, kc, "o-", ms=3, color=line.get_color())
        for c in s.critical:
            axs[0].axvline(c.speed / RPM, color=line.get_color(), ls="--", lw=1)
            axs[0].annotate(f"critical {c.speed / RPM:.0f} r/min", (c.speed / RPM, 0.0), fontsize=7,
                            rotation=90, va="bottom", color=line.get_color())
        for c in s.liftoff:
            axs[1].axvline(c.speed / RPM, color=line.get_color(), ls=":", lw=1)
            axs[1].annotate(f"lift-off {c.speed / RPM:.0f} r/min", (c.speed / RPM, 0.0), fontsize=7,
                            rotation=90, va="bottom", color=line.get_color())
    axs[0].axhline(0.0, color="k", lw=0.8)
    axs[0].set_yscale("symlog", linthresh=10.0)
    axs[0].set_ylabel("λ_max [1/s]")
    axs[1].set_ylabel("contact load [N]")
    axs[2].set_ylabel("k_c [N/m] (floored at 1)")
    axs[2].set_yscale("log")
    axs[2].set_xscale("log")
    axs[2].set_xlabel("speed n [r/min]")
    axs[0].legend(fontsize=8)
    mu = scans[0].friction if scans else float("nan")
    axs[0].set_title(f"speed sweep, μ_c = {mu:g}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path

