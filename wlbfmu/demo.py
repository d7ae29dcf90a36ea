"""``wlbfmu demo``: the main job end to end, into one folder with a Markdown report.

1. The bearing FMU of the default configuration (``table1``, ``WlbfmuBearing.fmu``) and the rig
   bearing's FMU (preset ``rig``, ``WlbfmuRig.fmu``), each built if the folder has none.
2. Start-up and shut-down ramps of the Table 1 FMU (20 → 1000 → 20 r/min) at three loads, stepped
   through fmpy: λ_max and the journal vibration, and the speed where the friction-noise risk ends.
3. The shipped rig log (``examples/rig``) replayed through the rig FMU, W from the logged loading
   pressure through the FMU's own geometry (W = p · 2 R_B L).
4. ``report.md`` with the figures and numbers, and ``summary.json``.

The rig FMU's table is coarse (:data:`RIG_TABLE`): 7 × 7 nodes over the rig's whole range,
where the default build has 16 × 24 over Table 1's. A rig node solved alone costs a bonded-layer
film solve of 0.4–6 s, and 3–7 s of CPU a node in the table (its warm starts along load often fail
on this bush: docs/validation.md §13), so the default grid would take many minutes; the demo says
what its table is.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEMO_LOADS", "RIG_TABLE", "TABLE1", "DemoTable", "plot_ramps", "rig_files", "run_demo"]

DEMO_LOADS = (2025.0, 4050.0, 6000.0)
RAMP_RPM = (20.0, 1000.0)
#: The rig DBC's own mapping: W from the loading pressure through the rig FMU's geometry.
RIG_MAPS = ("W=BearingLoad.LoadingPressure", "n=ShaftSpeed.Speed")


@dataclass(frozen=True)
class DemoTable:
    """One of the demo's FMUs: what it is built from.

    Attributes
    ----------
    name : str
        Model name = file name (``<name>.fmu``).
    preset : str
    loads : (float, float, int)
        Load nodes, evenly spaced: start [N], stop [N], count; or, with ``pressure``, start and
        stop specific pressure [MPa], W = p · 2 R_B L with the preset's geometry.
    speeds : (float, float, int)
        Speed nodes, log-spaced: start, stop [r/min], count.
    overrides : tuple of str
        Configuration overrides (``grid.n_theta=64`` ...).
    pressure : bool
    """

    name: str
    preset: str
    loads: tuple[float, float, int]
    speeds: tuple[float, float, int]
    overrides: tuple[str, ...] = ()
    pressure: bool = False

    def describe(self) -> str:
        lo, hi, n = self.loads
        unit = "MPa" if self.pressure else "N"
        slo, shi, ns = self.speeds
        grid = f", {', '.join(self.overrides)}" if self.overrides else ""
        return f"{n} × {ns} nodes over {lo:g}–{hi:g} {unit} × {slo:g}–{shi:g} r/min{grid}"


#: Table 1 bearing: the builder's default table (``wlbfmu build``).
TABLE1 = DemoTable("WlbfmuBearing", "table1", (500.0, 8000.0, 16), (10.0, 2000.0, 24))
#: The rig bearing over the rig's range (docs/validation.md §14: every point converges): one load
#: node per 0.05 MPa, so the log's 0.2 and 0.3 MPa holds lie on nodes, and 7 speeds a factor 1.92
#: apart over 5–250 r/min. Against the solver at the programme's 14 holds see docs/validation.md
#: §13; far coarser than the default 16 × 24, to keep the demo within minutes.
RIG_TABLE = DemoTable("WlbfmuRig", "rig", (0.05, 0.35, 7), (5.0, 250.0, 7), pressure=True)
_WHAT = {TABLE1.name: "the Table 1 bearing, preset table1", RIG_TABLE.name: "the rig bearing, preset rig"}
#: ``--quick`` (tests): the same ranges, fewer nodes and a coarse film grid.
_COARSE = ("grid.n_theta=64", "grid.n_axial=15")
TABLE1_QUICK = DemoTable("WlbfmuBearing", "table1", (1000.0, 8000.0, 8), (20.0, 2000.0, 10), _COARSE)
RIG_TABLE_QUICK = DemoTable("WlbfmuRig", "rig", (0.05, 0.35, 4), (5.0, 250.0, 4), _COARSE, pressure=True)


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


def plot_ramps(runs: dict[float, Any], path: str | Path, mu: float | None = None) -> Path:
    """Speed, λ_max and the journal vibration of start-up and shut-down ramps against time.

    Parameters
    ----------
    runs : dict
        Load W [N] → a mapping with arrays ``time`` [s], ``speed`` [r/min], ``lambda_max`` [1/s]
        and ``v_xi`` [m/s]; when every run also has ``a_xi`` [m/s²], a fourth panel shows it.
    path : str or Path
        PNG to write.
    mu : float, optional
        μ_c of the runs, named in the title.

    Returns
    -------
    Path
        ``path``.
    """
    from matplotlib.figure import Figure

    vibration = [("v_xi", "|v_ξ| [m/s]")]
    if runs and all("a_xi" in res for res in runs.values()):
        vibration.append(("a_xi", "|a_ξ| [m/s²]"))
    fig = Figure(figsize=(8, 6.0 + 1.5 * len(vibration)))
    axs = fig.subplots(2 + len(vibration), 1, sharex=True)
    for load, res in runs.items():
        line, = axs[0].plot(res["time"], res["speed"], label=f"W = {load:g} N")
        axs[1].plot(res["time"], res["lambda_max"], color=line.get_color())
        for ax, (key, _) in zip(axs[2:], vibration, strict=True):
            # + 1e-12 m/s (m/s²): the log axis takes the zero of a still journal
            ax.plot(res["time"], np.abs(res[key]) + 1e-12, color=line.get_color(), lw=0.5)
    axs[0].set_ylabel("speed n [r/min]")
    axs[0].set_yscale("log")
    axs[1].set_ylabel("λ_max [1/s]")
    axs[1].set_yscale("symlog", linthresh=10.0)
    axs[1].axhline(0, color="k", lw=0.6)
    for ax, (_, label) in zip(axs[2:], vibration, strict=True):
        ax.set_ylabel(label)
        ax.set_yscale("log")
    axs[-1].set_xlabel("t [s]")
    axs[0].legend(fontsize=8)
    friction = "" if mu is None else f", μ_c = {mu:g}"
    axs[0].set_title(f"start-up and shut-down{friction} (λ_max > 0: friction-noise risk)", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def _ensure_fmu(spec: DemoTable, out: Path, workers: int) -> dict[str, Any]:
    """``out/<name>.fmu`` of ``spec``, built unless the folder has it: ``{"path", "built",
    "seconds", "preset", "table"}``."""
    from .config import config_to_dict, load_config
    from .executors import executor
    from .fmu.builder import build_fmu
    from .fmu.table import build_table, table_nodes

    t0 = time.perf_counter()
    fmu = out / f"{spec.name}.fmu"
    built = not fmu.is_file()
    if built:
        bearing = load_config(spec.preset, overrides=list(spec.overrides))
        lo, hi, n = spec.loads
        if spec.pressure:  # W = p · 2 R_B L [N] from MPa
            area = 2.0 * bearing.geometry.radius * bearing.geometry.length
            lo, hi = lo * 1e6 * area, hi * 1e6 * area
        loads, speeds = table_nodes((lo, hi, n), spec.speeds)
        with executor(workers) as pool:
            table = build_table(bearing, loads, speeds, pool, config=config_to_dict(bearing))
        build_fmu(table, out, spec.name)
    return {"path": str(fmu), "built": built, "seconds": time.perf_counter() - t0, "preset": spec.preset,
            "table": spec.describe()}


def run_demo(out: str | Path = "wlbfmu-demo", workers: int = 2, quick: bool = False,
             say: Callable[[str], None] = print) -> dict[str, Any]:
    """Run the demo into ``out``; returns the summary.

    Parameters
    ----------
    out : path
        Folder (created); an FMU already in it is reused.
    workers : int
        Processes for the table builds.
    quick : bool
        Coarse tables (:data:`TABLE1_QUICK`, :data:`RIG_TABLE_QUICK`: 64 × 15 film grid) and
        shorter ramps, for tests.
    """
    from .canbridge.api import replay_log
    from .canbridge.replay import write_csv, write_plot, write_summary

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {"quick": quick, "fmus": {}}
    # Both tables first: the builds fork worker processes, best before any FMU is loaded here.
    specs = (TABLE1_QUICK, RIG_TABLE_QUICK) if quick else (TABLE1, RIG_TABLE)
    for k, spec in enumerate(specs):
        fmu = out / f"{spec.name}.fmu"
        if fmu.is_file():
            say(f"{k + 1}/5 using the FMU already in {out}: {fmu.name}")
        else:
            say(f"{k + 1}/5 building {fmu.name} ({_WHAT[spec.name]}): {spec.describe()}")
        summary["fmus"][spec.name] = _ensure_fmu(spec, out, workers)
    table1 = Path(summary["fmus"][TABLE1.name]["path"])
    rig = Path(summary["fmus"][RIG_TABLE.name]["path"])

    loads_text = ", ".join(f"{w:g}" for w in DEMO_LOADS)
    say(f"3/5 start-up and shut-down ramps 20 -> 1000 -> 20 r/min at {loads_text} N through {table1.name}")
    runs = {w: _ramp_run(table1, w, 4.0 if quick else 20.0, 0.01) for w in DEMO_LOADS}
    ramp_png = plot_ramps(runs, out / "startup.png")
    summary["startup"] = {f"{w:g}": {"stable_above_rpm": _crossing_up(r),
                                     "lambda_max_range": [float(r["lambda_max"].min()),
                                                          float(r["lambda_max"].max())]}
                          for w, r in runs.items()}

    say(f"4/5 replaying the shipped rig log through {rig.name} "
        f"(its table: {summary['fmus'][RIG_TABLE.name]['table']}; coarse, see report.md)")
    dbc, log = rig_files()
    rep = replay_log(log, dbc, rig, RIG_MAPS)
    write_csv(rep, out / "replay.csv")
    replay_png = write_plot(rep, out / "replay.png", title=f"rig log {log.name} through {rig.name}")
    write_summary(rep, out / "replay_summary.json")
    full = rep.summary()
    summary["replay"] = {"fmu": rig.stem, "maps": list(RIG_MAPS),
                         **{k: full[k] for k in ("unstable_intervals", "frames", "gaps", "log_seconds",
                                                 "lambda_max_range", "not_watched", "not_watched_seconds")}}
    summary["seconds"] = time.perf_counter() - t0
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float))
    report = _report(summary, ramp_png.name, replay_png.name)
    (out / "report.md").write_text(report)
    say(f"5/5 done in {summary['seconds']:.0f} s: {out / 'report.md'}")
    return summary


def _report(s: dict, ramp_png: str, replay_png: str) -> str:
    fmus = s["fmus"]
    lines = ["# wlbfmu demo", "",
             "Water-lubricated stern-tube bearing (Xiang et al., *Friction* 2026): where the",
             "friction-induced vibration risk (λ_max > 0) lies, from FMUs built by `wlbfmu build`.", ""]
    for name, f in fmus.items():
        lines.append(f"- `{name}.fmu`: {_WHAT[name]}; table {f['table']} "
                     f"({'built now' if f['built'] else 'reused'}, {f['seconds']:.0f} s)")
    lines += ["", "## Start-up and shut-down (Table 1 bearing)", "",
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
    lam = rep["lambda_max_range"]
    lam_text = f"{lam[0]:.3g} … {lam[1]:.3g} 1/s" if lam else "no step"
    nw = "; ".join(f"{iv['start']:.1f}–{iv['end']:.1f} s {iv['reason']}" for iv in rep["not_watched"])
    files = "`startup.png`, `replay.png`, `replay.csv`, `replay_summary.json`, `summary.json`"
    lines += ["", "## Rig log replay (rig bearing)", "", f"![replay]({replay_png})", "",
              f"- through `{rep['fmu']}.fmu` with `--map {' --map '.join(rep['maps'])}` (the loading "
              "pressure becomes W = p · 2 R_B L with the FMU's own geometry)",
              f"- the rig FMU's table is coarse: {fmus[rep['fmu']]['table']} (the default build has "
              "16 × 24 nodes), to keep this demo short; `benchmarks/compare_rig_table.py --fmu "
              f"{rep['fmu']}.fmu` compares it with the solver at the programme's holds "
              "(docs/validation.md §13), and `wlbfmu build --preset rig` builds a finer one",
              f"- {f['read']} frames over {rep['log_seconds']:.0f} s of log, {f['decoded']} decoded; "
              f"skipped: {skipped}",
              f"- unstable (λ_max > 0): {unstable}; λ_max {lam_text}",
              f"- not watched: {nw or 'none'}",
              f"- bus silent: {len(rep['gaps'])} gap(s)", "",
              f"Total {s['seconds']:.0f} s. Files: {files}.", ""]
    return "\n".join(lines)
