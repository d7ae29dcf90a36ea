"""Bearing configuration: presets, TOML files and ``KEY=VALUE`` overrides.

A configuration is a :class:`solver.params.Bearing`. Its dotted keys mirror the dataclass
sections and fields (``geometry.radius``, ``grid.n_theta``, ...) and are generated from them, so
every field of the solver is settable. Values are SI, with two edge conversions for people:

* angles are given in degrees: ``grooves.width_deg``, ``grooves.offset_deg`` and
  ``grid.theta_start_deg`` stand for the radian fields ``width``, ``offset``, ``theta_start``;
* ``friction.mu`` is an alias of ``dynamics.friction``.

The configuration is built in this order, later sources winning:

1. a preset (``table1``, the default, is the paper's Table 1 = the ``Bearing()`` defaults;
   ``rig`` is Table 4), stored as TOML in ``wlbfmu/presets/``;
2. a TOML file whose tables are the sections; a top-level ``preset = "rig"`` picks the base;
3. overrides, ``{"geometry.clearance": 0.12e-3}`` or ``["geometry.clearance=0.12e-3"]``.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import json
import math
import numbers
import re
import tomllib
import types
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any, NamedTuple, get_type_hints

from solver.params import UNIT, Bearing

from .errors import ConfigError, InputError

__all__ = [
    "DEFAULT_PRESET", "ConfigKey", "config_keys", "config_to_dict", "key_unit", "load_config", "presets",
    "toml_value",
]

DEFAULT_PRESET = "table1"

#: (section, field) of the radian fields that the configuration takes in degrees.
_DEGREE_FIELDS = frozenset({("grooves", "width"), ("grooves", "offset"), ("grid", "theta_start")})
#: Alternative key -> canonical key.
_ALIASES = {"friction.mu": "dynamics.friction"}
#: Strings that mean ``None`` for an optional field (e.g. ``grooves.offset_deg=auto``).
_NONE_WORDS = frozenset({"none", "auto"})


class ConfigKey(NamedTuple):
    """One configuration key, as listed by :func:`config_keys`."""

    key: str
    """Dotted key, e.g. ``"geometry.radius"``."""
    type: str
    """``"float"``, ``"int"``, ``"str"`` or ``"float | None"``."""
    default: Any
    """Value in ``Bearing()`` (the ``table1`` preset), in the key's unit."""
    unit: str
    """Unit of the value (``"m"``, ``"deg"``, ``"-"`` dimensionless; empty for text and switches),
    from the field's metadata (:data:`solver.params.UNIT`)."""
    doc: str
    """Description from the solver's dataclass docstring (``[A]`` marks an assumption)."""


@dataclass(frozen=True)
class _Key:
    key: str
    section: str
    field: str
    base: type
    optional: bool
    degrees: bool
    unit: str
    doc: str

    @property
    def type_name(self) -> str:
        return self.base.__name__ + (" | None" if self.optional else "")


def _field_docs(cls: type) -> dict[str, str]:
    """Descriptions of the ``Parameters`` section of a numpydoc class docstring, by name."""
    docs: dict[str, list[str]] = {}
    current: list[str] = []
    in_params = False
    lines = inspect.cleandoc(cls.__doc__ or "").splitlines()
    for i, line in enumerate(lines):
        if not in_params:
            in_params = line == "Parameters" and i + 1 < len(lines) and lines[i + 1].startswith("---")
            continue
        if line.startswith("---") or not line.strip():
            continue
        if line.startswith(" "):
            current.append(line.strip())
            continue
        m = re.match(r"^([\w, ]+) : ", line)
        if m is None:
            break
        current = []
        for name in m.group(1).split(","):
            docs[name.strip()] = current
    return {name: " ".join(words).replace("**[A]**", "[A]") for name, words in docs.items()}


