"""``wlbfmu replay``: a CAN log through the bearing FMU."""

from __future__ import annotations

import argparse
from typing import Any

from ._can import bridge_parser, flagged, import_can, live_view, params, report, settings


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = bridge_parser(
        sub, "replay", help="replay a CAN log through the bearing FMU",
        description="Read a CAN log (.blf .asc .trc .csv .log; .mf4 with the mf4 extra), decode it "
                    "with a DBC, map signals to the FMU inputs, step the FMU on the log's time base "
                    "and report where lambda_max > 0 (friction-noise risk).",
    )
    p.add_argument("log", metavar="LOG", help="CAN log file")
    p.add_argument("--realtime", action="store_true", help="follow the log's clock")
    p.add_argument("--speed-factor", type=float, metavar="X",
                   help="with --realtime: X times faster than real time (default 1)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from wlbfmu.canbridge.api import open_bus, parse_bus, replay_log
    from wlbfmu.errors import InputError

    from ._common import output_folder, progress_ticker

    if args.speed_factor is not None and not args.realtime:  # it was ignored without a word
        raise InputError("--speed-factor", args.speed_factor, "it only with --realtime (without it the "
                         "log is replayed as fast as it can be)")
    pace = 1.0 if args.speed_factor is None else args.speed_factor
    if args.realtime and not pace > 0:
        raise InputError("--speed-factor", pace, "a number > 0")
    import_can(mf4=str(args.log).lower().endswith(".mf4"))
    if args.out:
        output_folder(args.out)  # before the replay: a folder it cannot write loses no run
    try:
        bus = open_bus(*parse_bus(args.publish), name="publish") if args.publish else None
        try:
            result = replay_log(args.log, args.dbc, args.fmu, args.maps, params(args.params), settings(args),
                                publish=bus, pace=pace if args.realtime else None,
                                progress=None if args.realtime else progress_ticker("replay"),
                                dbc_strict=args.dbc_strict, channel=args.source_channel,
                                status=live_view(args) if args.realtime else None)
        finally:
            if bus is not None:
                bus.shutdown()
    except InputError as exc:
        raise flagged(exc) from None
    return report(result, args, args.log)
