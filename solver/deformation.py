"""Bush deformation by influence coefficients: a bonded elastic layer (the paper's IFM).

The bush is an elastic layer (modulus E, Poisson's ratio ν, thickness h_1) bonded to a rigid
housing and loaded by the normal pressure p_h + p_c on its bore (shear tractions neglected). The
radial displacement u of the bore at every node is the sum of influence coefficients times the
cell pressures, ``u = A q``. This module builds ``A`` once per configuration and applies it.

Model (docs/model.md, the deformation section)
----------------------------------------------
The layer is flattened: x = R_B θ along the bore (exactly periodic, period 2π R_B), y axial, free
of traction outside the bore (the bush ends are not loaded). For a Fourier component of the
pressure of wavenumber k = |(k_x, k_y)| the surface displacement is ``û = C(k) p̂`` with the
classical compliance of a layer on a rigid substrate, no shear traction on the face::

    C(k) = 2(1 − ν²)/(E k) · [(3 − 4ν) sinh 2kh − 2kh] / [(3 − 4ν) cosh 2kh + 2(kh)² + 5 − 12ν + 8ν²]

Its limits are the two checks of the tests: kh → ∞ gives the half-space 2(1 − ν²)/(E k)
(Boussinesq), kh → 0 the laterally constrained layer (1 + ν)(1 − 2ν) h/((1 − ν) E).

Why this construction (and not an FFT of sampled coefficients or a finite-element bush)
--------------------------------------------------------------------------------------
C(k) ~ 1/k at large k: the displacement under a uniformly loaded cell has a weak (1/r) singularity
that a sampled spectrum resolves only slowly. The compliance is therefore split into

    C_s(k) = 2(1 − ν²)/E · (1 − e^{−kc})/k      and      C_r(k) = C(k) − C_s(k).

``C_s`` has a closed form in real space, the half-space Boussinesq kernel minus the same kernel
seen from a height c, (1 − ν²)/(π E) · (1/ρ − 1/√(ρ² + c²)); its integral over a rectangular
cell is exact (Love's formula and its lifted twin, :func:`_rect_potential`). ``C_r`` is smooth at
large k (it decays like e^{−kc}), so its part of the coefficients is an accurately truncated
Fourier sum: exact Fourier modes in θ (with their aliases) and a trapezoidal k_y quadrature on a
period four times the bearing width plus four layer thicknesses. c is the smaller of three grid
steps and 0.3 h_1 (see ``SPLIT_THICKNESS``).

The coefficients are then stored per circumferential Fourier mode as dense axial blocks,
``Â[m, j, j']``: applying A is an rFFT in θ, one small matrix product per mode and an inverse
rFFT, O(N log N + N n_y) for N nodes. Cells at the bearing ends are the half cells of the
solver's trapezoidal grid. With the mid-plane symmetry the mirrored sources are folded in.

What the flattening costs: for a uniform pressure the curved bush bonded at its outer radius
(Lamé) and the flat constrained layer differ by (h_1/R_B)[1/2 − (1 − 2ν)/(1 − ν)] to first
order: Lamé is 1.0 % stiffer for Table 1 and 9.0 % more compliant for the rig
(``tests/test_deformation.py`` checks the sign and size).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError

__all__ = [
    "InfluenceOperator", "box_displacement", "constrained_layer_compliance", "influence_operator",
    "lame_bonded_tube_compliance", "layer_compliance", "rectangle_halfspace_displacement",
]

# c of the split C = C_s + C_r: at most SPLIT_STEPS grid steps and SPLIT_THICKNESS layer
# thicknesses. The k_y sum and the θ aliases resolve C_r whatever c is (they run to k c = K_CUT);
# c only sets their cost and the cancellation between the two parts at k → 0, where
# C_s(0)/C(0) = 2(1 − ν)² c / ((1 − 2ν) h): 0.3 h keeps it below 3 even for rubber (ν = 0.47), and
# uniform pressure then meets the constrained layer to 2e-4 (Table 1) and 1.2e-3 (rig).
SPLIT_STEPS = 3.0
SPLIT_THICKNESS = 0.3
# C_r is summed up to k c = K_CUT: beyond it C_r · (box spectrum) < e^{-20}/(k c)² ≈ 2e-9/(kc)² of C_s.
K_CUT = 20.0
# The k_y quadrature period in units of (width + 4 h_1): the trapezoidal rule periodises the
# axial response, and the images at ≥ 3 widths away are negligible (the layer's response decays
# exponentially beyond a few h_1; the C_s tail, ~c²/ρ³, is below 1e-6 of the self term there).
PERIOD_FACTOR = 4.0
# Periodic images of the closed-form part in θ (its tail decays like c²/ρ³).
THETA_IMAGES = 2
# c is never below half the finer grid step: a layer much thinner than a cell is local anyway,
# and a smaller c would only multiply the aliases and k_y points (the cost ~ 1/c²).
SPLIT_MIN_STEPS = 0.5
# Largest (modes × aliases × k_y) block evaluated at once [values].
MAX_CHUNK = 4_000_000


def layer_compliance(k: np.ndarray, modulus: float, poisson: float, thickness: float) -> np.ndarray:
    """Normal surface compliance C(k) of a layer bonded to a rigid base [m/Pa · m²].

    Parameters
    ----------
    k : array_like
        Wavenumber |k| ≥ 0 [1/m].
    modulus, poisson, thickness : float
        E [Pa], ν [-], h [m].

    Returns
    -------
    ndarray
        û/p̂ [m³/N]; at k = 0 the constrained-layer value (1 + ν)(1 − 2ν) h / ((1 − ν) E).

    Notes
    -----
    Written with e^{−2kh} so that it neither overflows for kh ≫ 1 nor loses digits for kh ≪ 1.
    """
    nu, h, E = poisson, thickness, modulus
    k = np.abs(np.asarray(k, dtype=float))
    s = k * h
    a = 3.0 - 4.0 * nu
    b = 5.0 - 12.0 * nu + 8.0 * nu * nu
    x = np.exp(-2.0 * s)
    # divide numerator and denominator by cosh 2s = (1 + x²)/(2x)
    sech = 2.0 * x / (1.0 + x * x)
    tanh = -np.expm1(-4.0 * s) / (1.0 + x * x)  # 1 − x² without cancellation at small kh
    ratio = (a * tanh - 2.0 * s * sech) / (a + (2.0 * s * s + b) * sech)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = 2.0 * (1.0 - nu * nu) / E * np.where(s > 1e-5, ratio / np.where(s > 0, k, 1.0), 0.0)
    small = s <= 1e-5
    return np.where(small, constrained_layer_compliance(modulus, poisson, thickness), c)


def constrained_layer_compliance(modulus: float, poisson: float, thickness: float) -> float:
    """(1 + ν)(1 − 2ν) h / ((1 − ν) E): uniform pressure on a flat bonded layer [m/Pa]."""
    nu = poisson
    return (1.0 + nu) * (1.0 - 2.0 * nu) * thickness / ((1.0 - nu) * modulus)


def lame_bonded_tube_compliance(modulus: float, poisson: float, inner_radius: float,
                                thickness: float) -> float:
    """Radial bore displacement per unit internal pressure of a long tube bonded at its outside.

    Lamé's thick cylinder in plane strain, u(b) = 0 at the outer radius b = a + h, pressure p on
    the bore r = a; the displacement is positive outwards (the film opens) [m/Pa].
    """
    nu, E, a = poisson, modulus, inner_radius
    b = a + thickness
    # u = A r + B / r, σ_r = E/((1+ν)(1−2ν)) A − E/(1+ν) B/r²; σ_r(a) = −p, u(b) = 0
    # → B = −A b², then σ_r(a) = E A [1/((1+ν)(1−2ν)) + b²/((1+ν) a²)] = −p
    A = -1.0 / (E * (1.0 / ((1 + nu) * (1 - 2 * nu)) + b * b / ((1 + nu) * a * a)))
    u = A * a - A * b * b / a
    return float(u)


def _rect_potential(x1, x2, y1, y2, z):
    """∫∫ dξ dη / √(ξ² + η² + z²) over [x1, x2] × [y1, y2] (arrays broadcast; z ≥ 0).

    The antiderivative F(a, b) = a asinh(b/√(a²+z²)) + b asinh(a/√(b²+z²)) − z atan(ab/(z R))
    (Love 1929 for z = 0) differs from the textbook a ln(b + R) + … by functions of one corner
    coordinate only, which cancel in the four-corner difference; this form has no log of 0.
    """
    def corner(a, b):
        ra = np.sqrt(a * a + z * z)
        rb = np.sqrt(b * b + z * z)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = np.where(ra > 0, a * np.arcsinh(b / np.where(ra > 0, ra, 1.0)), 0.0)
            t2 = np.where(rb > 0, b * np.arcsinh(a / np.where(rb > 0, rb, 1.0)), 0.0)
            if np.any(z > 0):
                R = np.sqrt(a * a + b * b + z * z)
                t3 = np.where(z > 0, z * np.arctan(a * b / np.where(z > 0, z * R, 1.0)), 0.0)
            else:
                t3 = 0.0
        return t1 + t2 - t3

    return corner(x2, y2) - corner(x1, y2) - corner(x2, y1) + corner(x1, y1)


def rectangle_halfspace_displacement(x, y, half_a: float, half_b: float, modulus: float,
                                     poisson: float) -> np.ndarray:
    """Boussinesq/Love: surface displacement of a half-space under unit uniform pressure [m/Pa].

    The pressure acts on the rectangle |ξ| ≤ a, |η| ≤ b; (x, y) is the field point [m].
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    integral = _rect_potential(-half_a - x, half_a - x, -half_b - y, half_b - y, np.zeros_like(x))
    return (1.0 - poisson**2) / (math.pi * modulus) * integral