@cache
def _keys() -> dict[str, _Key]:
    """Every canonical key, in section and field order, generated from the dataclasses."""
    table: dict[str, _Key] = {}
    for section in dataclasses.fields(Bearing):
        cls = get_type_hints(Bearing)[section.name]
        hints = get_type_hints(cls)
        docs = _field_docs(cls)
        for f in dataclasses.fields(cls):
            hint = hints[f.name]
            optional = isinstance(hint, types.UnionType) and type(None) in hint.__args__
            base = next(a for a in hint.__args__ if a is not type(None)) if optional else hint
            degrees = (section.name, f.name) in _DEGREE_FIELDS
            doc, unit = docs.get(f.name, ""), f.metadata[UNIT]
            name = f"{section.name}.{f.name}"
            if degrees:
                name, unit, doc = name + "_deg", "deg", doc.replace("[rad]", "[deg]")
            aliases = [alias for alias, canonical in _ALIASES.items() if canonical == name]
            if aliases:
                doc = f"{doc} (alias: {', '.join(aliases)})".lstrip()
            table[name] = _Key(name, section.name, f.name, base, optional, degrees, unit, doc)
    return table


def key_unit(key: str) -> str:
    """The unit of a configuration key's values (``"-"`` when dimensionless or undocumented).

    Raises
    ------
    ConfigError
        Unknown key (with close matches).
    """
    return _lookup(key, None).unit or "-"


def config_keys() -> list[ConfigKey]:
    """List every configuration key with its type, default, unit and description.

    Returns
    -------
    list of ConfigKey
        In the order of the sections and fields of :class:`solver.params.Bearing`; aliases
        (``friction.mu``) are named in the ``doc`` of their canonical key.
    """
    defaults = config_to_dict(Bearing())
    return [ConfigKey(k.key, k.type_name, defaults[k.key], k.unit, k.doc) for k in _keys().values()]


def config_to_dict(bearing: Bearing) -> dict[str, Any]:
    """Flatten a bearing into ``{dotted key: value}`` (SI, angles in degrees).

    Parameters
    ----------
    bearing : Bearing
        The configuration.

    Returns
    -------
    dict
        Every key of :func:`config_keys`; feeding it back as ``overrides`` to
        :func:`load_config` rebuilds the bearing (to round-off in the degree conversions).
    """
    out: dict[str, Any] = {}
    for k in _keys().values():
        value = getattr(getattr(bearing, k.section), k.field)
        out[k.key] = math.degrees(value) if k.degrees and value is not None else value
    return out


def presets() -> list[str]:
    """Names of the stored presets (``wlbfmu/presets/*.toml``)."""
    folder = resources.files("wlbfmu") / "presets"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def load_config(
    preset: str | None = None,
    config: str | PathLike[str] | None = None,
    overrides: Mapping[str, Any] | Sequence[str] = (),
) -> Bearing:
    """Build a bearing from a preset, an optional TOML file and overrides.

    Parameters
    ----------
    preset : str, optional
        Base preset (see :func:`presets`). Default: the file's top-level ``preset`` key if it has
        one, else ``"table1"``.
    config : path, optional
        TOML file; its tables are the sections (``[geometry]`` ``radius = 0.04``).
    overrides : mapping or sequence of str
        ``{"geometry.clearance": 1.2e-4}`` or ``["geometry.clearance=1.2e-4"]``, applied last.
        String values are parsed to the key's type (``"1e-3"`` to float, ``"48"`` to int,
        ``"auto"`` to None for optional keys).

    Returns
    -------
    Bearing

    Raises
    ------
    ConfigError
        Unknown key (with close matches), value of the wrong type, unknown preset, conflicting
        presets, unreadable or malformed TOML.
    InputError
        A value out of its valid range (named by its dotted key, the range in the key's unit).
    """
    data = _read_toml(Path(config)) if config is not None else {}
    file_preset = data.pop("preset", None)
    if file_preset is not None and not isinstance(file_preset, str):
        raise ConfigError(f"{config}: preset = {file_preset!r} must be a string", name="preset",
                          value=file_preset, expected="a preset name")
    if preset and file_preset and preset != file_preset:
        raise ConfigError(f"preset {preset!r} conflicts with preset = {file_preset!r} in {config}",
                          name="preset", value=preset, expected=repr(file_preset))
    if preset is not None and not isinstance(preset, str):
        raise ConfigError(f"preset = {preset!r} must be a preset name (a string)", name="preset",
                          value=preset, expected="a preset name")
    name = preset or file_preset or DEFAULT_PRESET
    values = _preset_values(name)
    values.update(_parse(_flatten(data), source=str(config)))
    values.update(_parse(_override_items(overrides), source=None))
    return _build(values)


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise ConfigError(f"cannot read configuration file {str(path)!r}: {exc.strerror or exc}",
                          name=str(path)) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"invalid TOML in {str(path)!r}: {exc}", name=str(path)) from None
    except UnicodeDecodeError as exc:  # TOML is UTF-8; tomllib raises this one itself
        raise ConfigError(f"invalid TOML in {str(path)!r}: not UTF-8 text (byte {exc.start})",
                          name=str(path)) from None


