"""Options and output shared by ``wlbfmu replay`` and ``wlbfmu monitor``.

Exit status of a replay or monitor run (:data:`EXIT_STATUS_TEXT`, also in ``--help``): 0 every
part of the log was watched (the verdict, stable or not, is in the report); 2 input error (an
unreadable, empty or foreign log, a bad DBC, mapping, ``--param``, FMU file or bus); 3 the FMU
failed; 4 the run finished but part of the log was not watched (the intervals and their reasons
are in the report; a log too short for one FMU step has nothing watched), or the log could not
be read to its end.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ._common import as_options, output_folder, print_json

DEFAULT_FMU = "fmus/build/WlbfmuBearing.fmu"
#: A run that finished with intervals not watched (or a log not read to its end).
EXIT_NOT_WATCHED = 4
EXIT_STATUS_TEXT = ("exit status: 0 the whole log was watched (stable or not: see the report); 2 input "
                    "error (unreadable, empty or foreign log, DBC, --map, --param, FMU file, bus); 3 the "
                    "FMU failed; 4 part of the log was not watched (FMU refused, input missing, outside "
                    "the FMU's table, log shorter than one FMU step) or the log could not be read to its "
                    "end")
#: Library parameter names -> the options that set them (library errors name the parameter).
FLAGS = {"log": "LOG", "dbc": "--dbc", "fmu": "--fmu", "maps": "--map", "params": "--param",
         "publish": "--publish", "bus": "--interface/--channel", "settings.step": "--step",
         "settings.filter": "--filter", "settings.hysteresis": "--hysteresis",
         "settings.input_timeout": "--input-timeout", "step": "--step", "filter": "--filter",
         "hysteresis": "--hysteresis", "input_timeout": "--input-timeout", "pace": "--speed-factor",
         "channel": "--source-channel"}


def bridge_parser(sub: Any, name: str, help: str, description: str) -> argparse.ArgumentParser:
    """A CAN bridge subcommand: the bridge options and the bridge's exit statuses, once for both."""
    return sub.add_parser(name, parents=[bridge_options()], help=help, description=description,
                          epilog=EXIT_STATUS_TEXT)


