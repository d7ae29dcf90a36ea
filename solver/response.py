"""Forced response of the 3-DOF journal/bush model to the asperity excitation (docs/model.md §7, §9).

    M Ẍ + C Ẋ + K X = F(t),   F(t) = f q(t),   f = k_c (−cosφ, −(sinφ + μ_c cosφ), cosφ)

with X = (Δξ, Δκ, Δζ) [m] and M, C, K from :func:`solver.stability.system_matrices`. In first-order
form z = (X, Ẋ), ż = A z + b q(t) with A = [[0, I], [−M⁻¹K, −M⁻¹C]] and b = [0; M⁻¹ f].

Two integrators, both taking q linear between the step times (first-order hold):

* ``"exact"``: z_{k+1} = Φ z_k + Γ0 q_k + Γ1 (q_{k+1} − q_k) with Φ = e^{AΔt} and Γ0, Γ1 from one
  matrix exponential of Van Loan's augmented matrix (:func:`discretise`). Exact, at any Δt, for an
  input that is linear over each step: when the step grid contains every sample time of q
  (q_rate·Δt = 1/integer), the result does not depend on Δt (to round-off). The fast path.
* ``"rk4"``: classical Runge–Kutta (the paper's scheme, docs/model.md §9), its test. Explicit: the
  fast real root near −5.4e5 1/s (b_ξξ/m_j) keeps it stable only for Δt below ~5 µs.

The model is linear: with λ_max > 0 (unstable friction-induced vibration) the response grows
as e^{λ_max t} without bound (docs/model.md §9). :func:`simulate` says so in ``Response.message`` and
``Response.bounded``; if the state overflows to non-finite values the march stops, the output is
truncated to the last finite sample and ``success`` is False. No NaN is ever returned.

(467 lines, over the 450 of one job per module: the two integrators, the discretisation they
share and the one result record are one contract, documented and tested together.)
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import _response_jit as rj
from .constants import FRICTION_RANGE
from .errors import InputError, check_finite
from .params import BUSH_COUPLINGS, Dynamics
from .stability import contact_forcing, eigenvalues

DEFAULT_COUPLING = Dynamics.bush_coupling  # the class default: "passive"

__all__ = [
    "METHODS", "Response", "discretise", "forcing_direction", "run_exact", "run_exact_numpy",
    "run_rk4", "run_rk4_numpy", "simulate", "state_space",
]

METHODS = ("exact", "rk4")
#: Largest number of steps of one call. The step grid's times and input are held whole, 16
#: bytes a step: 5e7 steps are 0.8 GB (1e9 were 16 GB, and `wlbfmu simulate --time 1000` at
#: the default 1 µs ran out of memory with a traceback). The exact method is exact at any step,
#: so a longer record takes a larger dt.
MAX_STEPS = 5 * 10**7
#: Relative slack when duration/Δt is meant to be a whole number of steps (2 s / 1 µs is
#: 1999999.9999999998 in floating point).
STEP_COUNT_RTOL = 1e-9


def forcing_direction(contact_stiffness: float, attitude: float, friction: float,
                      coupling: str = DEFAULT_COUPLING) -> np.ndarray:
    """Force per unit asperity excitation, F_q(t) = f q(t) (docs/model.md §7, Eq. 19–21, 30).

    Parameters
    ----------
    contact_stiffness : float
        k_c [N/m].
    attitude : float
        φ [rad].
    friction : float
        μ_c.
    coupling : str
        The bush row of K (``Dynamics.bush_coupling``); the forcing is consistent with it.

    Returns
    -------
    ndarray (3,)
        f [N/m] on (Δξ, Δκ, Δζ): with Eq. 31, k_c (−cosφ, −(sinφ + μ_c cosφ), cosφ).
    """
    kc = check_finite("k_c", contact_stiffness, 0.0, 1e15, unit="N/m")
    phi = check_finite("attitude", attitude, -math.pi, math.pi, unit="rad")
    mu = check_finite("mu_c", friction, *FRICTION_RANGE)
    if coupling not in BUSH_COUPLINGS:
        raise InputError("dynamics.bush_coupling", coupling, " or ".join(map(repr, BUSH_COUPLINGS)))
    return kc * contact_forcing(coupling, math.cos(phi), math.sin(phi), mu)


def state_space(M, C, K, force):
    """First-order form ż = A z + b u of M Ẍ + C Ẋ + K X = force · u, z = (X, Ẋ).

    Parameters
    ----------
    M, C, K : array_like (n, n)
        Mass [kg], damping [N·s/m] and stiffness [N/m]; M invertible.
    force : array_like (n,)
        Force per unit input [N per unit of u] (for u = q: [N/m]).

    Returns
    -------
    A : ndarray (2n, 2n)
        [[0, I], [−M⁻¹K, −M⁻¹C]] [1/s, 1/s²].
    b : ndarray (2n,)
        [0; M⁻¹ force].
    """
    M = _square("M", M)
    n = M.shape[0]
    C = _square("C", C, n)
    K = _square("K", K, n)
    f = _vector("force", force, n)
    try:
        # Solving, not inverting: M is diagonal here, but the form is general.
        MK, MC, Mf = np.split(np.linalg.solve(M, np.column_stack([K, C, f])), [n, 2 * n], axis=1)
    except np.linalg.LinAlgError:
        raise InputError("M", M, "an invertible mass matrix") from None
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-MK, -MC]])
    b = np.concatenate([np.zeros(n), Mf[:, 0]])
    return A, b


def discretise(A, b, dt: float):
    """Exact discretisation of ż = A z + b u for u linear over a step (Van Loan, 1978).

    One matrix exponential of the augmented generator (order m + 2)::

        expm(Δt [[A, b, 0], [0, 0, 1/Δt], [0, 0, 0]]) = [[Φ, Γ0, Γ1], [0, 1, 1], [0, 0, 1]]

    i.e. the state (z, u, Δu) with u̇ = Δu/Δt, so that
    z(t + Δt) = Φ z(t) + Γ0 u(t) + Γ1 (u(t + Δt) − u(t)). The augmented matrix is balanced first
    (``scipy.linalg.matrix_balance``, power-of-two scaling, so the similarity is exact): in SI the
    stiffness rows of A are ~1e7 times the velocity rows, and the balanced exponential keeps the
    small entries of Φ (e.g. ∂x/∂v ≈ Δt) to relative, not absolute, round-off.

    Parameters
    ----------
    A : array_like (m, m)
        State matrix [1/s].
    b : array_like (m,)
        Input vector.
    dt : float
        Step Δt [s], > 0.

    Returns
    -------
    Phi : ndarray (m, m)
        e^{AΔt}.
    gamma0 : ndarray (m,)
        ∫_0^Δt e^{Aσ} dσ b.
    gamma1 : ndarray (m,)
        (1/Δt) ∫_0^Δt e^{A(Δt−s)} s ds b.
    """
    A = _square("A", A)
    m = A.shape[0]
    b = _vector("b", b, m)
    h = check_finite("dt", dt, 0.0, 1e3, lo_open=True, unit="s")
    G = np.zeros((m + 2, m + 2))
    G[:m, :m] = A * h
    G[:m, m] = b * h
    G[m, m + 1] = 1.0
    Gb, (scale, _) = scipy.linalg.matrix_balance(G, permute=False, separate=True)
    E = scipy.linalg.expm(Gb) * scale[:, None] / scale[None, :]
    if not np.all(np.isfinite(E)):
        raise InputError("dt", dt, "a step for which e^{AΔt} is finite (smaller Δt)")
    return E[:m, :m].copy(), E[:m, m].copy(), E[:m, m + 1].copy()


# ---- kernels: thin wrappers and their NumPy twins -----------------------------------------------
def run_exact(Phi, gamma0, gamma1, z0, u, every: int = 1):
    """Exact-discretisation recurrence (numba :func:`solver._response_jit.exact_recurrence`).

    Parameters
    ----------
    Phi : array_like (m, m)
        e^{AΔt}.
    gamma0, gamma1 : array_like (m,)
        Input vectors from :func:`discretise`.
    z0 : array_like (m,)
        Initial state.
    u : array_like (steps + 1,)
        Input at the step times.
    every : int
        Store every ``every``-th state.

    Returns
    -------
    Z : ndarray (rows, m)
        Stored states z_0, z_every, ..., finite rows only.
    complete : bool
        False if the state overflowed (``Z`` then stops at the last finite row).
    """
    Phi, g0, g1, z0, u, every = _kernel_args(Phi, (gamma0, gamma1), z0, u, every, ("gamma0", "gamma1"))
    out = np.empty((_rows(u, every), z0.size))
    rows = rj.exact_recurrence(Phi, g0, g1, z0, u, every, out)
    return out[:rows], rows == out.shape[0]


def run_rk4(A, b, z0, u, dt: float, every: int = 1):
    """Classical RK4 with a linear input within each step (numba :func:`solver._response_jit.rk4`).

    Parameters
    ----------
    A, b : array_like (m, m) and (m,)
        ż = A z + b u: state matrix [1/s] and input vector (from :func:`state_space`).
    z0 : array_like (m,)
        Initial state.
    u : array_like (steps + 1,)
        Input at the step times.
    dt : float
        Step [s].
    every : int
        Store every ``every``-th state.

    Returns
    -------
    Z : ndarray (rows, m)
        Stored states, finite rows only.
    complete : bool
        False if the state overflowed.
    """
    A, b, z0, u, every = _kernel_args(A, (b,), z0, u, every, ("b",))
    h = check_finite("dt", dt, 0.0, 1e3, lo_open=True, unit="s")
    out = np.empty((_rows(u, every), z0.size))
    rows = rj.rk4(A, b, z0, u, h, every, out)
    return out[:rows], rows == out.shape[0]


def run_exact_numpy(Phi, gamma0, gamma1, z0, u, every: int = 1):
    """Slow pure-NumPy twin of :func:`run_exact` (a Python loop; for tests on short runs)."""
    Phi, g0, g1, z0, u, every = _kernel_args(Phi, (gamma0, gamma1), z0, u, every, ("gamma0", "gamma1"))
    return _march_numpy(lambda z, k: Phi @ z + g0 * u[k] + g1 * (u[k + 1] - u[k]), z0, u.size - 1, every)


def run_rk4_numpy(A, b, z0, u, dt: float, every: int = 1):
    """Slow pure-NumPy twin of :func:`run_rk4` (a Python loop; for tests on short runs)."""
    A, b, z0, u, every = _kernel_args(A, (b,), z0, u, every, ("b",))
    h = check_finite("dt", dt, 0.0, 1e3, lo_open=True, unit="s")

    def step(z, k):
        um = 0.5 * (u[k] + u[k + 1])
        k1 = A @ z + b * u[k]
        k2 = A @ (z + 0.5 * h * k1) + b * um
        k3 = A @ (z + 0.5 * h * k2) + b * um
        k4 = A @ (z + h * k3) + b * u[k + 1]
        return z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    return _march_numpy(step, z0, u.size - 1, every)


def _march_numpy(step, z0, steps: int, every: int):
    """The twins' march: z_{k+1} = step(z_k, k), every ``every``-th state kept while finite."""
    rows = [z0.copy()]
    z = z0.copy()
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is detected and reported
        for k in range(steps):
            z = step(z, k)
            if (k + 1) % every == 0:
                if not np.all(np.isfinite(z)):
                    return np.array(rows), False
                rows.append(z)
    return np.array(rows), True


