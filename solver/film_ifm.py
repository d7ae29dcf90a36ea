"""Film solve with the influence-coefficient bush (``bush.deformation = "ifm"``).

The bonded-layer deformation couples every node to every other (:mod:`solver.deformation`):
u = A q with q = p_h + p_c. The influence matrix is split into the self coefficient α (the
displacement of a node under its own cell's pressure) and the rest, ``N = A − α I``:

    h = h_r + s + α (p + p_c(h))        solved node by node (the Winkler kernel, α = self part)
    s = N (p + p_c(h))                  the non-local part, an unknown of its own

so the film and contact nonlinearity stays local and exact, and the unknowns are the film
pressure p on the unknown nodes and the non-local shift s on every stored node. Newton's method
on (p, s) with the Swift–Stieber complementarity of :mod:`solver.reynolds`:

    [ L    B      ] [δp]     [Φ]        L = ∂Φ/∂p  (the sparse five-point Jacobian, ruptured rows held)
    [−N f  I − N D] [δs] = − [Ψ]        B = ∂Φ/∂h · f,  f = 1/(1 − α dp_c/dh),  D = f dp_c/dh

with Ψ = s − N q. δp is eliminated with the sparse LU of L (the matrix of the Winkler solve),
leaving a dense but well-conditioned system in δs that GMRES solves with one LU solve and one
FFT product per iteration (no dense factorisation):

    δs + N f (P L⁻¹ B δs − (dp_c/dh) δs) = −Ψ − N f P L⁻¹ Φ

(P puts the unknown-node pressures on the stored rows, zero on the end rows). The linearised
film coefficients use the same two-block solve with the perturbation right-hand sides, all of
them in one stacked GMRES (:func:`two_block_solve`).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .linesearch import MeritLineSearch

__all__ = ["GMRES_RTOL", "JACOBIAN_RTOL", "SENSITIVITY_RTOL", "solve_ifm",
           "two_block_solve"]

logger = logging.getLogger(__name__)

# Inexact Newton (Eisenstat–Walker style forcing): each step's linear system is solved to
# min(GMRES_RTOL_MAX, res) relative, never tighter than GMRES_RTOL: loose far from the solution,
# tight enough near it that the outer iteration keeps converging superlinearly.
GMRES_RTOL = 1e-10
GMRES_RTOL_MAX = 1e-2
# The coefficient solves: far inside the 2 % that separates the linearised coefficients from
# finite differences.
SENSITIVITY_RTOL = 1e-7
# The force Jacobian of the journal-position Newton search: it sets only the outer convergence rate.
JACOBIAN_RTOL = 1e-3
GMRES_MAXITER = 400
MAX_FILM_CHANGE = 0.5  # as in solver.reynolds: largest change of the film per step, × local film


def _stencil_apply(problem, jh: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(∂R/∂h) x for a field x on the stored rows (n_theta, rows) → (n_theta, nu)."""
    g = problem.grid
    nu = g.unknown_rows
    u = slice(1, 1 + nu)
    out = jh[..., 0] * x[:, u]
    out += jh[..., 1] * np.roll(x, -1, axis=0)[:, u]
    out += jh[..., 2] * np.roll(x, 1, axis=0)[:, u]
    north = x[:, 2:2 + nu]
    if north.shape[1] < nu:  # mirrored grid: the mid-plane row has no north slot (folded into S)
        north = np.pad(north, ((0, 0), (0, nu - north.shape[1])))
    out += jh[..., 3] * north
    out += jh[..., 4] * x[:, 0:nu]
    return out


