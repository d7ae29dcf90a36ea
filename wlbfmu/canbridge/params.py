"""FMU parameters for a replay or monitor run, typed and checked before any work (pure, no I/O).

The parameters and their valid ranges are the FMU's own declaration,
:data:`wlbfmu.fmu.interface.VARIABLES` (the model description's ``min``/``max`` come from it). A
value outside its range used to pass start-up, and then the FMU refused every step: the run
ended with nothing watched instead of an input error naming the value.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any

from ..errors import InputError
from ..fmu.interface import VARIABLES, Variable

__all__ = ["BOOLEAN_TEXT", "parse_params"]

#: How a Boolean parameter may be written (lower case).
BOOLEAN_TEXT = {"true": True, "false": False, "1": True, "0": False, "yes": True, "no": False,
                "on": True, "off": False}
_PARAMETERS = {v.name: v for v in VARIABLES if v.causality == "parameter"}


def parse_params(params: Mapping[str, Any] | None) -> dict[str, Any]:
    """Each declared parameter's value as its FMU type, inside its declared range.

    Parameters
    ----------
    params : mapping, optional
        ``{name: value}``; a value is text (``"0.298"``, ``"true"``, from ``--param``) or a
        number (or bool) already.

    Returns
    -------
    dict
        The same names: Real parameters as float, Integer as int, Boolean as bool. A name the
        declaration lacks is passed on unchanged: the FMU itself then says it has no such
        parameter and lists the ones it has.

    Raises
    ------
    InputError
        ``name`` ``params.NAME``: a value that is not a number of the parameter's type, or is
        outside its declared range (the message says which range).
    """
    out: dict[str, Any] = {}
    for name, value in (params or {}).items():
        var = _PARAMETERS.get(name)
        out[name] = value if var is None else _parse(var, value)
    return out


def _parse(var: Variable, value: Any) -> Any:
    if var.type == "Boolean":
        return _boolean(var, value)
    if var.type == "Integer":
        return _integer(var, value)
    return _real(var, value)


def _fail(var: Variable, value: Any, expected: str) -> InputError:
    return InputError(f"params.{var.name}", value, expected)


def _range(var: Variable, kind: str) -> str:
    unit = f" {var.unit}" if var.unit else ""
    if var.low is None or var.high is None:
        return kind
    if var.type == "Integer":
        return f"{kind} in [{int(var.low)}, {int(var.high)}]{unit}"
    return f"{kind} in [{var.low:g}, {var.high:g}]{unit}"


def _inside(var: Variable, v: float) -> bool:
    return (var.low is None or v >= var.low) and (var.high is None or v <= var.high)


def _real(var: Variable, value: Any) -> float:
    expected = _range(var, "a finite number")
    if isinstance(value, str):
        try:
            v = float(value.strip())
        except ValueError:
            raise _fail(var, value, expected) from None
    elif isinstance(value, numbers.Real) and not isinstance(value, bool):
        v = float(value)
    else:  # a bool is no number of a Real parameter (True would pass as 1.0)
        raise _fail(var, value, expected)
    if not (math.isfinite(v) and _inside(var, v)):
        raise _fail(var, value, expected)
    return v


def _integer(var: Variable, value: Any) -> int:
    expected = _range(var, "an integer")
    if isinstance(value, str):
        try:
            v = int(value.strip())
        except ValueError:  # "1.5", "abc", "": an Integer parameter takes whole numbers only
            raise _fail(var, value, expected) from None
    elif isinstance(value, numbers.Real) and not isinstance(value, bool) and float(value).is_integer():
        v = int(value)  # an int, or a float of a whole number (7.0 from a script)
    else:
        raise _fail(var, value, expected)
    # checked here, not by the FMU: an FMI Integer is 32 bits, and a larger value wraps silently
    if not _inside(var, v):
        raise _fail(var, value, expected)
    return v


def _boolean(var: Variable, value: Any) -> bool:
    import numpy as np

    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in BOOLEAN_TEXT:
        return BOOLEAN_TEXT[value.strip().lower()]
    if isinstance(value, numbers.Integral) and int(value) in (0, 1):
        return bool(value)
    # a typo ("ture") used to read as False: the excitation was silently off
    raise _fail(var, value, "true or false (also 1/0, yes/no, on/off)")
