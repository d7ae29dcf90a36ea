"""``wlbfmu demo``: the main job end to end, into one folder with a Markdown report.

1. The bearing FMU of the default configuration (``table1``), built if the folder has none.
2. Start-up and shut-down ramps of that FMU (20 → 1000 → 20 r/min) at three loads, stepped through
   fmpy: λ_max and the journal vibration, and the speed where the friction-noise risk ends.
3. The shipped rig log (``examples/rig``) replayed through the FMU with the rig's commanded loads.
4. ``report.md`` with the figures and numbers, and ``summary.json``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEMO_LOADS", "rig_files", "run_demo"]

DEMO_LOADS = (2025.0, 4050.0, 6000.0)
RAMP_RPM = (20.0, 1000.0)
RIG_MAPS = ("W=BearingLoad.LoadCmd", "n=ShaftSpeed.Speed")


def rig_files() -> tuple[Path, Path]:
    """(DBC, log) of the rig example, installed as ``wlbfmu.data.rig`` or from the checkout."""
    try:
        base = resources.files("wlbfmu.data.rig")
        dbc, log = Path(str(base / "rig.dbc")), Path(str(base / "rig_log.blf"))
        if dbc.is_file() and log.is_file():
            return dbc, log
    except ModuleNotFoundError:
        pass
    base = Path(__file__).resolve().parents[1] / "examples" / "rig"  # editable install
    return base / "rig.dbc", base / "rig_log.blf"


def _ramp_run(fmu: Path, load: float, duration: float, step: float) -> dict[str, np.ndarray]:
    """Up (geometric in time) then down, inputs held per step, through :class:`FmuRunner`."""
    from .fmu.runner import FmuRunner, columns

    n_steps = round(duration / step)
    half = n_steps // 2
    lo, hi = RAMP_RPM
    up = lo * (hi / lo) ** (np.arange(half) / max(half - 1, 1))
    speeds = np.concatenate([up, up[::-1], [lo] * (n_steps - 2 * half)])
    rows = []
    with FmuRunner(fmu) as r:
        for k, n in enumerate(speeds):
            out = r.step(k * step, step, load, float(n))
            if out is None:
                raise RuntimeError(f"the FMU refused a step at W = {load} N, n = {n} rpm: {r.last_message()}")
            rows.append(out)
    res = columns(rows)
    res["time"] = (np.arange(n_steps) + 1) * step
    res["speed"] = speeds
    return res


def _crossing_up(res: dict) -> float | None:
    lam, n = res["lambda_max"], res["speed"]
    half = lam.size // 2
    i = np.flatnonzero((lam[: half - 1] > 0) & (lam[1:half] <= 0))
    return float(n[i[0] + 1]) if i.size else None


def _plot_ramps(runs: dict[float, dict], path: Path) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 7.5))
    axs = fig.subplots(3, 1, sharex=True)
    for load, res in runs.items():
        line, = axs[0].plot(res["time"], res["speed"], label=f"W = {load:g} N")
        axs[1].plot(res["time"], res["lambda_max"], color=line.get_color())
        axs[2].plot(res["time"], np.abs(res["v_xi"]) + 1e-12, color=line.get_color(), lw=0.5)
    axs[0].set_ylabel("speed n [r/min]")
    axs[0].set_yscale("log")
    axs[1].set_ylabel("λ_max [1/s]")
    axs[1].set_yscale("symlog", linthresh=10.0)
    axs[1].axhline(0, color="k", lw=0.6)
    axs[2].set_ylabel("|v_ξ| [m/s]")
    axs[2].set_yscale("log")
    axs[2].set_xlabel("t [s]")
    axs[0].legend(fontsize=8)
    axs[0].set_title("start-up and shut-down (λ_max > 0: friction-noise risk)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def run_demo(out: str | Path = "wlbfmu-demo", workers: int = 2, quick: bool = False,
             say: Callable[[str], None] = print) -> dict[str, Any]:
    """Run the demo into ``out``; returns the summary.

    Parameters
    ----------
    out : path
        Folder (created); an FMU already in it is reused.
    workers : int
        Processes for the table build.
    quick : bool
        A coarse table (64 × 15 grid, 8 × 10 nodes) and shorter ramps, for tests.
    """
    from .canbridge.api import replay_log
    from .canbridge.replay import write_csv, write_plot, write_summary
    from .config import config_to_dict, load_config
    from .fmu.builder import build_fmu
    from .fmu.table import build_table, table_nodes
    from .sweep import executor

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fmu = out / "WlbfmuBearing.fmu"
    summary: dict[str, Any] = {"quick": quick}
    if fmu.is_file():
        say(f"1/3 using the FMU already in {out}: {fmu.name}")
        summary["fmu_built"] = False
    else:
        say("1/3 building the bearing FMU (default configuration, Table 1 bearing)")
        overrides = ["grid.n_theta=64", "grid.n_axial=15"] if quick else []
        bearing = load_config(overrides=overrides)
        loads, speeds = table_nodes((1000.0, 8000.0, 8) if quick else (500.0, 8000.0, 16),
                                    (20.0, 2000.0, 10) if quick else (10.0, 2000.0, 24))
        with executor(workers) as pool:
            table = build_table(bearing, loads, speeds, pool, config=config_to_dict(bearing))
        build_fmu(table, out)
        summary["fmu_built"] = True
    summary["fmu"] = str(fmu)
    summary["build_seconds"] = time.perf_counter() - t0

    loads_text = ", ".join(f"{w:g}" for w in DEMO_LOADS)
    say(f"2/3 start-up and shut-down ramps 20 -> 1000 -> 20 r/min at {loads_text} N")
    runs = {w: _ramp_run(fmu, w, 4.0 if quick else 20.0, 0.01) for w in DEMO_LOADS}
    ramp_png = _plot_ramps(runs, out / "startup.png")
    summary["startup"] = {f"{w:g}": {"stable_above_rpm": _crossing_up(r),
                                     "lambda_max_range": [float(r["lambda_max"].min()),
                                                          float(r["lambda_max"].max())]}
                          for w, r in runs.items()}

    say("3/3 replaying the shipped rig log through the FMU")
    dbc, log = rig_files()
    rep = replay_log(log, dbc, fmu, RIG_MAPS)
    write_csv(rep, out / "replay.csv")
    replay_png = write_plot(rep, out / "replay.png", title=f"rig log {log.name}")
    write_summary(rep, out / "replay_summary.json")
    summary["replay"] = {k: rep.summary()[k] for k in ("unstable_intervals", "frames", "gaps", "log_seconds")}
    summary["seconds"] = time.perf_counter() - t0
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    report = _report(summary, ramp_png.name, replay_png.name)
    (out / "report.md").write_text(report)
    say(f"done in {summary['seconds']:.0f} s: {out / 'report.md'}")
    return summary


def _report(s: dict, ramp_png: str, replay_png: str) -> str:
    lines = ["# wlbfmu demo", "",
             "Water-lubricated stern-tube bearing (Table 1 of Xiang et al., *Friction* 2026): where the",
             "friction-induced vibration risk (λ_max > 0) lies, from the FMU built by `wlbfmu build`.", "",
             f"- FMU: `{Path(s['fmu']).name}` ({'built now' if s['fmu_built'] else 'reused'}, "
             f"{s['build_seconds']:.0f} s)", "", "## Start-up and shut-down", "",
             f"![start-up]({ramp_png})", "", "| load W [N] | stable above [r/min] | λ_max range [1/s] |",
             "|---|---|---|"]
    for w, r in s["startup"].items():
        crit = "stable throughout" if r["stable_above_rpm"] is None and r["lambda_max_range"][1] <= 0 else (
            "n/a" if r["stable_above_rpm"] is None else f"{r['stable_above_rpm']:.0f}")
        lo, hi = r["lambda_max_range"]
        lines.append(f"| {w} | {crit} | {lo:.3g} … {hi:.3g} |")
    rep = s["replay"]
    f = rep["frames"]
    skipped = ", ".join(f"{k} {v}" for k, v in f.items() if k not in ("read", "decoded") and v)
    unstable = ", ".join(f"{a:.1f}–{b:.1f} s" for a, b in rep["unstable_intervals"]) or "never"
    files = "`startup.png`, `replay.png`, `replay.csv`, `summary.json`"
    lines += ["", "## Rig log replay", "", f"![replay]({replay_png})", "",
              f"- {f['read']} frames over {rep['log_seconds']:.0f} s of log, {f['decoded']} decoded; "
              f"skipped: {skipped}",
              f"- unstable (λ_max > 0): {unstable}",
              f"- bus silent: {len(rep['gaps'])} gap(s)", "",
              f"Total {s['seconds']:.0f} s. Files: {files}.", ""]
    return "\n".join(lines)