# ---- the forced response -------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Response:
    """Time response of M Ẍ + C Ẋ + K X = force · q(t), sampled every ``every`` steps.

    Attributes
    ----------
    t : ndarray (n_out,)
        Times [s].
    displacement : ndarray (n_out, n)
        X = (Δξ, Δκ, Δζ) [m].
    velocity : ndarray (n_out, n)
        Ẋ [m/s].
    acceleration : ndarray (n_out, n)
        Ẍ = M⁻¹(force q − C Ẋ − K X) [m/s²].
    q : ndarray (n_out,)
        The input at ``t`` (interpolated to the step grid) [m].
    method : str
        ``"exact"`` or ``"rk4"``.
    dt : float
        Step [s].
    every : int
        Steps between stored samples.
    steps : int
        Steps marched (fewer than asked when the state overflowed).
    lambda_max : float
        Largest real part of the eigenvalues of A [1/s]; > 0: the response grows without bound.
    success : bool
        False if the state overflowed or RK4's step lies outside its stability region.
    message : str
        What happened, in words.
    """

    t: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    q: np.ndarray
    method: str
    dt: float
    every: int
    steps: int
    lambda_max: float
    success: bool
    message: str

    @property
    def bounded(self) -> bool:
        """λ_max ≤ 0: the free response decays (the forced one stays bounded for bounded q)."""
        return self.lambda_max <= 0.0

    @property
    def state(self) -> np.ndarray:
        """z = (X, Ẋ), shape (n_out, 2n) [m, m/s]."""
        return np.hstack([self.displacement, self.velocity])


