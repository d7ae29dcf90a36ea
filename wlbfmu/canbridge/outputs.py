"""Replay results to files: CSV, MF4 (asammdf), JSON summary and PNG (one job: writing).

Each file is written under a temporary name in its folder and renamed into place, and
:func:`write_outputs` writes a run's set of files holding a lock on the folder: two runs given
one ``--out`` at once left files interleaved from both (invalid JSON, a CSV of one run beside the
summary of the other). Now every file is whole, and the set is the last run's.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..fmu.interface import by_name
from ..fmu.runner import OUTPUTS

if TYPE_CHECKING:
    from .result import ReplayResult

__all__ = ["write_csv", "write_mf4", "write_outputs", "write_plot", "write_summary"]


@contextlib.contextmanager
def _atomic(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix: writers pick the format by it), renamed onto
    ``path`` when the block ends without error and removed otherwise."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".partial{path.suffix}")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


@contextlib.contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` itself (POSIX ``flock`` on the directory: no lock file
    is left behind). Where there is none, each file is still written whole by :func:`_atomic`."""
    try:
        import fcntl
    except ImportError:  # Windows
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def write_outputs(result: ReplayResult, folder: str | Path, *, mf4: bool = False, title: str = "",
                  extra: dict | None = None) -> dict[str, str]:
    """Write ``replay.csv``, ``replay.mf4`` (with ``mf4``), ``replay.png`` and ``summary.json``
    into ``folder`` as one set (see the module's docstring).

    Returns
    -------
    dict
        ``{"csv", "png", "summary"[, "mf4"]}``: the paths written, as strings; the summary carries
        them and ``extra``.
    """
    folder = Path(folder)
    paths = {"csv": folder / "replay.csv", **({"mf4": folder / "replay.mf4"} if mf4 else {}),
             "png": folder / "replay.png", "summary": folder / "summary.json"}
    written = {k: str(p) for k, p in paths.items()}
    with _folder_lock(folder):
        write_csv(result, paths["csv"])
        if mf4:
            write_mf4(result, paths["mf4"])
        write_plot(result, paths["png"], title=title)
        write_summary(result, paths["summary"], {**(extra or {}), **written})
    return written


def _unit(name: str) -> str:
    """The FMU's unit of variable ``name`` ("" when dimensionless)."""
    return by_name()[name].unit or ""


def write_csv(result: ReplayResult, path: str | Path) -> Path:
    """Time, inputs and outputs per step: columns ``t_s``, ``W_n``, ``n_rpm`` (input, underscore,
    its FMU unit in lower case), then every output of :data:`~wlbfmu.fmu.runner.OUTPUTS` in the
    FMU's units (flags as 0/1)."""
    path = Path(path)
    inputs = [f"{name}_{_unit(name).lower()}" for name in ("W", "n")]
    with _atomic(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", *inputs, *OUTPUTS])
        cols = [result.outputs[n] for n in OUTPUTS]
        for i in range(result.t.size):
            w.writerow([f"{result.t[i]:.6f}", f"{result.load[i]:.6g}", f"{result.speed[i]:.6g}",
                        *(f"{c[i]:.6g}" if c.dtype != bool else int(c[i]) for c in cols)])
    return path


def write_mf4(result: ReplayResult, path: str | Path) -> Path:
    """Time, inputs and outputs per step as ASAM MDF 4 (needs the ``mf4`` extra, asammdf).

    Raises
    ------
    MissingDependencyError
        asammdf is not installed (``pip install 'wlbfmu[mf4]'``).
    """
    try:
        from asammdf import MDF, Signal
    except ImportError:
        from ..errors import MissingDependencyError

        raise MissingDependencyError("asammdf", "mf4", "writing MF4 results") from None
    t = np.asarray(result.t, float)
    signals = [Signal(result.load, t, name="W", unit=_unit("W")),
               Signal(result.speed, t, name="n", unit=_unit("n"))]
    kinds = by_name()
    dtype = {"Real": float, "Boolean": np.uint8, "Integer": np.int64}
    for name in OUTPUTS:  # the FMU's own units (its variable table)
        values = np.asarray(result.outputs[name], dtype[kinds[name].type])
        signals.append(Signal(values, t, name=name, unit=_unit(name)))
    mdf = MDF(version="4.10")
    mdf.append(signals, comment="wlbfmu replay: bearing FMU outputs on the log's time base")
    path = Path(path)
    with _atomic(path) as tmp:
        mdf.save(tmp, overwrite=True)
    return path


def write_summary(result: ReplayResult, path: str | Path, extra: dict | None = None) -> Path:
    path = Path(path)
    text = json.dumps({**result.summary(), **(extra or {})}, indent=1, allow_nan=False)
    with _atomic(path) as tmp:
        tmp.write_text(text)
    return path


def write_plot(result: ReplayResult, path: str | Path, title: str = "") -> Path:
    """Speed, load and λ_max over log time; unstable intervals shaded, not-watched ones hatched."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 7))
    axs = fig.subplots(3, 1, sharex=True)
    axs[0].plot(result.t, result.speed, lw=0.8)
    axs[0].set_ylabel("speed n [r/min]")
    axs[1].plot(result.t, result.load / 1e3, lw=0.8, color="C1")
    axs[1].set_ylabel("load W [kN]")
    lam = result.outputs["lambda_max"]
    axs[2].plot(result.t, lam, lw=0.8, color="C3")
    axs[2].axhline(0.0, color="k", lw=0.6)
    if lam.size and (np.abs(lam) > 10).any():
        axs[2].set_yscale("symlog", linthresh=10.0)
    axs[2].set_ylabel("λ_max [1/s]")
    axs[2].set_xlabel("log time t [s]")
    for ax in axs:
        for a, b in result.unstable_intervals:
            ax.axvspan(a, b, color="red", alpha=0.12, lw=0)
        for a, b in result.gaps:
            ax.axvspan(a, b, color="grey", alpha=0.3, lw=0)
        for iv in result.not_watched:
            ax.axvspan(iv["start"], iv["end"], facecolor="none", edgecolor="darkorange", hatch="///", lw=0)
    if result.not_watched:
        axs[0].set_xlim(0.0, max(result.last_t, max(iv["end"] for iv in result.not_watched), 1e-3))
        reasons = sorted({iv["reason"] for iv in result.not_watched})
        axs[2].text(0.01, 0.97, "NOT WATCHED (hatched): " + ", ".join(reasons), transform=axs[2].transAxes,
                    va="top", fontsize=8, color="darkorange",
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    legend = "red: λ_max > 0 (friction-noise risk); grey: bus silent; orange hatch: not watched"
    axs[0].set_title((title + "\n" if title else "") + legend, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    with _atomic(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path
