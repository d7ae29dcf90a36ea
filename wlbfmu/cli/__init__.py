"""The ``wlbfmu`` command line: ``demo``, ``point``, ``eig``, ``map``, ``sweep speed``, ``simulate``,
``build``, ``replay``, ``monitor``, ``config``.

Each subcommand is a module with ``add_parser(subparsers, parents)`` and ``run(args) -> int``;
heavy imports (the numerical core) happen inside ``run``. Exit status: 0 success, 2 usage or
input error (one ``wlbfmu: error: ...`` line on stderr), 3 a solve that did not converge.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from wlbfmu import __version__

from . import _common
from . import build as build_cmd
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

EXIT_INPUT = 2
EXIT_CONVERGENCE = 3


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wlbfmu`` with all subcommands."""
    parser = argparse.ArgumentParser(
        prog="wlbfmu",
        description="Tribo-dynamic model of a water-lubricated stern-tube bearing.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    parents = [_common.config_options()]
    for module in (demo_cmd, point_cmd, eig_cmd, map_cmd, sweep_cmd, simulate_cmd, build_cmd, replay_cmd,
                   monitor_cmd, config_cmd):
        module.add_parser(sub, parents)
    return parser


def _fail(message: object, status: int) -> int:
    print(f"wlbfmu: error: {' '.join(str(message).split())}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 2 usage or input error, 3 no convergence.
    """
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) and usage errors (2), already printed
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    from wlbfmu.errors import CanBridgeError, ConvergenceError, FmuRunError, InputError, TableError

    try:
        return args.run(args)
    except (InputError, CanBridgeError) as exc:
        if isinstance(exc, FmuRunError):
            return _fail(exc, EXIT_CONVERGENCE)
        return _fail(exc, EXIT_INPUT)
    except (ConvergenceError, TableError) as exc:
        return _fail(exc, EXIT_CONVERGENCE)
    except BrokenPipeError:
        # The reader went away (e.g. `wlbfmu config | head`): stop quietly, and point stdout at
        # devnull so the interpreter's final flush does not raise again.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
