"""``wlbfmu map``: stability map of λ_max over two keys (the paper's Fig. 9)."""

from __future__ import annotations

import argparse
import time
from typing import Any

from solver.constants import DEFAULT_LOAD_N, DEFAULT_SPEED_RPM

from ._common import executor_options, output_folder, print_json, progress_bar


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "map", parents=[*parents, executor_options()],
        help="stability map: λ_max over two keys (CSV + PNG per panel)",
        description="λ_max over a grid of two keys, optionally at listed values of a third. Keys: "
                    "load [N], speed [r/min], mu [-] or any configuration key in its unit "
                    "(`wlbfmu config`). μ_c costs no film solve. Writes map.csv and a PNG per "
                    "panel with the λ_max = 0 boundary; points that fail to converge are kept, "
                    "marked and listed.",
        epilog="example: wlbfmu map --x load:500:8000:16 --y mu:0:0.4:17 --at speed=100,400 --out maps",
    )
    p.add_argument("--x", required=True, metavar="KEY:START:STOP:N", help="horizontal axis")
    p.add_argument("--y", required=True, metavar="KEY:START:STOP:N", help="vertical axis")
    p.add_argument("--at", metavar="KEY=V1,V2,...", help="one panel per value of a third key")
    p.add_argument("--load", type=float, default=DEFAULT_LOAD_N, metavar="N",
                   help=f"load W [N] where it is not swept (default {DEFAULT_LOAD_N:g})")
    p.add_argument("--speed", type=float, default=DEFAULT_SPEED_RPM, metavar="RPM",
                   help=f"speed n [r/min] where it is not swept (default {DEFAULT_SPEED_RPM:g})")
    p.add_argument("--mu", type=float, metavar="MU", help="μ_c where it is not swept "
                   "(default: the configuration's friction.mu)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for map.csv and the PNGs")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of text")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Solve, write and summarise the map."""
    import numpy as np

    from wlbfmu.sweep import MapSpec, executor, map_to_csv, parse_axis, parse_values, plot_map, run_map

    axes = [parse_axis(args.x), parse_axis(args.y)]
    if args.at:
        axes.insert(0, parse_values(args.at))
    spec = MapSpec(tuple(reversed(axes[-2:])) if not args.at else (axes[0], axes[2], axes[1]),
                   preset=args.preset, config=args.config, overrides=tuple(args.overrides),
                   load=args.load, speed=args.speed, mu=args.mu)
    out = output_folder(args.out)
    t0 = time.perf_counter()
    with executor(args.workers, args.scheduler) as pool:
        result = run_map(spec, pool, progress_bar("map"))
    seconds = time.perf_counter() - t0
    csv_path = map_to_csv(result, out / "map.csv")
    pngs = plot_map(result, out)
    lam = result.lambda_max
    failed = [{"index": list(ix), **{a.key: a.values[i] for a, i in zip(spec.axes, ix, strict=True)},
               "message": msg} for ix, msg in sorted(result.messages.items())]
    outside = [{"index": list(ix), **{a.key: a.values[i] for a, i in zip(spec.axes, ix, strict=True)},
                "notes": list(notes)} for ix, notes in sorted(result.notes.items())]
    summary = {
        "axes": [{"key": a.key, "unit": a.unit, "values": list(a.values)} for a in spec.axes],
        "points": int(lam.size), "unstable": int(np.nansum(lam > 0)), "failed": failed,
        "outside_model": outside,
        "lambda_max_range": [float(np.nanmin(lam)), float(np.nanmax(lam))] if np.isfinite(lam).any()
        else None,
        "csv": str(csv_path), "png": [str(p) for p in pngs], "seconds": seconds,
        "units": {"axes.values": "each axis' own unit", "lambda_max_range": "1/s", "seconds": "s"},
    }
    if args.json:
        print_json(summary)
    else:
        print(f"map of λ_max over {' x '.join(f'{a.key} ({len(a.values)})' for a in spec.axes)}: "
              f"{lam.size} points in {seconds:.1f} s")
        print(f"  unstable (λ_max > 0): {summary['unstable']} of {lam.size}")
        if summary["lambda_max_range"]:
            lo, hi = summary["lambda_max_range"]
            print(f"  λ_max range: {lo:.4g} to {hi:.4g} 1/s")
        note = " (NaN in the CSV, x in the PNG)" if failed else ""
        print(f"  did not converge: {len(failed)}{note}")
        for f in failed:
            where = ", ".join(f"{a.key} = {f[a.key]:g} {a.unit}" for a in spec.axes)
            print(f"    {where}: {f['message']}")
        if outside:
            print(f"  outside the model (computed, NOT a prediction): {len(outside)}")
            for f in outside[:20]:
                where = ", ".join(f"{a.key} = {f[a.key]:g} {a.unit}" for a in spec.axes)
                print(f"    {where}: {'; '.join(f['notes'])}")
        print(f"  wrote {csv_path}")
        for p in pngs:
            print(f"  wrote {p}")
    if failed and len(failed) == lam.size:
        from . import EXIT_CONVERGENCE, _fail

        # The files are written (the failures and their messages are in them), but a map
        # without one converged point is a failed run, not a map with no instability.
        return _fail(f"no point of the map converged ({len(failed)} of {lam.size})", EXIT_CONVERGENCE)
    return 0