def simulate(M, C, K, force, q, q_rate: float, dt: float = 1e-6, method: str = "exact",
             x0=None, v0=None, every: int = 1, duration: float | None = None) -> Response:
    """March M Ẍ + C Ẋ + K X = force · q(t) from (x0, v0) at t = 0.

    With λ_max > 0 the linear response grows as e^{λ_max t} without bound (docs/model.md §9): the run
    still succeeds (``bounded`` is False and ``message`` says so) unless the state overflows to
    non-finite values, which stops the march, truncates the output to the last finite sample and
    sets ``success`` False. Nothing bounds the motion here (no unilateral contact).

    Parameters
    ----------
    M, C, K : array_like (n, n)
        Mass [kg], damping [N·s/m], stiffness [N/m] (e.g. :func:`solver.stability.system_matrices`).
    force : array_like (n,)
        Force per metre of excitation [N/m] (:func:`forcing_direction`).
    q : array_like (N,)
        Excitation samples at t_i = i / q_rate [m], N ≥ 2, linearly interpolated in between
        (first-order hold). For a periodic record use ``Excitation.q_closed`` to cover [0, T].
    q_rate : float
        Sampling rate of ``q`` [Hz].
    dt : float
        Step [s]. The exact method is exact for any Δt when every sample time of q is a step
        time (q_rate·Δt = 1/integer); otherwise q is interpolated to the step grid and held linear
        between step times, which smooths it.
    method : {"exact", "rk4"}
        Integrator (see the module docstring).
    x0, v0 : array_like (n,), optional
        Initial displacement [m] and velocity [m/s]; zero by default.
    every : int
        Store every ``every``-th step (the first stored sample is t = 0). Memory: 48·(steps/every)
        bytes per array for n = 3.
    duration : float, optional
        Time span [s], at most (N − 1)/q_rate (the default). The march takes
        ⌊duration/Δt⌋ steps (duration/Δt within 1e-9 of a whole number counts as whole).

    Returns
    -------
    Response
    """
    if method not in METHODS:
        raise InputError("method", method, f"one of {METHODS}")
    A, bvec = state_space(M, C, K, force)
    n = A.shape[0] // 2
    qs = _as_float_array("q", q)
    if qs.ndim != 1 or qs.size < 2 or not np.all(np.isfinite(qs)):
        raise InputError("q", f"array of shape {qs.shape}", "a 1-D finite array of ≥ 2 samples in m")
    rate = check_finite("q_rate", q_rate, 0.0, 1e12, lo_open=True, unit="Hz")
    h = check_finite("dt", dt, 0.0, 1.0, lo_open=True, unit="s")
    span = (qs.size - 1) / rate
    T = span if duration is None else check_finite(
        "duration", duration, 0.0, span * (1.0 + STEP_COUNT_RTOL), lo_open=True,
        unit="s (the span of q)")
    r = T / h
    steps = round(r) if abs(r - round(r)) <= STEP_COUNT_RTOL * max(r, 1.0) else math.floor(r)
    if not 1 <= steps <= MAX_STEPS:
        raise InputError("dt", dt, f"a step giving 1 to {MAX_STEPS:.0e} steps over {T:g} s "
                         f"({T / MAX_STEPS:.2g} s to {T:g} s)")
    if not isinstance(every, numbers.Integral) or isinstance(every, bool) or not 1 <= every <= steps:
        raise InputError("every", every, f"an integer in [1, {steps}]")
    every = int(every)
    x = np.zeros(n) if x0 is None else _vector("x0", x0, n)
    v = np.zeros(n) if v0 is None else _vector("v0", v0, n)
    z0 = np.concatenate([x, v])

    t_steps = np.arange(steps + 1) * h
    u = np.interp(t_steps, np.arange(qs.size) / rate, qs)
    # The modes' own eigenvalues: a free coordinate's double zero exactly (the bearing at rest),
    # where the dense eigenvalues of A read +1e-15 1/s and the verdict "UNSTABLE" against
    # `point`'s stable λ_max = 0.
    eig = eigenvalues(M, C, K)
    lam = float(eig.real.max())

    notes = []
    success = True
    if method == "exact":
        Phi, g0, g1 = discretise(A, bvec, h)
        Z, complete = run_exact(Phi, g0, g1, z0, u, every)
    else:
        Z, complete = run_rk4(A, bvec, z0, u, h, every)
        zh = eig[eig.real < 0.0] * h
        amp = np.abs(1.0 + zh + zh**2 / 2.0 + zh**3 / 6.0 + zh**4 / 24.0)
        if amp.size and amp.max() > 1.0:
            success = False
            worst = eig[eig.real < 0.0][int(np.argmax(amp))]
            notes.append(f"RK4 is numerically unstable at dt = {h:g} s: |R(λΔt)| = {amp.max():.3g} > 1 "
                         f"for the decaying mode λ = {worst:.4g} 1/s; the output is not the physical "
                         "response")
    u_out = u[: (Z.shape[0] - 1) * every + 1 : every]
    with np.errstate(over="ignore", invalid="ignore"):
        acc = Z @ A[n:].T + np.outer(u_out, bvec[n:])
    finite = np.all(np.isfinite(acc), axis=1)
    if not finite.all():
        # A finite state near the overflow threshold can still give an infinite Ẍ: cut there too.
        complete = False
        rows = int(np.argmin(finite))
        Z, acc, u_out = Z[:rows], acc[:rows], u_out[:rows]
    rows = Z.shape[0]
    done = max(rows - 1, 0) * every if not complete else steps
    if not complete:
        success = False
        notes.append(f"the state overflowed to non-finite values after t = {done * h:.6g} s "
                     f"(λ_max = {lam:+.4g} 1/s); output truncated to the last finite sample")
    elif lam > 0.0:
        notes.append(f"λ_max = {lam:+.4g} 1/s > 0: the linear response grows as e^(λ_max t) without "
                     f"bound (e-folding time {1.0 / lam:.3g} s, docs/model.md §9)")
    head = f"{'exact discretisation' if method == 'exact' else 'RK4'}: {done} of {steps} steps of {h:g} s"
    return Response(
        t=t_steps[: rows * every : every], displacement=Z[:, :n].copy(),
        velocity=Z[:, n:].copy(), acceleration=acc, q=u_out, method=method, dt=h, every=every,
        steps=done, lambda_max=lam, success=success, message="; ".join([head, *notes]),
    )


