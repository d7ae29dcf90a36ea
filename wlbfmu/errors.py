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
    └── TableError(RuntimeError)      an operating table (FMU build) has nodes that did not
                                      converge, or a file is not a readable table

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
    "ConfigError",
    "ConvergenceError",
    "EquilibriumConvergenceError",
    "InputError",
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
