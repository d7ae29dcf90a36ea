"""Options and output shared by ``wlbfmu replay`` and ``wlbfmu monitor``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ._common import print_json

DEFAULT_FMU = "fmus/build/WlbfmuBearing.fmu"


def bridge_options() -> argparse.ArgumentParser:
    """Parent parser: --dbc, --map, --fmu, --param, --step, --publish, --out, --json."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("CAN bridge")
    g.add_argument("--dbc", required=True, metavar="FILE.dbc", help="DBC that decodes the frames")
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
    g.add_argument("--publish", metavar="INTERFACE:CHANNEL",
                   help="send BearingStatus result frames on this bus, e.g. virtual:results")
    g.add_argument("--out", metavar="DIR", help="folder for replay.csv, replay.png and summary.json")
    g.add_argument("--mf4", action="store_true", help="also write replay.mf4 (needs the mf4 extra, asammdf)")
    g.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    return p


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

    return ReplaySettings(step=args.step, hysteresis=args.hysteresis, filter=args.filter)


def report(result, args: argparse.Namespace, source: str) -> int:
    """Write the outputs (when --out) and print the summary."""
    from wlbfmu.canbridge.replay import write_csv, write_mf4, write_plot, write_summary

    extra: dict[str, Any] = {"source": source}
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        extra["csv"] = str(write_csv(result, out / "replay.csv"))
        if args.mf4:
            extra["mf4"] = str(write_mf4(result, out / "replay.mf4"))
        if result.t.size:
            extra["png"] = str(write_plot(result, out / "replay.png", title=source))
        extra["summary"] = str(out / "summary.json")
        write_summary(result, out / "summary.json", extra)
    s = {**result.summary(), **extra}
    if args.json:
        print_json(_json_safe(s))
        return 0
    f = s["frames"]
    print(f"{source}: {f['read']} frames, {f['decoded']} decoded, {s['steps']} FMU steps of "
          f"{args.step:g} s over {s['log_seconds']:.1f} s of log time ({s['wall_seconds']:.1f} s wall)")
    skipped = {k: v for k, v in f.items() if k not in ("read", "decoded") and v}
    if skipped:
        print("  skipped: " + ", ".join(f"{k} {v}" for k, v in skipped.items()))
    if s["truncated"]:
        print(f"  the log ended early: {s['truncated']} (every frame before it was used)")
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
    for key in ("csv", "mf4", "png", "summary"):
        if key in extra:
            print(f"  wrote {extra[key]}")
    return 0


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    return obj
