"""Asperity contact: Kogut–Etsion single asperity and a Gaussian rough surface (docs/model.md §6).

Single asperity of summit radius β pressed by interference ω (Kogut & Etsion 2002/2003, the
paper's Eq. 10–15)::

    ω_c = (π K H / (2 E_c))² β,   K = 0.454 + 0.41 ν_B,   P_c = (π³/6) (K H)³ β² / E_c²

    ω/ω_c < 1            P = (4/3) E_c β^½ ω^{3/2}
    1 ≤ ω/ω_c < 6        P = 1.03 P_c (ω/ω_c)^1.425
    6 ≤ ω/ω_c < 110      P = 1.40 P_c (ω/ω_c)^1.263
    ω/ω_c ≥ 110          P = 2π β H ω

KE's fits are not exactly continuous at the bounds: the load jumps by +3.0 % at ω_c, +2.1 % at
6 ω_c and +10.6 % at 110 ω_c (the stiffness by −2.2 %, −11.0 %, −12.7 %). That is the published
model, kept as it is.

Rough surface (Greenwood–Williamson with Gaussian summit heights of standard deviation σ_s,
density D): at local separation h of the mean planes, with ω = z − h,

    p_c(h) = D ∫_0^∞ P(ω) φ_s(ω + h) dω            (contact pressure, Eq. 17)
    k(h)   = D ∫_0^∞ (dP/dω)(ω) φ_s(ω + h) dω      (contact stiffness per area, Eq. 18)

Both are tabulated once per configuration on a fine grid of h by Gauss–Legendre quadrature split
at the regime bounds. Because P jumps at the bounds, −dp_c/dh = k(h) + D Σ_b [P]_b φ_s(ω_b + h):
the table keeps the exact derivative −dp_c/dh (for Newton and for the Hermite interpolant) and
k(h) of Eq. 18 (for the reported contact stiffness k_c) separately.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .params import Bearing

__all__ = [
    "AsperityModel", "ContactTable", "asperity_load", "asperity_stiffness", "build_contact_table",
    "table_eval",
]

# Table span in units of σ_s: below H_LO the table extrapolates linearly (all summits deep in
# the fully plastic range, where p_c is linear in h); above H_HI the Gaussian tail (< 1e-14) is 0.
H_LO = -12.0
H_HI = 8.0
N_TABLE = 2001
_MAX_LOCAL = 100  # as MAX_LOCAL_ITERATIONS in _contact_jit
N_GAUSS = 8  # Gauss–Legendre points per panel of width σ_s/4; converged to < 1e-7 relative (tests)


@dataclass(frozen=True)
class AsperityModel:
    """Kogut–Etsion constants of one asperity.

    Attributes
    ----------
    radius : float
        β [m].
    modulus : float
        Composite modulus E_c [Pa].
    hardness : float
        H of the softer material [Pa].
    k_factor : float
        K = 0.454 + 0.41 ν (Eq. 15).
    ep1_bound, plastic_bound : float
        ω/ω_c bounds of the elastic-plastic ranges (6 and 110 in KE 2003).
    """

    radius: float
    modulus: float
    hardness: float
    k_factor: float
    ep1_bound: float = 6.0
    plastic_bound: float = 110.0

    @classmethod
    def from_bearing(cls, bearing: Bearing) -> AsperityModel:
        """Constants from a configuration (E_c from bush and journal, ν from the bush)."""
        return cls(
            radius=bearing.surface.asperity_radius,
            modulus=bearing.composite_modulus,
            hardness=bearing.bush.hardness,
            k_factor=0.454 + 0.41 * bearing.bush.poisson,
            ep1_bound=bearing.contact.ep1_bound,
            plastic_bound=bearing.contact.plastic_bound,
        )

    @property
    def critical_interference(self) -> float:
        """ω_c [m] (Eq. 14)."""
        return (math.pi * self.k_factor * self.hardness / (2.0 * self.modulus)) ** 2 * self.radius

    @property
    def critical_load(self) -> float:
        """P_c [N]."""
        kh = self.k_factor * self.hardness
        return math.pi**3 / 6.0 * kh**3 * self.radius**2 / self.modulus**2

    @property
    def bounds(self) -> tuple[float, float, float]:
        """Regime bounds in interference [m]."""
        wc = self.critical_interference
        return wc, self.ep1_bound * wc, self.plastic_bound * wc


def asperity_load(omega: np.ndarray, m: AsperityModel) -> np.ndarray:
    """Kogut–Etsion load of one asperity.

    Parameters
    ----------
    omega : array_like
        Interference ω [m]; ω ≤ 0 gives 0.
    m : AsperityModel

    Returns
    -------
    ndarray
        Load P [N].
    """
    w = np.maximum(np.asarray(omega, dtype=float), 0.0)
    wc = m.critical_interference
    x = w / wc
    pc = m.critical_load
    return np.select(
        [x < 1.0, x < m.ep1_bound, x < m.plastic_bound],
        [4.0 / 3.0 * m.modulus * np.sqrt(m.radius) * w**1.5,
         1.03 * pc * x**1.425,
         1.40 * pc * x**1.263],
        2.0 * math.pi * m.radius * m.hardness * w,
    )


def asperity_stiffness(omega: np.ndarray, m: AsperityModel) -> np.ndarray:
    """Kogut–Etsion stiffness dP/dω of one asperity (Eq. 10–13) [N/m]."""
    w = np.maximum(np.asarray(omega, dtype=float), 0.0)
    x = w / m.critical_interference
    s = 2.0 / 3.0 * math.pi * m.k_factor * m.hardness * m.radius  # = P_c / ω_c
    return np.select(
        [x < 1.0, x < m.ep1_bound, x < m.plastic_bound],
        [2.0 * m.modulus * np.sqrt(m.radius) * np.sqrt(w),
         s * 1.03 * 1.425 * x**0.425,
         s * 1.40 * 1.263 * x**0.263],
        2.0 * math.pi * m.radius * m.hardness,
    )


@dataclass(frozen=True, eq=False)
class ContactTable:
    """Tabulated rough-surface contact on a uniform grid of separation h.

    Attributes
    ----------
    h0, dh : float
        First node and spacing of the h grid [m].
    pressure : ndarray
        p_c at the nodes [Pa].
    slope : ndarray
        dp_c/dh at the nodes [Pa/m] (exact, includes the KE load jumps).
    stiffness : ndarray
        k(h) of Eq. 18 at the nodes [Pa/m] (≥ 0).
    active : bool
        False for a smooth surface (no contact at all).
    """

    h0: float
    dh: float
    pressure: np.ndarray
    slope: np.ndarray
    stiffness: np.ndarray
    active: bool

    @property
    def h_end(self) -> float:
        """Largest tabulated separation [m]; p_c = 0 beyond."""
        return self.h0 + self.dh * (self.pressure.size - 1)


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def _quadrature_nodes(m: AsperityModel, sigma_s: float, w_max: float,
                      panel: float, n_gauss: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes on [0, w_max], split at the KE bounds, panels ≤ ``panel`` wide."""
    xg, wg = _gauss(n_gauss)
    cuts = [0.0, *[b for b in m.bounds if b < w_max], w_max]
    nodes, weights = [], []
    for lo, hi in itertools.pairwise(cuts):
        if lo == 0.0:
            # Elastic range: P ~ ω^{3/2}, dP/dω ~ ω^{1/2}. The substitution ω = hi·t² makes both
            # smooth in t, so Gauss–Legendre converges fast despite the root at ω = 0.
            t, wt = _gauss(2 * n_gauss)
            nodes.append(hi * t * t)
            weights.append(2.0 * hi * t * wt)
            continue
        n_pan = max(1, math.ceil((hi - lo) / panel))
        edges = np.linspace(lo, hi, n_pan + 1)
        for a, b in itertools.pairwise(edges):
            nodes.append(a + (b - a) * xg)
            weights.append((b - a) * wg)
    return np.concatenate(nodes), np.concatenate(weights)


