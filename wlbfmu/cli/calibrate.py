"""``wlbfmu calibrate``: fit configuration keys to observed targets."""

from __future__ import annotations

import argparse
import json
import shlex
from typing import Any

from ._common import as_options, executor_options, fmt, output_folder, print_json, progress_bar


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "calibrate", parents=[*parents, executor_options()],
        help="fit configuration keys to observed targets (TOML): calibrated.toml + report",
        description="Fit the --free configuration keys to the [[target]] observations of "
                    "TARGETS.toml by least squares (scipy), in log space for positive keys. "
                    "Writes calibrated.toml (loadable by --config), report.md (before/after per "
                    "target, fitted values with their uncertainty, correlations), "
                    "calibration.png and summary.json (the --json object). A target whose point "
                    "does not converge is reported and scores a large finite residual.",
        epilog="example: wlbfmu calibrate examples/calibration/paper_quick.toml "
               "--free surface.summit_std_ratio=0.3:1 --out cal --json",
    )
    p.add_argument("targets", metavar="TARGETS.toml", help="file of [[target]] tables")
    p.add_argument("--free", action="append", default=[], metavar="KEY[=LO:HI]",
                   help="a key to fit, with optional bounds in its unit (repeatable; default: the "
                        "targets file's free table)")
    p.add_argument("--max-nfev", type=int, default=20, metavar="N",
                   help="limit on the optimiser's trial points (default 20; each Jacobian costs "
                        "as many point batches as free keys)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the outputs")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of text")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Read, fit, write, summarise."""
    from wlbfmu.calibrate import Problem, calibrate
    from wlbfmu.calibrate_report import plot_calibration, summary, write_config, write_report
    from wlbfmu.calibrate_targets import parse_free, read_targets
    from wlbfmu.errors import InputError
    from wlbfmu.sweep import executor

    if args.max_nfev < 1:
        raise InputError("--max-nfev", args.max_nfev, "an integer ≥ 1")
    spec = read_targets(args.targets)
    try:
        free = parse_free(args.free or spec.free, args.preset, args.config, args.overrides)
    except InputError as exc:
        # keys from the command line (or, without --free, from the targets file's free table)
        source = "--free" if args.free or not spec.free else f"{spec.path}: free"
        raise as_options(exc, {"free": source}, {"in overrides: ": "with --set "}) from None
    out = output_folder(args.out)
    with executor(args.workers, args.scheduler) as pool:
        problem = Problem(spec.targets, free, args.preset, args.config, tuple(args.overrides), pool,
                          progress=lambda label: progress_bar(f"calibrate: {label}"))
        result = calibrate(problem, max_nfev=args.max_nfev)
    command = _command(args, [f.key if f.lo == -float("inf") and f.hi == float("inf") else
                              f"{f.key}={f.lo:g}:{f.hi:g}" for f in free])
    cfg = write_config(result, out / "calibrated.toml", args.preset, args.config, args.overrides)
    report = write_report(result, out / "report.md", f"Calibration to {spec.path}", command)
    png = plot_calibration(result, out / "calibration.png")
    d = summary(result, cfg, {"report": str(report), "plot": str(png),
                              "summary": str(out / "summary.json")})
    (out / "summary.json").write_text(json.dumps(d, indent=2, allow_nan=False), encoding="utf-8")
    # A fit that stopped before it converged (the evaluation limit, say) is a run that failed
    # (exit 3), as a point that does not converge is; its files hold where it stopped.
    status = 0 if d["converged"] else _not_converged(d["message"])
    if args.json:
        print_json(d)
        return status
    print(f"calibration to {spec.path}: {len(spec.targets)} targets, {len(free)} free keys")
    print(f"  cost {d['cost_before']:.4g} -> {d['cost_after']:.4g}; targets met "
          f"{d['met_before']} -> {d['met_after']} of {len(spec.targets)}; "
          f"{'converged' if d['converged'] else 'NOT converged'} ({d['message']})")
    for f in free:
        k = f.key
        bound = f" (at the {result.at_bound[k]} bound)" if result.at_bound[k] else ""
        sigma = fmt(result.sigma[k], ".2g")  # n/a where the Jacobian does not determine it
        print(f"  {k} = {result.fitted[k]:.4g} ± {sigma} (start {result.start[k]:.4g}){bound}")
    failed = [t for t in d["targets"] if t["note"]]
    for t in failed:
        print(f"  target {t['index']} ({t['source']}, {t['quantity']}): {t['note']}")
    print(f"  wrote {cfg}\n  wrote {report}\n  wrote {png}")
    return status


def _not_converged(message: str) -> int:
    from . import EXIT_CONVERGENCE, _fail

    return _fail(f"the fit did not converge ({message}); the files hold where it stopped", EXIT_CONVERGENCE)


def _command(args: argparse.Namespace, free: list[str]) -> str:
    """The command line that reproduces the fit (for the report)."""
    parts = ["wlbfmu", "calibrate", args.targets, *(f"--free={f}" for f in free)]
    if args.preset:
        parts += ["--preset", args.preset]
    if args.config:
        parts += ["--config", args.config]
    for item in args.overrides:
        parts += ["--set", item]
    parts += ["--max-nfev", str(args.max_nfev), "--out", args.out]
    return " ".join(shlex.quote(p) for p in parts)