def bridge_options() -> argparse.ArgumentParser:
    """Parent parser: --dbc, --map, --fmu, --param, --step, --publish, --out, --json."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("CAN bridge")
    g.add_argument("--dbc", required=True, metavar="FILE.dbc", help="DBC that decodes the frames")
    g.add_argument("--dbc-strict", action=argparse.BooleanOptionalAction, default=True,
                   help="cantools' strict DBC checks (default on); --no-dbc-strict loads DBCs with "
                        "overlapping signals, as many in use have")
    g.add_argument("--map", dest="maps", action="append", metavar="INPUT=Message.Signal[*scale][+offset]",
                   help="map a signal to FMU input W [N] or n [rpm] (repeatable; default "
                        "W=BearingLoad.LoadingPressure n=ShaftSpeed.Speed, converted by DBC unit)")
    g.add_argument("--fmu", default=DEFAULT_FMU, metavar="FILE.fmu",
                   help=f"bearing FMU from `wlbfmu build` (default {DEFAULT_FMU})")
    g.add_argument("--param", dest="params", action="append", default=[], metavar="NAME=VALUE",
                   help="FMU parameter, e.g. mu_c=0.298 (repeatable)")
    g.add_argument("--step", type=float, default=0.02, metavar="S",
                   help="FMU communication step [s] (default 0.02)")
    g.add_argument("--filter", type=float, default=0.1, metavar="S",
                   help="time constant of a low-pass on each mapped input [s] (default 0.1; 0: off)")
    g.add_argument("--hysteresis", type=float, default=0.5, metavar="1/S",
                   help="alarm on above +h, off below -h of lambda_max [1/s] (default 0.5)")
    g.add_argument("--input-timeout", type=float, default=0.5, metavar="S",
                   help="an input older than this is missing and the time is not watched [s] (default 0.5)")
    g.add_argument("--source-channel", metavar="CH",
                   help="take only the frames of this channel of a log or bus of several, as python-can "
                        "reads it: .asc and .blf count from 0 (Vector's channel 1 is 0), .trc from 1, "
                        "candump by name (can0); without it the mapped messages must all come on one")
    g.add_argument("--publish", metavar="INTERFACE:CHANNEL",
                   help="send BearingStatus result frames on this bus, e.g. virtual:results")
    g.add_argument("--out", metavar="DIR", help="folder for replay.csv, replay.png and summary.json")
    g.add_argument("--mf4", action="store_true", help="also write replay.mf4 (needs the mf4 extra, asammdf)")
    g.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    g.add_argument("--quiet", action="store_true",
                   help="no live view (monitor, replay --realtime) on stderr")
    g.add_argument("--status-every", type=float, default=5.0, metavar="S",
                   help="live view without a terminal: one status line every S seconds (default 5)")
    return p


def live_view(args: argparse.Namespace):
    """The live view for this run (None with --quiet)."""
    from wlbfmu.errors import InputError

    if args.quiet:
        return None
    if not args.status_every > 0:
        raise InputError("--status-every", args.status_every, "a number of seconds > 0")
    from ._live import LiveView

    return LiveView(args.hysteresis, args.status_every)


def import_can(mf4: bool) -> None:
    """Import python-can, without its MF4 log support when the run reads no MF4 log.

    python-can imports asammdf (and with it pandas: about 1.5 s) as soon as it is imported, when
    asammdf is installed. Its ``can.io.mf4`` falls back to "asammdf not installed" on an
    ImportError, so a run that reads no ``.mf4`` log imports it with asammdf hidden; asammdf
    itself stays importable (``--mf4`` writes results with it).
    """
    import sys

    if mf4 or "can" in sys.modules or "asammdf" in sys.modules:
        return
    sys.modules["asammdf"] = None  # type: ignore[assignment] - an import of it raises ImportError
    try:
        import can  # noqa: F401
    finally:
        del sys.modules["asammdf"]


def params(items: list[str]) -> dict[str, str]:
    from wlbfmu.errors import InputError

    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError("--param", item, "NAME=VALUE, e.g. mu_c=0.298")
        out[name.strip()] = value.strip()
    return out


def settings(args: argparse.Namespace):
    from wlbfmu.canbridge.replay import ReplaySettings

    return ReplaySettings(step=args.step, hysteresis=args.hysteresis, filter=args.filter,
                          input_timeout=args.input_timeout)


def flagged(exc):
    """The same error naming the command-line option instead of the library parameter
    (``params.mu_c`` is ``--param mu_c``)."""
    name = getattr(exc, "name", None)
    flags = FLAGS
    if isinstance(name, str) and name.startswith("params."):
        flags = {**FLAGS, name: "--param " + name.removeprefix("params.")}
    return as_options(exc, flags, {"dbc_strict=False": "--no-dbc-strict"})


def report(result, args: argparse.Namespace, source: str) -> int:
    """Write the outputs (when --out) and print the summary."""
    from wlbfmu.canbridge.outputs import write_outputs

    extra: dict[str, Any] = {"source": source}
    if args.out:
        extra.update(write_outputs(result, output_folder(args.out), mf4=args.mf4, title=source, extra=extra))
    s = {**result.summary(), **extra}
    status = 0 if result.watched_fully else EXIT_NOT_WATCHED
    if args.json:
        print_json(_json_safe(s))
        return status
    f = s["frames"]
    print(f"{source}: {f['read']} frames, {f['decoded']} decoded, {s['steps']} FMU steps of "
          f"{args.step:g} s over {s['log_seconds']:.1f} s of log time ({s['wall_seconds']:.1f} s wall)")
    skipped = {k: v for k, v in f.items() if k not in ("read", "decoded") and v}
    if skipped:
        print("  skipped: " + ", ".join(f"{k} {v}" for k, v in skipped.items()))
    if s["truncated"]:
        print(f"  the log ended early: {s['truncated']} (every frame before it was used)")
    if s["read_error"]:
        print(f"  the log could not be read past frame {f['read']}: {s['read_error']} (the rest is unknown)")
    if s["reordered"]:
        print(f"  reordered: {s['reordered']}")
    if s["lambda_max_range"]:
        lo, hi = s["lambda_max_range"]
        print(f"  lambda_max {lo:.4g} to {hi:.4g} 1/s")
    iv = s["unstable_intervals"]
    print(f"  unstable (lambda_max > 0): {len(iv)} interval(s)" + (":" if iv else ""))
    for a, b in iv[:20]:
        print(f"    {a:9.2f} s to {b:9.2f} s  ({b - a:.2f} s)")
    if len(iv) > 20:
        print(f"    ... and {len(iv) - 20} more (see summary.json)")
    flagged = (("out_of_range_steps", "steps outside the FMU table (clamped)"),
               ("saturated_steps", "steps at the saturation limit"), ("fmu_refused", "steps refused"))
    for key, label in flagged:
        if s[key]:
            print(f"  {label}: {s[key]}")
    if s["gaps"]:
        print(f"  bus silent: {len(s['gaps'])} gap(s), longest {max(b - a for a, b in s['gaps']):.2f} s")
    if result.published:
        print(f"  published {result.published} BearingStatus frames")
    nw = s["not_watched"]
    if nw:
        print(f"  NOT WATCHED: {len(nw)} interval(s), {s['not_watched_seconds']:.2f} s in all:")
        for iv in nw[:20]:
            print(f"    {iv['start']:9.2f} s to {iv['end']:9.2f} s  {iv['reason']}: {iv['detail']}")
        if len(nw) > 20:
            print(f"    ... and {len(nw) - 20} more (see summary.json)")
    for key in ("csv", "mf4", "png", "summary"):
        if key in extra:
            print(f"  wrote {extra[key]}")
    print("  verdict: " + _verdict(s, status))
    return status


def _verdict(s: dict, status: int) -> str:
    if not s["watched_steps"]:  # "stable wherever watched" would be true of nothing
        return f"NOTHING was watched: no verdict (exit {status})"
    iv = s["unstable_intervals"]
    risk = f"friction-noise risk in {len(iv)} interval(s)" if iv else "stable wherever watched"
    if status == 0:
        return risk + " (the whole log was watched)"
    return f"{risk}, but NOT the whole log was watched (exit {status})"


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    return obj
