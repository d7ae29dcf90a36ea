"""Limits, defaults and unit factors of the model: each number in one place.

The solver (SI) and wlbfmu (user units at its edges: r/min for speed) import them from here, so
that a load, speed or friction coefficient is refused by the same bound wherever it enters.
Ranges are ``(lo, hi)`` pairs for :func:`solver.errors.check_finite`, units in their names.

Plain numbers only: importing this module loads neither numpy nor the numerical core.
"""

from __future__ import annotations

import math

__all__ = [
    "DEFAULT_LOAD_N", "DEFAULT_SPEED_RPM", "FRICTION_RANGE", "GAP_FLOOR_BLEND", "LOAD_RANGE_N",
    "RAD_S_PER_RPM", "SPEED_CHECK_RPM", "SPEED_RANGE_RAD_S", "SPEED_RANGE_RPM", "UPWIND_BLEND",
]

#: Angular speed per shaft speed [rad/s per r/min]: ω [rad/s] = n [r/min] · 2π/60.
RAD_S_PER_RPM = math.pi / 30.0

#: External radial load W [N]: lower bound open (W > 0).
LOAD_RANGE_N = (0.0, 1e8)

#: Journal angular speed ω_j of an operating point [rad/s] (:class:`solver.params.OperatingPoint`).
SPEED_RANGE_RAD_S = (-1e5, 1e5)

#: Shaft speed n [r/min] where a person gives it (point, map, sweep, calibration targets): just
#: inside :data:`SPEED_RANGE_RAD_S` (1e5 rad/s = 954 930 r/min), so a speed that passes this
#: check passes the solver's too, and the message names r/min.
SPEED_RANGE_RPM = (-9.5e5, 9.5e5)

#: The r/min check of :meth:`solver.params.OperatingPoint.from_rpm` before it converts [r/min]:
#: wider than :data:`SPEED_RANGE_RPM`; the bound that holds is :data:`SPEED_RANGE_RAD_S`.
SPEED_CHECK_RPM = (-1e6, 1e6)

#: Boundary friction coefficient μ_c [-] (Eq. 31; it enters only K).
FRICTION_RANGE = (0.0, 2.0)

#: The default operating point: the paper's Table 3 check case (docs/model.md §7), load W [N]
#: and shaft speed n [r/min].
DEFAULT_LOAD_N = 2500.0
DEFAULT_SPEED_RPM = 400.0

#: Half-width of the gap floor's blend in the Poiseuille conductance, as a fraction of the floor
#: h_f [-]. The conductance holds the floor's value below h_f (1 − b) and follows the gap above
#: h_f (1 + b); a quadratic joins the two with a continuous slope (docs/model.md §4). With a
#: kink at h_f the film Newton swung one node across the floor at every step and stalled (the
#: rig, 0.2 MPa, 110 r/min, with the bonded layer's loads over their cells' widths).
GAP_FLOOR_BLEND = 0.1

#: Half-width of the band over which a node's circumferential faces go from the series (central)
#: Couette content to the upwind one, as a fraction of the floor h_f [-]: upwind below
#: h_f (1 − b), central above h_f (1 + b), a smoothstep between (docs/model.md §4).
UPWIND_BLEND = 0.25
