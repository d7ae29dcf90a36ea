"""Exception tree of the numerical core.

Every error the solver raises derives from :class:`BearingError`::

    BearingError
    ├── InputError(BearingError, ValueError)    bad argument: names the parameter, value, valid range
    └── ConvergenceError(BearingError, RuntimeError)   a solve stopped short; carries what it reached
        ├── ReynoldsConvergenceError   the film (complementarity) solve
        └── EquilibriumConvergenceError   the load balance on the journal position

The product package ``wlbfmu`` re-exports this tree from :mod:`wlbfmu.errors` and adds its own
branches below :class:`BearingError`.

Every error pickles (:meth:`BearingError.__reduce__`): raised in a worker process of a
``concurrent.futures`` executor, it reaches the caller as itself, with its attributes, rather
than as a ``BrokenProcessPool``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class BearingError(Exception):
    """Base of every error raised by ``solver`` and ``wlbfmu``."""

    def __reduce__(self) -> tuple[Any, ...]:
        # The default rebuilds an exception as ``type(self)(*self.args)``, but ``args`` holds the
        # formatted message, not the constructor's arguments (InputError takes name, value,
        # expected): unpickling would fail. Rebuild without calling __init__ instead, restoring
        # the message and every attribute, so each subclass pickles without a reduce of its own.
        return (_rebuild, (type(self), self.args, self.__dict__.copy()))


def _rebuild(cls: type[BearingError], args: tuple[Any, ...], state: dict[str, Any]) -> BearingError:
    """Unpickle a :class:`BearingError`: the message ``args`` and the attributes ``state``."""
    err = cls.__new__(cls, *args)
    err.args = args
    err.__dict__.update(state)
    return err


class InputError(BearingError, ValueError):
    """An argument is outside its valid range.

    Parameters
    ----------
    name : str
        Dotted name of the offending parameter (e.g. ``"geometry.clearance"``).
    value : object
        The value received.
    expected : str
        What would have been valid (e.g. ``"> 0 m"``).
    """

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"{name} = {value!r} is invalid: expected {expected}")


class ConvergenceError(BearingError, RuntimeError):
    """A solve did not converge.

    Parameters
    ----------
    message : str
        What failed.
    iterations : int
        Iterations performed.
    residual : float
        Relative residual reached.
    reached : object, optional
        The last iterate (a result object flagged ``success=False``), for inspection.
    """

    def __init__(
        self, message: str, iterations: int, residual: float, reached: Any = None
    ) -> None:
        self.iterations = iterations
        self.residual = residual
        self.reached = reached
        super().__init__(f"{message} (iterations={iterations}, residual={residual:.3e})")


class ReynoldsConvergenceError(ConvergenceError):
    """The mixed-lubrication film solve (complementarity Newton) did not converge."""


class EquilibriumConvergenceError(ConvergenceError):
    """The journal position balancing the load was not found."""


def check_finite(name: str, value: float, lo: float = -math.inf, hi: float = math.inf,
                 *, lo_open: bool = False, unit: str = "") -> float:
    """Return ``float(value)`` or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        Parameter name for the message.
    value : float
        Value to check.
    lo, hi : float
        Inclusive bounds (``lo`` exclusive when ``lo_open``).
    unit : str
        Unit shown in the message.
    """
    # float(True) is 1.0: a Boolean passed for a number (a load of True solved W = 1 N) is refused,
    # NumPy's too (np.True_: its type is named "bool" under NumPy 2, "bool_" before)
    if isinstance(value, bool | np.bool_):
        raise InputError(name, value, f"a number in {_range(lo, hi, lo_open, unit)}, not a Boolean")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(name, value, f"a number in {_range(lo, hi, lo_open, unit)}") from None
    bad = (not math.isfinite(x)) or x > hi or (x <= lo if lo_open else x < lo)
    if bad:
        raise InputError(name, value, f"a finite number in {_range(lo, hi, lo_open, unit)}")
    return x


def _range(lo: float, hi: float, lo_open: bool, unit: str) -> str:
    left = "(" if lo_open else "["
    u = f" {unit}" if unit else ""
    return f"{left}{lo:g}, {hi:g}]{u}"


def check_type(name: str, value: object, kind: type | tuple[type, ...], what: str) -> None:
    """Raise :class:`InputError` naming ``name`` unless ``value`` is a ``kind`` (``what`` says
    which, for the message): a wrong object failed deep inside with an AttributeError."""
    if not isinstance(value, kind):
        raise InputError(name, type(value).__name__, what)
