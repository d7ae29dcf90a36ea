"""Numba kernel of the local film: bush deformation and asperity contact at each node.

Private: use :func:`solver.contact.local_film`, whose pure-NumPy twin is
:func:`solver.contact.local_film_numpy`.

With the local (Winkler) bush, each node's film obeys the scalar equation

    h = h_r + α (p + p_c(h)),      α = (1 − ν_B²) h_1 / E_B,

where h_r is the rigid film (grooves and journal position) and p the film pressure. The left side
minus the right is increasing in h (p_c decreases with h), so the root is unique; Newton from
h_r + α p (where p_c ≥ 0 puts the root at or above the start) converges monotonically.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MAX_LOCAL_ITERATIONS = 100


@njit(cache=True)
def table_point(h, h0, dh, P, dP):
    """Contact pressure and dp_c/dh from the Hermite table at one separation h [m]."""
    n = P.size
    s = (h - h0) / dh
    if s < 0.0:
        return P[0] + dP[0] * (h - h0), dP[0]
    if s >= n - 1:
        return 0.0, 0.0
    i = int(s)
    if i > n - 2:
        i = n - 2
    t = s - i
    p0 = P[i]
    p1 = P[i + 1]
    m0 = dP[i] * dh
    m1 = dP[i + 1] * dh
    t2 = t * t
    t3 = t2 * t
    val = (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * m1
    der = ((6 * t2 - 6 * t) * p0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * p1
           + (3 * t2 - 2 * t) * m1) / dh
    return val, der


@njit(cache=True)
def local_film(hr, p, alpha, active, h0, dh, P, dP, htol):
    """Solve h = h_r + α (p + p_c(h)) at every node.

    Parameters
    ----------
    hr, p : ndarray (n_theta, rows)
        Rigid film [m] and film pressure [Pa].
    alpha : float
        Winkler compliance [m/Pa] (0 = rigid).
    active : bool
        Contact table in use (False for smooth surfaces).
    h0, dh, P, dP :
        Contact table (first node [m], step [m], p_c [Pa], dp_c/dh [Pa/m]).
    htol : float
        Absolute tolerance on h [m].

    Returns
    -------
    h, pc, dpc : ndarray
        Film [m], contact pressure [Pa], dp_c/dh [Pa/m].
    worst : int
        Most Newton iterations any node needed (MAX_LOCAL_ITERATIONS + 1 = not converged).
    """
    nt, rows = hr.shape
    h = np.empty((nt, rows))
    pc = np.zeros((nt, rows))
    dpc = np.zeros((nt, rows))
    worst = 0
    for i in range(nt):
        for j in range(rows):
            x = hr[i, j] + alpha * p[i, j]
            if not active:
                h[i, j] = x
                continue
            v, d = table_point(x, h0, dh, P, dP)
            if alpha == 0.0 or v == 0.0:
                h[i, j] = x
                pc[i, j] = v
                dpc[i, j] = d
                continue
            base = x
            it = 0
            while True:
                f = x - base - alpha * v
                step = f / (1.0 - alpha * d)
                x -= step
                v, d = table_point(x, h0, dh, P, dP)
                it += 1
                if abs(step) <= htol or it > MAX_LOCAL_ITERATIONS:
                    break
            if it > worst:
                worst = it
            h[i, j] = x
            pc[i, j] = v
            dpc[i, j] = d
    return h, pc, dpc, worst
