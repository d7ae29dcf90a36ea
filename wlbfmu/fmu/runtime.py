"""Run-time core of the wlbfmu bearing FMU: NumPy only, no solver, no SciPy.

This file is copied into every FMU's resources (under a module name unique to the FMU) and
imported by the pythonfmu slave script in the importing process. It must therefore import
nothing but the standard library, NumPy and its siblings, copied the same way:
:mod:`wlbfmu.fmu.numerics` (PCHIP, expm, FOH discretisation, the excitation),
:mod:`wlbfmu.fmu.operating` (the table) and :mod:`wlbfmu.fmu.model` (Eq. 31, an analysed point).

What it does per communication step (the 3-DOF model of Eq. 31, driven by the asperity excitation):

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

import importlib
import math

import numpy as np

# The siblings are named like this module (``wlbfmu.fmu.numerics`` here, ``<module>_numerics``
# inside an FMU), so that FMUs of different names never share them.
_PREFIX = __name__.rpartition("runtime")[0]
_numerics = importlib.import_module(_PREFIX + "numerics")
_operating = importlib.import_module(_PREFIX + "operating")
_model = importlib.import_module(_PREFIX + "model")
Excitation = _numerics.Excitation
discretise = _numerics.discretise
expm = _numerics.expm
pchip_evaluate = _numerics.pchip_evaluate
pchip_slopes = _numerics.pchip_slopes
_power = _numerics.power
FIELDS = _operating.FIELDS
LOG_FIELDS = _operating.LOG_FIELDS
OperatingState = _operating.OperatingState
RuntimeTable = _operating.RuntimeTable
ALGEBRAIC = _model.ALGEBRAIC
COUPLINGS = _model.COUPLINGS
Point = _model.Point
analyse = _model.analyse
contact_block = _model.contact_block
eigen = _model.eigen
forcing = _model.forcing
system_matrices = _model.system_matrices

__all__ = [
    "ALGEBRAIC",
    "COUPLINGS",
    "FIELDS",
    "BearingRuntime",
    "Excitation",
    "Point",
    "RuntimeTable",
    "analyse",
    "contact_block",
    "discretise",
    "eigen",
    "expm",
    "forcing",
    "pchip_evaluate",
    "pchip_slopes",
    "system_matrices",
]

RPM = math.pi / 30.0
#: Tolerance [sample intervals] for a time to count as on the excitation's sample grid ...
GRID_SNAP = 1e-6
#: ... or, far from t = 0, this fraction of the time itself: the slave's tolerance on the
#: communication point (its TIME_SNAP). A master that sums its steps (t += h) is 1e-4 samples off
#: the grid after 20 000 steps of 1 ms from t = 1000 s; off the grid, every step built a
#: propagator of its own (110 µs a step against 18 µs).
GRID_SNAP_REL = 1e-9


def _on_sample(x: float) -> tuple[int, bool]:
    """(nearest sample index, whether ``x`` [samples] counts as on it)."""
    k = round(x)
    return k, abs(x - k) < max(GRID_SNAP, GRID_SNAP_REL * abs(x))
#: Floats of cached discretisations kept per operating point before the cache is cleared
#: (4e6 floats = 32 MB: a few whole-period propagators of a 2 s, 10 kHz record).
MAX_CACHED_FLOATS = 4_000_000
#: Longest single exponential [s]: expm(A·h) of the stiff SI system loses the decay to round-off
#: (NaN) near h = 1e6 s; longer free motion is Φ(h)ᵏ by squaring.
SEGMENT_MAX = 1.0
#: Analysed operating points shared by the instances of one process, {(table, key): Point}
#: (a Point is never modified): a new instance at the start point, or instances driven alike,
#: interpolate and solve the eigenproblem once.
_POINTS: dict = {}
MAX_SHARED_POINTS = 256
#: Growth allowed over one chunk of an unstable step, as λ_max·h [-]: e^20 ≈ 5e8 times the
#: saturation bound stays far from overflow, and the motion is saturated after every chunk.
CHUNK_GROWTH = 20.0
#: What one memoised forced part of a fused step (a 9-vector, a float, a tuple and a dict slot,
#: about 300 bytes) counts against MAX_CACHED_FLOATS: 2000 of them for 1 ms steps through a 2 s,
#: 10 kHz record (0.6 MB); past the budget steps are not memoised until the cache is cleared.
FORCED_FLOATS = 40
#: Chunks of an unstable step actually integrated; beyond this the saturated (non-physical)
#: motion's phase is not tracked: the step integrates one chunk, then its last MAX_CHUNKS chunks.
MAX_CHUNKS = 64


class BearingRuntime:
    """The bearing at run time: inputs (W, n), dynamics parameters, state, outputs.

    Parameters
    ----------
    table : RuntimeTable
    """

    def __init__(self, table: RuntimeTable) -> None:
        self.table = table
        self.z = np.zeros(6)
        self._key = None
        self.excitation: Excitation | None = None
        self._exc_key = None
        self._clear_cache()

    # -- operating state and modes ---------------------------------------------------------------
    def prepare(self, load: float, speed: float, mj: float, mb: float, ks: float, delta: float,
                mu: float, tolerance: float = 0.0, hold: bool = True) -> Point:
        """Interpolate, assemble and analyse at (W [N], ω [rad/s]); cached on its arguments.

        ``tolerance`` [-]: keep the cached operating point while W and ω each stay within this
        relative distance of the point it was computed at (the dynamics parameters must match
        exactly), and on the same side of the table's edge. Sensor noise then does not force a
        new interpolation, eigen-analysis and discretisation at every step; 0 recomputes on any
        change. (Held across the edge, inputs that left the table read ``out_of_range`` false.)
        ``hold=False`` evaluates a point without making it the held one (reading outputs must
        not change the next step).
        """
        key = (load, speed, mj, mb, ks, delta, mu)
        if key == self._key:
            return self._op
        if (tolerance > 0.0 and self._key is not None and key[2:] == self._key[2:]
                and abs(load - self._key[0]) <= tolerance * abs(self._key[0])
                and abs(speed - self._key[1]) <= tolerance * abs(self._key[1])
                and self.table.contains(load, speed) != self._op.state.clamped):
            return self._op
        previous = getattr(self, "_op", None)
        shared = (self.table, key)
        point = _POINTS.get(shared)
        if point is None:
            if len(_POINTS) >= MAX_SHARED_POINTS:
                _POINTS.clear()
            point = _POINTS[shared] = analyse(self.table, load, speed, mj, mb, ks, delta, mu)
        self._op = point
        if not hold:
            op, self._op = self._op, previous
            return op
        self._key = key
        self._clear_cache()
        return self._op

    @property
    def held_point(self) -> Point:
        """The held operating point (the last :meth:`prepare` with ``hold``)."""
        return self._op

    @property
    def held(self) -> tuple | None:
        """The arguments of the held operating point (None before the first), for the FMU state."""
        return self._key

    def hold(self, key) -> None:
        """Make ``key`` (from :attr:`held`) the held operating point again: exact, it is recomputed."""
        if key is None:
            self._key = None
            return
        key = tuple(float(x) for x in key)
        if key != self._key:
            self.prepare(*key)

    def excitation_for(self, seed: int, duration: float) -> Excitation:
        """The q(t) record for (seed, duration), built once per change."""
        key = (int(seed), float(duration))
        if key != self._exc_key:
            self.excitation = Excitation(seed=int(seed), duration=float(duration))
            self._exc_key = key
            self._clear_cache()  # the fused steps' forced responses are of the old record
        return self.excitation

    # -- stepping ----------------------------------------------------------------------------------
    def _clear_cache(self) -> None:
        self._step_cache: dict = {}
        self._fused: dict = {}  # {m: fused step of m samples}, entries of _step_cache looked up fast
        self._cache_floats = 0

    def _cache(self, key, make):
        """Cached discretisation ``make()`` under ``key``; the cache is bounded in floats."""
        cached = self._step_cache.get(key)
        if cached is None:
            cached = make()
            size = sum(np.size(a) for a in cached)
            if self._cache_floats + size > MAX_CACHED_FLOATS:
                self._clear_cache()
            self._step_cache[key] = cached
            self._cache_floats += size
        return cached

    def _segment(self, h: float):
        """(Φ, Γ0, Γ1) of one sub-step of length h [s] (cached per operating point)."""
        return self._cache(("seg", h), lambda: discretise(self._op.A, self._op.b, h))

    def _propagator(self, H: float, m: int):
        """(Φᵐ, G) for m equal sub-steps of H/m: z_m = Φᵐ z_0 + G [u_0 … u_m].

        Segment k contributes Φ^{m−1−k} ((Γ0 − Γ1) u_k + Γ1 u_{k+1}), so column j of G is
        Φ^{m−1−j}(Γ0 − Γ1) + Φ^{m−j} Γ1 (each term where its index is valid). The powers
        Φ⁰ … Φ^{m−1} come from log2(m) batched products (doubling).
        """
        return self._cache(("uniform", H, m), lambda: self._make_propagator(H, m))

    def _make_propagator(self, H: float, m: int):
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
        return P, G

    def _on_grid(self, first: int, m: int, q_scale: float) -> float:
        """Advance over samples ``first`` … ``first + m`` of the excitation; returns the last u.

        At most one record period is batched at a time: whole periods repeat the same input, so
        k of them are z ← Pᵏ z + (I + P + … + P^{k−1}) c with c = G u_period, taken by doubling
        (memory bounded by one period whatever the step length).
        """
        exc = self.excitation
        n = exc.n
        if m <= n:  # the usual step: one cached product
            P, G = self._propagator(m / exc.rate, m)
            u = exc.samples(first, m + 1)
            self.z = P @ self.z + (G @ u) * q_scale
            return float(u[-1]) * q_scale
        k, r = divmod(m, n)
        if k:
            P, G = self._propagator(n / exc.rate, n)
            c = G @ (q_scale * exc.samples(first, n + 1))
            Pk, Sk = np.eye(6), np.zeros((6, 6))  # P^done and the sum of P^0 … P^(done−1)
            Pa, Sa = P, np.eye(6)  # the same for a = 2^j periods
            j = k
            while j:
                if j & 1:
                    Sk = Sk + Pk @ Sa
                    Pk = Pk @ Pa
                j >>= 1
                if j:
                    Sa = Sa + Pa @ Sa
                    Pa = Pa @ Pa
            self.z = Pk @ self.z + Sk @ c
            first += k * n
        if r:
            P, G = self._propagator(r / exc.rate, r)
            u = q_scale * exc.samples(first, r + 1)
            self.z = P @ self.z + G @ u
            return float(u[-1])
        return float(q_scale * exc.q[first % n])

    def _piece(self, t0: float, t1: float, q_scale: float) -> float:
        """Advance over [t0, t1] inside one sample interval (q linear): one FOH segment."""
        u0, u1 = q_scale * self.excitation.at(np.array([t0, t1]))
        if t1 > t0:
            Phi, G0, G1 = self._segment(t1 - t0)
            self.z = Phi @ self.z + G0 * u0 + G1 * (u1 - u0)
        return float(u1)

    def _advance_exact(self, t: float, H: float, q_scale: float) -> float:
        """Exact (FOH) advance over [t, t + H] without saturation; returns q(t + H) [m]."""
        exc = self.excitation
        if exc is None or q_scale == 0.0:
            k = max(1, math.ceil(H / SEGMENT_MAX))
            P, _ = self._propagator(H / k, 1)
            self.z = _power(P, k) @ self.z
            return 0.0
        a, b = t * exc.rate, (t + H) * exc.rate  # step ends in sample units
        (ra, a_on), (rb, b_on) = _on_sample(a), _on_sample(b)
        head_off, tail_off = not a_on, not b_on
        ka = math.ceil(a) if head_off else ra
        kb = math.floor(b) if tail_off else rb
        if kb < ka or (kb == ka and not (head_off and tail_off)):  # no sample strictly inside
            return self._piece(t, t + H, q_scale)
        # q(t) is linear between samples: an off-grid head, whole samples, an off-grid tail. With
        # both ends off the grid and ka == kb (e.g. [1.3, 2.6] samples) one sample lies inside:
        # a head and a tail, no whole sample.
        if head_off:
            self._piece(t, ka / exc.rate, q_scale)
        q = self._on_grid(ka, kb - ka, q_scale) if kb > ka else None
        if tail_off:
            q = self._piece(kb / exc.rate, t + H, q_scale)
        return q

    def advance(self, t: float, H: float, q_scale: float, bound: float = math.inf) -> tuple[float, float]:
        """Advance the state over [t, t + H] [s], bounded by ``bound`` [m].

        q(t) is linear between its samples, so the step is split at the sample times inside it
        and every piece is integrated exactly (first-order hold); whole samples are batched (one
        cached product per step on the sample grid, whole record periods in closed form). At an
        unstable operating point the step is cut into chunks of λ_max·h ≤ CHUNK_GROWTH and the
        motion saturated after each, so no step length overflows.

        Returns
        -------
        q : float
            q(t + H) [m] (0 when the excitation is off).
        peak : float
            Largest displacement reached at a chunk end, as a fraction of ``bound`` (> 1: it was
            saturated).
        """
        if t + H == t:  # the step does not move time
            return self.q_at(t, q_scale), self.peak(bound)
        lam = self._op.lambda_max
        chunks = max(1, math.ceil(min(lam * H / CHUNK_GROWTH, 1e15))) if lam > 0.0 else 1
        if chunks == 1 and H <= SEGMENT_MAX:  # the usual step (no overflow possible: not warned about)
            q = self._advance_exact(t, H, q_scale)
            return q, self.saturate(bound)
        with np.errstate(all="ignore"):  # a non-finite result is the caller's to refuse
            return self._advance_chunks(t, H, q_scale, bound, chunks)

    def _advance_chunks(self, t, H, q_scale, bound, chunks):
        if chunks == 1:
            q = self._advance_exact(t, H, q_scale)
            return q, self.saturate(bound)
        h = H / chunks
        starts = range(chunks)
        if chunks > MAX_CHUNKS:  # one chunk, then the last MAX_CHUNKS (see MAX_CHUNKS)
            starts = [0, *range(chunks - MAX_CHUNKS, chunks)]
        peak, q = 0.0, 0.0
        for i in starts:
            t0 = t + i * h
            t1 = t + H if i == chunks - 1 else t + (i + 1) * h
            q = self._advance_exact(t0, t1 - t0, q_scale)
            peak = max(peak, self.saturate(bound))
        return q, peak

    def step(self, t: float, H: float, q_scale: float, bound: float) -> tuple[list[float], float, float]:
        """:meth:`advance` then :meth:`outputs`: (x, v, a of ξ, κ, ζ as 9 floats, q, peak).

        The usual co-simulation step (excitation on, both ends on the sample grid, at most one
        record period, no chunking) is one fused product: the rows [I; acc] of the outputs are
        multiplied into the step's propagator once per operating point, so the state and the
        accelerations come out of ``P₉ z + G₉ u``. The excitation is periodic, so the forced part
        ``G₉ u`` of a step of m samples depends only on the sample it starts at: it is memoised
        per start (the same product, so bit-equal whether memoised or not), and from the second
        record period on the step is ``P₉ z + F[start]``.
        """
        exc = self.excitation
        op = self._op
        if exc is not None and q_scale != 0.0 and 0.0 < H <= SEGMENT_MAX and (
                op.lambda_max <= 0.0 or op.lambda_max * H <= CHUNK_GROWTH):
            (ra, a_on), (rb, b_on) = _on_sample(t * exc.rate), _on_sample((t + H) * exc.rate)
            m = rb - ra
            if a_on and b_on and 0 < m <= exc.n:
                fused = self._fused.get(m)
                if fused is None:
                    fused = self._fused[m] = self._cache(("fused", m), lambda: self._make_fused(m))
                P9, G9, forced = fused
                i = ra % exc.n
                f = forced.get(i)  # (G₉ u, q at the step's end) of a step from sample i
                if f is None:
                    u = exc.samples(ra, m + 1)
                    f = (G9 @ u, float(u[-1]))
                    if self._cache_floats < MAX_CACHED_FLOATS:
                        forced[i] = f
                        self._cache_floats += FORCED_FLOATS
                y = P9 @ self.z + (f[0] if q_scale == 1.0 else f[0] * q_scale)
                q = f[1] * q_scale
                self.z = y[:6]  # a view of this step's own vector: never written in place
                out = y.tolist()
                peak = max(abs(out[0]), abs(out[1]), abs(out[2])) / bound
                if peak <= 1.0:
                    return out, q, peak
                self.saturate(bound)
                return self.outputs(q), q, peak
        q, peak = self.advance(t, H, q_scale, bound)
        return self.outputs(q), q, peak

    def _make_fused(self, m: int):
        """(P₉, G₉, {start sample: memoised forced part}) of a step of m samples."""
        P, G = self._propagator(m / self.excitation.rate, m)
        op = self._op
        out = np.vstack([np.eye(6), op.acc])  # (9, 6): z and the accelerations
        G9 = out @ G
        G9[6:, -1] += op.acc_q  # + acc_q q with q = u_m
        return out @ P, G9, {}

    def q_at(self, t: float, q_scale: float) -> float:
        """q(t) of the current record times ``q_scale`` [m] (0 without a record)."""
        if self.excitation is None or q_scale == 0.0:
            return 0.0
        return float(q_scale * self.excitation.at(np.array([t]))[0])

    def peak(self, bound: float) -> float:
        """Largest displacement as a fraction of ``bound`` [-]."""
        return float(np.abs(self.z[:3]).max()) / bound

    def outputs(self, q: float, op: Point | None = None) -> list[float]:
        """x, v, a of (ξ, κ, ζ) [m, m/s, m/s²] from the state and the current q, as 9 floats
        (accelerations at ``op``, by default the held point)."""
        op = op or self._op
        return [*self.z.tolist(), *(op.acc @ self.z + op.acc_q * q).tolist()]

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
