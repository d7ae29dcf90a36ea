"""Numba kernels of the linear forced response (docs/model.md §9). Private: use ``solver.response``.

Both march ż = A z + b u(t) for a scalar input u given at the step times t_k = k Δt and taken as
linear within each step (first-order hold). Pure-NumPy twins: ``solver.response.run_exact_numpy``
and ``solver.response.run_rk4_numpy``; ``tests/test_response.py`` compares them.

Each kernel writes z_0, z_every, z_2every, ... into ``out`` (rows) and returns the number of rows
written before the state stopped being finite (``out.shape[0]`` when it stayed finite). A
non-finite state stays non-finite under a linear map (inf − inf and 0·inf give NaN, NaN
propagates), so checking the stored rows only is enough to catch an overflow; the march stops
there so that no NaN row is ever handed back.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _finite(z):
    # an explicit loop, not all(<generator>): plain loops are what nopython mode compiles best
    for i in range(z.shape[0]):  # noqa: SIM110
        if not math.isfinite(z[i]):
            return False
    return True


@njit(cache=True)
def exact_recurrence(Phi, gamma0, gamma1, z0, u, every, out):
    """z_{k+1} = Φ z_k + Γ0 u_k + Γ1 (u_{k+1} − u_k), k = 0..len(u) − 2.

    Parameters
    ----------
    Phi : ndarray (n, n)
        e^{A Δt}.
    gamma0, gamma1 : ndarray (n,)
        Input vectors of the held and the ramped part of u over a step.
    z0 : ndarray (n,)
        Initial state.
    u : ndarray (steps + 1,)
        Input at the step times.
    every : int
        Store every ``every``-th state.
    out : ndarray (steps // every + 1, n)
        Stored states (written in place).

    Returns
    -------
    int
        Rows of ``out`` written with finite states.
    """
    n = z0.shape[0]
    steps = u.shape[0] - 1
    z = z0.copy()
    zn = np.empty(n)
    for i in range(n):
        out[0, i] = z[i]
    row = 1
    count = 0
    for k in range(steps):
        uk = u[k]
        du = u[k + 1] - uk
        for i in range(n):
            s = gamma0[i] * uk + gamma1[i] * du
            for j in range(n):
                s += Phi[i, j] * z[j]
            zn[i] = s
        z, zn = zn, z
        count += 1
        if count == every:
            count = 0
            if not _finite(z):
                return row
            for i in range(n):
                out[row, i] = z[i]
            row += 1
    return row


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
    """Classical RK4 of ż = A z + b u(t), u linear within a step (start, midpoint mean, end).

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix [1/s].
    b : ndarray (n,)
        Input vector.
    z0 : ndarray (n,)
        Initial state.
    u : ndarray (steps + 1,)
        Input at the step times.
    dt : float
        Step Δt [s].
    every : int
        Store every ``every``-th state.
    out : ndarray (steps // every + 1, n)
        Stored states (written in place).

    Returns
    -------
    int
        Rows of ``out`` written with finite states.
    """
    n = z0.shape[0]
    steps = u.shape[0] - 1
    z = z0.copy()
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    w = np.empty(n)
    h2 = 0.5 * dt
    h6 = dt / 6.0
    for i in range(n):
        out[0, i] = z[i]
    row = 1
    count = 0
    for k in range(steps):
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
        count += 1
        if count == every:
            count = 0
            if not _finite(z):
                return row
            for i in range(n):
                out[row, i] = z[i]
            row += 1
    return row
