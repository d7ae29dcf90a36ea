"""Exceptions raised by ``wlbfmu`` and by the numerical core it wraps: the one exception tree.

Every error derives from :class:`BearingError`, so ``except wlbfmu.BearingError`` catches them
all; the leaves subclass the matching built-in (``ValueError``, ``RuntimeError``, ``ImportError``)
too::

    BearingError                      base of everything raised by ``solver`` and ``wlbfmu``
    ├── InputError(ValueError)        a value is out of range; ``.name`` (dotted key such as
    │   │                             ``"geometry.clearance"``), ``.value``, ``.expected``
    │   └── ConfigError               the configuration itself is wrong: unknown key (with close
    │                                 matches), value of the wrong type, unknown preset,
    │                                 unreadable or malformed TOML file
    ├── MissingDependencyError(ImportError)   an optional package is not installed; ``.package``,
    │                                 ``.extra`` (``pip install 'wlbfmu[EXTRA]'`` installs it),
    │                                 ``.feature`` (what needed it)
    ├── ConvergenceError(RuntimeError)   a solve stopped short; ``.iterations``, ``.residual``,
    │   │                                ``.reached`` (the last iterate, ``success=False``)
    │   ├── ReynoldsConvergenceError     the mixed-lubrication film solve
    │   └── EquilibriumConvergenceError  the search for the journal position balancing the load
    ├── TableError(RuntimeError)      an operating table (FMU build) has nodes that did not
    │                                 converge, or a file is not a readable table
    ├── FmuBuildError(RuntimeError)   pythonfmu could not pack the FMU (its output in the message)
    └── CanBridgeError                the CAN bridge (wlbfmu.canbridge)
        ├── MappingError(ValueError)  a signal mapping is malformed, or names a message or signal
        │                             the DBC lacks, or a unit it cannot convert (raised before
        │                             any work)
        └── FmuRunError(RuntimeError) the FMU cannot be loaded, or refused a step

The numerical core's part of the tree (``BearingError``, ``InputError``, ``ConvergenceError`` and
its two leaves) is defined in :mod:`solver.errors`, which does not depend on ``wlbfmu``; this
module re-exports it, and is the one place that documents the whole tree.

Every error pickles (``__reduce__``), so one raised in a worker process reaches the caller as
itself.

The command line (``wlbfmu.cli.main``) catches :class:`BearingError` and maps it to its exit
status: 2 for an input error (:class:`InputError`, :class:`MappingError`,
:class:`MissingDependencyError`), 3 for a solve or a run that failed (everything else:
:class:`ConvergenceError`, :class:`TableError`, :class:`FmuBuildError`, :class:`FmuRunError`).
"""

from __future__ import annotations

from typing import Any

from solver.errors import (
    BearingError,
    ConvergenceError,
    EquilibriumConvergenceError,
    InputError,
    ReynoldsConvergenceError,
)

__all__ = [
    "BearingError",
    "CanBridgeError",
    "ConfigError",
    "ConvergenceError",
    "EquilibriumConvergenceError",
    "FmuBuildError",
    "FmuRunError",
    "InputError",
    "MappingError",
    "MissingDependencyError",
    "ReynoldsConvergenceError",
    "TableError",
    "Terminated",
]


class ConfigError(InputError):
    """The bearing configuration cannot be built as written.

    Parameters
    ----------
    message : str
        The complete, human-readable message.
    name : str, optional
        Dotted key (or file name, or preset name) concerned.
    value : object, optional
        The offending value.
    expected : str, optional
        What would have been valid.
    """

    def __init__(self, message: str, *, name: str = "", value: Any = None, expected: str = "") -> None:
        self.name = name
        self.value = value
        self.expected = expected
        Exception.__init__(self, message)


class MissingDependencyError(BearingError, ImportError):
    """An optional package that a feature needs is not installed.

    Parameters
    ----------
    package : str
        The import name of the missing package (e.g. ``"asammdf"``).
    extra : str
        The wlbfmu extra that installs it (e.g. ``"mf4"``: ``pip install 'wlbfmu[mf4]'``).
    feature : str, optional
        What needed it, for the message (e.g. ``"writing MF4 results"``).
    """

    def __init__(self, package: str, extra: str, feature: str = "") -> None:
        self.package = package
        self.extra = extra
        self.feature = feature
        what = f"{feature} needs {package}" if feature else f"{package} is not installed"
        super().__init__(f"{what}: pip install 'wlbfmu[{extra}]'", name=package)

    def __reduce__(self) -> tuple[Any, ...]:
        # ImportError keeps ``name`` outside __dict__: rebuild through the constructor instead.
        return (type(self), (self.package, self.extra, self.feature))


class TableError(BearingError, RuntimeError):
    """An operating table cannot be built (nodes did not converge) or read."""


class FmuBuildError(BearingError, RuntimeError):
    """pythonfmu could not build the FMU (its output is in the message)."""


class CanBridgeError(BearingError):
    """Base of the CAN bridge's errors."""


class MappingError(CanBridgeError, ValueError):
    """A signal mapping cannot be used (malformed, not in the DBC, unknown unit)."""


class FmuRunError(CanBridgeError, RuntimeError):
    """The FMU could not be loaded or stepped."""



class Terminated(BaseException):
    """SIGTERM, raised in the command line's main thread so that ``with`` blocks (the worker
    pool) clean up. Not a :class:`BearingError`: like ``KeyboardInterrupt``, it is a stop, not a
    fault."""
