"""Helpers shared by the tests (configurations and unit conversions)."""

from __future__ import annotations

import math

import numpy as np

from solver import Bearing, Bush, Geometry, Grid, Grooves, Surface

# The paper's Table 3 operating point (docs/model.md §7).
TABLE3_LOAD = 2500.0  # N
TABLE3_RPM = 400.0  # r/min


def short_bearing(**grid) -> Bearing:
    """Smooth, rigid, ungrooved bearing with L/D = 1/8 (the Ocvirk limit of docs/model.md §12)."""
    return Bearing(
        geometry=Geometry(radius=45e-3, length=90e-3 / 8, clearance=0.1e-3),
        grooves=Grooves(count=0), surface=Surface(roughness=0.0), bush=Bush(deformation="rigid"),
        grid=Grid(**grid) if grid else Grid(),
    )


def omega(rpm: float) -> float:
    """r/min → rad/s."""
    return rpm * 2.0 * math.pi / 60.0


def ocvirk(eps: float, R: float, L: float, C: float, eta: float, w: float):
    """Load [N], attitude [deg], dimensionless K = kC/W and B = bCω/W (docs/model.md §12)."""
    a = math.pi**2 * (1 - eps**2) + 16 * eps**2
    h0 = 1 / a**1.5
    s = math.sqrt(1 - eps**2)
    W = eta * w * R * L**3 * eps * math.sqrt(a) / (4 * C**2 * (1 - eps**2) ** 2)
    att = math.degrees(math.atan(math.pi * s / (4 * eps)))
    pi2 = math.pi**2
    K = np.array([
        [4 * h0 * (pi2 * (2 - eps**2) + 16 * eps**2),
         h0 * math.pi * (pi2 * (1 - eps**2) ** 2 - 16 * eps**4) / (eps * s)],
        [-h0 * math.pi * (pi2 * (1 - eps**2) * (1 + 2 * eps**2) + 32 * eps**2 * (1 + eps**2)) / (eps * s),
         4 * h0 * (pi2 * (1 + 2 * eps**2) + 32 * eps**2 * (1 + eps**2) / (1 - eps**2))],
    ])
    bxy = -8 * h0 * (pi2 * (1 + 2 * eps**2) - 16 * eps**2)
    B = np.array([
        [2 * math.pi * h0 * s * (pi2 * (1 + 2 * eps**2) - 16 * eps**2) / eps, bxy],
        [bxy, 2 * math.pi * h0 * (pi2 * (1 - eps**2) ** 2 + 48 * eps**2) / (eps * s)],
    ])
    return W, att, K, B


def axial_flux_profile(hl: float, hr: float, sigma: float, points: int = 20001):
    """The film across one axial interval of the local bush, built from the flux, independently
    of the solver's quadrature: with dh = α dp and a constant flux q = −φ_p h³/(12 η) ∂p/∂y,
    Φ(h) = ∫ φ_p h³ dh is linear in y. Φ by the trapezoid rule on ``points`` gaps from ``hl`` to
    ``hr`` [m], inverted by interpolation.

    Returns
    -------
    y, h : ndarray
        ``points`` positions on [0, 1] (the interval's fraction) and the film there [m].
    """
    from solver.flow_factors import pressure_factor

    hh = np.linspace(hl, hr, points)
    g = pressure_factor(hh / sigma)[0] * hh**3
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(hh))])
    y = np.linspace(0.0, 1.0, points)
    return y, np.interp(y, phi / phi[-1], hh)
