"""Numba kernels of the linear forced response (docs/model.md §9). Private: use ``solver.response``.

Both march ż = A z + b u(t) for a scalar input u given at the step times t_k = k Δt and taken as
linear within each step (first-order hold). Pure-NumPy twins: ``solver.response.run_exact_numpy``
and ``solver.response.run_rk4_numpy``; ``tests/test_response.py`` compares them.

Each kernel takes the arguments of its wrapper in ``solver.response`` (:func:`~solver.response.run_exact`,
:func:`~solver.response.run_rk4`: documented there), validated to contiguous float64, then ``out``,
an ndarray (len(u) − 1) // every + 1 by n. It writes z_0, z_every, z_2every, ... into the rows of
``out`` and returns the number of rows written before the state stopped being finite
(``out.shape[0]`` when it stayed finite). A non-finite state stays non-finite under a linear map
(inf − inf and 0·inf give NaN, NaN propagates), so checking the stored rows only is enough to catch
an overflow; the march stops there so that no NaN row is ever handed back. The steps after the last
stored row are not taken: nothing would see them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _keep(z, out, row):
    """Write z into ``out[row]``; False, writing nothing, if z is not finite."""
    # explicit loops, not all(<generator>): plain loops are what nopython mode compiles best
    for i in range(z.shape[0]):
        if not math.isfinite(z[i]):
            return False
    for i in range(z.shape[0]):
        out[row, i] = z[i]
    return True


@njit(cache=True)
def exact_recurrence(Phi, gamma0, gamma1, z0, u, every, out):
    """z_{k+1} = Φ z_k + Γ0 u_k + Γ1 (u_{k+1} − u_k): the kernel of ``run_exact``.

    Arguments and return value as in the module docstring.
    """
    n = z0.shape[0]
    z = z0.copy()
    zn = np.empty(n)
    out[0] = z
    for row in range(1, out.shape[0]):
        for k in range((row - 1) * every, row * every):
            uk = u[k]
            du = u[k + 1] - uk
            for i in range(n):
                s = gamma0[i] * uk + gamma1[i] * du
                for j in range(n):
                    s += Phi[i, j] * z[j]
                zn[i] = s
            z, zn = zn, z
        if not _keep(z, out, row):
            return row
    return out.shape[0]


@njit(cache=True)
def _deriv(A, b, z, u, dz):
    n = z.shape[0]
    for i in range(n):
        s = b[i] * u
        for j in range(n):
            s += A[i, j] * z[j]
        dz[i] = s


@njit(cache=True)
def rk4(A, b, z0, u, dt, every, out):
    """Classical RK4 of ż = A z + b u(t), u linear within a step: the kernel of ``run_rk4``.

    u is taken at the start, the midpoint (mean of the ends) and the end of each step; arguments and
    return value as in the module docstring.
    """
    n = z0.shape[0]
    z = z0.copy()
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    w = np.empty(n)
    h2 = 0.5 * dt
    h6 = dt / 6.0
    out[0] = z
    for row in range(1, out.shape[0]):
        for k in range((row - 1) * every, row * every):
            u0 = u[k]
            u1 = u[k + 1]
            um = 0.5 * (u0 + u1)
            _deriv(A, b, z, u0, k1)
            for i in range(n):
                w[i] = z[i] + h2 * k1[i]
            _deriv(A, b, w, um, k2)
            for i in range(n):
                w[i] = z[i] + h2 * k2[i]
            _deriv(A, b, w, um, k3)
            for i in range(n):
                w[i] = z[i] + dt * k3[i]
            _deriv(A, b, w, u1, k4)
            for i in range(n):
                z[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if not _keep(z, out, row):
            return row
    return out.shape[0]
