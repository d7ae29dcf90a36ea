"""Mixed-lubrication film at a given journal position and velocity (docs/model.md §3–§4).

The average Reynolds equation with Patir–Cheng flow factors and the Wu–Zheng contact factor is
discretised by finite volumes (see :mod:`solver._film_jit`); the bush deforms locally under
p_h + p_c (Winkler, Eq. 38) and the asperities carry the load where the film is thin.

Cavitation is the Swift–Stieber condition written as a complementarity problem: with R the net
outflow of each cell, ``p ≥ 0, R ≥ 0, p R = 0``. It is solved as ``min(d p, R) = 0`` (d the
operator's diagonal, to make both sides the same unit) by a semi-smooth Newton method — the
primal–dual active-set method — with a sparse LU for each step; for a rigid bush (a linear
M-matrix problem) it ends in finitely many steps. The bush deformation and the contact make
the equation nonlinear; they are inside the same Newton (their Jacobian is local, so the matrix
keeps the five-point pattern). Never clipping: negative pressures only ever appear in an
iterate, and the next step takes those nodes into the ruptured set.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import flow_factors as ff
from ._film_numpy import assemble_numpy
from .contact import ContactTable, build_contact_table, local_film, table_eval
from .deformation import InfluenceOperator, influence_operator
from .errors import InputError, ReynoldsConvergenceError
from .film_state import FilmState
from .geometry import FilmGrid, make_grid
from .linesearch import MeritLineSearch
from .params import Bearing
from .results import FilmSolution
from .sparse_lu import OrderedLU, OrderedPattern, ordered_pattern

__all__ = ["FilmProblem", "FilmState", "assemble_numpy", "solve_film"]

logger = logging.getLogger(__name__)

# Gauss–Legendre points per axial interval of the contact integrals (load, k_c, their Jacobian),
# in the film variable h between the rows, weighted by the axial-flux profile
# (FilmProblem._profile_weight). The asperity pressure decays over a fraction of σ while the film
# rises by several σ across an end cell, where the last contact sits (the film is thinnest at the
# free ends): node values weigh it by whatever the nearest row happens to see. 8 points integrate
# that tail to < 1e-4 against 32 at the Table 3 and lift-off points (tests/test_contact.py).
CONTACT_GAUSS_POINTS = 8
_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(CONTACT_GAUSS_POINTS)
_GAUSS_T = 0.5 * (_GAUSS_T + 1.0)  # on [0, 1]
_GAUSS_W = 0.5 * _GAUSS_W

# Trust region of the soft bush: one Newton step may change the predicted bush deformation at a
# node by at most this fraction of the local film. Without it, a step from a thin rigid film
# predicts pressures whose deformation opens the film many times over, and the iteration
# oscillates between overshoots (soft elastohydrodynamic contact).
MAX_FILM_CHANGE = 0.5


@dataclass(eq=False)
class _Profile:
    """A film's axial-flux profile at the Gauss points (``FilmProblem._profile``): the gaps
    ``hq`` [m], the weight φ_p h³ and its h-derivative, their Gauss sum per interval, the
    weighted mean position t̄, and the contact table at ``hq`` (filled on first use)."""

    hq: np.ndarray
    w: np.ndarray
    dw: np.ndarray
    den: np.ndarray
    frac: np.ndarray
    vals: np.ndarray | None = None


def _at_gauss(x: np.ndarray) -> np.ndarray:
    """A nodal field (n_theta, rows) on the straight segment of each axial interval at the Gauss
    points, (n_theta, rows − 1, CONTACT_GAUSS_POINTS)."""
    t = _GAUSS_T[None, None, :]
    return x[:, :-1, None] + t * (x[:, 1:, None] - x[:, :-1, None])


def negative_pressure(pu: np.ndarray, cav: np.ndarray) -> float:
    """Deepest free-node pressure below zero, relative to the largest pressure [-].

    The complementarity residual weighs each node by its diagonal, the film's conductance. Where
    the film is below its gap floor that is tiny, and a free node can sit at −5 MPa with the
    residual inside a loose tolerance (1e-2, 64 × 15, next to the contact). Counting this measure
    in the residual keeps such an iterate from passing as converged.
    """
    free = pu[~cav]
    low = float(free.min()) if free.size else 0.0
    if low >= 0.0:
        return 0.0
    top = float(pu.max())
    return -low / top if top > 0.0 else math.inf


def returned_pressure(p: np.ndarray, cav: np.ndarray) -> np.ndarray:
    """The film pressure as a FilmState holds it: 0 on ruptured nodes, never below 0 [Pa].

    A free node of a converged solve may still read −1e-18 Pa (round-off), or down to
    −tol · max p (``negative_pressure``); p ≥ 0 is the complementarity's own condition.
    """
    rows, nu = p.shape[1], cav.shape[1]
    return np.maximum(np.where(np.pad(cav, ((0, 0), (1, rows - 1 - nu))), 0.0, p), 0.0)


def _pair(name: str, value) -> np.ndarray:
    """``value`` as the two components (ξ, κ) [m or m/s], or an InputError naming ``name``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.size != 2:
        raise InputError(name, value, "two numbers (ξ, κ)")
    return a.reshape(2)