@dataclass(frozen=True)
class _Layer:
    modulus: float
    poisson: float
    thickness: float


def box_displacement(layer: tuple[float, float, float], period: float, n_x: int, width_x: float,
                     y_targets: np.ndarray, boxes: np.ndarray, split: float,
                     y_period: float) -> np.ndarray:
    """Displacement at (i·width_x, y_t) per unit pressure on boxes centred at x = 0, in θ-modes.

    Parameters
    ----------
    layer : (E, ν, h)
        Layer modulus [Pa], Poisson's ratio, thickness [m].
    period : float
        Circumferential period 2π R_B [m] (= n_x · width_x).
    n_x : int
        Nodes around the bore.
    width_x : float
        Box (cell) width along x [m]; field points at x = i · width_x.
    y_targets : ndarray (n_t,)
        Axial positions of the field points [m].
    boxes : ndarray (n_b, 2)
        Axial extent [y_lo, y_hi] of each source box [m].
    split : float
        c of the split C = C_s + C_r [m].
    y_period : float
        Period of the trapezoidal k_y quadrature [m] (≫ the axial extent of the targets).

    Returns
    -------
    ndarray (n_x // 2 + 1, n_t, n_b), complex
        rFFT over i of the displacement field [m/Pa]: the θ-mode influence blocks.
    """
    E, nu, h = layer
    y_targets = np.asarray(y_targets, dtype=float)
    boxes = np.asarray(boxes, dtype=float)
    nm = n_x // 2 + 1
    # --- C_r part: θ modes with aliases, trapezoidal k_y sum --------------------------------
    k_cut = K_CUT / split
    n_alias = math.ceil(k_cut * width_x / (2.0 * math.pi)) + 1
    m0 = np.arange(nm)
    a = np.arange(-n_alias, n_alias + 1)
    m_all = m0[:, None] + a[None, :] * n_x  # (nm, n_a)
    kx = 2.0 * math.pi * m_all / period
    dky = 2.0 * math.pi / y_period
    n_ky = math.ceil(k_cut / dky) + 1
    ky = dky * np.arange(n_ky)
    wk = np.full(n_ky, 2.0)  # ±k_y folded: 2 Re(...) for k_y > 0
    wk[0] = 1.0
    sx = np.sinc(kx * width_x / (2.0 * math.pi))  # np.sinc(t) = sin(πt)/(πt): the box in x / width
    M = np.empty((nm, n_ky))
    chunk = max(1, MAX_CHUNK // (kx.shape[1] * n_ky))
    for lo in range(0, nm, chunk):  # in chunks of modes: bounded memory
        sl = slice(lo, lo + chunk)
        kk = np.sqrt(kx[sl, :, None] ** 2 + ky[None, None, :] ** 2)  # (chunk, n_a, n_ky)
        cs = 2.0 * (1.0 - nu * nu) / E * np.where(
            kk > 0, -np.expm1(-kk * split) / np.where(kk > 0, kk, 1.0), split)
        cr = layer_compliance(kk, E, nu, h) - cs
        # the alias sum over m: all aliases land on the same nodes i·width_x
        M[sl] = np.einsum("mak,ma->mk", cr, sx[sl]) * wk[None, :] / y_period
    # axial factor: ∫_box cos(k_y (y_t − η)) dη
    dy_lo = y_targets[:, None] - boxes[None, :, 0]
    dy_hi = y_targets[:, None] - boxes[None, :, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ky_safe = np.where(ky > 0, ky, 1.0)
        Ey = (np.sin(ky[None, None, :] * dy_lo[..., None]) - np.sin(ky[None, None, :] * dy_hi[..., None])) \
            / ky_safe[None, None, :]
    Ey[..., 0] = (boxes[None, :, 1] - boxes[None, :, 0]) * np.ones_like(dy_lo)
    nt_, nb_ = dy_lo.shape
    out = (M @ Ey.reshape(nt_ * nb_, n_ky).T).reshape(nm, nt_, nb_).astype(complex)
    # --- C_s part: closed form in real space, over θ images, then rFFT ----------------------
    xi = np.arange(n_x) * width_x
    xi = np.where(xi > 0.5 * period, xi - period, xi)  # nearest image first
    pref = (1.0 - nu * nu) / (math.pi * E)
    ks = np.zeros((n_x, nt_, nb_))
    for img in range(-THETA_IMAGES, THETA_IMAGES + 1):
        x = (xi + img * period)[:, None, None]
        x1 = -0.5 * width_x - x
        x2 = 0.5 * width_x - x
        y1 = (boxes[None, :, 0] - y_targets[:, None])[None]
        y2 = (boxes[None, :, 1] - y_targets[:, None])[None]
        ks += pref * (_rect_potential(x1, x2, y1, y2, 0.0) - _rect_potential(x1, x2, y1, y2, split))
    out += np.fft.rfft(ks, axis=0)
    return out


class InfluenceOperator:
    """u = A q on the solver's stored rows, applied through θ-Fourier modes.

    Parameters
    ----------
    blocks : ndarray (n_theta // 2 + 1, rows, rows), complex
        Influence blocks per circumferential mode (mirrored sources already folded in).
    n_theta : int

    Attributes
    ----------
    self_coefficient : float
        Displacement of an interior node per unit pressure on its own cell [m/Pa]: the local part
        the film solve treats node by node.
    uniform_compliance : ndarray (rows,)
        Displacement per unit uniform pressure over the whole bore, at each stored row [m/Pa].
    """

    def __init__(self, blocks: np.ndarray, n_theta: int) -> None:
        self.blocks = blocks
        self.n_theta = n_theta
        rows = blocks.shape[1]
        # diagonal of the real-space matrix: mean over modes of the diagonal blocks
        diag = np.fft.irfft(np.diagonal(blocks, axis1=1, axis2=2), n=n_theta, axis=0)[0]
        self.diagonal = diag  # (rows,)
        self.self_coefficient = float(diag[rows // 2]) if rows > 2 else float(diag[-1])
        self.uniform_compliance = blocks[0].real.sum(axis=1)
        for a in (self.blocks, self.diagonal, self.uniform_compliance):
            a.flags.writeable = False

    def apply(self, q: np.ndarray) -> np.ndarray:
        """Displacement [m] at every stored node for pressures q [Pa], shape (..., n_theta, rows)

        (a stack of fields on leading axes is applied field by field, in one FFT product)."""
        qh = np.fft.rfft(q, axis=-2)
        uh = np.matmul(self.blocks, qh[..., None])[..., 0]
        return np.fft.irfft(uh, n=self.n_theta, axis=-2)

    def dense(self) -> np.ndarray:
        """The real-space matrix A[(i, j), (i', j')] (for tests on small grids) [m/Pa]."""
        nt, rows = self.n_theta, self.blocks.shape[1]
        kern = np.fft.irfft(self.blocks, n=nt, axis=0)  # (nt, rows, rows): offset i − i'
        A = np.empty((nt, rows, nt, rows))
        for ip in range(nt):
            A[:, :, ip, :] = np.roll(kern, ip, axis=0)
        return A.reshape(nt * rows, nt * rows)


def _cells(y: np.ndarray) -> np.ndarray:
    """Trapezoidal cells of the nodes y: half cells at both ends."""
    mid = 0.5 * (y[1:] + y[:-1])
    lo = np.concatenate([[y[0]], mid])
    hi = np.concatenate([mid, [y[-1]]])
    return np.column_stack([lo, hi])


@functools.lru_cache(maxsize=16)
def _cached(E: float, nu: float, h: float, radius: float, length: float, n_theta: int,
            n_axial: int, mirror: bool) -> InfluenceOperator:
    y = np.linspace(0.0, length, n_axial)
    dx = 2.0 * math.pi * radius / n_theta
    dy = y[1] - y[0]
    split = max(min(SPLIT_STEPS * max(dx, dy), SPLIT_THICKNESS * h), SPLIT_MIN_STEPS * min(dx, dy))
    y_period = PERIOD_FACTOR * (length + 4.0 * h)
    full = box_displacement((E, nu, h), 2.0 * math.pi * radius, n_theta, dx, y, _cells(y), split,
                            y_period)
    if mirror:
        mid = n_axial // 2
        rows = mid + 1
        blocks = full[:, :rows, :rows].copy()
        blocks[:, :, :mid] += full[:, :rows, n_axial - 1:mid:-1]
    else:
        blocks = full
    return InfluenceOperator(np.ascontiguousarray(blocks), n_theta)


def influence_operator(modulus: float, poisson: float, thickness: float, radius: float,
                       length: float, n_theta: int, n_axial: int, mirror: bool) -> InfluenceOperator:
    """The bonded-layer influence operator of a bush on the film grid (cached per configuration).

    Parameters
    ----------
    modulus, poisson, thickness : float
        Bush E_B [Pa], ν_B, h_1 [m].
    radius, length : float
        Bore radius R_B and width L [m].
    n_theta, n_axial : int
        Film grid (n_axial on the full width, both end rows included).
    mirror : bool
        The solver stores rows 0 … mid-plane only (mid-plane symmetry).

    Raises
    ------
    InputError
        For a non-positive size or a Poisson's ratio outside [0, 0.5).
    """
    if not 0.0 <= poisson < 0.5:
        raise InputError("bush.poisson", poisson, "a number in [0, 0.5)")
    for name, v in (("bush.modulus", modulus), ("bush.thickness", thickness),
                    ("geometry.radius", radius), ("geometry.length", length)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(name, v, "a finite number > 0")
    return _cached(float(modulus), float(poisson), float(thickness), float(radius), float(length),
                   int(n_theta), int(n_axial), bool(mirror))
