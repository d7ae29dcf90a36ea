"""Options and helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from solver.params import Bearing


def config_options() -> argparse.ArgumentParser:
    """Parent parser with ``--preset``, ``--config`` and ``--set``."""
    parent = argparse.ArgumentParser(add_help=False)
    group = parent.add_argument_group("bearing configuration")
    group.add_argument("--preset", metavar="NAME",
                       help="base preset: table1 (default, the paper's Table 1) or rig (Table 4)")
    group.add_argument("--config", metavar="FILE.toml",
                       help="TOML file with sections such as [geometry]; may set preset = \"rig\"")
    group.add_argument("--set", metavar="KEY=VALUE", dest="overrides", action="append", default=[],
                       help="override one key, e.g. --set geometry.clearance=1.2e-4 "
                            "(repeatable; `wlbfmu config` lists the keys)")
    return parent


def bearing_from(args: argparse.Namespace) -> Bearing:
    """The bearing selected by ``--preset``, ``--config`` and ``--set``."""
    from wlbfmu.config import load_config

    return load_config(args.preset, args.config, args.overrides)


def print_json(obj: Any) -> None:
    """Print one JSON object (strict JSON: no NaN)."""
    print(json.dumps(obj, indent=2, allow_nan=False))


def fmt(x: float | None, spec: str = ".4g") -> str:
    """Format a number for people (``n/a`` for a missing or non-finite value)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return format(x, spec)


def progress_bar(label: str):
    """A ``callback(done, total)`` drawing a bar on stderr when it is a terminal (else silent)."""
    import sys
    import time

    start = time.perf_counter()
    tty = sys.stderr.isatty()

    def update(done: int, total: int) -> None:
        if not tty:
            return
        width = 30
        filled = int(width * done / max(total, 1))
        elapsed = time.perf_counter() - start
        sys.stderr.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}  "
                         f"{elapsed:.0f} s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return update


def executor_options() -> argparse.ArgumentParser:
    """Parent parser with ``--workers`` and ``--scheduler``."""
    parent = argparse.ArgumentParser(add_help=False)
    group = parent.add_argument_group("parallel execution")
    group.add_argument("--workers", type=int, default=1, metavar="N",
                       help="local worker processes (default 1: run in this process)")
    group.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="run on a Dask distributed cluster (needs: pip install 'wlbfmu[dask]')")
    return parent


def as_options(exc: BaseException, flags: dict[str, str], phrases: dict[str, str] | None = None
               ) -> BaseException:
    """The same error in the words of the command line.

    Library errors name their parameters (an :class:`~wlbfmu.errors.InputError` ``name``, and
    phrases of its ``expected`` text); the command line names the options that set them.

    Parameters
    ----------
    exc : Exception
        Any error; only an ``InputError`` (exactly) whose ``name`` is in ``flags`` is translated.
    flags : dict
        Library parameter name -> the option (``{"free": "--free"}``).
    phrases : dict, optional
        Phrases of ``expected`` to replace (``{"overrides: ": "--set "}``).
    """
    from wlbfmu.errors import InputError

    flag = flags.get(getattr(exc, "name", None))
    if type(exc) is not InputError or flag is None:
        return exc
    expected = exc.expected
    for library, option in (phrases or {}).items():
        expected = expected.replace(library, option)
    return InputError(flag, exc.value, expected)


def output_folder(path: str | Path) -> Path:
    """Create ``--out`` (and parents), or say why it cannot be written: an input error.

    Called before the work, so that a folder that cannot be written costs no solve (a table's
    build took minutes before it reached the folder).
    """
    import os

    from wlbfmu.errors import InputError

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError("--out", str(path), "a folder (a file of that name exists)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        why = exc.strerror or exc
        raise InputError("--out", str(path), f"a folder that can be created ({why})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError("--out", str(path), "a folder this user can write to")
    return out


def progress_ticker(label: str):
    """A ``callback(frames, log_time)`` for work of unknown length (a log being read): a status
    line on stderr when it is a terminal, at most every 0.2 s; silent otherwise."""
    import sys
    import time

    tty = sys.stderr.isatty()
    last = [0.0]

    def update(frames: int, t: float) -> None:
        now = time.perf_counter()
        if not tty or now - last[0] < 0.2:
            return
        last[0] = now
        sys.stderr.write(f"\r{label}: {frames} frames, log time {t:.1f} s")
        sys.stderr.flush()

    return update