def _preset_values(name: str) -> dict[str, Any]:
    names = presets()
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"unknown preset {name!r}{hint}; presets: {', '.join(names)}",
                          name="preset", value=name, expected=" or ".join(names))
    text = (resources.files("wlbfmu") / "presets" / f"{name}.toml").read_text(encoding="utf-8")
    return _parse(_flatten(tomllib.loads(text)), source=f"preset {name!r}")


def _flatten(table: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    for name, value in table.items():
        if isinstance(value, Mapping):
            yield from _flatten(value, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", value


def _override_items(overrides: Mapping[str, Any] | Sequence[str]) -> Iterator[tuple[str, Any]]:
    expected = "a mapping {KEY: VALUE} or KEY=VALUE strings"
    if isinstance(overrides, Mapping):
        for key, value in overrides.items():
            if not isinstance(key, str):
                raise ConfigError(f"override key {key!r} is not a string", name=str(key), value=key,
                                  expected=expected)
            yield key, value
        return
    if overrides is None or not isinstance(overrides, str | Sequence):
        raise ConfigError(f"overrides = {overrides!r}: expected {expected}", name="overrides",
                          value=overrides, expected=expected)
    for item in [overrides] if isinstance(overrides, str) else overrides:
        if not isinstance(item, str):  # ("grid.n_theta", 64) failed with an AttributeError
            raise ConfigError(f"override {item!r} is not a KEY=VALUE string", name="overrides",
                              value=item, expected=expected)
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"override {item!r} is not KEY=VALUE (e.g. geometry.clearance=1.2e-4)",
                              name=item, value=item, expected="KEY=VALUE")
        yield key.strip(), value.strip()


def _parse(items: Iterable[tuple[str, Any]], source: str | None) -> dict[str, Any]:
    """``{canonical key: value in the field's SI unit}`` from raw (key, value) pairs.

    In a file, a key given twice under two names (``friction.mu`` and ``dynamics.friction``)
    is an error: TOML itself refuses a repeated key, and the alias let the second win silently.
    On the command line the last ``--set`` of a key wins, as options do.
    """
    out: dict[str, Any] = {}
    named: dict[str, str] = {}
    for key, value in items:
        k = _lookup(key, source)
        if source is not None and k.key in named:
            raise ConfigError(f"{key!r} and {named[k.key]!r} set the same key {k.key!r}"
                              f"{_where(source)}: give it once", name=key, value=value,
                              expected="each key once")
        named[k.key] = key
        out[k.key] = _coerce(k, value, source)
    return out


def _where(source: str | None) -> str:
    return f" (in {source})" if source else ""


def _lookup(key: str, source: str | None) -> _Key:
    table = _keys()
    try:
        return table[_ALIASES.get(key, key)]
    except KeyError:
        close = _suggest(key, [*table, *_ALIASES])
        hint = (f"did you mean {' or '.join(map(repr, close))}?" if close
                else "`wlbfmu config` lists the keys")
        raise ConfigError(f"unknown configuration key {key!r}{_where(source)}; {hint}",
                          name=key, expected="a known key") from None


def _suggest(key: str, known: Sequence[str]) -> list[str]:
    """Up to three keys close to ``key``: the same field name in any section, then spelling."""
    tail = key.rpartition(".")[2]
    same_field = [k for k in known if k.rpartition(".")[2] in (tail, f"{tail}_deg")]
    scored = sorted(((difflib.SequenceMatcher(None, key, k).ratio(), k) for k in known), reverse=True)
    spelled = [k for r, k in scored[:3] if r >= max(0.6, scored[0][0] - 0.1)]
    return list(dict.fromkeys(same_field + spelled))[:3]


def _coerce(k: _Key, value: Any, source: str | None) -> Any:
    """Check (and for strings, parse) a value for key ``k``; degrees become radians."""
    if k.optional and (value is None or (isinstance(value, str) and value.strip().lower() in _NONE_WORDS)):
        return None
    if k.base is bool:
        text = value.strip().lower() if isinstance(value, str) else value
        if text in (True, "true", "yes", "on", "1"):
            return True
        if text in (False, "false", "no", "off", "0"):
            return False
        expected = "a boolean (true or false)"
        raise ConfigError(f"{k.key} = {value!r} is invalid{_where(source)}: expected {expected}",
                          name=k.key, value=value, expected=expected)
    kind = {int: numbers.Integral, float: numbers.Real, str: str}[k.base]
    try:
        if isinstance(value, str) and k.base is not str:
            value = k.base(value.strip())
        elif isinstance(value, bool) or not isinstance(value, kind):
            raise TypeError
    except (TypeError, ValueError):
        expected = {int: "an integer", float: "a number (e.g. 0.045 or 1e-3)", str: "a string"}[k.base]
        if k.optional:
            expected += " or 'auto'"
        raise ConfigError(f"{k.key} = {value!r} is invalid{_where(source)}: expected {expected}",
                          name=k.key, value=value, expected=expected) from None
    value = k.base(value)
    return math.radians(value) if k.degrees else value


def _build(values: Mapping[str, Any]) -> Bearing:
    changes: dict[str, dict[str, Any]] = {}
    for key, value in values.items():
        k = _keys()[key]
        changes.setdefault(k.section, {})[k.field] = value
    base = Bearing()
    sections = {}
    for section, fields in changes.items():
        try:
            sections[section] = dataclasses.replace(getattr(base, section), **fields)
        except InputError as exc:
            restated = _in_config_terms(exc)
            if restated is exc:
                raise
            raise restated from exc
    return base.with_(**sections)


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _in_config_terms(exc: InputError) -> InputError:
    """Restate a solver range error on a radian field in the degree key the user wrote."""
    section, _, field = exc.name.partition(".")
    if (section, field) not in _DEGREE_FIELDS:
        return exc
    # The value the user typed, back from radians: round-trip noise (30 → 29.999999999999996)
    # trimmed to 12 significant digits.
    value = float(f"{math.degrees(exc.value):.12g}") if isinstance(exc.value, numbers.Real) else exc.value
    expected = _NUMBER.sub(lambda m: f"{math.degrees(float(m.group())):.6g}", exc.expected)
    return InputError(f"{exc.name}_deg", value, re.sub(r"\brad\b", "deg", expected))


def toml_value(v: Any) -> str:
    """One configuration value as TOML, as `wlbfmu config` prints it and `--config` reads it back."""
    if v is None:
        return '"auto"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string
    if isinstance(v, float):
        if not math.isfinite(v):  # never a valid value: written as a string --config refuses
            return '"nan"'
        if v and not 1e-4 <= abs(v) < 1e6:  # 15 significant digits hide round-off like 14.999999999999998
            mantissa, exponent = f"{v:.14e}".split("e")
            return f"{mantissa.rstrip('0').rstrip('.')}e{exponent}"
        return repr(float(f"{v:.15g}"))
    return str(v)