def _hold_ruptured(cav, diag, J, Ge, Gv) -> None:
    """Make the ruptured rows read ``d·p = 0`` (identity rows scaled by d, no sensitivities)."""
    J[cav] = 0.0
    J[cav, 0] = diag[cav]
    Ge[cav] = 0.0
    Gv[cav] = 0.0


class FilmProblem:
    """Discretisation of one configuration, reused for every journal position and speed.

    Parameters
    ----------
    bearing : Bearing
        Configuration (grid, geometry, grooves, surface, bush).
    """

    def __init__(self, bearing: Bearing) -> None:
        self.bearing = bearing
        self.grid: FilmGrid = make_grid(bearing)
        # θ quadrature: R_B Δθ [m] times each column's cell width (FilmGrid.cell_width), kept as
        # two factors so that every bore integral multiplies in the same order (bore_force)
        self.theta_step = bearing.geometry.radius * (2.0 * math.pi / self.grid.n_theta)
        self.table: ContactTable = build_contact_table(bearing)
        self.influence: InfluenceOperator | None = None
        self._ifm_stencil_pattern = None  # CSR pattern of ∂R/∂h (solver.film_ifm), built on first use
        self._profile_cache: tuple[np.ndarray, _Profile] | None = None  # last film (FilmProblem._profile)
        if bearing.bush.deformation == "ifm":
            b, geo = bearing.bush, bearing.geometry
            self.influence = influence_operator(b.modulus, b.poisson, b.thickness, geo.radius,
                                                geo.length, bearing.grid.n_theta,
                                                bearing.grid.n_axial, self.grid.mirror)
            # the self coefficient is the local part, solved node by node with the contact
            self.alpha = self.influence.self_coefficient
        else:
            self.alpha = bearing.bush.compliance
        # each node's cell width, for the bush's loads (nonlocal_deformation); None without edges
        width = self.grid.cell_width
        self._load_width = None if np.all(width == 1.0) else width[:, None]
        self.rough = not bearing.surface.smooth
        C = bearing.geometry.clearance
        sigma = bearing.surface.roughness
        self.sigma = sigma if self.rough else C  # only a length scale when smooth
        self.h_floor = bearing.film.gap_floor * sigma if self.rough else bearing.film.smooth_gap_floor * C
        self.htol = 1e-9 * C
        g = self.grid
        self.base = np.repeat((C + g.groove)[:, None], g.rows, axis=1)
        self._pattern()

    def _pattern(self) -> None:
        """CSC structure of the five-point Jacobian on the unknown nodes (computed once)."""
        g = self.grid
        nt, nu = g.n_theta, g.unknown_rows
        i, jj = np.meshgrid(np.arange(nt), np.arange(nu), indexing="ij")
        node = i * nu + jj
        cols = np.stack([node, ((i + 1) % nt) * nu + jj, ((i - 1) % nt) * nu + jj,
                         node + 1, node - 1], axis=-1)
        valid = np.ones((nt, nu, 5), dtype=bool)
        valid[:, nu - 1, 3] = False  # north of the last unknown row: end row or mirrored into S
        valid[:, 0, 4] = False  # south of the first unknown row: the end row (p = 0)
        rows = np.broadcast_to(node[..., None], cols.shape)
        r, c = rows[valid], cols[valid]
        order = np.lexsort((r, c))
        self._valid = valid
        self._order = order
        self._indices = r[order].astype(np.int32)
        self._indptr = np.searchsorted(c[order], np.arange(nt * nu + 1)).astype(np.int32)
        self._n = nt * nu
        self._lu_order: OrderedPattern | None = None  # sparse_lu order of this pattern, on first use

    def rigid_film(self, position: np.ndarray) -> np.ndarray:
        """Film of the undeformed bush, h_geo + h_gro, on the stored rows [m]."""
        g = self.grid
        return self.base - position[0] * g.cos[:, None] - position[1] * g.sin[:, None]

    def _csc(self, J: np.ndarray) -> sp.csc_matrix:
        data = J[self._valid][self._order]
        return sp.csc_matrix((data, self._indices, self._indptr), shape=(self._n, self._n))

    def factorise(self, A: sp.csc_matrix) -> OrderedLU:
        """Sparse LU of a matrix on the Jacobian's pattern (from :meth:`_csc`).

        In the pattern's fill-reducing order, computed on first use and kept per process
        (:mod:`solver.sparse_lu`). Raises RuntimeError (SuperLU's) if A is exactly singular.
        """
        if self._lu_order is None:
            self._lu_order = ordered_pattern(self._indices, self._indptr, self._n)
        return self._lu_order.factorise(A.data)

    def _assemble(self, p, h, dhdp, factor, u_half, vel):
        """The Reynolds kernel at film h with local film sensitivity ``dhdp`` = ∂h/∂p [m/Pa]."""
        from ._film_jit import assemble

        g = self.grid
        return assemble(
            p, h, dhdp, -g.cos[:, None] * factor, -g.sin[:, None] * factor,
            g.cos, g.sin, float(vel[0]), float(vel[1]), g.dx, g.dy, u_half,
            1.0 / (12.0 * self.bearing.lubricant.viscosity), self.sigma, self.h_floor,
            self.rough, g.mirror, g.face_weight, g.cell_width)

    def contact_columns(self, h: np.ndarray, which: int, dh: np.ndarray | None = None) -> np.ndarray:
        """∫ over y of a contact-table quantity on each θ column [·m], sub-cell in y.

        ``which``: 0 = p_c(h), 2 = the local stiffness k(h); 1 = the derivative of the 0-integral
        along a nodal film change ``dh`` [m]. Over the full width (the mirrored half counted
        twice). Inside each axial interval the film follows the profile of the 1-D axial flux
        (see :meth:`_profile_weight`), not a straight line between the rows.
        """
        prof = self._profile(h)
        w, dw, den = prof.w, prof.dw, prof.den
        if prof.vals is None:
            prof.vals = table_eval(self.table, prof.hq)
        vals = prof.vals
        if which == 1:
            dq = _at_gauss(dh)
            num = np.einsum("ijk,k->ij", vals[0] * w, _GAUSS_W)
            dnum = np.einsum("ijk,k->ij", (vals[1] * w + vals[0] * dw) * dq, _GAUSS_W)
            dden = np.einsum("ijk,k->ij", dw * dq, _GAUSS_W)
            mean = dnum / den - num * dden / den**2
        else:
            mean = np.einsum("ijk,k->ij", vals[which] * w, _GAUSS_W) / den
        return self._axial_sum(mean)

    def film_columns(self, p: np.ndarray, h: np.ndarray, dp: np.ndarray | None = None,
                     dh: np.ndarray | None = None) -> np.ndarray:
        """∫ p dy on each θ column [Pa·m], sub-cell in y; with ``dp``, ``dh`` its derivative.

        Inside each axial interval the film follows the axial-flux profile of
        :meth:`_profile_weight`, and the pressure follows the film: with a constant flux
        q = −g ∂p/∂y and ∫ g dh linear in y, ∂p/∂h is constant along the interval, so p is
        linear in h there, and ∫ p dy = Δy [p_l + (p_r − p_l) t̄] with t̄ the g-weighted mean of
        the position t ∈ [0, 1] on the straight segment in h. With h_l = h_r (rigid bush) t̄ = 1/2,
        the trapezoid rule. Where it matters: at a free end the film closes and p climbs most of
        its rise close to the end row, which the trapezoid misses (at 8000 N, 100 r/min on
        160 × 41 the film force is 0.6 % low with it, 0.2 % with the profile, against 161 axial
        nodes; docs/validation.md §3). Over the full width (the mirrored half counted twice).
        With the influence bush, whose gap does not follow the local pressure alone, the
        trapezoid rule.

        Parameters
        ----------
        p, h : ndarray (n_theta, rows)
            Pressure [Pa] (0 on the end rows and where ruptured) and film [m].
        dp, dh : ndarray (n_theta, rows), optional
            A change of the pressure [Pa] and of the film [m] along which to differentiate.
        """
        g = self.grid
        if self.influence is not None:
            # p linear in h needs dh = α dp, the local bush: with the bonded layer the gap also
            # moves with the pressure elsewhere, and the trapezoid rule converges better (k_ξξ
            # on 160 × 41 against 320 × 81: +0.88 / −0.07 % at 2500 / 8000 N, against +1.33 /
            # +2.12 % with the profile; docs/validation.md §3).
            f = p if dp is None else dp
            return f @ g.weights
        t = _GAUSS_T[None, None, :]
        prof = self._profile(h)
        dw, den, frac = prof.dw, prof.den, prof.frac
        if dp is None:
            mean = p[:, :-1] + (p[:, 1:] - p[:, :-1]) * frac
        else:
            dq = _at_gauss(dh)
            dfrac = (np.einsum("ijk,k->ij", dw * dq * t, _GAUSS_W)
                     - frac * np.einsum("ijk,k->ij", dw * dq, _GAUSS_W)) / den
            mean = dp[:, :-1] + (dp[:, 1:] - dp[:, :-1]) * frac + (p[:, 1:] - p[:, :-1]) * dfrac
        return self._axial_sum(mean)

    def _axial_sum(self, mean: np.ndarray) -> np.ndarray:
        """Per θ column, the sum over the axial intervals of their means times Δy, over the full
        width (the mirrored half counted twice)."""
        cols = self.grid.dy * mean.sum(axis=1)
        return 2.0 * cols if self.grid.mirror else cols

    def _profile(self, h: np.ndarray) -> _Profile:
        """The axial-flux profile of film ``h`` at the Gauss points of every axial interval.

        Cached for the last film seen (compared by value): the equilibrium's force, its Jacobian
        and k_c integrate over the same film three to six times, and the table and weights are
        most of the cost of each integral.
        """
        c = self._profile_cache
        if c is not None and c[0].shape == h.shape and np.array_equal(c[0], h):
            return c[1]
        t = _GAUSS_T[None, None, :]
        hq = _at_gauss(h)
        w, dw = self._profile_weight(hq)
        den = np.einsum("ijk,k->ij", w, _GAUSS_W)
        prof = _Profile(hq=hq, w=w, dw=dw, den=den, frac=np.einsum("ijk,k->ij", w * t, _GAUSS_W) / den)
        self._profile_cache = (np.array(h, copy=True), prof)
        return prof

    def _profile_weight(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The axial conductance φ_p h³ (its 12 η dropped) and its h-derivative, at film ``h``.

        Why it weighs the contact integrals: along an axial line the rigid gap is constant
        (aligned journal, straight grooves), so with the local bush dh = α dp, and a constant
        axial flux through the interval, q = −g(h) ∂p/∂y, makes ∫ g dh linear in y (a Kirchhoff
        transform). The film then rises steeply where it is thin: at a free end, where p falls
        to 0 and the gap closes, it climbs most of its rise within the first tenth of the end
        cell, and the last asperity contact sits in that sliver. In the variable h this is
        ∫ f(h(y)) dy = Δy ∫ f g dh / ∫ g dh over [h_l, h_r]: a g-weighted mean of f on the
        straight segment, and the plain mean when h_l = h_r (rigid bush, dry contact). Exact for
        the Winkler bush where the film pressure sets the gap (p_c ≪ p_h in the interval, as at
        the ends near lift-off); elsewhere, and for the influence bush, one more second-order
        interpolation. (Weighting by g (1 − α dp_c/dh), which keeps p_c in dh = α dp, was tried:
        it converges no better with the axial grid, docs/validation.md §3.)
        Below the gap floor g is held (as in the kernel), and so is the weight.
        """
        return ff.poiseuille_content(h, self.h_floor, self.sigma, self.rough)

    def contact_force(self, h: np.ndarray, dh: np.ndarray | None = None) -> np.ndarray:
        """Asperity contact force on the journal [F_ξ, F_κ] [N] at film ``h`` (sub-cell in y).

        With ``dh`` (a nodal film change [m]): the force's derivative along it instead [N].
        """
        if not self.table.active:
            return np.zeros(2)
        return self.bore_force(self.contact_columns(h, 0 if dh is None else 1, dh))

    def bore_force(self, cols: np.ndarray) -> np.ndarray:
        """−∫ f · n dA over the bore, [ξ, κ] [N], from the axial integrals ∫ f dy of each θ column.

        Each column counts over its cell's width (``FilmGrid.cell_width``: to the true groove edge
        next to a groove).
        """
        g = self.grid
        wc = cols * g.cell_width
        return -self.theta_step * np.array([np.dot(wc, g.cos), np.dot(wc, g.sin)])

    def bore_integral(self, cols: np.ndarray) -> float:
        """∫ f dA over the bore [·m²] from the axial integrals ∫ f dy of each θ column (each over
        its cell's width, as in :meth:`bore_force`)."""
        return float(self.theta_step * np.dot(self.grid.cell_width, cols))

    def nonlocal_deformation(self, q: np.ndarray) -> np.ndarray:
        """(A − α I)(w q): the non-local part of the influence-bush deformation [m].

        A is built for full cells; each node's load acts over its own cell's width w
        (``FilmGrid.cell_width``), as in the film's force and load balance, so a land node next
        to a groove edge loads the bush with the land it really has. Without the weights the
        bonded layer's k_ξξ at 8000 N, 100 r/min scattered over ±2.8 % from 320 to 960 × 81
        nodes; with them 320, 640 and 800 × 81 agree within 0.3 % (docs/validation.md §3). The
        local part α q stays unweighted (weighting it too did not settle).
        """
        wq = q * self._load_width if self._load_width is not None else q
        return self.influence.apply(wq) - self.alpha * wq

    def _local(self, hr, p):
        return local_film(self.table, hr, p, self.alpha, self.htol)

    def _evaluate(self, p, hr, u_half, vel):
        g = self.grid
        h, pc, dpc, worst = local_film(self.table, hr, p, self.alpha, self.htol)
        factor = 1.0 / (1.0 - self.alpha * dpc)
        R, diag, J, Ge, Gv, src, Jh = self._assemble(p, h, self.alpha * factor, factor, u_half, vel)
        pu = p[:, 1:1 + g.unknown_rows]
        cav = diag * pu <= R
        phi = np.where(cav, diag * pu, R)
        return h, pc, dpc, factor, R, diag, J, Ge, Gv, src, cav, phi, worst, Jh

    def solve(self, position, speed: float, velocity=(0.0, 0.0), p0: np.ndarray | None = None,
              tol: float | None = None, max_iterations: int | None = None,
              s0: np.ndarray | None = None) -> FilmState:
        """Solve the film at one journal position, speed and velocity.

        Parameters
        ----------
        position : array_like (2,)
            Journal centre (e_ξ, e_κ) [m].
        speed : float
            ω_j [rad/s].
        velocity : array_like (2,)
            Journal centre velocity (v_ξ, v_κ) [m/s] (squeeze film).
        p0 : ndarray (n_theta, rows), optional
            Starting pressure (warm start) [Pa].
        s0 : ndarray (n_theta, rows), optional
            Starting non-local deformation (influence bush; default: from ``p0``) [m].
        tol : float, optional
            Relative complementarity residual (default ``bearing.tolerances.reynolds``).
        max_iterations : int, optional

        Returns
        -------
        FilmState
            ``success`` False when the tolerance was not met (never raised here).
        """
        e, vel = _pair("position", position), _pair("velocity", velocity)
        if not (np.all(np.isfinite(e)) and np.all(np.isfinite(vel)) and math.isfinite(speed)):
            raise InputError("position/velocity/speed", (e.tolist(), vel.tolist(), speed), "finite numbers")
        tol = self.bearing.tolerances.reynolds if tol is None else tol
        maxit = self.bearing.tolerances.max_reynolds_iterations if max_iterations is None else max_iterations
        if self.influence is not None:
            from .film_ifm import solve_ifm

            return solve_ifm(self, e, speed, vel, p0, s0, tol, maxit)
        g = self.grid
        nt, nu = g.n_theta, g.unknown_rows
        hr = self.rigid_film(e)
        u_half = 0.5 * speed * self.bearing.geometry.radius
        p = np.zeros((nt, g.rows))
        if p0 is not None:
            p[:, 1:1 + nu] = np.asarray(p0)[:, 1:1 + nu]
        lu = lu_cav = None
        p_prev = delta = None
        ls = MeritLineSearch()
        it = 0
        while True:
            ev = self._evaluate(p, hr, u_half, vel)
            h, pc, dpc, factor, _, diag, J, Ge, Gv, src, cav, phi, worst, _ = ev
            scale = float(src.max())
            merit = float(np.linalg.norm(phi))
            # Without a Couette or squeeze source p = 0 solves the problem exactly.
            res = float(np.abs(phi).max()) / scale if scale > 0.0 else (math.inf if np.any(p) else 0.0)
            res = max(res, negative_pressure(p[:, 1:1 + nu], cav))
            logger.debug("  film it %d: res %.3g merit %.3g step %.3g cav %d", it, res, merit, ls.step,
                         int(np.count_nonzero(cav)))
            if res <= tol or it >= maxit:
                break
            if ls.backtrack(merit):  # along the last Newton direction
                p = p_prev + ls.step * delta
                it += 1
                continue
            ls.new_direction(cav)
            _hold_ruptured(cav, diag, J, Ge, Gv)
            if scale == 0.0:
                p[:] = 0.0
                it += 1
                continue
            try:
                lu = self.factorise(self._csc(J))
            except RuntimeError:  # singular Jacobian: report the iterate as unconverged
                break
            lu_cav = cav
            delta_u = -lu.solve(phi.ravel())
            if not np.all(np.isfinite(delta_u)):
                break
            delta = np.zeros_like(p)
            delta[:, 1:1 + nu] = delta_u.reshape(nt, nu)
            step = 1.0
            if self.alpha > 0.0:
                dh = np.abs(self.alpha * factor[:, 1:1 + nu] * delta[:, 1:1 + nu])
                room = MAX_FILM_CHANGE * np.maximum(h[:, 1:1 + nu], self.h_floor)
                worst_ratio = float(np.max(dh / room))
                if worst_ratio > 1.0:
                    step = 1.0 / worst_ratio
            ls.accept(merit, step)
            p_prev = p
            p = p + step * delta
            it += 1
        _hold_ruptured(cav, diag, J, Ge, Gv)
        from ._contact_jit import MAX_LOCAL_ITERATIONS

        success = bool(res <= tol and worst <= MAX_LOCAL_ITERATIONS)
        p_out = returned_pressure(p, cav)
        return FilmState(
            problem=self, position=e, speed=float(speed), velocity=vel, p=p_out, h=h, pc=pc,
            dpc=dpc, factor=factor, jac=self._csc(J), ge=Ge.reshape(nt * nu, 2),
            gv=Gv.reshape(nt * nu, 2), cavitated=cav, iterations=it, residual=res, success=success,
            _lu_last_step=lu if success and lu_cav is not None and np.array_equal(lu_cav, cav) else None,
        )


def solve_film(bearing: Bearing, position, speed: float, velocity=(0.0, 0.0),
               problem: FilmProblem | None = None) -> FilmSolution:
    """Solve the film at a prescribed journal position; raise if it does not converge.

    Parameters
    ----------
    bearing : Bearing
    position : array_like (2,)
        (e_ξ, e_κ) [m].
    speed : float
        ω_j [rad/s].
    velocity : array_like (2,)
        (v_ξ, v_κ) [m/s].
    problem : FilmProblem, optional
        Reuse a discretisation of ``bearing``.

    Raises
    ------
    ReynoldsConvergenceError
        With the unconverged :class:`FilmSolution` as ``reached``.
    """
    pr = problem if problem is not None else FilmProblem(bearing)
    st = pr.solve(position, speed, velocity)
    sol = st.solution()
    if not st.success:
        raise ReynoldsConvergenceError("film solve did not converge", st.iterations, st.residual, sol)
    return sol
