"""3-DOF journal/bush model and its complex eigenvalues (MODEL.md §7, Eq. 31–37).

State X = (Δξ, Δκ, Δζ): journal vertical and horizontal, bush vertical (ζ positive upward).
K is Eq. 31's (MODEL.md records that Eq. 30's third row carries a stray μ_c). The eigenvalues of
M Ẍ + C Ẋ + K X = 0 come from the equivalent first-order form ż = [[0, I], [−M⁻¹K, −M⁻¹C]] z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError, check_finite
from .params import Dynamics

__all__ = ["Modes", "modes", "system_matrices"]


def system_matrices(k: np.ndarray, b: np.ndarray, contact_stiffness: float, attitude: float,
                    dynamics: Dynamics, friction: float | None = None):
    """M, C, K of Eq. 31.

    Parameters
    ----------
    k, b : array_like (2, 2)
        Film stiffness [N/m] and damping [N·s/m], rows/cols (ξ, κ).
    contact_stiffness : float
        k_c [N/m].
    attitude : float
        φ [rad].
    dynamics : Dynamics
        Masses, support stiffness k_s, damping ratio δ (c_s = 2 δ sqrt(k_s m_b)) and μ_c.
    friction : float, optional
        μ_c overriding ``dynamics.friction``.

    Returns
    -------
    M, C, K : ndarray (3, 3)
    """
    k = np.asarray(k, dtype=float)
    b = np.asarray(b, dtype=float)
    if k.shape != (2, 2) or b.shape != (2, 2):
        raise InputError("k/b", (k.shape, b.shape), "two 2×2 matrices")
    kc = check_finite("k_c", contact_stiffness, 0.0, 1e15, unit="N/m")
    phi = check_finite("attitude", attitude, -math.pi, math.pi, unit="rad")
    mu = dynamics.friction if friction is None else check_finite("mu_c", friction, 0.0, 2.0)
    c, s = math.cos(phi), math.sin(phi)
    mj, mb, ks = dynamics.journal_mass, dynamics.bush_mass, dynamics.support_stiffness
    cs = 2.0 * dynamics.damping_ratio * math.sqrt(ks * mb)
    M = np.diag([mj, mj, mb])
    C = np.array([[b[0, 0], b[0, 1], 0.0], [b[1, 0], b[1, 1], 0.0], [0.0, 0.0, cs]])
    K = np.array([
        [k[0, 0] + kc * c, k[0, 1], kc * c],
        [k[1, 0] + kc * s + mu * kc * c, k[1, 1], kc * s + mu * kc * c],
        [-kc * c, 0.0, ks - kc * c],
    ])
    return M, C, K


@dataclass(frozen=True, eq=False)
class Modes:
    """Complex eigenvalues τ_i = λ_i ± jω_i, sorted by decreasing real part, then imaginary part.

    Attributes
    ----------
    eigenvalues : ndarray (6,) complex
        [1/s].
    lambda_max : float
        Largest real part [1/s]; > 0 means unstable friction-induced vibration.
    frequency : float
        |Im τ|/2π of the least-stable mode [Hz].
    """

    eigenvalues: np.ndarray
    lambda_max: float
    frequency: float

    @property
    def stable(self) -> bool:
        """λ_max ≤ 0."""
        return self.lambda_max <= 0.0


def modes(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> Modes:
    """Eigenvalues of M Ẍ + C Ẋ + K X = 0 by a dense solver (numpy.linalg.eigvals)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    tau = np.linalg.eigvals(A)
    order = np.lexsort((-tau.imag, -tau.real))
    tau = tau[order]
    freq = abs(float(tau.imag[0])) / (2 * math.pi)
    return Modes(eigenvalues=tau, lambda_max=float(tau.real[0]), frequency=freq)
