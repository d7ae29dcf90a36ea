"""The 3-DOF journal/bush model of Eq. 31 at run time, and one analysed operating point.

Copied into every FMU (as ``<module>_model.py``, beside the run time): NumPy only. The contact
block is a twin of :func:`solver.stability.contact_block` (the FMU carries no solver); the
eigenvalues are those of the 6 × 6 first-order form, as :func:`solver.stability.modes` takes them.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass

import numpy as np

# ``wlbfmu.fmu.operating`` here, ``<module>_operating`` inside an FMU (see wlbfmu.fmu.runtime)
OperatingState = importlib.import_module(__name__.rpartition("model")[0] + "operating").OperatingState

__all__ = ["ALGEBRAIC", "COUPLINGS", "Point", "analyse", "contact_block", "eigen", "forcing",
           "system_matrices"]

#: The bush rows of K the run time knows (the library's ``Dynamics.bush_coupling``).
COUPLINGS = ("eq31", "eq30", "passive")


def contact_block(coupling, c, s, mu):
    """The contact's part of K per unit k_c on (ξ, κ, ζ): twin of solver.stability.contact_block.

    eq31 and eq30 as the paper prints them; passive: k_c u uᵀ with u = (cos φ, sin φ, cos φ)
    plus the friction μ_c cos φ on κ (docs/model.md §7). The FMU carries no solver, hence the twin.
    """
    fr = mu * c
    if coupling == "passive":
        return np.array([[c * c, c * s, c * c], [c * s + fr, s * s, c * s + fr], [c * c, c * s, c * c]])
    if coupling not in COUPLINGS:
        raise ValueError(f"bush coupling {coupling!r} is not one of {COUPLINGS}")
    bush = c if coupling == "eq31" else mu * c
    return np.array([[c, 0.0, c], [s + fr, 0.0, s + fr], [-bush, 0.0, -bush]])


def system_matrices(k, b, kc, phi, mj, mb, ks, delta, mu, coupling="eq31"):
    """M, C, K of Eq. 31 (or the build's bush coupling); c_s = 2 δ sqrt(k_s m_b)."""
    c, s = math.cos(phi), math.sin(phi)
    cs = 2.0 * delta * math.sqrt(ks * mb)
    M = np.diag([mj, mj, mb])
    C = np.array([[b[0][0], b[0][1], 0.0], [b[1][0], b[1][1], 0.0], [0.0, 0.0, cs]])
    K = np.array([[k[0][0], k[0][1], 0.0], [k[1][0], k[1][1], 0.0], [0.0, 0.0, ks]])
    K += kc * contact_block(coupling, c, s, mu)
    return M, C, K


def forcing(kc, phi, mu, coupling="eq31"):
    """Force per metre of q on (ξ, κ, ζ): −k_c times the ξ column of the contact block.

    With Eq. 31: k_c (−cosφ, −(sinφ + μ_c cosφ), cosφ) (Eq. 31's right-hand side).
    """
    return -kc * contact_block(coupling, math.cos(phi), math.sin(phi), mu)[:, 0]


#: A K or C column below this times the matrix's largest entry is rounding (as
#: ``solver.stability.FREE_RTOL``).
FREE_RTOL = 64.0 * np.finfo(float).eps


def eigen(M, C, K):
    """(eigenvalues sorted by −Re then −Im, λ_max [1/s], frequency of the least-stable mode [Hz]).

    M is diagonal. A free coordinate (its K and C columns zero to rounding: the bearing at rest,
    along the bore) gives an exact double zero, as in ``solver.stability.eigenvalues``.
    """
    n = M.shape[0]
    free = [j for j in range(n)
            if all(np.all(np.abs(a[:, j]) <= FREE_RTOL * np.abs(a).max()) for a in (K, C))]
    keep = [j for j in range(n) if j not in free]
    tau = np.zeros(2 * len(free), dtype=complex)
    if keep:
        m = len(keep)
        Minv = np.diag(1.0 / np.diag(M)[keep])
        Kk, Ck = K[np.ix_(keep, keep)], C[np.ix_(keep, keep)]
        A = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ Kk, -Minv @ Ck]])
        # a mass of 1e-300 kg overflows M⁻¹K: eigvals would raise; NaN makes the point non-finite,
        # and its step is refused
        eig = np.linalg.eigvals(A) if np.isfinite(A).all() else np.full(2 * m, np.nan, dtype=complex)
        tau = np.concatenate([eig, tau])
    tau = tau[np.lexsort((-tau.imag, -tau.real))]
    return tau, float(tau.real[0]), abs(float(tau.imag[0])) / (2 * math.pi)


