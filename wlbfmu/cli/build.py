"""``wlbfmu build``: the bearing as an FMI 2.0 co-simulation FMU."""

from __future__ import annotations

import argparse
import time
from typing import Any

from solver.constants import RAD_S_PER_RPM

from ._common import as_options, bearing_from, executor_options, output_folder, print_json, progress_bar


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "build", parents=[*parents, executor_options()],
        help="build the FMU (operating table over load x speed + NumPy run time)",
        description="Solve the steady state on a load x speed grid for the configuration "
                    "(--preset/--config/--set), then pack an FMI 2.0 co-simulation FMU with "
                    "pythonfmu: the table, a NumPy-only run time and the slave. Parameters that "
                    "change the film are fixed here; mu_c, masses, k_s, delta and the excitation "
                    "are FMU parameters. The host needs Python with NumPy.",
    )
    p.add_argument("--loads", default="500:8000:16", metavar="START:STOP:N",
                   help="load nodes W [N], evenly spaced (default 500:8000:16)")
    p.add_argument("--speeds", default="10:2000:24", metavar="START:STOP:N",
                   help="speed nodes n [r/min], log-spaced (default 10:2000:24)")
    p.add_argument("--name", default="WlbfmuBearing",
                   help="model name = FMU file name (default WlbfmuBearing)")
    p.add_argument("--out", default="fmus/build", metavar="DIR", help="output folder (default fmus/build)")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of text")
    p.set_defaults(run=run)


def _triple(text: str, name: str) -> tuple[float, float, int]:
    from wlbfmu.errors import InputError

    parts = text.split(":")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise InputError(name, text, "START:STOP:N with numbers START < STOP and an integer N ≥ 2") from None
    if len(parts) != 3:
        raise InputError(name, text, "START:STOP:N")
    return lo, hi, n


def run(args: argparse.Namespace) -> int:
    """Build the table and the FMU."""
    from wlbfmu.config import config_to_dict
    from wlbfmu.errors import InputError
    from wlbfmu.fmu.builder import build_fmu, check_destination, check_name
    from wlbfmu.fmu.table import build_table, table_nodes
    from wlbfmu.sweep import executor

    try:
        loads, speeds = table_nodes(_triple(args.loads, "--loads"), _triple(args.speeds, "--speeds"))
    except InputError as exc:  # the library names loads.N, speeds.start ...: the options here
        raise as_options(exc, {f"{axis}{part}": f"--{axis}" for axis in ("loads", "speeds")
                               for part in ("", ".start", ".stop", ".N")}) from None
    bearing = bearing_from(args)
    try:  # before the table: a name or a destination refused after it lost the solve
        check_name(args.name)
        check_destination(output_folder(args.out), args.name)
    except InputError as exc:
        raise as_options(exc, {"name": "--name", "out": "--out"}) from None
    t0 = time.perf_counter()
    with executor(args.workers, args.scheduler) as pool:
        table = build_table(bearing, loads, speeds, pool, progress_bar("table"), config_to_dict(bearing))
    result = build_fmu(table, args.out, args.name)
    d = {"fmu": str(result.fmu), "osp_description": str(result.osp_description),
         "nodes": int(loads.size * speeds.size), "table_seconds": result.table_seconds,
         "pack_seconds": result.pack_seconds, "seconds": time.perf_counter() - t0,
         "load_range_n": [float(loads[0]), float(loads[-1])],
         "speed_range_rpm": [float(speeds[0] / RAD_S_PER_RPM), float(speeds[-1] / RAD_S_PER_RPM)]}
    if args.json:
        print_json(d)
    else:
        print(f"built {d['fmu']} ({d['nodes']} table nodes: W {loads[0]:g}-{loads[-1]:g} N, "
              f"n {d['speed_range_rpm'][0]:g}-{d['speed_range_rpm'][1]:g} r/min) in {d['seconds']:.1f} s")
        print(f"  table {result.table_seconds:.1f} s, packing {result.pack_seconds:.1f} s")
        print(f"  OSP model description: {d['osp_description']}")
        print("  host needs: Python 3 with NumPy (pythonfmu's runtime is inside the FMU)")
    return 0
