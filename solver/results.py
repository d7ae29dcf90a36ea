"""Result records of the steady solver: frozen dataclasses, SI units.

Axes: ξ along the load (vertical, downward), κ horizontal; 2×2 matrices are laid out
``[[xx_ξξ, xx_ξκ], [xx_κξ, xx_κκ]]`` with ``k_ij = −∂F_i/∂x_j`` (docs/model.md §5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Coefficients", "Equilibrium", "FilmSolution", "PointResult"]


@dataclass(frozen=True, eq=False)
class FilmSolution:
    """The film at one journal position and velocity.

    Attributes
    ----------
    theta : ndarray, shape (n_theta,)
        Node angles from the load line in the sense of rotation [rad].
    y : ndarray, shape (n_axial,)
        Axial node positions [m].
    h : ndarray, shape (n_theta, n_axial)
        Film thickness including grooves and bush deformation [m] (negative = interference).
    p_h : ndarray
        Film (hydrodynamic) pressure [Pa], ≥ 0.
    p_c : ndarray
        Asperity contact pressure [Pa].
    film_force, contact_force : ndarray, shape (2,)
        Forces of film and contact on the journal, [F_ξ, F_κ] [N].
    iterations : int
        Newton iterations of the complementarity solve.
    residual : float
        Final relative complementarity residual.
    success : bool
        Whether ``residual`` met the tolerance.
    cavitated_fraction : float
        Fraction of interior nodes held at p = 0.
    shift : ndarray or None
        The influence bush's non-local deformation on the solved rows (``bush.deformation =
        "ifm"``; None for the other bushes) [m]. With ``p_h`` it is the whole state of the film:
        a solve started from both starts where this one ended (from ``p_h`` alone the shift is
        rebuilt in one pass that misses the contact's share).
    """

    theta: np.ndarray
    y: np.ndarray
    h: np.ndarray
    p_h: np.ndarray
    p_c: np.ndarray
    film_force: np.ndarray
    contact_force: np.ndarray
    iterations: int
    residual: float
    success: bool
    cavitated_fraction: float
    shift: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Coefficients:
    """Water-film stiffness [N/m] and damping [N·s/m], 2×2 each, rows/cols (ξ, κ)."""

    k: np.ndarray
    b: np.ndarray
    method: str


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """Journal position where film + contact forces balance the load.

    Attributes
    ----------
    position : ndarray, shape (2,)
        Journal-centre displacement (e_ξ, e_κ) [m].
    eccentricity : float
        ε = e / C [-] (may exceed 1 with a deformed bush).
    attitude : float
        φ, angle of the displacement from the load line in the sense of rotation [rad].
    film : FilmSolution
        The film at the equilibrium.
    h_min : float
        Smallest film thickness [m] (negative = interference).
    contact_load : float
        Magnitude of the resultant asperity contact force [N].
    contact_fraction : float
        contact_load / W [-].
    max_contact_pressure, max_film_pressure : float
        [Pa].
    regime : str
        ``"hydrodynamic"``, ``"mixed"`` or ``"boundary"`` (thresholds in ``Bearing.regime``).
    iterations : int
        Newton iterations on the position.
    reynolds_iterations : int
        Film Newton iterations summed over the whole search.
    residual : float
        |film + contact + load| / W at the end.
    success : bool
    notes : tuple of str
        Where the converged result lies outside the model's assumptions (empty: nowhere): a
        contact pressure at or above the hardness H_B (:func:`solver.equilibrium.validity_notes`).
    """

    position: np.ndarray
    eccentricity: float
    attitude: float
    film: FilmSolution
    h_min: float
    contact_load: float
    contact_fraction: float
    max_contact_pressure: float
    max_film_pressure: float
    regime: str
    iterations: int
    reynolds_iterations: int
    residual: float
    success: bool
    notes: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class PointResult:
    """Everything the steady solver knows about one operating point.

    Attributes
    ----------
    load : float
        W [N].
    speed : float
        ω_j [rad/s].
    equilibrium : Equilibrium
    coefficients : Coefficients
        Water-film k and b at the equilibrium (fast path).
    contact_stiffness : float
        k_c, local asperity stiffness integrated over the bore [N/m] (docs/model.md §6).
    seconds : float
        Wall time of the solve [s].
    viscous_friction : float
        Film shear force on the journal, opposing rotation [N] (see
        :meth:`solver.film_state.FilmState.viscous_friction`); the asperity friction μ_c × contact
        load comes on top and depends on μ_c.
    """

    load: float
    speed: float
    equilibrium: Equilibrium
    coefficients: Coefficients
    contact_stiffness: float
    seconds: float
    viscous_friction: float = float("nan")

    @property
    def success(self) -> bool:
        """True when the equilibrium and its film solve converged."""
        return self.equilibrium.success
