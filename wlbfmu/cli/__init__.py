"""The ``wlbfmu`` command line: ``demo``, ``point``, ``eig``, ``map``, ``sweep speed``, ``simulate``,
``calibrate``, ``build``, ``replay``, ``monitor``, ``config``.

Each subcommand is a module with ``add_parser(subparsers, parents)`` and ``run(args) -> int``;
heavy imports (the numerical core) happen inside ``run``. Exit status: 0 success, 2 usage or
input error (one ``wlbfmu: error: ...`` line on stderr), 3 a solve or run that failed, 4
(``replay``, ``monitor``) the run finished but part of the log was not watched. ``main``
catches the base of the exception tree (:class:`wlbfmu.errors.BearingError`), so no error of
the package ends in a traceback.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence

from wlbfmu import __version__

from . import _common
from . import build as build_cmd
from . import calibrate as calibrate_cmd
from . import config as config_cmd
from . import demo as demo_cmd
from . import eig as eig_cmd
from . import map as map_cmd
from . import monitor as monitor_cmd
from . import point as point_cmd
from . import replay as replay_cmd
from . import simulate as simulate_cmd
from . import sweep as sweep_cmd

__all__ = ["main"]

#: The thread counts of the BLAS builds NumPy and SciPy may load (OpenBLAS, MKL, OpenMP).
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")

#: Exit status for a usage or input error: a bad value, configuration or signal mapping, or an
#: optional package that is not installed.
EXIT_INPUT = 2
#: Exit status for a solve or a run that failed: no convergence, an operating table with failed
#: nodes, an FMU that could not be built or refused a step.
EXIT_CONVERGENCE = 3
#: Exit status after Ctrl-C (SIGINT): 128 + 2, as a shell reports a process it interrupted.
EXIT_INTERRUPTED = 130
#: Exit status after SIGTERM: 128 + 15.
EXIT_TERMINATED = 143


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wlbfmu`` with all subcommands."""
    parser = argparse.ArgumentParser(
        prog="wlbfmu",
        description="Tribo-dynamic model of a water-lubricated stern-tube bearing.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    parents = [_common.config_options()]
    for module in (demo_cmd, point_cmd, eig_cmd, map_cmd, sweep_cmd, calibrate_cmd, simulate_cmd, build_cmd,
                   replay_cmd, monitor_cmd, config_cmd):
        module.add_parser(sub, parents)
    return parser


def _fail(message: object, status: int) -> int:
    print(f"wlbfmu: error: {' '.join(str(message).split())}", file=sys.stderr)
    return status


def exit_status(exc: BaseException) -> int:
    """The exit status for an error of the :mod:`wlbfmu.errors` tree (2 input, 3 failed run).

    Parameters
    ----------
    exc : BearingError

    Returns
    -------
    int
        :data:`EXIT_INPUT` or :data:`EXIT_CONVERGENCE`.
    """
    from wlbfmu.errors import InputError, MappingError, MissingDependencyError

    if isinstance(exc, InputError | MappingError | MissingDependencyError):
        return EXIT_INPUT
    return EXIT_CONVERGENCE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 2 usage or input error, 3 a solve or run that failed.
    """
    # One BLAS thread per process unless the user set one (before NumPy loads, which the
    # subcommands import in ``run``): the solver is single-threaded by design, and with
    # --workers N each worker is a process whose multithreaded BLAS (the bonded-layer bush's
    # GMRES and FFT products) oversubscribes the cores. The default FMU table, 2 workers, took
    # 118.6 s with OpenBLAS's own thread count and 30.0 s with one.
    for var in BLAS_THREAD_VARS:
        os.environ.setdefault(var, "1")
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) and usage errors (2), already printed
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    from wlbfmu.errors import BearingError, Terminated

    # SIGTERM (kill, a scheduler's stop) as Ctrl-C: Python's default ended the process at once,
    # leaving the worker processes of --workers orphaned and no line saying why.
    previous = signal.getsignal(signal.SIGTERM) if _main_thread() else None
    if previous is not None:
        signal.signal(signal.SIGTERM, _terminated)
    try:
        return args.run(args)
    except Terminated:
        print("wlbfmu: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except BearingError as exc:
        return _fail(exc, exit_status(exc))
    except KeyboardInterrupt:
        # Ctrl-C: a line instead of a traceback, and the shell's status for SIGINT (128 + 2).
        # Files written before it stay; a run's summary is written only at its end.
        print("wlbfmu: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (e.g. `wlbfmu config | head`): stop quietly, and point stdout at
        # devnull so the interpreter's final flush does not raise again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:
        if exc.filename is None:
            raise
        # A file the run had to read or write (an --out folder that refuses the file although
        # it passed the up-front check: sysfs, a full disk, a read-only mount). Files written
        # before it stay.
        return _fail(f"cannot use {exc.filename}: {exc.strerror or exc}", EXIT_INPUT)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _terminated(signum, frame) -> None:
    from wlbfmu.errors import Terminated

    raise Terminated


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()