def _stencil_pattern(problem):
    """Column of each (node, stencil slot) entry, and the CSR pattern with the map that sums the
    entries into it (the same for every solve on a grid: built once per problem)."""
    cached = getattr(problem, "_ifm_stencil_pattern", None)
    if cached is not None:
        return cached
    grid = problem.grid
    nt, rows, nu = grid.n_theta, grid.rows, grid.unknown_rows
    i, jj = np.meshgrid(np.arange(nt), np.arange(nu), indexing="ij")
    j = jj + 1
    cols = np.stack([i * rows + j, ((i + 1) % nt) * rows + j, ((i - 1) % nt) * rows + j,
                     i * rows + np.minimum(j + 1, rows - 1), i * rows + j - 1], axis=-1)
    r = np.broadcast_to((i * nu + jj)[..., None], cols.shape)
    # Duplicate (row, column) pairs (the mirror row's N and S, on 1-row grids E and W) are
    # summed by the COO → CSR conversion; the index map below does the same sum with bincount.
    lin = r.ravel() * (nt * rows) + cols.ravel()
    uniq, slot = np.unique(lin, return_inverse=True)
    indptr = np.searchsorted(uniq // (nt * rows), np.arange(nt * nu + 1))
    pattern = (cols, slot, uniq % (nt * rows), indptr, uniq.size)
    problem._ifm_stencil_pattern = pattern
    return pattern


def _stencil_matrix(problem, jh: np.ndarray, factor: np.ndarray, keep: np.ndarray) -> sp.csr_matrix:
    """B = diag(keep) (∂R/∂h) diag(f) as a sparse (n_theta·nu) × (n_theta·rows) matrix.

    The same product as :func:`_stencil_apply` (its twin in the tests), assembled once per
    solve so that each GMRES iteration costs one sparse product.
    """
    g = problem.grid
    nt, rows, nu = g.n_theta, g.rows, g.unknown_rows
    cols, slot, indices, indptr, nnz = _stencil_pattern(problem)
    vals = np.where(keep[..., None], jh, 0.0)
    if g.mirror:  # the mid-plane row has no north slot (folded into S)
        vals[:, nu - 1, 3] = 0.0
    vals = vals * factor.ravel()[cols]
    data = np.bincount(slot, weights=vals.ravel(), minlength=nnz)
    return sp.csr_matrix((data, indices, indptr), shape=(nt * nu, nt * rows))


def two_block_solve(problem, lu, jh, factor, dpc, cav, r_phi, r_psi, rtol):
    """Solve the (δp, δs) Newton system for right-hand sides −(Φ, Ψ) (module docstring).

    The k right-hand sides share one GMRES: the columns, each scaled to unit norm, are stacked
    into one vector of the block-diagonal operator I_k ⊗ S (S the Schur operator of the module
    docstring). Its Krylov space applies one polynomial of S to every column, so it takes about
    the iterations of one column, each a batched product (one LU solve of k columns, one FFT
    product of k fields) that costs far less than k single ones. The stacked tolerance
    rtol / √k bounds every column's relative residual by ``rtol``.

    Parameters
    ----------
    lu : OrderedLU or SuperLU
        Factorisation of L (ruptured rows held): anything whose ``solve`` takes an (n, k) block.
    jh : ndarray (n_theta, nu, 5)
        ∂R/∂h stencil; ruptured rows are ignored here.
    factor, dpc : ndarray (n_theta, rows)
        f and dp_c/dh at the current film.
    cav : ndarray (n_theta, nu) of bool
        Ruptured set.
    r_phi : ndarray (n_theta·nu, k)
    r_psi : ndarray (n_theta·rows, k)
    rtol : float
        GMRES relative tolerance of each column.

    Returns
    -------
    dp : ndarray (n_theta·nu, k)
    ds : ndarray (n_theta·rows, k)
    gmres_iterations : int
        Iterations of the stacked GMRES (each one batched product of all k columns).
    converged : bool
    """
    g = problem.grid
    nt, rows, nu = g.n_theta, g.rows, g.unknown_rows
    nonlocal_ = problem.nonlocal_deformation
    bmat = _stencil_matrix(problem, jh, factor, ~cav)
    k = r_phi.shape[1]

    def prolong(v):  # (nt·nu, k) → (k, nt, rows), zero on the end rows
        out = np.zeros((k, nt, rows))
        out[:, :, 1:1 + nu] = v.T.reshape(k, nt, nu)
        return out

    def schur(x_flat):
        x = x_flat.reshape(k, nt * rows).T  # (nt·rows, k)
        y = prolong(lu.solve(bmat @ x)) - dpc * x.T.reshape(k, nt, rows)
        return (x.T.reshape(k, nt, rows) + nonlocal_(factor * y)).ravel()

    lphi = lu.solve(np.asarray(r_phi, dtype=float))
    rhs = (-np.asarray(r_psi, dtype=float).T.reshape(k, nt, rows)
           - nonlocal_(factor * prolong(lphi))).reshape(k, nt * rows)
    norms = np.linalg.norm(rhs, axis=1)
    live = norms > 0.0  # a zero column has the zero solution
    scale = np.where(live, norms, 1.0)
    x = np.zeros((k, nt * rows))
    total = 0
    info = 0
    if np.any(live):
        counter = [0]

        def cb(_x):
            counter[0] += 1

        op = spla.LinearOperator((k * nt * rows, k * nt * rows), matvec=schur, dtype=float)
        xs, info = spla.gmres(op, (rhs / scale[:, None]).ravel(), rtol=rtol / math.sqrt(k),
                              atol=0.0, restart=60, maxiter=GMRES_MAXITER, callback=cb,
                              callback_type="pr_norm")
        # a zero column's block of the Krylov space stays zero, and so does its solution
        x = xs.reshape(k, nt * rows) * scale[:, None]
        total = counter[0]
    ds = x.T.copy()
    dp = -(lphi + lu.solve(bmat @ ds))
    return dp, ds, total, info == 0


def solve_ifm(problem, e, speed, vel, p0, s0, tol, maxit):
    """Newton–Krylov film solve with the influence-coefficient bush; returns a FilmState."""
    from ._contact_jit import MAX_LOCAL_ITERATIONS
    from .reynolds import FilmState, _hold_ruptured, negative_pressure, returned_pressure

    g = problem.grid
    nt, nu, rows = g.n_theta, g.unknown_rows, g.rows
    hr = problem.rigid_film(e)
    u_half = 0.5 * speed * problem.bearing.geometry.radius
    alpha = problem.alpha
    hs = problem.sigma  # length scale of the deformation residual
    p = np.zeros((nt, rows))
    if p0 is not None:
        p[:, 1:1 + nu] = np.asarray(p0)[:, 1:1 + nu]
    if s0 is not None:
        s = np.array(s0, dtype=float)
    elif p0 is not None:  # consistent with the warm pressure (one Picard pass)
        h, pc, _, _ = problem._local(hr, p)
        s = problem.nonlocal_deformation(p + pc)
    else:
        s = np.zeros((nt, rows))
    p_prev = s_prev = dp = ds = None
    ls = MeritLineSearch()  # the same rule as the Winkler solve's
    it = 0
    gm_total = 0
    lu = lu_cav = None
    while True:
        ev = problem._evaluate(p, hr + s, u_half, vel)
        h, pc, dpc, factor, _, diag, J, Ge, Gv, src, cav, phi, worst, jh = ev
        psi = s - problem.nonlocal_deformation(p + pc)
        scale = float(src.max())
        res_phi = float(np.abs(phi).max()) / scale if scale > 0.0 else (math.inf if np.any(p) else 0.0)
        res_psi = float(np.abs(psi).max()) / hs
        res = max(res_phi, res_psi, negative_pressure(p[:, 1:1 + nu], cav))
        merit = (float(np.linalg.norm(phi)) / scale if scale > 0 else 0.0) + float(np.linalg.norm(psi)) / hs
        logger.debug("  ifm it %d: res_phi %.3g res_psi %.3g merit %.3g step %.3g cav %d", it, res_phi,
                     res_psi, merit, ls.step, int(np.count_nonzero(cav)))
        if res <= tol or it >= maxit:
            break
        if ls.backtrack(merit):
            p = p_prev + ls.step * dp
            s = s_prev + ls.step * ds
            it += 1
            continue
        ls.new_direction(cav)
        _hold_ruptured(cav, diag, J, Ge, Gv)
        if scale == 0.0:
            p[:] = 0.0
            s = problem.nonlocal_deformation(pc)
            it += 1
            continue
        try:
            lu = problem.factorise(problem._csc(J))
        except RuntimeError:
            break
        lu_cav = cav
        dpu, dsf, gm, _ = two_block_solve(problem, lu, jh, factor, dpc, cav, phi.reshape(-1, 1),
                                         psi.reshape(-1, 1),
                                         max(GMRES_RTOL, min(GMRES_RTOL_MAX, 0.1 * res)))
        gm_total += gm
        if not (np.all(np.isfinite(dpu)) and np.all(np.isfinite(dsf))):
            break
        dp = np.zeros_like(p)
        dp[:, 1:1 + nu] = dpu.reshape(nt, nu)
        ds = dsf.reshape(nt, rows)
        step = 1.0
        dh = np.abs(factor * (alpha * dp + ds))
        room = MAX_FILM_CHANGE * np.maximum(h, problem.h_floor)
        worst_ratio = float(np.max(dh / room))
        if worst_ratio > 1.0:
            step = 1.0 / worst_ratio
        ls.accept(merit, step)
        p_prev, s_prev = p, s
        p = p + step * dp
        s = s + step * ds
        it += 1
    _hold_ruptured(cav, diag, J, Ge, Gv)
    success = bool(res <= tol and worst <= MAX_LOCAL_ITERATIONS)
    p_out = returned_pressure(p, cav)
    logger.debug("ifm film: %d Newton, %d GMRES iterations, residual %.3g", it, gm_total, res)
    return FilmState(
        problem=problem, position=e, speed=float(speed), velocity=vel, p=p_out, h=h, pc=pc,
        dpc=dpc, factor=factor, jac=problem._csc(J), ge=Ge.reshape(nt * nu, 2),
        gv=Gv.reshape(nt * nu, 2), cavitated=cav, iterations=it, residual=res, success=success,
        shift=s, jh=jh, krylov_iterations=gm_total,
        # As in the Winkler solve: the force Jacobian may eliminate δp with the last step's LU.
        _lu_last_step=lu if success and lu_cav is not None and np.array_equal(lu_cav, cav) else None,
    )
