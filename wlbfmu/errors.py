"""Exceptions raised by ``wlbfmu`` and by the numerical core it wraps.

Every error derives from :class:`BearingError`, so ``except wlbfmu.BearingError`` catches them
all; the leaves subclass the matching built-in (``ValueError``, ``RuntimeError``) too::

    BearingError                      base of everything raised by ``solver`` and ``wlbfmu``
    ├── InputError(ValueError)        a value is out of range; ``.name`` (dotted key such as
    │   │                             ``"geometry.clearance"``), ``.value``, ``.expected``
    │   └── ConfigError               the configuration itself is wrong: unknown key (with close
    │                                 matches), value of the wrong type, unknown preset,
    │                                 unreadable or malformed TOML file
    ├── ConvergenceError(RuntimeError)   a solve stopped short; ``.iterations``, ``.residual``,
    │   │                                ``.reached`` (the last iterate, ``success=False``)
    │   ├── ReynoldsConvergenceError     the mixed-lubrication film solve
    │   └── EquilibriumConvergenceError  the search for the journal position balancing the load
    ├── TableError(RuntimeError)      an operating table (FMU build) has nodes that did not
    │                                 converge, or a file is not a readable table
    └── CanBridgeError                the CAN bridge (wlbfmu.canbridge)
        ├── MappingError(ValueError)  a --map is malformed, or names a message or signal the DBC
        │                             lacks, or a unit it cannot convert (raised before any work)
        └── FmuRunError(RuntimeError) the FMU cannot be loaded, or refused a step

The command line maps :class:`InputError` (and so :class:`ConfigError`) to exit status 2 and
:class:`ConvergenceError` and :class:`TableError` to exit status 3.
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
    "FmuRunError",
    "InputError",
    "MappingError",
    "ReynoldsConvergenceError",
    "TableError",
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


class TableError(BearingError, RuntimeError):
    """An operating table cannot be built (nodes did not converge) or read."""


class CanBridgeError(BearingError):
    """Base of the CAN bridge's errors."""


class MappingError(CanBridgeError, ValueError):
    """A signal mapping cannot be used (malformed, not in the DBC, unknown unit)."""


class FmuRunError(CanBridgeError, RuntimeError):
    """The FMU could not be loaded or stepped."""
