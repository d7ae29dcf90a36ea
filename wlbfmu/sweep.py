"""Stability maps and speed sweeps: the public entry point, gathering four modules.

=========================  ===============================================================
module                     owns
=========================  ===============================================================
:mod:`wlbfmu.axes`         swept keys and values in user units; ``KEY:START:STOP:N`` parsing
:mod:`wlbfmu.maps`         :class:`MapSpec`, :func:`run_map`, its CSV and contour plots
:mod:`wlbfmu.speed_sweep`  speed sweeps with located crossings (Fig. 16): JSON, CSV, plot
:mod:`wlbfmu.executors`    the executor work runs on (local process pool or Dask scheduler)
=========================  ===============================================================

Import from here or from the module that owns a name; both stay.
"""

from __future__ import annotations

from .axes import Axis, parse_axis, parse_values
from .executors import executor
from .maps import MapSpec, StabilityMap, map_to_csv, plot_map, run_map
from .speed_sweep import plot_speed_sweep, speed_sweep, speed_sweep_to_csv, speed_sweep_to_dict

__all__ = [
    "Axis", "MapSpec", "StabilityMap", "executor", "map_to_csv", "parse_axis", "parse_values",
    "plot_map", "plot_speed_sweep", "run_map", "speed_sweep", "speed_sweep_to_csv", "speed_sweep_to_dict",
]
