"""Helpers shared by the tests (configurations and unit conversions)."""

from __future__ import annotations

import math

from solver import Bearing, Bush, Geometry, Grid, Grooves, Surface

# The paper's Table 3 operating point (MODEL.md §7).
TABLE3_LOAD = 2500.0  # N
TABLE3_RPM = 400.0  # r/min


def short_bearing(**grid) -> Bearing:
    """Smooth, rigid, ungrooved bearing with L/D = 1/8 (the Ocvirk limit of MODEL.md §12)."""
    return Bearing(
        geometry=Geometry(radius=45e-3, length=90e-3 / 8, clearance=0.1e-3),
        grooves=Grooves(count=0), surface=Surface(roughness=0.0), bush=Bush(deformation="rigid"),
        grid=Grid(**grid) if grid else Grid(),
    )


def omega(rpm: float) -> float:
    """r/min → rad/s."""
    return rpm * 2.0 * math.pi / 60.0
