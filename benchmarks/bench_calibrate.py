"""The full calibration to the paper's numbers: ``examples/calibration/paper.toml`` with its
``[free]`` keys, on the default grid, through the command line (``wlbfmu calibrate``).

Run from the repository root (about a minute on 2 busy cores: the first batch of cold point
solves is most of it; later batches are warm-started)::

    nice -n 10 python benchmarks/bench_calibrate.py [--workers 2] [--out cal-paper] [--max-nfev 20]
        [--set KEY=VALUE ...]

Prints the command's text summary, then the report's path; the last line is one JSON object
with ``seconds``, ``cost_before``, ``cost_after``, ``met_before``, ``met_after``, ``targets``,
``converged``, ``point_solves`` and the fitted ``parameters``.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
from contextlib import redirect_stdout
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread per process: the workers own the cores
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
TARGETS = ROOT / "examples" / "calibration" / "paper.toml"


from _options import positive_int  # noqa: E402 - beside this script (run as a file)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--out", default="cal-paper")
    ap.add_argument("--max-nfev", type=int, default=20)
    ap.add_argument("--targets", default=str(TARGETS))
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()

    from wlbfmu.cli import main as cli

    argv = ["calibrate", args.targets, "--out", args.out, "--workers", str(args.workers),
            "--max-nfev", str(args.max_nfev), "--json"]
    for item in args.overrides:
        argv += ["--set", item]
    buf = io.StringIO()
    t0 = time.perf_counter()
    with redirect_stdout(buf):
        status = cli(argv)
    seconds = time.perf_counter() - t0
    if status != 0 and not buf.getvalue().strip():
        print(f"wlbfmu calibrate exited with {status}", file=sys.stderr)
        sys.exit(status)
    # status 3 with a summary: the fit stopped before it converged; its figures are printed
    # (with "converged": false) and the status is kept
    d = json.loads(buf.getvalue())
    print(f"calibration to {args.targets}: {len(d['targets'])} targets, {d['point_solves']} point solves")
    print(f"  cost {d['cost_before']:.4g} -> {d['cost_after']:.4g}; "
          f"met {d['met_before']} -> {d['met_after']}")
    for k, v in d["parameters"].items():
        print(f"  {k} = {v:.4g} ± {d['uncertainty'][k] or float('nan'):.2g} (start {d['start'][k]:.4g})")
    print(f"  report: {d['report']}")
    print(json.dumps({"seconds": round(seconds, 1), "cost_before": d["cost_before"],
                      "cost_after": d["cost_after"], "met_before": d["met_before"],
                      "met_after": d["met_after"], "targets": len(d["targets"]),
                      "converged": d["converged"], "point_solves": d["point_solves"],
                      "workers": args.workers, "parameters": d["parameters"]}))
    if status:
        sys.exit(status)


if __name__ == "__main__":
    main()
