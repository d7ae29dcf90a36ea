"""3-DOF journal/bush model and its complex eigenvalues (docs/model.md §7, Eq. 31–37).

State X = (Δξ, Δκ, Δζ): journal vertical and horizontal, bush vertical (ζ positive upward).
K is Eq. 31's (Eq. 30's third row differs; the row is an option, docs/model.md §7). The eigenvalues of
M Ẍ + C Ẋ + K X = 0 come from the equivalent first-order form ż = [[0, I], [−M⁻¹K, −M⁻¹C]] z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .constants import FRICTION_RANGE
from .errors import InputError, check_finite
from .params import Dynamics
from .results import PointResult

__all__ = ["LundThreshold", "Modes", "contact_block", "contact_forcing", "eigenvalues", "lund_threshold",
           "modes", "point_modes", "system_matrices"]


def contact_forcing(coupling: str, c: float, s: float, mu: float) -> np.ndarray:
    """Force per unit k_c and unit asperity excitation q on (ξ, κ, ζ) [-].

    Eq. 31: (−cos φ, −(sin φ + μ_c cos φ), cos φ) (Eq. 19–21, 30); in general minus the ξ column
    of :func:`contact_block`, since q enters the gap as the vertical approach ξ + ζ does.
    """
    return -contact_block(coupling, c, s, mu)[:, 0]


def system_matrices(k: np.ndarray, b: np.ndarray, contact_stiffness: float, attitude: float,
                    dynamics: Dynamics, friction: float | None = None):
    """M, C, K of Eq. 31 (or its variants: ``dynamics.bush_coupling``).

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
    mu = dynamics.friction if friction is None else check_finite("mu_c", friction, *FRICTION_RANGE)
    c, s = math.cos(phi), math.sin(phi)
    mj, mb, ks = dynamics.journal_mass, dynamics.bush_mass, dynamics.support_stiffness
    cs = 2.0 * dynamics.damping_ratio * math.sqrt(ks * mb)
    M = np.diag([mj, mj, mb])
    C = np.array([[b[0, 0], b[0, 1], 0.0], [b[1, 0], b[1, 1], 0.0], [0.0, 0.0, cs]])
    K = np.array([[k[0, 0], k[0, 1], 0.0], [k[1, 0], k[1, 1], 0.0], [0.0, 0.0, ks]])
    K += kc * contact_block(dynamics.bush_coupling, c, s, mu)
    return M, C, K


def contact_block(coupling: str, c: float, s: float, mu: float) -> np.ndarray:
    """The contact's part of K per unit k_c, (ξ, κ, ζ), for each bush coupling.

    Eq. 31 and Eq. 30 as printed; ``"passive"``: the normal contact as a spring across the gap.
    With ξ down and ζ up the gap at the contact (angle φ from the load line) closes by
    δ = (ξ + ζ) cos φ + κ sin φ, so the spring's energy ½ k_c δ² gives k_c u uᵀ with
    u = (cos φ, sin φ, cos φ), symmetric and positive semi-definite; the friction force
    μ_c k_c cos φ (ξ + ζ) on κ is kept as in Eq. 31 (docs/model.md §7).

    The asperity excitation q(t) closes the gap as a vertical approach ξ + ζ does (Eq. 19–21),
    so its force per unit q is minus the block's ξ column times k_c (:func:`contact_forcing`).
    """
    fr = mu * c
    if coupling == "passive":
        u = np.array([c, s, c])
        block = np.outer(u, u)
        block[1, 0] += fr
        block[1, 2] += fr
        return block
    bush = c if coupling == "eq31" else mu * c
    return np.array([[c, 0.0, c], [s + fr, 0.0, s + fr], [-bush, 0.0, -bush]])


