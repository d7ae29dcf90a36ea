"""Film geometry: grid, grooves and rigid film thickness (MODEL.md §2–§3).

Coordinates (fixed once for the whole package)
----------------------------------------------
* ξ is vertical and positive along the load W (downward); κ is horizontal.
* θ is measured on the bore **from the +ξ axis (the load line)**, positive **in the sense of
  journal rotation** (from +ξ towards +κ). A positive speed ω_j turns the journal surface in +θ.
* The journal centre sits at (e_ξ, e_κ) = e (cos φ, sin φ): φ is the attitude angle, measured
  from the load line in the sense of rotation.
* The bore normal at θ is n(θ) = (cos θ, sin θ), so the rigid film is

      h_geo(θ) = C − e_ξ cos θ − e_κ sin θ = C (1 − ε cos(θ − φ)),

  which is the paper's Eq. 23, C (1 + ε cos(θ' − φ)), with its angle θ' = θ + π counted from the
  upward vertical (−ξ). The thinnest film is at θ = φ.
* A pressure p on the journal pushes it along −n, so F = −∫ p n R dθ dy (Eq. 3).

Grooves (Eq. 24–29): each groove's bottom is the half-ellipse centred on the groove centre line
at distance R_B cos γ from the bearing centre, semi-axes R_B sin γ (along the chord) and
R_B (1 − cos γ) + h_gro (radially), γ half the groove's angular width. The depth at angle θ'
from the groove centre is r(θ') − R_B where the ray from the bearing centre meets the ellipse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import Bearing, Grooves

__all__ = ["FilmGrid", "groove_depth", "make_grid"]


def groove_depth(theta: np.ndarray, grooves: Grooves, radius: float) -> np.ndarray:
    """Depth of the grooves below the bore at each angle.

    Parameters
    ----------
    theta : array_like
        Angles from the load line [rad].
    grooves : Grooves
    radius : float
        Bore radius R_B [m].

    Returns
    -------
    ndarray
        Depth [m]; 0 on the lands, ``grooves.depth`` on each groove's centre line.
    """
    theta = np.asarray(theta, dtype=float)
    if grooves.count == 0 or grooves.depth == 0.0:
        return np.zeros_like(theta)
    pitch = 2.0 * math.pi / grooves.count
    # angle from the nearest groove centre, in (−pitch/2, pitch/2]
    rel = np.mod(theta - grooves.first_centre + 0.5 * pitch, pitch) - 0.5 * pitch
    gamma = 0.5 * grooves.width
    a = radius * math.sin(gamma)  # chord-wise semi-axis
    b = radius * (1.0 - math.cos(gamma)) + grooves.depth  # radial semi-axis
    x0 = radius * math.cos(gamma)  # ellipse centre, radial distance
    c, s = np.cos(rel), np.sin(rel)
    # ((r c − x0)/b)² + (r s / a)² = 1  →  A r² − 2 B r + Cq = 0, outer root
    qa = (c / b) ** 2 + (s / a) ** 2
    qb = c * x0 / b**2
    qc = (x0 / b) ** 2 - 1.0
    disc = np.maximum(qb * qb - qa * qc, 0.0)
    r = (qb + np.sqrt(disc)) / qa
    depth = np.where(np.abs(rel) < gamma, r - radius, 0.0)
    return np.maximum(depth, 0.0)


@dataclass(frozen=True, eq=False)
class FilmGrid:
    """Finite-difference grid of the film.

    Attributes
    ----------
    theta : ndarray, shape (n_theta,)
        Node angles [rad].
    y : ndarray, shape (n_axial,)
        Axial positions on the full width, 0 … L [m].
    rows : int
        Axial rows stored by the solver: all n_axial, or 0 … mid-plane when ``mirror``.
    mirror : bool
        True when the solver uses the mid-plane symmetry (odd n_axial).
    dx, dy : float
        Circumferential arc step R_B Δθ and axial step [m].
    weights : ndarray, shape (rows,)
        Axial integration weights over the full width for the stored rows [m] (trapezoid;
        doubled for mirrored rows).
    groove : ndarray, shape (n_theta,)
        Groove depth at each angle [m].
    cos, sin : ndarray, shape (n_theta,)
        Components of the bore normal n(θ).
    """

    theta: np.ndarray
    y: np.ndarray
    rows: int
    mirror: bool
    dx: float
    dy: float
    weights: np.ndarray
    groove: np.ndarray
    cos: np.ndarray
    sin: np.ndarray

    @property
    def n_theta(self) -> int:
        """Circumferential node count."""
        return self.theta.size

    @property
    def unknown_rows(self) -> int:
        """Axial rows with unknown pressure (p = 0 on the end rows)."""
        return self.rows - 1 if self.mirror else self.rows - 2

    def full(self, a: np.ndarray) -> np.ndarray:
        """Expand a (n_theta, rows) field to the full (n_theta, n_axial) width."""
        if not self.mirror:
            return a
        return np.concatenate([a, a[:, -2::-1]], axis=1)


def make_grid(bearing: Bearing) -> FilmGrid:
    """Build the grid of a configuration (MODEL.md §4; 160 × 41 by default)."""
    g = bearing.grid
    R, L = bearing.geometry.radius, bearing.geometry.length
    dtheta = 2.0 * math.pi / g.n_theta
    theta = g.theta_start + dtheta * np.arange(g.n_theta)
    y = np.linspace(0.0, L, g.n_axial)
    dy = L / (g.n_axial - 1)
    w = np.full(g.n_axial, dy)
    w[0] = w[-1] = 0.5 * dy
    mirror = g.symmetry and g.n_axial % 2 == 1
    if mirror:
        mid = g.n_axial // 2
        rows = mid + 1
        weights = 2.0 * w[:rows]
        weights[mid] = w[mid]
    else:
        rows = g.n_axial
        weights = w
    return FilmGrid(
        theta=theta, y=y, rows=rows, mirror=mirror, dx=R * dtheta, dy=dy, weights=weights,
        groove=groove_depth(theta, bearing.grooves, R), cos=np.cos(theta), sin=np.sin(theta),
    )
