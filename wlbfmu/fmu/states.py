"""What an FMU state of the bearing FMU holds, and why a given one is not one (NumPy-free).

Copied into every FMU as ``<module>_states`` (:data:`wlbfmu.fmu.builder.RUNTIME_MODULES`) and
used by the slave's ``_set_fmu_state`` and ``_fmu_state_from_bytes``. pythonfmu 0.7 turns a
Python exception in those calls into fmi2Fatal and frees the instance while the importer still
holds it (fmpy then crashes on the next call), so nothing here raises: :func:`state_problem`
says why a state is refused, and :func:`from_bytes` turns bytes that do not parse into a
placeholder that it refuses.
"""

from __future__ import annotations

import importlib
import json
import math

# The siblings are named like this module (``wlbfmu.fmu.interface`` here, ``<module>_interface``
# inside an FMU), so that FMUs of different names never share them.
_PREFIX = __name__.rpartition("states")[0]
iface = importlib.import_module(_PREFIX + "interface")

__all__ = ["MODES", "REFUSED", "from_bytes", "show", "state_problem"]

RPM = math.pi / 30.0
_NUMBER = (float, int)
#: Real inputs and parameters with their ranges (as the slave checks them before each step).
CHECKED = iface.checked()

#: Values of ``_mode`` (the FMI 2.0 co-simulation states the slave tracks).
MODES = ("instantiated", "initialization", "step", "terminated")
#: Key of the placeholder state :func:`from_bytes` returns for bytes that
#: do not parse (its value says why); the slave's ``_set_fmu_state`` refuses it.
REFUSED = "_refused"
_INT32 = (-(2**31), 2**31 - 1)
_ANY = (-math.inf, math.inf)
#: Ranges of the held operating point's arguments (W [N], ω [rad/s], m_j, m_b, k_s, delta, mu_c):
#: those of the variables they come from, since only checked values are ever held. Restoring a
#: held point outside them could fail in the eigen-analysis.
_RANGE = {name: (lo, hi) for name, lo, hi in CHECKED}
HELD_RANGES = tuple((_RANGE[name][0] * f, _RANGE[name][1] * f)
                    for name, f in (("W", 1.0), ("n", RPM), ("m_j", 1.0), ("m_b", 1.0), ("k_s", 1.0),
                                    ("delta", 1.0), ("mu_c", 1.0)))


def _finite(x) -> bool:
    """A finite real number (not a Boolean)."""
    if isinstance(x, bool) or not isinstance(x, _NUMBER):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:  # an int beyond the float range
        return False


def _integer(lo: int, hi: int):
    return lambda x: isinstance(x, int) and not isinstance(x, bool) and lo <= x <= hi


def _vector(ranges):
    return lambda x: isinstance(x, (list, tuple)) and len(x) == len(ranges) and all(
        _finite(v) and lo <= v <= hi for v, (lo, hi) in zip(x, ranges, strict=True))


def _is_bool(x) -> bool:
    return isinstance(x, bool)


def _real(x) -> bool:
    """A real number, finite or not (not a Boolean)."""
    return isinstance(x, _NUMBER) and not isinstance(x, bool)


def _value_check(v):
    """(test, what is expected) of variable ``v``'s value in an FMU state.

    A Real output must be finite (it is returned under fmi2OK). A Real input or parameter holds
    what the importer set, NaN included: the next step refuses it, as it would have before the
    state was saved. Requiring it finite refused the FMU's own states saved with such a value.
    """
    if v.type == "Real":
        if v.causality in ("input", "parameter"):
            return _real, "a number"
        return _finite, "a finite number"
    if v.type == "Integer":  # getInteger hands it to C as a 32-bit int
        lo, hi = (int(v.low), int(v.high)) if v.low is not None else _INT32
        return _integer(lo, hi), f"an integer in [{lo}, {hi}]"
    return _is_bool, "true or false"


#: {key: (test, what is expected)} of an FMU state: the variables, then the slave's own entries.
STATE_KEYS = {v.name: _value_check(v) for v in iface.VARIABLES} | {
    "_warned_range": (_is_bool, "true or false"),
    "_warned_saturation": (_is_bool, "true or false"),
    "_mode": (lambda x: x in MODES, "one of " + ", ".join(MODES)),
    "_time": (lambda x: x is None or _finite(x), "null or a finite time [s]"),
}
#: The entries of an instance with an operating table: the state vector and the held point.
RUNTIME_KEYS = {
    "_z": (_vector((_ANY,) * 6), "a list of 6 finite numbers"),
    "_held": (lambda x: x is None or _vector(HELD_RANGES)(x),
              "null or a list of 7 finite numbers (W, omega, m_j, m_b, k_s, delta, mu_c) in the ranges "
              "of those variables"),
}


def _cut(text: str, limit: int = 60) -> str:
    """``text`` cut at ``limit`` characters (for a log line)."""
    return text if len(text) <= limit else text[:limit] + "..."


def show(x) -> str:
    """``repr(x)``, cut for a log line."""
    return _cut(repr(x))


def _names(keys: list) -> str:
    """The first few of ``keys``, quoted (for a log line)."""
    more = f" and {len(keys) - 4} more" if len(keys) > 4 else ""
    return ", ".join(map(repr, keys[:4])) + more


def state_problem(state, with_runtime: bool = True) -> str:
    """Why ``state`` is not an FMU state of this FMU ("" when it is one).

    Parameters
    ----------
    state : object
        From ``_get_fmu_state``, or what ``_fmu_state_from_bytes`` made of serialized bytes.
    with_runtime : bool
        The instance has an operating table, so the state must hold ``_z`` and ``_held``.

    Returns
    -------
    str
        The first problem found, naming the key, what was expected and what came.
    """
    keys = STATE_KEYS | RUNTIME_KEYS if with_runtime else STATE_KEYS
    own = ", ".join(k for k in keys if k.startswith("_"))
    if not isinstance(state, dict):
        return f"expected a JSON object of the FMU's variables and {own}, got {show(state)}"
    if REFUSED in state:
        return str(state[REFUSED])
    missing = [k for k in keys if k not in state]
    if missing:
        return f"{_names(missing)} missing: expected every variable of the FMU and {own}"
    unknown = [k for k in state if k not in keys]
    if unknown:
        return f"unknown {_names(unknown)}: expected only the FMU's variables and {own}"
    for key, (test, expected) in keys.items():
        if not test(state[key]):
            return f"{key!r} = {show(state[key])}: expected {expected}"
    return ""


def from_bytes(data: bytes):
    """The FMU state in the bytes of fmi2DeSerializeFMUstate; never raises.

    Bytes that do not parse come back as a placeholder state, ``{REFUSED: why}``, which
    :func:`state_problem` reports (pythonfmu calls fmi2DeSerializeFMUstate on the class: there
    is no instance to log to yet).
    """
    try:
        return json.loads(data.decode("utf-8"))
    except Exception as exc:  # noqa: BLE001 - the FMI boundary: a raise here is fmi2Fatal
        why = f"{type(exc).__name__}: {_cut(str(exc), 100)}"
        return {REFUSED: f"the serialized state is not JSON text ({why}): expected the bytes of "
                         f"fmi2SerializeFMUstate of this FMU, got {show(data)}"}
