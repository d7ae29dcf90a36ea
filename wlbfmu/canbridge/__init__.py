"""CAN bridge: replay logs or listen to a live bus, decode with a DBC, step the bearing FMU.

Pipeline: python-can source (``can.LogReader`` or ``can.Bus``) → :class:`FrameDecoder` (cantools,
a DBC and :class:`SignalMap` mappings; pure) → :class:`~wlbfmu.fmu.runner.FmuRunner` (fmpy
``FMU2Slave``) stepped at a fixed communication step on the log's time base, holding the latest
input values → results
(CSV, PNG, JSON summary) and, optionally, result frames published on a bus.

Errors live in :mod:`wlbfmu.errors` (``CanBridgeError``, ``MappingError``, ``FmuRunError``).
"""

from .decode import SKIP_REASONS, FrameDecoder
from .mapping import DEFAULT_MAPS, SignalMap, parse_map, resolve_maps

__all__ = ["DEFAULT_MAPS", "SKIP_REASONS", "FrameDecoder", "SignalMap", "parse_map", "resolve_maps"]
