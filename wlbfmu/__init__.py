"""wlbfmu: tribo-dynamic model of a water-lubricated stern-tube bearing.

The product layer over the numerical core ``solver``: configuration (presets, TOML files,
``KEY=VALUE`` overrides), the operating-point API and the ``wlbfmu`` command line.

The split: ``solver`` is SI numerics only (no files, FMI, CAN or command line); ``wlbfmu``
owns everything that meets a person or another program: user units, files and plots, the FMU,
the CAN bridge, the CLI. Imports go one way: ``wlbfmu.cli`` → ``wlbfmu`` → ``solver``.

=====================  ======================================================================
module                 owns
=====================  ======================================================================
``config``             presets, TOML files, ``KEY=VALUE`` overrides, the key list with units
``errors``             the one exception tree (the core's errors and the product's)
``point``              one operating point in user units: ``operating_point``, its dict
``response``           the time response of one point (Fig. 8)
``axes``               swept axes: a key and its values, as a person types them
``maps``               stability maps: define, solve, write, plot
``speed_sweep``        speed sweeps (Fig. 16)
``executors``          where sweeps, maps and calibrations run (process pool, Dask)
``sweep``              the public entry point gathering the four above
``calibrate``          fitting configuration keys to observed targets
``calibrate_targets``  the targets file and the residual of one target
``calibrate_report``   ``calibrated.toml``, ``report.md`` and the plot of a calibration
``demo``               the main job end to end (``wlbfmu demo``)
``fmu``                the FMU: variable table, operating table, NumPy run time, builder, runner
``canbridge``          CAN logs and live buses through the FMU: decode, map, replay, publish
``cli``                the command line, one module per subcommand
=====================  ======================================================================

Examples
--------
>>> import wlbfmu
>>> bearing = wlbfmu.load_config("rig", overrides=["grid.n_theta=80"])
>>> result = wlbfmu.operating_point(5120.0, 100.0, bearing)  # doctest: +SKIP
>>> wlbfmu.point_to_dict(result)["eccentricity"]  # doctest: +SKIP
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from solver import lazy_exports

# Names load on first use (PEP 562), so the command line starts without the numerical core.
_LAZY = {
    **dict.fromkeys(("config_keys", "config_to_dict", "load_config", "presets"), "config"),
    **dict.fromkeys(("BearingError", "ConfigError", "ConvergenceError", "EquilibriumConvergenceError",
                     "InputError", "ReynoldsConvergenceError"), "errors"),
    **dict.fromkeys(("operating_point", "point_to_dict"), "point"),
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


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
