"""Film geometry: grid, grooves and rigid film thickness (docs/model.md §2–§3).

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

Groove edges between nodes (sub-cell position)
----------------------------------------------
The depth is sampled at the node angles, so a groove edge falls somewhere between a land node
and a groove node. The circumferential face between nodes i and i + 1 joins the two nodes'
gaps in series (:func:`solver._film_jit.series_face`); ``FilmGrid.face_weight[i]`` is the share
a of that interval carried by node i's gap (1 − a by node i + 1's). On a face that crosses a
groove edge, a is the edge's fractional position from node i, so the land ends where the groove
does, not at the mid-face; elsewhere a = 1/2 (the central scheme). The groove, at least 1 mm
deep one node inside its edge against a film of ~0.1 mm, is a pressure reservoir: what the
flux sees is the length of land up to the edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import Bearing, Grooves

__all__ = ["FilmGrid", "face_weights", "groove_depth", "make_grid"]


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


def face_weights(theta: np.ndarray, grooves: Grooves, radius: float) -> np.ndarray:
    """Share of each circumferential face interval carried by its left node's gap.

    Parameters
    ----------
    theta : ndarray, shape (n,)
        Equally spaced node angles over the full circle, rising [rad].
    grooves : Grooves
    radius : float
        Bore radius R_B [m].

    Returns
    -------
    ndarray, shape (n,)
        a_i ∈ [0, 1] for the face between nodes i and (i + 1) mod n [-]: the fractional
        position of the groove edge from node i where exactly one of the two nodes lies in a
        groove, 1/2 elsewhere. A groove narrower than the node spacing that holds no node is
        not seen by the grid at all (its faces keep 1/2), as with node sampling.
    """
    theta = np.asarray(theta, dtype=float)
    n = theta.size
    a = np.full(n, 0.5)
    if grooves.count == 0 or grooves.depth == 0.0:
        return a
    dtheta = 2.0 * math.pi / n
    inside = groove_depth(theta, grooves, radius) > 0.0
    pitch = 2.0 * math.pi / grooves.count
    gamma = 0.5 * grooves.width
    centres = grooves.first_centre + pitch * np.arange(grooves.count)
    edges = np.concatenate([centres - gamma, centres + gamma])
    for i in np.nonzero(inside != np.roll(inside, -1))[0]:
        # edges within [θ_i, θ_i + Δθ] (mod 2π, round-off either side of a node allowed)
        s = (np.mod(edges - theta[i] + math.pi, 2.0 * math.pi) - math.pi) / dtheta
        s = s[(s >= -1e-9) & (s <= 1.0 + 1e-9)]
        if s.size == 1:
            a[i] = min(max(float(s[0]), 0.0), 1.0)
    return a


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
    face_weight : ndarray, shape (n_theta,)
        Share of the circumferential face interval (i, i + 1) carried by node i's gap (the
        groove-edge position, see :func:`face_weights`) [-].
    cell_width : ndarray, shape (n_theta,)
        Circumferential extent of node i's cell in steps Δθ [-]: from the west face interval's
        share to the east one's, ``face_weight[i] + 1 − face_weight[i − 1]``. 1 on a smooth
        film; next to a groove the land node's cell reaches the groove edge, so that the lands
        keep their true width in the cell balance and the θ quadratures.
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
    face_weight: np.ndarray
    cell_width: np.ndarray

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
    """Build the grid of a configuration (docs/model.md §4; 160 × 41 by default)."""
    g = bearing.grid
    R, L = bearing.geometry.radius, bearing.geometry.length
    dtheta = 2.0 * math.pi / g.n_theta
    theta = g.theta_start + dtheta * np.arange(g.n_theta)
    y = np.linspace(0.0, L, g.n_axial)
    dy = L / (g.n_axial - 1)
    w = np.full(g.n_axial, dy)
    w[0] = w[-1] = 0.5 * dy
    aw = face_weights(theta, bearing.grooves, R)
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
        face_weight=aw, cell_width=aw + 1.0 - np.roll(aw, 1),
    )
