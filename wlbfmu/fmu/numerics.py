"""Numerics of the FMU run time: PCHIP, the matrix exponential, the exact (first-order-hold)
discretisation and the asperity excitation q(t). NumPy only.

Copied into every FMU next to the run time (as ``<module>_numerics.py``) and imported by it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Excitation", "discretise", "expm", "pchip_evaluate", "pchip_slopes", "power"]

#: Velocity scaling of ``discretise`` uses at least this step [s]: 1/h overflows for h ≤ 1e-308.
SCALE_FLOOR = 1e-9


# --- monotone cubic interpolation (Fritsch–Butland / PCHIP, as scipy.interpolate) ---------


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """PCHIP derivatives at the nodes, along axis 0 of ``y`` (shape (n, ...))."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n = x.size
    shape = (-1,) + (1,) * (y.ndim - 1)
    h = np.diff(x).reshape(shape)
    m = np.diff(y, axis=0) / h
    if n == 2:
        return np.concatenate([m, m], axis=0)
    d = np.zeros_like(y)
    w1 = 2 * h[1:] + h[:-1]
    w2 = h[1:] + 2 * h[:-1]
    same = (np.sign(m[:-1]) * np.sign(m[1:])) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
    d[1:-1] = np.where(same, hm, 0.0)
    d[0] = _edge(h[0], h[1], m[0], m[1])
    d[-1] = _edge(h[-1], h[-2], m[-1], m[-2])
    return d


def _edge(h0, h1, m0, m1):
    """One-sided three-point end slope, kept shape-preserving (scipy's ``_edge_case``)."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    return np.where((np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3 * np.abs(m0)), 3 * m0, d)


def pchip_evaluate(x: np.ndarray, y: np.ndarray, d: np.ndarray, xq: float) -> np.ndarray:
    """Cubic Hermite value at ``xq`` (inside [x0, x_last]) from node values and slopes."""
    i = int(np.clip(np.searchsorted(x, xq) - 1, 0, x.size - 2))
    h = x[i + 1] - x[i]
    t = (xq - x[i]) / h
    t2, t3 = t * t, t * t * t
    return ((2 * t3 - 3 * t2 + 1) * y[i] + (t3 - 2 * t2 + t) * h * d[i]
            + (-2 * t3 + 3 * t2) * y[i + 1] + (t3 - t2) * h * d[i + 1])


# --- matrix exponential and the exact discretisation --------------------------------------

_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
           40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152


def expm(A: np.ndarray) -> np.ndarray:
    """exp(A) by scaling and squaring with the degree-13 Padé approximant (Higham 2005)."""
    A = np.asarray(A, float)
    n = A.shape[0]
    norm = float(np.abs(A).sum(axis=0).max())
    s = max(0, math.ceil(math.log2(norm / _THETA13))) if norm > _THETA13 else 0
    A = A / (2.0 ** s)
    b = _PADE13
    ident = np.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * ident)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * ident
    R = np.linalg.solve(V - U, V + U)
    for _ in range(s):
        R = R @ R
    return R


def discretise(A: np.ndarray, b: np.ndarray, h: float):
    """Φ, Γ0, Γ1 with z(t+h) = Φ z + Γ0 u(t) + Γ1 (u(t+h) − u(t)) for u linear over the step.

    One exponential of the Van Loan matrix [[A, b, 0], [0, 0, 1/h], [0, 0, 0]]·h. The velocity
    rows are scaled by h first (an exact similarity, z = D z̃ with D = diag(1, h⁻¹)): in SI the
    stiffness entries of A are ~1e7 times the others, and the scaled matrix keeps the small
    entries of Φ (∂x/∂v ≈ h) to relative round-off without a general balancing pass per step.
    """
    n = A.shape[0]
    half = n // 2
    d = np.ones(n + 2)
    d[half:n] = 1.0 / max(h, SCALE_FLOOR)  # velocities in displacement per step
    E = np.zeros((n + 2, n + 2))
    E[:n, :n] = A * h
    E[:n, n] = b * h
    E[n, n + 1] = 1.0
    F = expm(E * d[None, :] / d[:, None])
    F = F * d[:, None] / d[None, :]
    return F[:n, :n], F[:n, n], F[:n, n + 1]


def power(P: np.ndarray, k: int) -> np.ndarray:
    """Pᵏ by binary powering (k ≥ 1)."""
    result = None
    while True:
        if k & 1:
            result = P if result is None else result @ P
        k >>= 1
        if not k:
            return result
        P = P @ P


# --- the asperity excitation, the same construction as solver.excitation --------------------


#: Sample rate of the q(t) record [Hz] (Table 2's excitation up to its 5 kHz cut-off).
EXCITATION_RATE = 10e3


def record_problem(duration: float, rate: float = EXCITATION_RATE) -> str:
    """Why a q(t) record of ``duration`` [s] cannot be built ("" when it can): it must hold a
    whole number (≥ 4) of samples at ``rate`` [Hz]."""
    n = round(rate * duration)
    if n < 4 or abs(n - rate * duration) > 1e-6 * n:
        return (f"excitation_period = {duration!r} s is invalid: expected a whole number (at least 4) of "
                f"samples of {1e3 / rate:g} ms (rate · period = {rate * duration!r})")
    return ""


class Excitation:
    """q(t) from the FRA PSD, periodic with the record length; seeded, reproducible.

    Lines at k/T, k = 1 … N/2 − 1, amplitude sqrt(2 ∫_cell S dΩ) (closed form), random phases
    from ``numpy.random.default_rng(seed)``; Ω in Hz **[A]**.
    """

    def __init__(self, seed: int = 0, duration: float = 2.0, rate: float = EXCITATION_RATE,
                 gamma1: float = 0.25, roughness_coefficient: float = 5.0e-14,
                 cutoff: float = 5000.0) -> None:
        problem = record_problem(duration, rate)
        if problem:
            raise ValueError(problem)
        n = round(rate * duration)
        self.rate, self.duration, self.n = float(rate), float(duration), n
        T = n / rate
        k = np.arange(1, (n + 1) // 2)
        lo, hi = (k - 0.5) / T, (k + 0.5) / T
        amp = np.sqrt(2.0 * _band(lo, hi, gamma1, roughness_coefficient, cutoff))
        phases = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, k.size)
        spec = np.zeros(n // 2 + 1, complex)
        spec[k] = 0.5 * n * amp * np.exp(1j * phases)
        self.q = np.fft.irfft(spec, n)
        self._wrapped = np.concatenate([self.q, self.q])  # slices across the period end
        self.rms = float(np.sqrt(np.mean(self.q**2)))

    def samples(self, first: int, count: int) -> np.ndarray:
        """``count`` consecutive samples from sample index ``first`` (periodic) [m]."""
        i = first % self.n
        if count <= self.n:
            return self._wrapped[i:i + count]
        return self.q[(i + np.arange(count)) % self.n]

    def at(self, t: np.ndarray) -> np.ndarray:
        """q at times t [s] (linear between samples, periodic with the record) [m]."""
        x = (np.asarray(t, float) * self.rate) % self.n
        i = np.floor(x).astype(int)
        f = x - i
        return self.q[i % self.n] * (1 - f) + self.q[(i + 1) % self.n] * f


def _band(lo, hi, g, a, c):
    """∫_lo^hi γ A Ωc² / (Ω²(Ω² + Ωc²)) dΩ in closed form, arranged against cancellation."""
    return g * a * ((hi - lo) / (lo * hi) - (np.arctan(hi / c) - np.arctan(lo / c)) / c)
