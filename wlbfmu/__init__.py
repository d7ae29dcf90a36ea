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

from .config import config_keys, config_to_dict, load_config, presets
from .errors import (
    BearingError,
    ConfigError,
    ConvergenceError,
    EquilibriumConvergenceError,
    InputError,
    ReynoldsConvergenceError,
)
from .point import operating_point, point_to_dict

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
