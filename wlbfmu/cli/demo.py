"""``wlbfmu demo``: build the two FMUs if missing, run the start-up, replay the rig log, write a report."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "demo", help="the main job end to end: FMUs, start-up, rig-log replay, report",
        description="Build the bearing FMU of the default configuration (Table 1 bearing, "
                    "WlbfmuBearing.fmu) and the rig bearing's FMU (preset rig, WlbfmuRig.fmu, on a "
                    "coarse 7 x 7 table over 0.05-0.35 MPa x 5-250 r/min) unless the folder has them, "
                    "run start-up and shut-down ramps of the Table 1 FMU at three loads, replay the "
                    "shipped rig CAN log through the rig FMU, and write report.md with the plots.",
    )
    p.add_argument("--out", default="wlbfmu-demo", metavar="DIR",
                   help="output folder (default ./wlbfmu-demo)")
    p.add_argument("--workers", type=int, default=2, metavar="N", help="processes for the table (default 2)")
    p.add_argument("--quick", action="store_true", help="coarse tables and short ramps (for tests)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from wlbfmu.demo import run_demo
    from wlbfmu.errors import InputError
    from wlbfmu.executors import check_workers

    from ._common import as_options, output_folder, print_json

    try:
        check_workers(args.workers)  # before step 1 is announced
    except InputError as exc:
        raise as_options(exc, {"workers": "--workers"}) from None
    say = (lambda m: print(m, file=sys.stderr)) if args.json else print
    summary = run_demo(output_folder(args.out), args.workers, args.quick, say)
    if args.json:
        print_json(summary)
    return 0