# ---- validation helpers --------------------------------------------------------------------------
def _as_float_array(name: str, value) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, value, "an array of numbers") from None


def _square(name: str, value, n: int | None = None) -> np.ndarray:
    a = _as_float_array(name, value)
    ok = a.ndim == 2 and a.shape[0] == a.shape[1] and a.shape[0] >= 1 and (n is None or a.shape[0] == n)
    if not ok:
        want = f"({n}, {n})" if n is not None else "(n, n)"
        raise InputError(name, f"array of shape {a.shape}", f"a square matrix of shape {want}")
    if not np.all(np.isfinite(a)):
        raise InputError(name, "array with non-finite entries", "finite entries")
    return np.ascontiguousarray(a, dtype=np.float64)


def _vector(name: str, value, n: int) -> np.ndarray:
    a = _as_float_array(name, value)
    if a.shape != (n,):
        raise InputError(name, f"array of shape {a.shape}", f"shape ({n},)")
    if not np.all(np.isfinite(a)):
        raise InputError(name, a.tolist(), "finite entries")
    return np.ascontiguousarray(a, dtype=np.float64)


def _kernel_args(matrix, vectors, z0, u, every, names):
    """Validate and coerce the kernel arguments to contiguous float64 (numba compiles one type)."""
    Mx = _square("matrix", matrix)
    m = Mx.shape[0]
    vecs = tuple(_vector(nm, v, m) for nm, v in zip(names, vectors, strict=True))
    z = _vector("z0", z0, m)
    uu = _as_float_array("u", u)
    if uu.ndim != 1 or uu.size < 2 or not np.all(np.isfinite(uu)):
        raise InputError("u", f"array of shape {uu.shape}", "a 1-D finite array of ≥ 2 step inputs")
    if not isinstance(every, numbers.Integral) or isinstance(every, bool) or not 1 <= every < uu.size:
        raise InputError("every", every, f"an integer in [1, {uu.size - 1}]")
    return (Mx, *vecs, z, np.ascontiguousarray(uu, dtype=np.float64), int(every))


def _rows(u: np.ndarray, every: int) -> int:
    return (u.size - 1) // every + 1