# --- one analysed operating point -------------------------------------------------------------


#: Real outputs that depend only on the operating point, in the order of ``Point.algebraic``.
ALGEBRAIC = ("lambda_max", "frequency", "eccentricity", "attitude", "h_min", "contact_load", "k_c",
             "friction_force", "friction_torque")


@dataclass(frozen=True, eq=False)
class Point:
    """One analysed operating point (SI): the model of Eq. 31 and what the FMU outputs from it.

    Attributes
    ----------
    state : OperatingState
        Interpolated steady state.
    M, C, K : ndarray (3, 3)
        Mass, damping, stiffness of (ξ, κ, ζ).
    f : ndarray (3,)
        Force per metre of q.
    A, b : ndarray (6, 6), (6,)
        State space ż = A z + b q.
    Minv : ndarray (3,)
    eigenvalues : ndarray (6,) complex
    lambda_max : float
        [1/s].
    frequency : float
        Least-stable mode [Hz].
    acc, acc_q : ndarray (3, 6), (3,)
        Accelerations a = acc z + acc_q q.
    algebraic : tuple of float
        The outputs named in :data:`ALGEBRAIC` (friction force [N] = viscous friction + μ_c ×
        contact load; torque [N·m] = force × radius).
    regime : int
        0 hydrodynamic, 1 mixed, 2 boundary (contact fraction against the build's thresholds).
    finite : bool
        Every algebraic output is finite.
    """

    state: OperatingState
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f: np.ndarray
    A: np.ndarray
    b: np.ndarray
    Minv: np.ndarray
    eigenvalues: np.ndarray
    lambda_max: float
    frequency: float
    acc: np.ndarray
    acc_q: np.ndarray
    algebraic: tuple
    regime: int
    finite: bool


def analyse(table, load, speed, mj, mb, ks, delta, mu) -> Point:
    """The operating point (W [N], ω [rad/s]) of ``table`` (a ``RuntimeTable``) analysed.

    Interpolates the steady state, assembles M, C, K with the table's bush coupling and solves the
    eigenproblem; masses [kg], k_s [N/m], damping ratio δ and μ_c [-] are the dynamics parameters.
    """
    st = table.evaluate(load, speed)
    v = st.values
    k = ((v["k_xx"], v["k_xk"]), (v["k_kx"], v["k_kk"]))
    b = ((v["b_xx"], v["b_xk"]), (v["b_kx"], v["b_kk"]))
    kc, phi = max(v["k_c"], 0.0), v["attitude"]
    coupling = table.coupling
    M, C, K = system_matrices(k, b, kc, phi, mj, mb, ks, delta, mu, coupling)
    tau, lam, freq = eigen(M, C, K)
    Minv = 1.0 / np.diag(M)
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -Minv[:, None] * K
    A[3:, 3:] = -Minv[:, None] * C
    f = forcing(kc, phi, mu, coupling)
    bvec = np.concatenate([np.zeros(3), Minv * f])
    # friction: film shear plus boundary friction μ_c on the asperity contact load
    meta = table.meta
    contact = max(v["contact_load"], 0.0)
    friction = v["viscous_friction"] + mu * contact
    frac, reg = v["contact_fraction"], meta["regime"]
    regime = 0 if frac < reg["hydrodynamic"] else (2 if frac > reg["boundary"] else 1)
    algebraic = (lam, freq, v["eccentricity"], v["attitude"], v["h_min"], contact, kc, friction,
                 friction * meta["geometry"]["radius"])
    # accelerations: a = M⁻¹ (f q − K x − C v) = A[3:] z + b[3:] q
    return Point(st, M, C, K, f, A, bvec, Minv, tau, lam, freq, A[3:].copy(), bvec[3:].copy(),
                 algebraic, regime, all(math.isfinite(x) for x in algebraic))