def rough_surface_integrals(h: np.ndarray, m: AsperityModel, sigma_s: float, density: float,
                            n_gauss: int = N_GAUSS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact pressure, its exact h-derivative and the Eq. 18 stiffness by quadrature.

    The interference axis ω is split at the regime bounds (where P has kinks and jumps) and into
    panels no wider than σ_s/4 (the Gaussian's scale), each with ``n_gauss`` Gauss–Legendre points.

    Parameters
    ----------
    h : ndarray
        Separations [m].
    m : AsperityModel
    sigma_s : float
        Summit-height standard deviation [m].
    density : float
        Summit density D [1/m²].
    n_gauss : int
        Gauss–Legendre points per panel.

    Returns
    -------
    p, dp_dh, k : ndarray
        [Pa], [Pa/m], [Pa/m].
    """
    h = np.atleast_1d(np.asarray(h, dtype=float))
    span = 8.5 * sigma_s
    w_max = max(float(np.max(-h)) + span, span)
    w, wq = _quadrature_nodes(m, sigma_s, w_max, 0.25 * sigma_s, n_gauss)
    z = (w[None, :] + h[:, None]) / sigma_s
    phi = np.exp(-0.5 * z * z) * (density / (sigma_s * math.sqrt(2.0 * math.pi)))
    load = wq * asperity_load(w, m)
    p = phi @ load
    # d/dh φ_s(ω + h) = −(ω + h)/σ_s² φ_s: differentiating the Gaussian, not P, keeps the jumps.
    dp = (phi * (-z / sigma_s)) @ load
    k = phi @ (wq * asperity_stiffness(w, m))
    return p, dp, k


def build_contact_table(bearing: Bearing, n: int = N_TABLE) -> ContactTable:
    """Tabulate the rough-surface contact of a configuration (cached per material set).

    The table depends only on the surface, bush, journal and KE settings, so sweeps over load,
    speed or geometry share one; its arrays are read-only.

    Parameters
    ----------
    bearing : Bearing
    n : int
        Table nodes between H_LO σ_s and H_HI σ_s.

    Returns
    -------
    ContactTable
        Inactive (all zeros) for a smooth surface or zero summit density.
    """
    if n < 16:
        raise InputError("n", n, "at least 16 table nodes")
    return _table(bearing.surface, bearing.bush, bearing.journal, bearing.contact, n)


@functools.lru_cache(maxsize=32)
def _table(surface, bush, journal, contact, n: int) -> ContactTable:
    bearing = Bearing(surface=surface, bush=bush, journal=journal, contact=contact)
    s = bearing.surface
    if s.smooth or s.asperity_density == 0.0:
        z = np.zeros(2)
        return ContactTable(0.0, 1.0, z, z.copy(), z.copy(), active=False)
    sigma_s = s.summit_std_ratio * s.roughness
    h = np.linspace(H_LO * sigma_s, H_HI * sigma_s, n)
    p, dp, k = rough_surface_integrals(h, AsperityModel.from_bearing(bearing), sigma_s, s.asperity_density)
    # Above H_HI the pressure is below 1e-14 of its H=0 value: pin the last node to 0 so the
    # interpolant meets the zero beyond it continuously.
    p[-1] = 0.0
    dp[-1] = 0.0
    k[-1] = 0.0
    for a in (p, dp, k):
        a.flags.writeable = False
    return ContactTable(float(h[0]), float(h[1] - h[0]), p, dp, k, active=True)


def table_eval(table: ContactTable, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate the contact table (pure-NumPy twin of the kernel in ``_contact_jit``).

    Cubic Hermite on (p_c, dp_c/dh) inside the table, linear extrapolation below it, zero above.

    Parameters
    ----------
    table : ContactTable
    h : array_like
        Separation [m].

    Returns
    -------
    p : ndarray
        Contact pressure [Pa].
    dp : ndarray
        Its derivative dp_c/dh [Pa/m] (of the interpolant, exactly).
    k : ndarray
        Eq. 18 stiffness per area [Pa/m] (linear interpolation).
    """
    h = np.asarray(h, dtype=float)
    if not table.active:
        z = np.zeros_like(h)
        return z, z.copy(), z.copy()
    n = table.pressure.size
    s = (h - table.h0) / table.dh
    touching = s < n - 1
    if h.ndim and not touching.all():
        # Above the table all three are 0: evaluate only where the asperities can touch (a
        # small part of the bore at most points, and the film integrals ask on 8 points per cell).
        out = tuple(np.zeros_like(h) for _ in range(3))
        if touching.any():
            for o, v in zip(out, table_eval(table, h[touching]), strict=True):
                o[touching] = v
        return out
    i = np.clip(np.floor(s).astype(np.int64), 0, n - 2)
    t = s - i
    p0, p1 = table.pressure[i], table.pressure[i + 1]
    m0, m1 = table.slope[i] * table.dh, table.slope[i + 1] * table.dh
    t2, t3 = t * t, t * t * t
    p = (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * m1
    dp = ((6 * t2 - 6 * t) * p0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * p1
          + (3 * t2 - 2 * t) * m1) / table.dh
    k = (1 - t) * table.stiffness[i] + t * table.stiffness[i + 1]
    below = s < 0.0
    p = np.where(below, table.pressure[0] + table.slope[0] * (h - table.h0), p)
    dp = np.where(below, table.slope[0], dp)
    k = np.where(below, table.stiffness[0], k)
    above = s >= n - 1
    p = np.where(above, 0.0, p)
    dp = np.where(above, 0.0, dp)
    k = np.where(above, 0.0, k)
    return p, dp, k


def local_film_numpy(table: ContactTable, hr: np.ndarray, p: np.ndarray, alpha: float,
                     htol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Pure-NumPy twin of :func:`solver._contact_jit.local_film` (vectorised Newton)."""
    x = np.asarray(hr, dtype=float) + alpha * np.asarray(p, dtype=float)
    pc, dpc, _ = table_eval(table, x)
    if not table.active or alpha == 0.0:
        return x, pc, dpc, 0
    base = x.copy()
    todo = pc != 0.0
    it = 0
    while np.any(todo) and it <= _MAX_LOCAL:
        f = x - base - alpha * pc
        step = np.where(todo, f / (1.0 - alpha * dpc), 0.0)
        x = x - step
        pc, dpc, _ = table_eval(table, x)
        todo &= np.abs(step) > htol
        it += 1
    return x, pc, dpc, it


def local_film(table: ContactTable, hr: np.ndarray, p: np.ndarray, alpha: float,
               htol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Film thickness with the local bush deformation and asperity contact at every node.

    Solves h = h_r + α (p + p_c(h)) node by node (numba kernel).

    Parameters
    ----------
    table : ContactTable
    hr : ndarray
        Rigid film thickness (bore, grooves, journal position) [m].
    p : ndarray
        Film pressure [Pa], same shape.
    alpha : float
        Winkler compliance [m/Pa] (0 = rigid bush).
    htol : float
        Absolute tolerance on h [m].

    Returns
    -------
    h : ndarray
        Film thickness [m].
    pc : ndarray
        Contact pressure [Pa].
    dpc : ndarray
        dp_c/dh [Pa/m] (≤ 0).
    iterations : int
        Largest Newton count of any node.
    """
    from ._contact_jit import local_film as kernel

    hr = np.ascontiguousarray(hr, dtype=np.float64)
    p = np.ascontiguousarray(p, dtype=np.float64)
    if hr.shape != p.shape or hr.ndim != 2:
        raise InputError("p", p.shape, f"a 2-D array shaped like h_r {hr.shape}")
    return kernel(hr, p, float(alpha), bool(table.active), table.h0, table.dh,
                  table.pressure, table.slope, float(htol))
