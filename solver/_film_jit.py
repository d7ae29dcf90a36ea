"""Numba kernels of the average Reynolds equation (docs/model.md §4). Private: use ``solver.reynolds``.

Pure-NumPy twins: ``solver.flow_factors`` (the scalar factors) and
``solver._film_numpy.assemble_numpy`` (the assembly, re-exported by ``solver.reynolds``);
``tests/test_kernels.py`` compares them.

Discrete equation at an interior node (i, j), finite volumes on faces, x = R_B θ::

    R = [G_e (p − p_E) + G_w (p − p_W)] / Δx² + [g_n (p − p_N) + g_s (p − p_S)] / Δy²
        + (ω R_B / 2) (c_e − c_w) / Δx + φ_c ∂h/∂t

with the Couette content c(h) = h̄_T(h) + σ φ_s(H) and g = φ_p h³ / (12 η). Circumferential
faces join the two nodes' gaps in series (see :func:`series_face`: harmonic conductance G and a
conductance-weighted face content c_e), which is exact for a step in the gap inside the
interval; the step sits at the groove edge's true position (``FilmGrid.face_weight``), not at
the mid-face; axial faces use g at the mean gap of the two nodes.
``R`` is the net outflow of the node's cell (per area): R = 0 where
the film is full (p > 0), R ≥ 0 where it has ruptured (p = 0), the Swift–Stieber
complementarity of Eq. 4.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .constants import GAP_FLOOR_BLEND, UPWIND_BLEND

# Gauss–Legendre nodes on [0, 1] for the mean-gap integral of the contact factor (φ_c is the
# exponential of a cubic: 12 points integrate it to ~1e-15).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
GL_X = 0.5 * (_GL_X + 1.0)
GL_W = 0.5 * _GL_W
CONTACT_FACTOR_H_MAX = 3.0


@njit(cache=True)
def contact_factor(H):
    """Wu & Zheng φ_c(H) and dφ_c/dH, H clamped into [0, 3]."""
    if H >= CONTACT_FACTOR_H_MAX:
        return 1.0, 0.0
    Hc = H if H > 0.0 else 0.0
    v = math.exp(-0.6912 + 0.782 * Hc - 0.304 * Hc * Hc + 0.0401 * Hc * Hc * Hc)
    if H <= 0.0:
        return v, 0.0
    return v, v * (0.782 - 0.608 * Hc + 0.1203 * Hc * Hc)


@njit(cache=True)
def mean_gap(H):
    """T(H) = ∫_0^H φ_c (the mean gap h̄_T/σ up to a constant); dT/dH = φ_c."""
    if H <= 0.0:
        v0, _ = contact_factor(0.0)
        return v0 * H
    Hq = H if H < CONTACT_FACTOR_H_MAX else CONTACT_FACTOR_H_MAX
    s = 0.0
    for k in range(GL_X.size):
        v, _ = contact_factor(Hq * GL_X[k])
        s += GL_W[k] * v
    s *= Hq
    if H > CONTACT_FACTOR_H_MAX:
        s += H - CONTACT_FACTOR_H_MAX
    return s


@njit(cache=True)
def shear_factor(H):
    """Patir & Cheng (1979) Φ_s(H) and dΦ_s/dH for isotropic roughness (γ = 1)."""
    if H <= 5.0:
        v = 1.899 * H**0.98 * math.exp(-0.92 * H + 0.05 * H * H)
        return v, v * (0.98 / H - 0.92 + 0.1 * H)
    v = 1.126 * math.exp(-0.25 * H)
    return v, -0.25 * v


@njit(cache=True)
def floored_gap(h, h_floor):
    """The gap the flow factors see, h_c ≥ h_floor, and dh_c/dh: h above h_floor (1 + b), the
    floor below h_floor (1 − b), a quadratic between (b = ``GAP_FLOOR_BLEND``; value and slope
    continuous). Twin: ``flow_factors.floored_gap``."""
    d = GAP_FLOOR_BLEND * h_floor
    if h >= h_floor + d:
        return h, 1.0
    if h <= h_floor - d:
        return h_floor, 0.0
    t = h - h_floor + d
    return h_floor + t * t / (4.0 * d), t / (2.0 * d)


@njit(cache=True)
def floor_upwind_share(h, h_floor):
    """Share of the upwind Couette content at a node and its h-derivative [-, 1/m]: 1 below
    h_floor (1 − b), 0 above h_floor (1 + b), a smoothstep between (b = ``UPWIND_BLEND``; value
    and slope continuous). Twin: ``flow_factors.floor_share``."""
    d = UPWIND_BLEND * h_floor
    if h >= h_floor + d:
        return 0.0, 0.0
    if h <= h_floor - d:
        return 1.0, 0.0
    t = (h - h_floor + d) / (2.0 * d)
    return 1.0 - t * t * (3.0 - 2.0 * t), -6.0 * t * (1.0 - t) / (2.0 * d)


@njit(cache=True)
def face_conductance(h, h_floor, sigma, inv12eta, rough):
    """g = φ_p(H) h³/(12 η) and dg/dh at a face; h below ``h_floor`` is held at the floor, through
    a blend with a continuous slope (:func:`floored_gap`; twin: ``flow_factors.poiseuille_content``)."""
    hf, act = floored_gap(h, h_floor)
    if rough:
        e = math.exp(-0.56 * hf / sigma)
        phi = 1.0 - 0.9 * e
        dphi = 0.504 * e / sigma
    else:
        phi = 1.0
        dphi = 0.0
    h3 = hf * hf * hf
    return phi * h3 * inv12eta, act * (dphi * h3 + 3.0 * phi * hf * hf) * inv12eta


@njit(cache=True)
def series_face(gl, gr, dgl, dgr, cl, cr, dcl, dcr, a):
    """Circumferential face between two gaps in series (a Rayleigh step inside the interval).

    Node l's gap holds over the share a of the interval between the nodes, node r's over 1 − a.
    Flux continuity, q = −g ∂p/∂x + (U/2) c constant through both, gives the face conductance
    1/G = a/g_l + (1 − a)/g_r and the Couette content c_f = G (a c_l/g_l + (1 − a) c_r/g_r).
    With a = 1/2 (half-cells, a smooth film) this is the harmonic mean
    G = 2 g_l g_r / (g_l + g_r) and c_f = (g_r c_l + g_l c_r)/(g_l + g_r), the central scheme to
    second order; at a groove edge a is the edge's position (``FilmGrid.face_weight``), so the
    land's gap governs the flux up to the true edge (no smearing of the 2 mm groove into the
    land, and no snapping of the edge to the mid-face).

    Returns G, dG/dh_l, dG/dh_r, c_f, dc_f/dh_l, dc_f/dh_r.
    """
    b = 1.0 - a
    D = a * gr + b * gl
    D2 = D * D
    G = gl * gr / D
    dG_l = a * gr * gr / D2 * dgl
    dG_r = b * gl * gl / D2 * dgr
    cf = (a * gr * cl + b * gl * cr) / D
    dcf_l = a * gr / D * dcl + a * b * gr * (cr - cl) / D2 * dgl
    dcf_r = b * gl / D * dcr + a * b * gl * (cl - cr) / D2 * dgr
    return G, dG_l, dG_r, cf, dcf_l, dcf_r


@njit(cache=True)
def node_content(h, h_floor, sigma, rough):
    """Couette content c(h), dc/dh, φ_c and dφ_c/dh at a node.

    With the roughness on the stationary bush and a smooth moving journal, Patir & Cheng's
    combined shear factor is φ_s = V_r1 Φ_s(H) − V_r2 Φ_s(H) = −Φ_s(H) (surface 1 = journal,
    moving, smooth; surface 2 = bush, rough): the valleys of the stationary surface hold fluid
    back, so the shear flow reduces the Couette transport, c = h̄_T − σ Φ_s(H).
    Φ_s is held at its value at the gap floor below it (validity range of the fit), through the
    same blend as the conductance (:func:`floored_gap`): with a corner there dc/dh jumped from
    φ_c − dΦ_s/dH ≈ 0.02 to φ_c ≈ 0.69 (H = 0.5), and the film's Newton iteration stalled on a
    node crossing it.
    """
    if not rough:
        return h, 1.0, 1.0, 0.0
    H = h / sigma
    phic, dphic = contact_factor(H)
    T = mean_gap(H)
    hs, act = floored_gap(h, h_floor)
    ps, dps = shear_factor(hs / sigma)
    return sigma * (T - ps), phic - act * dps, phic, dphic / sigma


@njit(cache=True)
def assemble(p, h, dhdp, dhdex, dhdek, cosv, sinv, vx, vk, dx, dy, u_half, inv12eta,
             sigma, h_floor, rough, mirror, aw, cw):
    """Residual, Jacobian and sensitivities of the discrete Reynolds equation.

    Parameters
    ----------
    p, h : ndarray (n_theta, rows)
        Pressure [Pa] (0 on end rows) and film thickness [m] on the stored rows.
    dhdp : ndarray (n_theta, rows)
        ∂h/∂p at each node from the local bush deformation [m/Pa].
    dhdex, dhdek : ndarray (n_theta, rows)
        ∂h/∂e_ξ, ∂h/∂e_κ at fixed p [-].
    cosv, sinv : ndarray (n_theta,)
        Bore normal.
    vx, vk : float
        Journal velocity (squeeze) [m/s].
    dx, dy : float
        Grid steps [m].
    u_half : float
        ω R_B / 2 [m/s].
    inv12eta : float
        1/(12 η) [1/(Pa·s)].
    sigma, h_floor : float
        Roughness and the Poiseuille gap floor [m].
    rough, mirror : bool
        Average-Reynolds factors on; last stored row is the mid-plane.
    aw : ndarray (n_theta,)
        Share of the face interval (i, i+1) carried by node i's gap (groove-edge position,
        ``FilmGrid.face_weight``) [-].
    cw : ndarray (n_theta,)
        Circumferential extent of each node's cell in steps Δx (``FilmGrid.cell_width``): the
        axial and squeeze terms of the cell balance scale with it [-].

    Returns
    -------
    R : ndarray (n_theta, nu)
        Net outflow of the cell per area [m/s]; nu unknown rows.
    diag : ndarray (n_theta, nu)
        Diagonal of the conductance operator (the scale of p in the complementarity) [m/(Pa·s)].
    J : ndarray (n_theta, nu, 5)
        ∂R/∂p for (self, E, W, N, S).
    Ge, Gv : ndarray (n_theta, nu, 2)
        ∂R/∂(e_ξ, e_κ) at fixed p, ∂R/∂(v_ξ, v_κ).
    src : ndarray (n_theta, nu)
        Magnitude of the source terms (Couette + squeeze), for the relative residual.
    Jh : ndarray (n_theta, nu, 5)
        ∂R/∂h at fixed p for (self, E, W, N, S) [m/(Pa·s)/m]: J is affine in each stencil
        node's ∂h/∂p with these slopes (J = J|_{∂h/∂p=0} + Jh ∂h/∂p), and Ge is Jh applied to
        ∂h/∂e. The influence bush's Newton–Krylov solve needs it (:mod:`solver.film_ifm`).
    """
    nt, rows = h.shape
    nu = rows - 1 if mirror else rows - 2
    c = np.empty((nt, rows))
    dc = np.empty((nt, rows))
    phic = np.empty((nt, rows))
    dphic = np.empty((nt, rows))
    gn = np.empty((nt, rows))  # nodal conductance
    dgn = np.empty((nt, rows))
    up = np.empty((nt, rows))  # nodal share of the upwind Couette content
    dup = np.empty((nt, rows))
    for i in range(nt):
        for j in range(rows):
            c[i, j], dc[i, j], phic[i, j], dphic[i, j] = node_content(h[i, j], h_floor, sigma, rough)
            gn[i, j], dgn[i, j] = face_conductance(h[i, j], h_floor, sigma, inv12eta, rough)
            up[i, j], dup[i, j] = floor_upwind_share(h[i, j], h_floor)
    # circumferential faces (i, i+1): series half-cells
    gt = np.empty((nt, rows))
    gt_l = np.empty((nt, rows))
    gt_r = np.empty((nt, rows))
    cf = np.empty((nt, rows))
    cf_l = np.empty((nt, rows))
    cf_r = np.empty((nt, rows))
    for i in range(nt):
        ie = (i + 1) % nt
        for j in range(rows):
            gt[i, j], gt_l[i, j], gt_r[i, j], cf[i, j], cf_l[i, j], cf_r[i, j] = series_face(
                gn[i, j], gn[ie, j], dgn[i, j], dgn[ie, j], c[i, j], c[ie, j], dc[i, j], dc[ie, j],
                aw[i])
            # Both gaps at the floor: the face carries Couette transport alone, and the central
            # content leaves odd and even nodes decoupled; there it is the upwind node's.
            bl, dbl, br, dbr = up[i, j], dup[i, j], up[ie, j], dup[ie, j]
            beta = bl * br
            if beta > 0.0:
                if u_half >= 0.0:
                    cup, dup_l, dup_r = c[i, j], dc[i, j], 0.0
                else:
                    cup, dup_l, dup_r = c[ie, j], 0.0, dc[ie, j]
                diff = cup - cf[i, j]
                cf_l[i, j] = (1.0 - beta) * cf_l[i, j] + beta * dup_l + dbl * br * diff
                cf_r[i, j] = (1.0 - beta) * cf_r[i, j] + beta * dup_r + bl * dbr * diff
                cf[i, j] += beta * diff
    gy = np.empty((nt, rows - 1))  # axial faces (j, j+1): gap averaged (smooth along y)
    dgy = np.empty((nt, rows - 1))
    for i in range(nt):
        for j in range(rows - 1):
            gy[i, j], dgy[i, j] = face_conductance(0.5 * (h[i, j] + h[i, j + 1]), h_floor, sigma,
                                                   inv12eta, rough)
    R = np.zeros((nt, nu))
    diag = np.zeros((nt, nu))
    J = np.zeros((nt, nu, 5))
    Ge = np.zeros((nt, nu, 2))
    Gv = np.zeros((nt, nu, 2))
    src = np.zeros((nt, nu))
    Jh = np.zeros((nt, nu, 5))
    ax = 1.0 / (dx * dx)
    ay = 1.0 / (dy * dy)
    cu = u_half / dx
    for i in range(nt):
        ie = (i + 1) % nt
        iw = (i - 1) % nt
        for jj in range(nu):
            j = jj + 1
            pij = p[i, j]
            # east face (this node on its left): G (p − p_E)/Δx² + (U/2) c_f/Δx
            dp = pij - p[ie, j]
            a_self = gt_l[i, j] * dp * ax + cu * cf_l[i, j]
            a_nb = gt_r[i, j] * dp * ax + cu * cf_r[i, j]
            r = gt[i, j] * dp * ax + cu * cf[i, j]
            sc = gt[i, j] * ax
            d0 = gt[i, j] * ax + a_self * dhdp[i, j]
            dE = -gt[i, j] * ax + a_nb * dhdp[ie, j]
            dW = 0.0
            dN = 0.0
            dS = 0.0
            gex = a_self * dhdex[i, j] + a_nb * dhdex[ie, j]
            gek = a_self * dhdek[i, j] + a_nb * dhdek[ie, j]
            h0 = a_self
            hE = a_nb
            hN = 0.0
            hS = 0.0
            # west face (this node on its right): G (p − p_W)/Δx² − (U/2) c_f/Δx
            dp = pij - p[iw, j]
            a_self = gt_r[iw, j] * dp * ax - cu * cf_r[iw, j]
            a_nb = gt_l[iw, j] * dp * ax - cu * cf_l[iw, j]
            r += gt[iw, j] * dp * ax - cu * cf[iw, j]
            sc += gt[iw, j] * ax
            d0 += gt[iw, j] * ax + a_self * dhdp[i, j]
            dW += -gt[iw, j] * ax + a_nb * dhdp[iw, j]
            h0 += a_self
            hW = a_nb
            gex += a_self * dhdex[i, j] + a_nb * dhdex[iw, j]
            gek += a_self * dhdek[i, j] + a_nb * dhdek[iw, j]
            cou = cu * (cf[i, j] - cf[iw, j])
            # south (j-1); on the mid-plane row the mirrored north face equals it. The axial
            # faces and the squeeze act over the cell's width w Δx (w ≠ 1 next to a groove edge).
            w = cw[i]
            fs = 2.0 if (mirror and jj == nu - 1) else 1.0
            g = gy[i, j - 1]
            dg = dgy[i, j - 1]
            dp = pij - p[i, j - 1]
            wy = w * fs * ay
            r += wy * g * dp
            sc += wy * g
            d0 += wy * (g + 0.5 * dg * dhdp[i, j] * dp)
            dS += wy * (-g + 0.5 * dg * dhdp[i, j - 1] * dp)
            h0 += wy * 0.5 * dg * dp
            hS += wy * 0.5 * dg * dp
            gex += wy * 0.5 * dg * (dhdex[i, j] + dhdex[i, j - 1]) * dp
            gek += wy * 0.5 * dg * (dhdek[i, j] + dhdek[i, j - 1]) * dp
            if fs == 1.0:
                g = gy[i, j]
                dg = dgy[i, j]
                dp = pij - p[i, j + 1]
                wy = w * ay
                r += wy * g * dp
                sc += wy * g
                d0 += wy * (g + 0.5 * dg * dhdp[i, j] * dp)
                dN += wy * (-g + 0.5 * dg * dhdp[i, j + 1] * dp)
                h0 += wy * 0.5 * dg * dp
                hN += wy * 0.5 * dg * dp
                gex += wy * 0.5 * dg * (dhdex[i, j] + dhdex[i, j + 1]) * dp
                gek += wy * 0.5 * dg * (dhdek[i, j] + dhdek[i, j + 1]) * dp
            # squeeze: φ_c ∂h/∂t with ∂h/∂t = −(v_ξ cos θ + v_κ sin θ), over the cell's width
            hd = -(vx * cosv[i] + vk * sinv[i]) * w
            r += phic[i, j] * hd
            d0 += dphic[i, j] * dhdp[i, j] * hd
            h0 += dphic[i, j] * hd
            gex += dphic[i, j] * dhdex[i, j] * hd
            gek += dphic[i, j] * dhdek[i, j] * hd
            R[i, jj] = r
            diag[i, jj] = sc
            J[i, jj, 0] = d0
            J[i, jj, 1] = dE
            J[i, jj, 2] = dW
            J[i, jj, 3] = dN
            J[i, jj, 4] = dS
            Ge[i, jj, 0] = gex
            Ge[i, jj, 1] = gek
            Gv[i, jj, 0] = -phic[i, j] * cosv[i] * w
            Gv[i, jj, 1] = -phic[i, j] * sinv[i] * w
            src[i, jj] = abs(cou) + abs(phic[i, j] * hd)
            Jh[i, jj, 0] = h0
            Jh[i, jj, 1] = hE
            Jh[i, jj, 2] = hW
            Jh[i, jj, 3] = hN
            Jh[i, jj, 4] = hS
    return R, diag, J, Ge, Gv, src, Jh