@dataclass(frozen=True, eq=False)
class Modes:
    """Complex eigenvalues τ_i = λ_i ± jω_i, sorted by decreasing real part, then imaginary part.

    Attributes
    ----------
    eigenvalues : ndarray (2n,) complex
        τ_i [1/s]; the first is the least-stable mode.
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

    @property
    def frequencies(self) -> np.ndarray:
        """f_i = |Im τ_i|/2π [Hz], in the order of ``eigenvalues``."""
        return np.abs(self.eigenvalues.imag) / (2.0 * math.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        """ζ_i = −λ_i/|τ_i| [-] (negative for a growing mode; 1 for a real decaying root)."""
        mag = np.abs(self.eigenvalues)
        return np.divide(-self.eigenvalues.real, mag, out=np.zeros(mag.shape), where=mag > 0)

    @property
    def least_stable(self) -> complex:
        """τ of the least-stable mode (largest real part; of a pair, the one with Im ≥ 0)."""
        return complex(self.eigenvalues[0])


#: Entries of a K or C column below this times the matrix's largest entry are rounding (64 ε:
#: the assembly's few products and sums each round at ε).
FREE_RTOL = 64.0 * np.finfo(float).eps


def eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """τ of M Ẍ + C Ẋ + K X = 0, a free coordinate's double zero taken out exactly.

    A coordinate j on which no force depends (column j of K and C zero to rounding, and of M
    but for its own mass) is free: the system is block-triangular in it, and X_j contributes
    τ = 0 twice, exactly. The bearing at rest has one: no film, so nothing resists the journal's
    motion along the bore (κ) but the contact's k_c sin φ, and φ is 0 to the balance's rounding
    (1e-14°, which leaves 1e-6 N/m in a K of 5e9 N/m). Left to the dense solver, that double
    zero came out as ±6.4e-5 1/s at μ_c = 0.2 and +1.7e-16 1/s at μ_c = 0, and rounding read as
    an instability. "Zero to rounding": below FREE_RTOL times the matrix's largest entry.
    """
    n = M.shape[0]
    own = np.diag(np.diag(M))

    def negligible(a: np.ndarray, j: int) -> bool:
        return bool(np.all(np.abs(a[:, j]) <= FREE_RTOL * np.abs(a).max()))

    free = [j for j in range(n)
            if negligible(K, j) and negligible(C, j) and not (M[:, j] - own[:, j]).any()]
    keep = [j for j in range(n) if j not in free]
    zeros = np.zeros(2 * len(free), dtype=complex)
    if not keep:
        return zeros
    # Rows of the kept coordinates, columns of the kept ones: the free coordinates' rows (the
    # forces driving them) do not feed back.
    Mk, Ck, Kk = (a[np.ix_(keep, keep)] for a in (M, C, K))
    m = len(keep)
    with np.errstate(over="ignore", invalid="ignore"):
        Minv = np.linalg.inv(Mk)
        A = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ Kk, -Minv @ Ck]])
    if not np.isfinite(A).all():  # a mass of 1e-300 kg: M⁻¹K overflows, and eigvals would raise
        raise InputError("M/C/K", f"masses {np.diag(Mk).tolist()} kg",
                         "masses (dynamics.journal_mass, dynamics.bush_mass) for which M⁻¹K "
                         "and M⁻¹C are finite")
    return np.concatenate([np.linalg.eigvals(A), zeros])


def modes(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> Modes:
    """Eigenvalues of M Ẍ + C Ẋ + K X = 0 by a dense solver (numpy.linalg.eigvals).

    A free coordinate (no force depends on it: the bearing at rest, along the bore) gives an
    exact double zero instead of the dense solver's ±√(rounding) (:func:`eigenvalues`).

    Parameters
    ----------
    M, C, K : array_like (n, n)
        Mass [kg], damping [N·s/m] and stiffness [N/m]; M invertible.

    Returns
    -------
    Modes
    """
    M, C, K = (np.asarray(a, dtype=float) for a in (M, C, K))
    n = M.shape[0]
    if M.shape != (n, n) or C.shape != (n, n) or K.shape != (n, n):
        raise InputError("M/C/K", (M.shape, C.shape, K.shape), "three square matrices of one size")
    if not (np.isfinite(M).all() and np.isfinite(C).all() and np.isfinite(K).all()):
        raise InputError("M/C/K", "non-finite entries", "finite matrices")
    tau = eigenvalues(M, C, K)
    # Deterministic order: the eigen-solver returns conjugate pairs in either order.
    order = np.lexsort((-tau.imag, -tau.real))
    tau = tau[order]
    freq = abs(float(tau.imag[0])) / (2 * math.pi)
    return Modes(eigenvalues=tau, lambda_max=float(tau.real[0]), frequency=freq)


def point_modes(result: PointResult, dynamics: Dynamics, friction: float | None = None) -> Modes:
    """Eigen-analysis of a solved operating point (docs/model.md §1 step 5).

    Parameters
    ----------
    result : PointResult
        Equilibrium, film coefficients and k_c (steps 1–4).
    dynamics : Dynamics
        Masses, k_s, δ and the default μ_c.
    friction : float, optional
        μ_c [-] overriding ``dynamics.friction``; it enters only K, so a sweep over μ_c calls
        this repeatedly on one ``result``.
    """
    c = result.coefficients
    return modes(*system_matrices(c.k, c.b, result.contact_stiffness, result.equilibrium.attitude,
                                  dynamics, friction))


@dataclass(frozen=True)
class LundThreshold:
    """Lund's rigid-rotor stability threshold of a journal on the film alone (docs/model.md §12).

    Attributes
    ----------
    stiffness : float
        K_eq [N/m].
    whirl_squared : float
        γ² ω² = ω_whirl² [1/s²]; ≤ 0 means stable for any mass.
    critical_mass : float
        m_c = K_eq/ω_whirl² [kg] (``inf`` when ``whirl_squared`` ≤ 0).
    """

    stiffness: float
    whirl_squared: float
    critical_mass: float


def lund_threshold(k: np.ndarray, b: np.ndarray) -> LundThreshold:
    """Lund's threshold from dimensional film coefficients.

    The dimensionless formulas of docs/model.md §12 hold unchanged in dimensional form, with
    ``γ²`` becoming the whirl frequency squared; they are invariant to swapping or mirroring the
    axes, so (ξ, κ) and the short-bearing (x, y) give the same mass.

    Parameters
    ----------
    k, b : array_like (2, 2)
        Film stiffness [N/m] and damping [N·s/m].
    """
    k = np.asarray(k, dtype=float)
    b = np.asarray(b, dtype=float)
    if k.shape != (2, 2) or b.shape != (2, 2):
        raise InputError("k/b", (k.shape, b.shape), "two 2×2 matrices")
    keq = (k[0, 0] * b[1, 1] + k[1, 1] * b[0, 0] - k[0, 1] * b[1, 0] - k[1, 0] * b[0, 1]) / (
        b[0, 0] + b[1, 1])
    g2 = ((keq - k[0, 0]) * (keq - k[1, 1]) - k[0, 1] * k[1, 0]) / (
        b[0, 0] * b[1, 1] - b[0, 1] * b[1, 0])
    mass = keq / g2 if g2 > 0 else math.inf
    return LundThreshold(stiffness=float(keq), whirl_squared=float(g2), critical_mass=float(mass))
