"""``wlbfmu monitor``: a live CAN bus through the bearing FMU, until Ctrl-C or SIGTERM."""

from __future__ import annotations

import argparse
from typing import Any

from ._can import bridge_parser, flagged, import_can, live_view, params, report, settings


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = bridge_parser(
        sub, "monitor", help="watch a live CAN bus through the bearing FMU",
        description="Listen on a python-can interface, decode with a DBC, step the FMU on the "
                    "frames' timestamps and report friction-noise risk; Ctrl-C or SIGTERM ends it "
                    "cleanly and writes the results.",
    )
    p.add_argument("--interface", required=True,
                   help="python-can interface: socketcan (Linux), udp_multicast (across processes on one "
                        "machine or a LAN), virtual (in-process only: another process never reaches it), ...")
    p.add_argument("--channel", required=True,
                   help="channel, e.g. can0, vcan0; for udp_multicast a multicast group such as 239.74.163.2")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds of wall time")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import contextlib

    import_can(mf4=False)  # a live bus: no MF4 log to read
    if getattr(args, "out", None):
        from ._common import output_folder

        output_folder(args.out)  # before the session: a folder it cannot write loses no watch
    from wlbfmu.canbridge.api import monitor_bus, open_bus, parse_bus
    from wlbfmu.errors import InputError

    try:
        with contextlib.ExitStack() as buses:  # every bus opened is shut down, on every path
            bus = open_bus(args.interface, args.channel, name="bus")
            buses.callback(bus.shutdown)
            out_bus = None
            if args.publish:
                out_bus = open_bus(*parse_bus(args.publish), name="publish")
                buses.callback(out_bus.shutdown)
            view = live_view(args)
            result = monitor_bus(bus, args.dbc, args.fmu, args.maps, params(args.params), settings(args),
                                 publish=out_bus, duration=args.duration, dbc_strict=args.dbc_strict,
                                 channel=args.source_channel, status=view, status_every=0.5)
    except InputError as exc:
        raise flagged(exc) from None
    return report(result, args, f"{args.interface}:{args.channel}")
