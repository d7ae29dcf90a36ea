"""Pure-NumPy twin of the Reynolds assembly kernel (:func:`solver._film_jit.assemble`).

Vectorised, same outputs; ``tests/test_kernels.py`` compares the two on every preset. Split from
:mod:`solver.reynolds` (which re-exports it) so that the film solve and its twin each stay one
readable module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import flow_factors as ff

if TYPE_CHECKING:
    from .reynolds import FilmProblem

__all__ = ["assemble_numpy"]


def assemble_numpy(problem: FilmProblem, p: np.ndarray, h: np.ndarray, dhdp: np.ndarray,
                   dhdex: np.ndarray, dhdek: np.ndarray, speed: float, velocity=(0.0, 0.0)):
    """Pure-NumPy twin of :func:`solver._film_jit.assemble` (vectorised, same outputs)."""
    g = problem.grid
    nt, nu = g.n_theta, g.unknown_rows
    eta = problem.bearing.lubricant.viscosity
    sigma, hf, rough = problem.sigma, problem.h_floor, problem.rough

    def cond(hface):
        g12, dg12 = ff.poiseuille_content(hface, hf, sigma, rough)
        return g12 / (12 * eta), dg12 / (12 * eta)

    if rough:
        H = h / sigma
        phic, dphic = ff.contact_factor(H)
        dphic = dphic / sigma
        hs, act = ff.floored_gap(h, hf)
        ps, dps = ff.shear_factor(hs / sigma)
        c = sigma * (ff.mean_gap(H) - ps)
        dc = phic - act * dps
    else:
        c, dc, phic, dphic = h, np.ones_like(h), np.ones_like(h), np.zeros_like(h)
    E = lambda a: np.roll(a, -1, axis=0)  # noqa: E731  east neighbour (i+1)
    W = lambda a: np.roll(a, 1, axis=0)  # noqa: E731  west neighbour (i-1)
    gn, dgn = cond(h)
    gE, dgE, cE, dcE = E(gn), E(dgn), E(c), E(dc)
    a = g.face_weight[:, None]  # share of face (i, i+1) carried by node i (groove-edge position)
    b = 1 - a
    D = a * gE + b * gn
    G = gn * gE / D  # face (i, i+1), the two gaps in series
    G_l = a * gE**2 / D**2 * dgn
    G_r = b * gn**2 / D**2 * dgE
    cf = (a * gE * c + b * gn * cE) / D
    cf_l = a * gE / D * dc + a * b * gE * (cE - c) / D**2 * dgn
    cf_r = b * gn / D * dcE + a * b * gn * (c - cE) / D**2 * dgE
    # both gaps at the floor: the upwind node's content (the kernel's comment says why)
    bl, dbl = ff.floor_share(h, hf)
    br, dbr = E(bl), E(dbl)
    beta = bl * br
    if speed >= 0.0:
        cup, dup_l, dup_r = c, dc, np.zeros_like(c)
    else:
        cup, dup_l, dup_r = cE, np.zeros_like(c), dcE
    diff = cup - cf
    cf_l = (1 - beta) * cf_l + beta * dup_l + dbl * br * diff
    cf_r = (1 - beta) * cf_r + beta * dup_r + bl * dbr * diff
    cf = cf + beta * diff
    gy, dgy = cond(0.5 * (h[:, :-1] + h[:, 1:]))
    ax, ay = 1 / g.dx**2, 1 / g.dy**2
    cu = 0.5 * speed * problem.bearing.geometry.radius / g.dx
    u = slice(1, 1 + nu)
    P = p[:, u]
    J = np.zeros((nt, nu, 5))
    Jh = np.zeros((nt, nu, 5))  # ∂R/∂h: the slopes of J in each stencil node's ∂h/∂p
    Ge = np.zeros((nt, nu, 2))
    dex = np.stack([dhdex, dhdek])[:, :, u]
    # east face: this node is the face's left node
    dp = P - E(p)[:, u]
    a_self = G_l[:, u] * dp * ax + cu * cf_l[:, u]
    a_nb = G_r[:, u] * dp * ax + cu * cf_r[:, u]
    R = G[:, u] * dp * ax + cu * cf[:, u]
    diag = G[:, u] * ax
    J[..., 0] = G[:, u] * ax + a_self * dhdp[:, u]
    J[..., 1] = -G[:, u] * ax + a_nb * E(dhdp)[:, u]
    Jh[..., 0] = a_self
    Jh[..., 1] = a_nb
    for k in range(2):
        Ge[..., k] = a_self * dex[k] + a_nb * E(dex[k])
    # west face: face (i-1, i), this node is its right node
    Gw, Gw_l, Gw_r, cw, cw_l, cw_r = (W(a)[:, u] for a in (G, G_l, G_r, cf, cf_l, cf_r))
    dp = P - W(p)[:, u]
    a_self = Gw_r * dp * ax - cu * cw_r
    a_nb = Gw_l * dp * ax - cu * cw_l
    R = R + Gw * dp * ax - cu * cw
    diag = diag + Gw * ax
    J[..., 0] += Gw * ax + a_self * dhdp[:, u]
    J[..., 2] = -Gw * ax + a_nb * W(dhdp)[:, u]
    Jh[..., 0] += a_self
    Jh[..., 2] = a_nb
    for k in range(2):
        Ge[..., k] += a_self * dex[k] + a_nb * W(dex[k])
    cou = cu * (cf[:, u] - cw)
    dexf = np.stack([dhdex, dhdek])  # on all stored rows
    # south (j-1) for every unknown row, doubled on the mid-plane row (its mirrored north face)
    fs = np.ones(nu)
    if g.mirror:
        fs[-1] = 2.0
    w = g.cell_width[:, None]  # axial faces and squeeze act over the cell's width w Δx
    dp = P - p[:, :nu]
    gS, dgS = w * fs * gy[:, :nu], w * fs * dgy[:, :nu]
    R = R + ay * gS * dp
    diag = diag + ay * gS
    J[..., 0] += ay * (gS + 0.5 * dgS * dhdp[:, u] * dp)
    J[..., 4] += ay * (-gS + 0.5 * dgS * dhdp[:, :nu] * dp)
    Jh[..., 0] += ay * 0.5 * dgS * dp
    Jh[..., 4] += ay * 0.5 * dgS * dp
    for k in range(2):
        Ge[..., k] += ay * 0.5 * dgS * (dexf[k][:, u] + dexf[k][:, :nu]) * dp
    # north (j+1) for every unknown row except the mid-plane (mirrored into S above); on the
    # last row of a full-width grid the north neighbour is the end row, p = 0, no matrix slot
    n_n = nu - 1 if g.mirror else nu
    dp = P[:, :n_n] - p[:, 2:2 + n_n]
    gN, dgN = w * gy[:, 1:1 + n_n], w * dgy[:, 1:1 + n_n]
    R[:, :n_n] += ay * gN * dp
    diag[:, :n_n] += ay * gN
    J[:, :n_n, 0] += ay * (gN + 0.5 * dgN * dhdp[:, 1:1 + n_n] * dp)
    J[:, :n_n, 3] += ay * (-gN + 0.5 * dgN * dhdp[:, 2:2 + n_n] * dp)
    Jh[:, :n_n, 0] += ay * 0.5 * dgN * dp
    Jh[:, :n_n, 3] += ay * 0.5 * dgN * dp
    for k in range(2):
        Ge[:, :n_n, k] += ay * 0.5 * dgN * (dexf[k][:, 1:1 + n_n] + dexf[k][:, 2:2 + n_n]) * dp
    vx, vk = velocity
    hd = -(vx * g.cos + vk * g.sin)[:, None] * w
    R = R + phic[:, u] * hd
    J[..., 0] += dphic[:, u] * dhdp[:, u] * hd
    Jh[..., 0] += dphic[:, u] * hd
    for k in range(2):
        Ge[..., k] += dphic[:, u] * dexf[k][:, u] * hd
    Gv = np.stack([-phic[:, u] * g.cos[:, None] * w, -phic[:, u] * g.sin[:, None] * w], axis=-1)
    src = np.abs(cou) + np.abs(phic[:, u] * hd)
    return R, diag, J, Ge, Gv, src, Jh
