"""Run-time core of the wlbfmu bearing FMU: NumPy only, no solver, no SciPy.

This file is copied into every FMU's resources (under a module name unique to the FMU) and
imported by the pythonfmu slave script in the importing process. It must therefore import
nothing but the standard library and NumPy.

What it does per communication step (MODEL.md §7–§9):

1. interpolate the steady operating state (ε, φ, h_min, contact load, k_c, the 8 film
   coefficients, viscous friction) from the table built by ``wlbfmu build`` — monotone cubic
   (PCHIP) along load and along log(speed), so no overshoot between nodes;
2. assemble M, C, K of Eq. 31 and take the complex eigenvalues (λ_max, frequency);
3. advance the perturbation state (Δξ, Δκ, Δζ and their rates) over the step with the exact
   discretisation of the linear system (first-order hold of the excitation q(t) over sub-steps
   of at most one q sample), ``z⁺ = Φᵐ z + G u``.

Everything is SI. The cache makes a step with unchanged inputs and parameters cost two small
matrix-vector products.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "FIELDS", "BearingRuntime", "Excitation", "OperatingTable", "discretise", "eigen", "expm",
    "pchip_evaluate", "pchip_slopes", "system_matrices",
]

#: Table fields, in the order of the table's last axis.
FIELDS = (
    "eccentricity", "attitude", "h_min", "contact_load", "contact_fraction", "k_c",
    "k_xx", "k_xk", "k_kx", "k_kk", "b_xx", "b_xk", "b_kx", "b_kk", "viscous_friction",
)
#: Fields interpolated as log1p(x / scale): they span decades towards lift-off and are ≥ 0.
LOG_FIELDS = {"contact_load": 1e-3, "contact_fraction": 1e-9, "k_c": 1.0}
RPM = math.pi / 30.0
#: Tolerance [sample intervals] for a time to count as on the excitation's sample grid.
GRID_SNAP = 1e-6
#: Sub-step discretisations kept per operating point before the cache is cleared.
MAX_CACHED_STEPS = 256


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


# --- the operating table -------------------------------------------------------------------


@dataclass
class OperatingState:
    """Interpolated steady state at (W, n), SI."""

    values: dict
    load: float
    speed: float
    clamped: bool


class OperatingTable:
    """The (W, n) table of the steady solver, interpolated by PCHIP in (W, ln ω).

    Parameters
    ----------
    loads : ndarray (nL,)
        W nodes [N], rising.
    speeds : ndarray (nS,)
        ω nodes [rad/s], rising, > 0.
    data : ndarray (nL, nS, len(FIELDS))
    meta : dict
        Build metadata (configuration, units, defaults of the dynamics).
    """

    def __init__(self, loads, speeds, data, meta) -> None:
        self.loads = np.asarray(loads, float)
        self.speeds = np.asarray(speeds, float)
        self.meta = dict(meta)
        raw = np.array(data, float)
        if raw.shape != (self.loads.size, self.speeds.size, len(FIELDS)):
            raise ValueError(f"table data has shape {raw.shape}, expected "
                             f"({self.loads.size}, {self.speeds.size}, {len(FIELDS)})")
        if not np.isfinite(raw).all():
            raise ValueError("table data has non-finite entries")
        self._u = np.log(self.speeds)
        self._t = raw.copy()
        for name, scale in LOG_FIELDS.items():
            j = FIELDS.index(name)
            self._t[..., j] = np.log1p(np.maximum(raw[..., j], 0.0) / scale)
        self._dload = pchip_slopes(self.loads, self._t)  # (nL, nS, F)

    @classmethod
    def from_npz(cls, path) -> OperatingTable:
        """Read a table written by ``wlbfmu.table.save_table`` (no pickle)."""
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            fields = tuple(meta.get("fields", FIELDS))
            if fields != FIELDS:
                raise ValueError(f"table fields {fields} do not match the runtime's {FIELDS}")
            return cls(z["loads"], z["speeds"], z["data"], meta)

    @property
    def load_range(self) -> tuple[float, float]:
        return float(self.loads[0]), float(self.loads[-1])

    @property
    def speed_range(self) -> tuple[float, float]:
        return float(self.speeds[0]), float(self.speeds[-1])

    def evaluate(self, load: float, speed: float) -> OperatingState:
        """Interpolated state at (W [N], ω [rad/s]); outside the table, at the nearest edge."""
        w = min(max(load, self.loads[0]), self.loads[-1])
        s = min(max(speed, self.speeds[0]), self.speeds[-1])
        clamped = (w != load) or (s != speed)
        along = pchip_evaluate(self.loads, self._t, self._dload, w)  # (nS, F)
        t = pchip_evaluate(self._u, along, pchip_slopes(self._u, along), math.log(s))
        values = {}
        for j, name in enumerate(FIELDS):
            v = float(t[j])
            if name in LOG_FIELDS:
                v = LOG_FIELDS[name] * math.expm1(v)
            values[name] = v
        return OperatingState(values, w, s, clamped)


# --- the 3-DOF model ---------------------------------------------------------------------------


def system_matrices(k, b, kc, phi, mj, mb, ks, delta, mu):
    """M, C, K of Eq. 31 (MODEL.md §7); c_s = 2 δ sqrt(k_s m_b)."""
    c, s = math.cos(phi), math.sin(phi)
    cs = 2.0 * delta * math.sqrt(ks * mb)
    M = np.diag([mj, mj, mb])
    C = np.array([[b[0][0], b[0][1], 0.0], [b[1][0], b[1][1], 0.0], [0.0, 0.0, cs]])
    K = np.array([
        [k[0][0] + kc * c, k[0][1], kc * c],
        [k[1][0] + kc * s + mu * kc * c, k[1][1], kc * s + mu * kc * c],
        [-kc * c, 0.0, ks - kc * c],
    ])
    return M, C, K


def forcing(kc, phi, mu):
    """Force per metre of q on (ξ, κ, ζ): k_c (−cosφ, −(sinφ + μ_c cosφ), cosφ) (MODEL.md §7)."""
    c, s = math.cos(phi), math.sin(phi)
    return kc * np.array([-c, -(s + mu * c), c])


def eigen(M, C, K):
    """(eigenvalues sorted by −Re then −Im, λ_max [1/s], frequency of the least-stable mode [Hz])."""
    n = M.shape[0]
    Minv = np.diag(1.0 / np.diag(M))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    tau = np.linalg.eigvals(A)
    tau = tau[np.lexsort((-tau.imag, -tau.real))]
    return tau, float(tau.real[0]), abs(float(tau.imag[0])) / (2 * math.pi)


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
    d[half:n] = 1.0 / h  # velocities in units of displacement per step
    E = np.zeros((n + 2, n + 2))
    E[:n, :n] = A * h
    E[:n, n] = b * h
    E[n, n + 1] = 1.0
    F = expm(E * d[None, :] / d[:, None])
    F = F * d[:, None] / d[None, :]
    return F[:n, :n], F[:n, n], F[:n, n + 1]


# --- the asperity excitation (MODEL.md §8), the same construction as solver.excitation -------


class Excitation:
    """q(t) from the FRA PSD, periodic with the record length; seeded, reproducible.

    Lines at k/T, k = 1 … N/2 − 1, amplitude sqrt(2 ∫_cell S dΩ) (closed form), random phases
    from ``numpy.random.default_rng(seed)``; Ω in Hz **[A]**.
    """

    def __init__(self, seed: int = 0, duration: float = 2.0, rate: float = 10e3, gamma1: float = 0.25,
                 roughness_coefficient: float = 5.0e-14, cutoff: float = 5000.0) -> None:
        n = round(rate * duration)
        if n < 4 or abs(n - rate * duration) > 1e-6 * n:
            raise ValueError(f"excitation: rate·duration = {rate * duration!r} must be a whole number ≥ 4")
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


# --- the stepping model ------------------------------------------------------------------------


class BearingRuntime:
    """The bearing at run time: inputs (W, n), dynamics parameters, state, outputs.

    Parameters
    ----------
    table : OperatingTable
    """

    def __init__(self, table: OperatingTable) -> None:
        self.table = table
        self.z = np.zeros(6)
        self._key = None
        self._step_cache: dict = {}
        self.excitation: Excitation | None = None
        self._exc_key = None

    # -- operating state and modes ---------------------------------------------------------------
    def prepare(self, load: float, speed: float, mj: float, mb: float, ks: float, delta: float,
                mu: float, tolerance: float = 0.0) -> dict:
        """Interpolate, assemble and analyse at (W [N], ω [rad/s]); cached on its arguments.

        ``tolerance`` [-]: keep the cached operating point while W and ω each stay within this
        relative distance of the point it was computed at (the dynamics parameters must match
        exactly). Sensor noise then does not force a new interpolation, eigen-analysis and
        discretisation at every step; 0 recomputes on any change.
        """
        key = (load, speed, mj, mb, ks, delta, mu)
        if key == self._key:
            return self._op
        if (tolerance > 0.0 and self._key is not None and key[2:] == self._key[2:]
                and abs(load - self._key[0]) <= tolerance * abs(self._key[0])
                and abs(speed - self._key[1]) <= tolerance * abs(self._key[1])):
            return self._op
        st = self.table.evaluate(load, speed)
        v = st.values
        k = ((v["k_xx"], v["k_xk"]), (v["k_kx"], v["k_kk"]))
        b = ((v["b_xx"], v["b_xk"]), (v["b_kx"], v["b_kk"]))
        kc, phi = max(v["k_c"], 0.0), v["attitude"]
        M, C, K = system_matrices(k, b, kc, phi, mj, mb, ks, delta, mu)
        tau, lam, freq = eigen(M, C, K)
        Minv = 1.0 / np.diag(M)
        A = np.zeros((6, 6))
        A[:3, 3:] = np.eye(3)
        A[3:, :3] = -Minv[:, None] * K
        A[3:, 3:] = -Minv[:, None] * C
        f = forcing(kc, phi, mu)
        bvec = np.concatenate([np.zeros(3), Minv * f])
        # accelerations: a = M⁻¹ (f q − K x − C v) = A[3:] z + b[3:] q
        self._op = {"state": st, "M": M, "C": C, "K": K, "f": f, "A": A, "b": bvec, "Minv": Minv,
                    "eigenvalues": tau, "lambda_max": lam, "frequency": freq,
                    "acc": A[3:].copy(), "acc_q": bvec[3:].copy()}
        self._key = key
        self._step_cache = {}
        return self._op

    def excitation_for(self, seed: int, duration: float) -> Excitation:
        """The q(t) record for (seed, duration), built once per change."""
        key = (int(seed), float(duration))
        if key != self._exc_key:
            self.excitation = Excitation(seed=int(seed), duration=float(duration))
            self._exc_key = key
        return self.excitation

    # -- stepping ----------------------------------------------------------------------------------
    def _segment(self, h: float):
        """(Φ, Γ0, Γ1) of one sub-step of length h [s] (cached per operating point)."""
        key = ("seg", h)
        cached = self._step_cache.get(key)
        if cached is None:
            if len(self._step_cache) > MAX_CACHED_STEPS:
                self._step_cache.clear()
            cached = discretise(self._op["A"], self._op["b"], h)
            self._step_cache[key] = cached
        return cached

    def _propagator(self, H: float, m: int):
        """(Φᵐ, G) for m equal sub-steps of H/m: z_m = Φᵐ z_0 + G [u_0 … u_m].

        Segment k contributes Φ^{m−1−k} ((Γ0 − Γ1) u_k + Γ1 u_{k+1}), so column j of G is
        Φ^{m−1−j}(Γ0 − Γ1) + Φ^{m−j} Γ1 (each term where its index is valid). The powers
        Φ⁰ … Φ^{m−1} come from log2(m) batched products (doubling).
        """
        key = ("uniform", H, m)
        cached = self._step_cache.get(key)
        if cached is not None:
            return cached
        Phi, G0, G1 = self._segment(H / m)
        powers = np.empty((m, 6, 6))
        powers[0] = np.eye(6)
        have, block = 1, Phi
        while have < m:
            take = min(have, m - have)
            powers[have:have + take] = powers[:take] @ block
            have += take
            block = block @ block
        X = powers @ (G0 - G1)  # (m, 6): Φ^p (Γ0 − Γ1)
        Y = powers @ G1  # (m, 6): Φ^p Γ1
        G = np.zeros((6, m + 1))
        G[:, :m] += X[::-1].T  # j = 0 … m−1 ← p = m−1−j
        G[:, 1:] += Y[::-1].T  # j = 1 … m ← p = m−j
        P = powers[m - 1] @ Phi
        self._step_cache[key] = (P, G)
        return P, G

    def advance(self, t: float, H: float, q_scale: float) -> float:
        """Advance the state over [t, t + H] [s]; returns q(t + H) [m] (0 when off).

        q(t) is linear between its samples, so the step is split at the sample times inside it
        and every piece is integrated exactly (first-order hold). When the step starts and ends
        on the sample grid (the usual fixed-step case) the pieces are equal and one cached
        product does the whole step.
        """
        exc = self.excitation
        if exc is None or q_scale == 0.0:
            P, _ = self._propagator(H, 1)
            self.z = P @ self.z
            return 0.0
        a, b = t * exc.rate, (t + H) * exc.rate  # step ends in sample units
        ra, rb = round(a), round(b)
        if abs(a - ra) < GRID_SNAP and abs(b - rb) < GRID_SNAP and rb > ra:
            # on the sample grid: equal pieces of one sample, one cached product
            P, G = self._propagator(H, rb - ra)
            u = q_scale * exc.samples(ra, rb - ra + 1)
            self.z = P @ self.z + G @ u
            return float(u[-1])
        k0 = math.floor(a + GRID_SNAP) + 1
        k1 = math.ceil(b - GRID_SNAP) - 1
        inner = np.arange(k0, k1 + 1) / exc.rate if k1 >= k0 else np.empty(0)
        times = np.concatenate([[t], inner, [t + H]])
        u = q_scale * exc.at(times)
        for i in range(times.size - 1):
            Phi, G0, G1 = self._segment(float(times[i + 1] - times[i]))
            self.z = Phi @ self.z + G0 * u[i] + G1 * (u[i + 1] - u[i])
        return float(u[-1])

    def outputs(self, q: float) -> list[float]:
        """x, v, a of (ξ, κ, ζ) [m, m/s, m/s²] from the state and the current q, as 9 floats."""
        op = self._op
        return [*self.z.tolist(), *(op["acc"] @ self.z + op["acc_q"] * q).tolist()]

    def saturate(self, bound: float) -> float:
        """Scale the state so that no displacement exceeds ``bound`` [m].

        Returns the peak displacement before scaling as a fraction of ``bound`` (> 1: it was
        saturated).
        """
        x0, x1, x2 = self.z[:3].tolist()
        peak = max(abs(x0), abs(x1), abs(x2))
        if peak > bound:
            self.z = self.z * (bound / peak)
        return peak / bound
