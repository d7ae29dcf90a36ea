"""wlbfmu: tribo-dynamic model of a water-lubricated stern-tube bearing.

The product layer over the numerical core ``solver``: configuration (presets, TOML files,
``KEY=VALUE`` overrides), the operating-point API and the ``wlbfmu`` command line.

Examples
--------
>>> import wlbfmu
>>> bearing = wlbfmu.load_config("rig", overrides=["grid.n_theta=80"])
>>> result = wlbfmu.operating_point(5120.0, 100.0, bearing)  # doctest: +SKIP
>>> wlbfmu.point_to_dict(result)["eccentricity"]  # doctest: +SKIP
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

# Names load on first use (PEP 562), so the command line starts without the numerical core.
_LAZY = {
    **dict.fromkeys(("config_keys", "config_to_dict", "load_config", "presets"), "config"),
    **dict.fromkeys(("BearingError", "ConfigError", "ConvergenceError", "EquilibriumConvergenceError",
                     "InputError", "ReynoldsConvergenceError"), "errors"),
    **dict.fromkeys(("operating_point", "point_to_dict"), "point"),
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'wlbfmu' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


try:
    __version__ = version("wlbfmu")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = [
    "BearingError",
    "ConfigError",
    "ConvergenceError",
    "EquilibriumConvergenceError",
    "InputError",
    "ReynoldsConvergenceError",
    "__version__",
    "config_keys",
    "config_to_dict",
    "load_config",
    "operating_point",
    "point_to_dict",
    "presets",
]
