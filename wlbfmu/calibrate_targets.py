"""Calibration targets and free keys: parsing, validation and the residual of one target.

A targets file (TOML) holds ``[[target]]`` tables, each one observation of the bearing at one
operating point::

    [[target]]
    load = 2500            # W [N]
    speed = 400            # n [r/min]
    mu = 0.3               # optional μ_c [-] (default friction.mu); only lambda_max and stable use it
    set = { "geometry.clearance" = 0.05e-3 }   # optional configuration overrides for this target
    quantity = "k_c"       # a number of `wlbfmu point --json`, "k[0][1]", "b[0][0]", or "stable"
    value = 4.81e8         # SI as in `point --json`; for "stable": true or false
    tolerance = 0.2        # relative (stable: the growth rate [1/s] that counts as one tolerance)
    source = "Table 3"     # free text, kept in the report

Optional top-level keys: ``set`` (overrides applied to every target, before the target's own,
e.g. a coarser grid), ``free`` (``{KEY = [LO, HI]}``: the free keys used when the command line
names none).

Residuals (dimensionless, one tolerance = 1):

* a value target: ``ln(model / value) / ln(1 + tolerance)``; met when ``|r| <= 1``;
* a ``stable`` target: a hinge on λ_max on the wrong side of zero, grown like a log:
  ``asinh(x / tolerance) / asinh(1)`` with ``x = max(0, λ_max)`` when stability is expected and
  ``max(0, −λ_max)`` when instability is (``tolerance`` a growth rate [1/s]: x = tolerance
  scores 1, x = 100 tolerances about 6); met when the sign of λ_max agrees (λ_max = 0 counts as
  stable, as in ``point``). The square, the cost, has a continuous derivative. Not scaled by
  the least-stable mode's frequency: that mode switches between a vibrating pair and a real
  root as parameters change, and its frequency jumps with it, which made the residual jump
  (1 to 100 between neighbouring configurations); λ_max itself is continuous;
* a target whose point did not converge, or whose model value is not positive: a finite
  :data:`FAILED_RESIDUAL`, flagged, never a crash.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from solver.errors import check_finite

from .config import config_to_dict, key_unit, load_config
from .errors import ConfigError, InputError

__all__ = [
    "FAILED_RESIDUAL", "QUANTITIES", "FreeKey", "Target", "TargetFile",
    "model_value", "parse_free", "read_targets", "residual",
]

#: Residual of a target that cannot be evaluated (point not converged, model value ≤ 0 for a
#: log residual): ten tolerances, large against a met target (|r| ≤ 1) yet finite, so that the
#: optimiser's cost stays defined and other targets still steer it.
FAILED_RESIDUAL = 10.0
#: Default tolerance of a value target [-]: the 20 % goal for the Table 3 coefficients.
DEFAULT_TOLERANCE = 0.2
#: Default tolerance of a stable target [1/s]: a growth (or decay) rate of 10 1/s on the wrong
#: side, an amplitude changing by e in 0.1 s, costs one tolerance. The Table 3 bush mode decays
#: at 72 1/s: a stable verdict where instability is observed costs asinh(7.2)/asinh(1) = 3.1.
DEFAULT_STABLE_TOLERANCE = 10.0

#: Scalar numbers of `wlbfmu point --json` that are observations of the bearing (run metadata
#: such as iterations or seconds are not).
SCALARS = ("eccentricity", "attitude_deg", "h_min", "contact_load", "contact_fraction",
           "max_contact_pressure", "max_film_pressure", "k_c", "viscous_friction", "lambda_max",
           "frequency_hz")
#: Quantities that depend on μ_c (the eigen-analysis).
MU_QUANTITIES = frozenset({"lambda_max", "frequency_hz", "stable"})
_INDEXED = re.compile(r"^(k|b)\[([01])\]\[([01])\]$|^film_force\[([01])\]$")
QUANTITIES = (*SCALARS, "k[i][j]", "b[i][j]", "film_force[i]", "stable")
_FIELDS = frozenset({"load", "speed", "mu", "set", "quantity", "value", "tolerance", "source", "note"})
_TOP = frozenset({"target", "set", "free"})


@dataclass(frozen=True)
class Target:
    """One observation.

    Attributes
    ----------
    index : int
        Position in the file (0-based), used in messages and the report.
    load : float
        W [N].
    speed : float
        n [r/min].
    mu : float or None
        μ_c [-] (None: the configuration's friction.mu).
    overrides : tuple of (str, object)
        Configuration overrides of this target (file-wide ``set`` first).
    quantity : str
    value : float or bool
        SI; a bool for ``stable``.
    tolerance : float
    source, note : str
    """

    index: int
    load: float
    speed: float
    mu: float | None
    overrides: tuple[tuple[str, Any], ...]
    quantity: str
    value: float | bool
    tolerance: float
    source: str = ""
    note: str = ""

    @property
    def is_stable(self) -> bool:
        return self.quantity == "stable"

    @property
    def label(self) -> str:
        """Short human label: ``quantity @ W N, n r/min[, μ_c][, overrides]``."""
        parts = [f"{self.load:g} N", f"{self.speed:g} r/min"]
        if self.mu is not None:
            parts.append(f"μ_c {self.mu:g}")
        own = [f"{k}={v:g}" if isinstance(v, float | int) else f"{k}={v}" for k, v in self.overrides
               if not k.startswith("grid.")]
        return f"{self.quantity} @ {', '.join(parts + own)}"


@dataclass(frozen=True)
class FreeKey:
    """A configuration key the fit may change.

    Attributes
    ----------
    key : str
        Canonical dotted key (as `wlbfmu config`).
    lo, hi : float
        Bounds in the key's unit (±inf: unbounded).
    log : bool
        Fitted as ln(value) (positive keys with a positive lower bound or none).
    """

    key: str
    lo: float
    hi: float
    log: bool


@dataclass(frozen=True)
class TargetFile:
    """A parsed targets file."""

    path: str
    targets: tuple[Target, ...]
    free: tuple[tuple[str, float, float], ...]
    """The file's ``free`` table: (key, lo, hi)."""


def _err(where: str, field: str, value: Any, expected: str) -> InputError:
    return InputError(f"{where}: {field}", value, expected)


def _number(where: str, field: str, value: Any, lo: float = -math.inf, hi: float = math.inf,
            lo_open: bool = False, unit: str = "") -> float:
    rng = f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _err(where, field, value, rng)
    if value < lo or value > hi or (lo_open and value == lo):
        raise _err(where, field, value, rng)
    return float(value)


def _quantity(where: str, text: Any) -> str:
    if not isinstance(text, str) or not (text in SCALARS or text == "stable" or _INDEXED.match(text)):
        raise _err(where, "quantity", text, "a number of `wlbfmu point --json`: " + ", ".join(QUANTITIES)
                   + " (i, j = 0 for ξ, 1 for κ)")
    return text


def _overrides(where: str, table: Any) -> tuple[tuple[str, Any], ...]:
    if not isinstance(table, Mapping):
        raise _err(where, "set", table, 'a table of configuration keys, e.g. { "geometry.clearance" = 5e-5 }')
    for key in table:
        try:
            key_unit(key)
        except ConfigError as exc:
            raise _err(where, "set", key, f"a configuration key ({exc})") from None
    return tuple(table.items())


def _target(i: int, raw: Any, common: tuple[tuple[str, Any], ...]) -> Target:
    where = f"target[{i}]"
    if not isinstance(raw, Mapping):
        raise _err(where, "table", raw, "a [[target]] table")
    unknown = sorted(set(raw) - _FIELDS)
    if unknown:
        raise _err(where, "field", unknown[0], "one of " + ", ".join(sorted(_FIELDS)))
    for field in ("load", "speed", "quantity", "value"):
        if field not in raw:
            raise _err(where, field, None, f"a {field} (every target needs load, speed, quantity, value)")
    from solver.constants import FRICTION_RANGE, LOAD_RANGE_N, SPEED_RANGE_RPM

    load = _number(where, "load", raw["load"], *LOAD_RANGE_N, lo_open=True, unit="N")
    speed = _number(where, "speed", raw["speed"], *SPEED_RANGE_RPM, unit="r/min")
    mu = None if "mu" not in raw else _number(where, "mu", raw["mu"], *FRICTION_RANGE)
    quantity = _quantity(where, raw["quantity"])
    value = raw["value"]
    if quantity == "stable":
        if not isinstance(value, bool):
            raise _err(where, "value", value, "true or false for quantity = \"stable\"")
        tol = _number(where, "tolerance", raw.get("tolerance", DEFAULT_STABLE_TOLERANCE), 0.0, 1e4,
                      lo_open=True, unit="1/s")
    else:
        value = _number(where, "value", value, 0.0, math.inf, lo_open=True,
                        unit="(SI, > 0: the residual is a log ratio)")
        tol = _number(where, "tolerance", raw.get("tolerance", DEFAULT_TOLERANCE), 0.0, 100.0, lo_open=True)
    for text_field in ("source", "note"):
        if not isinstance(raw.get(text_field, ""), str):
            raise _err(where, text_field, raw[text_field], "a string")
    own = _overrides(where, raw.get("set", {}))
    return Target(i, load, speed, mu, common + own, quantity, value, tol,
                  raw.get("source", ""), raw.get("note", ""))


def read_targets(path: str | Path) -> TargetFile:
    """Read and check a targets file.

    Raises
    ------
    InputError
        Unreadable or malformed file, no targets, or a bad field; the message names the target
        index and field, the value and what is valid.
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise InputError("targets file", str(path), f"a readable TOML file ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError("targets file", str(path), f"valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:  # TOML is UTF-8; tomllib raises this one itself
        raise InputError("targets file", str(path), f"UTF-8 TOML text (byte {exc.start} is not)") from None
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise InputError(f"{path.name}: top-level key", unknown[0], "[[target]] tables, set or free")
    raw = data.get("target", [])
    if not isinstance(raw, list) or not raw:
        raise InputError(f"{path.name}: target", len(raw) if isinstance(raw, list) else raw,
                         "at least one [[target]] table")
    common = _overrides(f"{path.name}", data.get("set", {}))
    targets = tuple(_target(i, t, common) for i, t in enumerate(raw))
    free = []
    table = data.get("free", {})
    if not isinstance(table, Mapping):
        raise InputError(f"{path.name}: free", table, "a table KEY = [LO, HI]")
    for key, bounds in table.items():
        if not (isinstance(bounds, list) and len(bounds) == 2):
            raise InputError(f"{path.name}: free.{key}", bounds, "[LO, HI]")
        lo = _number(f"{path.name}", f"free.{key} LO", bounds[0])
        hi = _number(f"{path.name}", f"free.{key} HI", bounds[1])
        free.append((key, lo, hi))
    return TargetFile(str(path), targets, tuple(free))


def _bound(key: str, bound, default: float) -> float:
    """A bound of a ``(key, lo, hi)`` tuple as a float: None is none (``default``), ±inf stays.

    NumPy numbers are taken: written back as their repr (``np.float64(3e8)``) they were refused
    as outside the key's range.
    """
    if bound is None:
        return default
    if isinstance(bound, float | int) and not isinstance(bound, bool) and math.isinf(bound):
        return float(bound)
    return check_finite("free", bound, unit=f"(a bound of {key})")


def parse_free(items: Sequence[str] | Sequence[tuple[str, float, float]], preset: str | None = None,
               config: str | None = None, overrides: Sequence[str] = ()) -> tuple[FreeKey, ...]:
    """Free keys from ``KEY[=LO:HI]`` strings (or ``(key, lo, hi)`` tuples).

    A key is fitted in log space when its start value is positive and its lower bound (if any)
    too; otherwise linearly.

    Raises
    ------
    InputError
        Malformed text, unknown or non-numeric key, LO ≥ HI, a start value with no number
        (``auto``), a key named twice, no key at all. Its ``name`` is ``"free"`` (the command
        line says which option or file the keys came from).
    """
    start = config_to_dict(load_config(preset, config, overrides))
    out: list[FreeKey] = []
    for item in items:
        if isinstance(item, str):
            key, sep, rest = item.partition("=")
            key = key.strip()
            lo, hi = -math.inf, math.inf
            if sep:
                a, colon, b = rest.partition(":")
                try:
                    if not colon:
                        raise ValueError
                    lo, hi = float(a), float(b)
                except ValueError:
                    raise InputError("free", item, "KEY or KEY=LO:HI with numbers LO < HI") from None
        else:
            if not isinstance(item, Sequence) or len(item) != 3 or not isinstance(item[0], str):
                raise InputError("free", item, "KEY[=LO:HI] strings or (key, lo, hi) tuples")
            key = item[0]
            lo, hi = _bound(key, item[1], -math.inf), _bound(key, item[2], math.inf)
        try:
            key_unit(key)
        except ConfigError as exc:
            raise InputError("free", key, f"a configuration key ({exc})") from None
        canonical = next(k for k in start if k == key or (key == "friction.mu" and k == "dynamics.friction"))
        value = start[canonical]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError("free", key, "a numeric key (its value here is "
                             f"{value!r}; give it a number in overrides: {key}=VALUE)")
        if isinstance(value, int):
            # A least-squares fit moves keys continuously; an integer key (grooves.count) cannot
            # take its trial values, and every target then failed to build.
            raise InputError("free", key, "a real-valued key (this one takes whole numbers only)")
        if not (math.isfinite(lo) or lo == -math.inf) or not (math.isfinite(hi) or hi == math.inf) \
                or math.isnan(lo) or math.isnan(hi) or lo >= hi:
            raise InputError("free", f"{key}={lo:g}:{hi:g}", "bounds LO < HI")
        for bound in (lo, hi):
            # a bound outside the key's own range: the fit would evaluate configurations that
            # cannot be built, and score every target there as failed
            if math.isfinite(bound):
                try:
                    load_config(preset, config, [*overrides, f"{canonical}={bound!r}"])
                except InputError as exc:  # ConfigError, or the field's own range check
                    raise InputError("free", f"{key}={lo:g}:{hi:g}",
                                     f"bounds inside the key's range ({exc})") from None
        if any(f.key == canonical for f in out):
            raise InputError("free", key, "each key once")
        log = value > 0 and (lo > 0 or lo == -math.inf)
        out.append(FreeKey(canonical, lo, hi, log))
    if not out:
        raise InputError("free", "", "at least one free key KEY[=LO:HI] (or a free table in the "
                         "targets file)")
    return tuple(out)


def model_value(target: Target, values: Mapping[str, Any]) -> float | None:
    """The model's number for ``target`` from an evaluated point (``None`` if missing).

    ``values`` is :func:`wlbfmu.point.point_to_dict` output with ``lambda_max`` and
    ``frequency_hz`` replaced by ``{mu: value}`` mappings.
    """
    q = target.quantity
    m = _INDEXED.match(q)
    if m:
        if m.group(4) is not None:
            return values["film_force"][int(m.group(4))]
        return values[m.group(1)][int(m.group(2))][int(m.group(3))]
    if q in MU_QUANTITIES:
        key = "lambda_max" if q == "stable" else q
        return values[key].get(target.mu)
    return values.get(q)


def residual(target: Target, values: Mapping[str, Any] | None) -> tuple[float, bool, str]:
    """Residual, met flag and a note (empty, or why the target could not be evaluated).

    Parameters
    ----------
    target : Target
    values : mapping or None
        The evaluated point (see :func:`model_value`); ``None`` when it did not converge.
    """
    if values is None:
        return FAILED_RESIDUAL, False, "point did not converge"
    model = model_value(target, values)
    if model is None or not math.isfinite(model):
        return FAILED_RESIDUAL, False, "no finite model value"
    if target.is_stable:
        wrong = max(0.0, model if target.value else -model)
        stable = model <= 0.0
        return math.asinh(wrong / target.tolerance) / math.asinh(1.0), stable == target.value, ""
    if model <= 0.0:
        return FAILED_RESIDUAL, False, f"model value {model:.4g} ≤ 0 (no log ratio)"
    r = math.log(model / target.value) / math.log1p(target.tolerance)
    return r, abs(r) <= 1.0, ""
