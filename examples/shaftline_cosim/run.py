"""Propulsion shaft line co-simulated with the bearing FMU, in OSP's libcosim and as an SSP in fmpy.

    python examples/shaftline_cosim/run.py [--bearing-fmu FILE] [--time 30] [--step 0.01] [--out DIR]

1. Builds the shaft-line FMU from ``fmus/wlbfmu_shaftline.py`` (pythonfmu; module name
   ``wlbfmu_shaftline``, unique beside the bearing's ``wlbfmu_bearing``) and takes the bearing FMU
   (``--bearing-fmu``, default ``fmus/build/WlbfmuBearing.fmu``, built with ``wlbfmu build`` if
   missing).
2. Writes ``OspSystemStructure.xml`` (with the two FMUs' ``*_OspModelDescription.xml``) and
   ``shaftline.ssp`` (SSP 1.0: ``SystemStructure.ssd`` + the FMUs) with the same connections:
   shaftline.W → bearing.W, shaftline.n → bearing.n, bearing.friction_torque →
   shaftline.friction_torque.
3. Runs the start-up from rest to cruise (the shaft line's speed ramp), each master in its own
   process, (a) in libcosim through
   libcosimpy's ``CosimExecution.from_osp_config_file`` (skipped where libcosimpy is absent) and
   (b) with ``fmpy.ssp.simulation.simulate_ssp``. Both masters are fixed-step Jacobi: every
   connected input holds the other FMU's output from the end of the previous step (a one-step
   delay of ``--step``).
4. Writes ``osp.csv``, ``ssp.csv``, ``startup.png`` (speed, load, λ_max, friction torque; the
   critical-speed crossing marked) and ``summary.json`` (the crossing in each master, their
   differences).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
SHAFTLINE_SCRIPT = ROOT / "fmus" / "wlbfmu_shaftline.py"
DEFAULT_BEARING = ROOT / "fmus" / "build" / "WlbfmuBearing.fmu"
#: Connections (from simulator, variable) → (to simulator, variable).
CONNECTIONS = (
    (("shaftline", "W"), ("bearing", "W")),
    (("shaftline", "n"), ("bearing", "n")),
    (("bearing", "friction_torque"), ("shaftline", "friction_torque")),
)
#: Recorded series: (simulator, variable).
RECORDED = (("shaftline", "n"), ("shaftline", "W"), ("shaftline", "n_command"), ("shaftline", "motor_torque"),
            ("bearing", "lambda_max"), ("bearing", "friction_torque"), ("bearing", "xi"),
            ("bearing", "eccentricity"))
#: Exit status of a child run whose master is not installed (libcosimpy absent).
MASTER_ABSENT = 5
OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"


def build_shaftline(out: Path) -> Path:
    """pythonfmu build of the shaft-line slave into ``out``."""
    proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(SHAFTLINE_SCRIPT), "-d",
                           str(out), "--handle-state", "--serialize-state"], capture_output=True, text=True,
                          check=False)
    fmu = out / "WlbfmuShaftline.fmu"
    if proc.returncode != 0 or not fmu.is_file():
        raise SystemExit(f"pythonfmu build of the shaft line failed: {proc.stderr[-1500:]}")
    return fmu


def bearing_fmu(path: Path | None, out: Path) -> Path:
    src = path or DEFAULT_BEARING
    if not src.is_file():
        print(f"{src} missing: building it with `wlbfmu build` (default bearing)", flush=True)
        subprocess.run([sys.executable, "-m", "wlbfmu", "build", "--out", str(src.parent)], check=True)
    dest = out / "WlbfmuBearing.fmu"
    shutil.copy2(src, dest)
    osp = src.with_name(src.stem + "_OspModelDescription.xml")
    if osp.is_file():
        shutil.copy2(osp, out / osp.name)
    return dest


def write_shaftline_osp(out: Path) -> Path:
    """OSP-IS description of the shaft line: its load and speed outputs, friction torque input."""
    ns = "https://open-simulation-platform.com/OspModelDescription/1.0.0"
    ET.register_namespace("", ns)
    root = ET.Element(f"{{{ns}}}OspModelDescription", version="1.0")
    groups = ET.SubElement(root, f"{{{ns}}}VariableGroups")
    for kind, name, var in (("Force", "bearing_load", "W"), ("AngularVelocity", "shaft_speed", "n"),
                            ("Torque", "friction_torque", "friction_torque")):
        g = ET.SubElement(groups, f"{{{ns}}}{kind}", name=name)
        ET.SubElement(g, f"{{{ns}}}Variable", ref=var)
    ET.indent(root)
    path = out / "WlbfmuShaftline_OspModelDescription.xml"
    path.write_bytes(ET.tostring(root, encoding="utf-8", xml_declaration=True))
    return path


def write_osp_structure(out: Path, step: float) -> Path:
    ET.register_namespace("", OSP_NS)
    q = lambda tag: f"{{{OSP_NS}}}{tag}"  # noqa: E731 - a short qualifier for the element names
    root = ET.Element(q("OspSystemStructure"), version="0.1")
    ET.SubElement(root, q("StartTime")).text = "0.0"
    ET.SubElement(root, q("BaseStepSize")).text = repr(step)
    ET.SubElement(root, q("Algorithm")).text = "fixedStep"
    sims = ET.SubElement(root, q("Simulators"))
    for name, source in (("shaftline", "WlbfmuShaftline.fmu"), ("bearing", "WlbfmuBearing.fmu")):
        ET.SubElement(sims, q("Simulator"), name=name, source=source, stepSize=repr(step))
    conns = ET.SubElement(root, q("Connections"))
    for (s1, v1), (s2, v2) in CONNECTIONS:
        c = ET.SubElement(conns, q("VariableConnection"))
        ET.SubElement(c, q("Variable"), simulator=s1, name=v1)
        ET.SubElement(c, q("Variable"), simulator=s2, name=v2)
    ET.indent(root)
    path = out / "OspSystemStructure.xml"
    path.write_bytes(ET.tostring(root, encoding="utf-8", xml_declaration=True))
    return path


def write_ssp(out: Path, fmus: dict[str, Path]) -> Path:
    """SSP 1.0 archive: SystemStructure.ssd and resources/<FMU>."""
    ET.register_namespace("ssd", SSD_NS)
    ET.register_namespace("ssc", SSC_NS)
    d = lambda tag: f"{{{SSD_NS}}}{tag}"  # noqa: E731
    root = ET.Element(d("SystemStructureDescription"), version="1.0", name="shaftline_cosim")
    system = ET.SubElement(root, d("System"), name="shaftline_cosim")
    elements = ET.SubElement(system, d("Elements"))
    kinds = {}
    for (s1, v1), (s2, v2) in CONNECTIONS:
        kinds[(s1, v1)], kinds[(s2, v2)] = "output", "input"
    for sim, var in RECORDED:
        kinds.setdefault((sim, var), "output")
    for sim, fmu in fmus.items():
        comp = ET.SubElement(elements, d("Component"), name=sim, source=f"resources/{fmu.name}",
                             type="application/x-fmu-sharedlibrary")
        connectors = ET.SubElement(comp, d("Connectors"))
        for (s, var), kind in kinds.items():
            if s == sim:
                c = ET.SubElement(connectors, d("Connector"), name=var, kind=kind)
                ET.SubElement(c, f"{{{SSC_NS}}}Real")
    conns = ET.SubElement(system, d("Connections"))
    for (s1, v1), (s2, v2) in CONNECTIONS:
        ET.SubElement(conns, d("Connection"), startElement=s1, startConnector=v1, endElement=s2,
                      endConnector=v2)
    ET.indent(root)
    path = out / "shaftline.ssp"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for fmu in fmus.values():
            z.write(fmu, f"resources/{fmu.name}")
    return path


def run_ssp(ssp: Path, stop: float, step: float) -> dict[str, np.ndarray]:
    from fmpy.ssp.simulation import simulate_ssp

    res = simulate_ssp(str(ssp), stop_time=stop, step_size=step)
    # fmpy records each row before advancing time: row k holds the outputs after the step from t_k
    out = {"time": res["time"] + step}
    for sim, var in RECORDED:
        out[f"{sim}.{var}"] = res[f"{sim}.{var}"]
    return out


def run_osp(structure: Path, stop: float, step: float) -> dict[str, np.ndarray] | None:
    try:
        from libcosimpy.CosimEnums import CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except ImportError:
        return None
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_osp_config_file(str(structure.parent))
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    refs = {}
    for sim, var in RECORDED:
        idx = ex.slave_index_from_instance_name(sim)
        for v in ex.slave_variables(idx):
            if v.name.decode() == var and v.type == CosimVariableType.REAL.value:
                refs[(sim, var)] = (idx, v.reference)
    n = round(stop / step)
    out = {"time": np.arange(1, n + 1) * step, **{f"{s}.{v}": np.empty(n) for s, v in RECORDED}}
    for k in range(n):
        if not ex.step():
            raise SystemExit(f"libcosim step {k} failed")
        for (sim, var), (idx, ref) in refs.items():
            out[f"{sim}.{var}"][k] = obs.last_real_values(idx, [ref])[0]
    return out


def crossing(series: dict[str, np.ndarray]) -> dict | None:
    """First time λ_max falls through 0 (speed rising): time and shaft speed there."""
    lam, t, n = series["bearing.lambda_max"], series["time"], series["shaftline.n"]
    i = np.flatnonzero((lam[:-1] > 0) & (lam[1:] <= 0))
    if not i.size:
        return None
    k = int(i[0]) + 1
    return {"time_s": float(t[k]), "speed_rpm": float(n[k]), "load_n": float(series["shaftline.W"][k])}


def write_csv(series: dict[str, np.ndarray], path: Path) -> None:
    keys = list(series)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for row in zip(*(series[k] for k in keys), strict=True):
            w.writerow([f"{v:.8g}" for v in row])


def plot(runs: dict[str, dict], path: Path, cross: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for label, s in runs.items():
        style = "-" if label == "libcosim (OSP)" else "--"
        axs[0].plot(s["time"], s["shaftline.n"], style, label=label)
        axs[1].plot(s["time"], s["shaftline.W"] / 1e3, style, lw=0.6)
        axs[2].plot(s["time"], s["bearing.lambda_max"], style)
        axs[3].plot(s["time"], s["bearing.friction_torque"], style)
    first = runs[next(iter(runs))]
    axs[0].plot(first["time"], first["shaftline.n_command"], ":", color="grey", label="command")
    axs[0].set_ylabel("shaft speed n [r/min]")
    axs[1].set_ylabel("bearing load W [kN]")
    axs[2].set_ylabel("λ_max [1/s]")
    axs[2].axhline(0, color="k", lw=0.6)
    axs[2].set_yscale("symlog", linthresh=10.0)
    axs[3].set_ylabel("friction torque [N·m]")
    axs[3].set_xlabel("t [s]")
    for label, c in cross.items():
        if c:
            for ax in axs:
                ax.axvline(c["time_s"], color="red", lw=0.8, ls="--")
            axs[0].annotate(f"critical speed crossed: {c['speed_rpm']:.0f} r/min ({label})",
                            (c["time_s"], c["speed_rpm"]), fontsize=8, color="red")
            break
    axs[0].legend(fontsize=8)
    axs[0].set_title("shaft-line start-up with the water-lubricated stern bearing", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _in_own_process(master: str, source: Path, stop: float, step: float) -> dict[str, np.ndarray] | None:
    """Run one master in a child process, as a host application would.

    Both masters in one process load the pythonfmu binaries of the same two FMUs twice (libcosim's
    copies and fmpy's); the process then aborted at exit in about 1 run of 7 ("corrupted
    double-linked list", after all results were written), while each master alone never did in
    15 runs. A process per master avoids the double load.
    """
    series = source.parent / f"{master}_series.npz"
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--master", master, "--source",
                           str(source), "--time", repr(stop), "--step", repr(step), "--series", str(series)],
                          capture_output=True, text=True, check=False)
    if proc.returncode == MASTER_ABSENT:
        return None
    if proc.returncode != 0 or not series.is_file():
        raise SystemExit(f"the {master} run failed (exit {proc.returncode}): {proc.stderr[-1500:]}")
    with np.load(series) as z:
        return {k: z[k] for k in z.files}


def _master_main(args) -> int:
    """Child-process entry: run one master, save its series to ``--series``."""
    run = run_osp if args.master == "osp" else run_ssp
    series = run(args.source, args.time, args.step)
    if series is None:
        return MASTER_ABSENT
    np.savez(args.series, **series)
    # Two pythonfmu 0.7 FMUs (the shaft line and the bearing) in one process can abort in the
    # interpreter's teardown ("corrupted double-linked list"), after every result is written:
    # a pythonfmu teardown defect, open (see the README's FMU section). The series is on disk,
    # so this worker skips the teardown.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


#: Shortest communication step [s]: libcosim takes steps in whole nanoseconds (1e-12 s was 0
#: and failed its assertion), and one microsecond keeps the rounding below 1e-3 of a step.
MIN_STEP = 1e-6
#: Fewest and most steps of one run (the comparison of the masters skips the first step; each
#: step is a Python call of both FMUs in both masters).
MIN_STEPS, MAX_STEPS = 10, 10**6


def _check_options(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Usage errors (exit 2) for options the masters would fail on with a traceback."""
    if not (math.isfinite(args.time) and args.time > 0):
        ap.error(f"--time {args.time!r}: expected a finite number of seconds > 0")
    if not (math.isfinite(args.step) and MIN_STEP <= args.step <= args.time / MIN_STEPS):
        ap.error(f"--step {args.step!r}: expected a step in [{MIN_STEP:g}, --time / {MIN_STEPS} = "
                 f"{args.time / MIN_STEPS:g}] s")
    if args.time / args.step > MAX_STEPS:
        ap.error(f"--time / --step = {args.time / args.step:.3g} steps: at most {MAX_STEPS:g}")
    fmu = args.bearing_fmu
    if fmu is not None and not (fmu.is_file() and zipfile.is_zipfile(fmu)):
        ap.error(f"--bearing-fmu {fmu}: expected an FMU file (build one with `wlbfmu build`)")
    if args.out.exists() and not args.out.is_dir():
        ap.error(f"--out {args.out}: a file of that name exists")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--master", choices=("osp", "ssp"), help=argparse.SUPPRESS)
    ap.add_argument("--source", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--series", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--bearing-fmu", type=Path)
    ap.add_argument("--time", type=float, default=30.0, help="simulated time [s] (default 30)")
    ap.add_argument("--step", type=float, default=0.01, help="communication step [s] (default 0.01)")
    ap.add_argument("--out", type=Path, default=Path("shaftline-cosim"))
    args = ap.parse_args(argv)
    if args.master:
        return _master_main(args)
    _check_options(ap, args)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    fmus = {"shaftline": build_shaftline(out), "bearing": bearing_fmu(args.bearing_fmu, out)}
    write_shaftline_osp(out)
    structure = write_osp_structure(out, args.step)
    ssp = write_ssp(out, fmus)
    runs = {}
    osp = _in_own_process("osp", structure, args.time, args.step)
    if osp is not None:
        runs["libcosim (OSP)"] = osp
        write_csv(osp, out / "osp.csv")
    else:
        from wlbfmu.errors import MissingDependencyError

        print(f"{MissingDependencyError('libcosimpy', 'osp', 'the libcosim (OSP) run')}; skipped it",
              file=sys.stderr)
    runs["fmpy SSP"] = _in_own_process("ssp", ssp, args.time, args.step)
    write_csv(runs["fmpy SSP"], out / "ssp.csv")
    cross = {label: crossing(s) for label, s in runs.items()}
    summary = {"time_s": args.time, "step_s": args.step, "crossing": cross,
               "masters": list(runs), "one_step_delay_s": args.step}
    if osp is not None:
        a, b = runs["libcosim (OSP)"], runs["fmpy SSP"]
        # fmpy's loop (`while time < stop_time`, time += step) may add one step; compare the common
        # ones. Its connectors start at 0.0, so the bearing sees W = n = 0 in the first step, where
        # libcosim has already passed the shaft line's initial outputs: compare from the second step.
        m = min(a["time"].size, b["time"].size)
        summary["max_abs_difference"] = {k: float(np.max(np.abs(a[k][1:m] - b[k][1:m])))
                                         for k in a if k != "time"}
        summary["first_step_lambda_max"] = {"libcosim": float(a["bearing.lambda_max"][0]),
                                            "fmpy_ssp": float(b["bearing.lambda_max"][0])}
    plot(runs, out / "startup.png", cross)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    for label, c in cross.items():
        where = f"at t = {c['time_s']:.2f} s, n = {c['speed_rpm']:.1f} r/min" if c else "not within the run"
        print(f"{label}: critical speed crossed {where}")
    if "max_abs_difference" in summary:
        d = summary["max_abs_difference"]
        print(f"libcosim vs fmpy SSP: max |dn| = {d['shaftline.n']:.3g} r/min, "
              f"max |d lambda_max| = {d['bearing.lambda_max']:.3g} 1/s")
    print(f"wrote {out / 'startup.png'}, {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
