"""Average-flow factors of the Reynolds equation, vectorised (docs/model.md §4).

These are the pure-NumPy twins of the scalar kernels in :mod:`solver._film_jit` and the
reference for its tests. H = h/σ throughout.

* Pressure flow factor, isotropic roughness (Patir & Cheng 1978): φ_p = 1 − 0.9 exp(−0.56 H).
  Its fit is valid for H ≳ 0.5: the solver holds h at the gap floor (``FilmModel.gap_floor``,
  0.5 σ by default) in the Poiseuille term, so H never goes below that there.
* Shear flow factor (Patir & Cheng 1979, γ = 1): Φ_s = 1.899 H^0.98 exp(−0.92 H + 0.05 H²) for
  H ≤ 5, 1.126 exp(−0.25 H) above; held at its floor value below the gap floor.
* Contact factor (Wu & Zheng 1989): φ_c = exp(−0.6912 + 0.782 H − 0.304 H² + 0.0401 H³) for
  0 ≤ H < 3, 1 for H ≥ 3; H is clamped into [0, 3] (φ_c = φ_c(0) ≈ 0.501 for interference).
  φ_c = d h̄_T / d h, so the mean gap is h̄_T/σ = T(H) = ∫_0^H φ_c (+ const).
"""

from __future__ import annotations

import numpy as np

from .constants import GAP_FLOOR_BLEND, UPWIND_BLEND

__all__ = ["contact_factor", "floor_share", "floored_gap", "mean_gap", "poiseuille_content",
           "pressure_factor", "shear_factor"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)


def pressure_factor(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ_p(H) and dφ_p/dH (no clamping: the caller applies the gap floor)."""
    H = np.asarray(H, dtype=float)
    e = np.exp(-0.56 * H)
    return 1.0 - 0.9 * e, 0.504 * e


def floored_gap(h: np.ndarray, h_floor: float) -> tuple[np.ndarray, np.ndarray]:
    """The gap the flow factors see (conductance and shear factor), h_c(h) ≥ h_floor, and dh_c/dh [m, -].

    h_c = h above h_f (1 + b), h_f below h_f (1 − b), and h_f + (h − h_f + b h_f)² / (4 b h_f)
    between, b = ``GAP_FLOOR_BLEND``: value and slope continuous (docs/model.md §4).
    """
    h = np.asarray(h, dtype=float)
    d = GAP_FLOOR_BLEND * h_floor
    t = np.clip(h - h_floor + d, 0.0, 2.0 * d)
    blend = np.abs(h - h_floor) < d
    hc = np.where(blend, h_floor + t * t / (4.0 * d), np.maximum(h, h_floor))
    dhc = np.where(blend, t / (2.0 * d), np.where(h > h_floor, 1.0, 0.0))
    return hc, dhc


def floor_share(h: np.ndarray, h_floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Share of the upwind Couette content at a node and its h-derivative [-, 1/m]: 1 below
    h_f (1 − b), 0 above h_f (1 + b), a smoothstep between (b = ``UPWIND_BLEND``). A
    circumferential face takes the product of its two nodes' shares (docs/model.md §4)."""
    h = np.asarray(h, dtype=float)
    d = UPWIND_BLEND * h_floor
    t = np.clip((h - h_floor + d) / (2.0 * d), 0.0, 1.0)
    return 1.0 - t * t * (3.0 - 2.0 * t), -6.0 * t * (1.0 - t) / (2.0 * d)


def poiseuille_content(h: np.ndarray, h_floor: float, sigma: float,
                       rough: bool) -> tuple[np.ndarray, np.ndarray]:
    """φ_p h³ and its h-derivative [m³, m²]: the Poiseuille conductance times 12 η.

    ``h`` below ``h_floor`` is held at the floor (:func:`floored_gap`); ``rough`` False: φ_p = 1.
    The twin of the kernel's ``face_conductance`` (:mod:`solver._film_jit`) without its 1/(12 η).
    """
    hc, dhc = floored_gap(h, h_floor)
    if rough:
        phi, dphi = pressure_factor(hc / sigma)
        dphi = dphi / sigma
    else:
        phi, dphi = np.ones_like(hc), np.zeros_like(hc)
    return phi * hc**3, dhc * (dphi * hc**3 + 3.0 * phi * hc**2)


def shear_factor(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Φ_s(H) and dΦ_s/dH for H > 0."""
    H = np.asarray(H, dtype=float)
    Hl = np.minimum(H, 5.0)  # the low branch only matters below 5; keeps exp finite in grooves
    low = 1.899 * Hl**0.98 * np.exp(-0.92 * Hl + 0.05 * Hl * Hl)
    high = 1.126 * np.exp(-0.25 * H)
    v = np.where(H <= 5.0, low, high)
    d = np.where(H <= 5.0, low * (0.98 / Hl - 0.92 + 0.1 * Hl), -0.25 * high)
    return v, d


def contact_factor(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ_c(H) and dφ_c/dH with H clamped into [0, 3]."""
    H = np.asarray(H, dtype=float)
    Hc = np.clip(H, 0.0, 3.0)
    v = np.exp(-0.6912 + 0.782 * Hc - 0.304 * Hc**2 + 0.0401 * Hc**3)
    d = v * (0.782 - 0.608 * Hc + 0.1203 * Hc**2)
    inside = (H > 0.0) & (H < 3.0)
    return np.where(H >= 3.0, 1.0, v), np.where(inside, d, 0.0)


def mean_gap(H: np.ndarray) -> np.ndarray:
    """T(H) = ∫_0^H φ_c(s) ds (12-point Gauss–Legendre on [0, min(H, 3)], linear outside)."""
    H = np.asarray(H, dtype=float)
    Hq = np.clip(H, 0.0, 3.0)
    s = 0.5 * (_GL_X + 1.0)
    vals, _ = contact_factor(Hq[..., None] * s)
    T = Hq * np.sum(0.5 * _GL_W * vals, axis=-1)
    phi0 = contact_factor(np.zeros(()))[0]
    return np.where(H <= 0.0, phi0 * H, T + np.maximum(H - 3.0, 0.0))
