"""The solved film at one journal position: its forces, its linearisation, its record.

:class:`FilmState` is what :meth:`solver.reynolds.FilmProblem.solve` (and the influence-bush
solve, :mod:`solver.film_ifm`) returns: the converged pressure, film and contact fields, the
Jacobian at the solution, and the integrals built on them: the film and contact forces, the
force Jacobian of the position search, the linearised stiffness and damping (Eq. 5–9, the
ruptured set held) and k_c (Eq. 16–18). Split from :mod:`solver.reynolds`, which assembles and
solves the film equation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from . import flow_factors as ff
from .errors import ReynoldsConvergenceError
from .results import FilmSolution

if TYPE_CHECKING:
    from .reynolds import FilmProblem

__all__ = ["FilmState"]

GMRES_MAXITER_REPORT = 400  # reported with a failed linearised influence-bush solve


@dataclass(eq=False)
class FilmState:
    """A converged (or last) film solve with what is needed to linearise it.

    Not frozen: it caches the LU factorisation lazily. Public results are :class:`FilmSolution`.
    """

    problem: FilmProblem
    position: np.ndarray
    speed: float
    velocity: np.ndarray
    p: np.ndarray  # (n_theta, rows) film pressure
    h: np.ndarray
    pc: np.ndarray
    dpc: np.ndarray
    factor: np.ndarray  # 1 / (1 − α dp_c/dh)
    jac: sp.csc_matrix  # ∂Φ/∂p at the solution (ruptured rows = identity·d)
    ge: np.ndarray  # (nu·n_theta, 2) ∂Φ/∂e at fixed p
    gv: np.ndarray  # (nu·n_theta, 2) ∂Φ/∂v
    cavitated: np.ndarray
    iterations: int
    residual: float
    success: bool
    shift: np.ndarray | None = None  # non-local bush deformation s = N q (influence bush only)
    jh: np.ndarray | None = None  # ∂R/∂h stencil at the solution (influence bush only)
    krylov_iterations: int = 0  # GMRES iterations of the influence-bush solve
    _lu: object = None
    _lu_last_step: object = None  # LU of the last Newton step's matrix (same ruptured set)
    _ifm_sens: object = None  # cached (dp, ds) of the four perturbations (influence bush)
    _position_sens: object = None  # (dp, ds) along (e_ξ, e_κ) of the last force_jacobian

    # ---- integrals -------------------------------------------------------------------------
    def _film_force_change(self, dp: np.ndarray, dh: np.ndarray) -> np.ndarray:
        """Change of the film force [N] along a pressure change ``dp`` [Pa] and film change ``dh`` [m].

        The film force's axial integral follows the film's profile (``FilmProblem.film_columns``),
        so it moves with the film as well as with the pressure.
        """
        return self.problem.bore_force(self.problem.film_columns(self.p, self.h, dp, dh))

    def _film_changes(self, dp: np.ndarray, ds: np.ndarray | None, normals: bool) -> np.ndarray:
        """Film changes [m] of the perturbations ``dp`` (k, n_theta, rows) [Pa per unit].

        ``normals``: the perturbations are the journal positions (e_ξ, e_κ), which move the rigid
        gap by −n; else velocities (the gap moves only with the bush). ``ds``: the non-local
        deformation's part (influence bush), (k, n_theta, rows) [m per unit], or None.
        """
        pr = self.problem
        out = pr.alpha * dp + (0.0 if ds is None else ds)
        if normals:
            out = out - np.stack([pr.grid.cos, pr.grid.sin])[:, :, None]
        return self.factor * out

    @property
    def film_force(self) -> np.ndarray:
        """Film force on the journal [F_ξ, F_κ] [N] (sub-cell in y, ``FilmProblem.film_columns``)."""
        return self.problem.bore_force(self.problem.film_columns(self.p, self.h))

    @property
    def contact_force(self) -> np.ndarray:
        """Asperity contact force on the journal [F_ξ, F_κ] [N] (sub-cell in y)."""
        return self.problem.contact_force(self.h)

    # ---- linearisation -----------------------------------------------------------------------
    def _solve_linear(self, rhs: np.ndarray, approximate: bool = False) -> np.ndarray:
        if approximate and self._lu is None and self._lu_last_step is not None:
            return self._lu_last_step.solve(rhs)
        if self._lu is None:
            self._lu = self.problem.factorise(self.jac)
        return self._lu.solve(rhs)

    def sensitivities(self, approximate: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """∂p/∂(e_ξ, e_κ) [Pa/m] and ∂p/∂(v_ξ, v_κ) [Pa·s/m], each (2, n_theta, rows).

        From the linearised film equation at the solution with the ruptured set held (Eq. 5–7:
        perturbation pressures vanish where p_h = 0), including the local bush deformation.
        """
        pr = self.problem
        nt, rows, nu = pr.grid.n_theta, pr.grid.rows, pr.grid.unknown_rows
        if pr.influence is not None:
            sol = self._ifm_sensitivities(positions_only=approximate)[0]
            if sol.shape[1] == 2:  # only the position columns (force Jacobian): no velocities
                sol = np.column_stack([sol, np.zeros_like(sol)])
        else:
            sol = -self._solve_linear(np.column_stack([self.ge, self.gv]), approximate)
        out = np.zeros((4, nt, rows))
        out[:, :, 1:1 + nu] = sol.T.reshape(4, nt, nu)
        return out[:2], out[2:]

    def _ifm_right_hand_sides(self) -> tuple[np.ndarray, np.ndarray]:
        """(r_Φ, r_Ψ) of the perturbations (e_ξ, e_κ, v_ξ, v_κ) in the two-block system of
        :func:`solver.film_ifm.two_block_solve`: (n_theta·nu, 4) and (n_theta·rows, 4).

        A position moves the rigid gap by −n, so the contact moves the non-local deformation by
        N (f dp_c/dh n); a velocity moves neither.
        """
        g = self.problem.grid
        dn = self.dpc * self.factor
        r_psi = np.zeros((4, g.n_theta, g.rows))
        r_psi[:2] = self.problem.nonlocal_deformation(dn * np.stack([g.cos, g.sin])[:, :, None])
        return np.column_stack([self.ge, self.gv]), r_psi.reshape(4, -1).T

    def _ifm_sensitivities(self, positions_only: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(dp, ds) of the perturbations (e_ξ, e_κ, v_ξ, v_κ), influence bush (cached).

        ``positions_only``: the two position columns, to a looser tolerance (the Newton search
        on the journal position needs a Jacobian, not a coefficient).
        """
        need = 2 if positions_only else 4
        if self._ifm_sens is None or self._ifm_sens[0].shape[1] < need:
            from .film_ifm import JACOBIAN_RTOL, SENSITIVITY_RTOL, two_block_solve

            pr = self.problem
            if positions_only and self._lu is None and self._lu_last_step is not None:
                # The Newton search's Jacobian: δp eliminated with the last step's LU (same
                # ruptured set, a quadratically small step away), as the Winkler solve does.
                lu = self._lu_last_step
            else:
                if self._lu is None:
                    self._lu = self.problem.factorise(self.jac)
                lu = self._lu
            r_phi, r_psi = self._ifm_right_hand_sides()
            rtol = JACOBIAN_RTOL if positions_only else SENSITIVITY_RTOL
            dp, ds, _, ok = two_block_solve(pr, lu, self.jh, self.factor, self.dpc,
                                            self.cavitated, r_phi[:, :need], r_psi[:, :need], rtol)
            if not ok:
                raise ReynoldsConvergenceError("linearised influence-bush film (GMRES)",
                                               GMRES_MAXITER_REPORT, SENSITIVITY_RTOL, self.solution())
            self._ifm_sens = (dp, ds)
        return self._ifm_sens

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Film stiffness k_ij = −∂F_i/∂e_j [N/m] and damping b_ij = −∂F_i/∂v_j [N·s/m]."""
        dpe, dpv = self.sensitivities()
        pr = self.problem
        nt, rows = pr.grid.n_theta, pr.grid.rows
        ds = (self._ifm_sensitivities()[1].T.reshape(4, nt, rows) if pr.influence is not None
              else np.zeros((4, nt, rows)))
        dhe = self._film_changes(dpe, ds[:2], normals=True)
        dhv = self._film_changes(dpv, ds[2:], normals=False)
        k = -np.column_stack([self._film_force_change(dpe[j], dhe[j]) for j in range(2)])
        b = -np.column_stack([self._film_force_change(dpv[j], dhv[j]) for j in range(2)])
        return k, b

    def force_jacobian(self) -> np.ndarray:
        """d(F_film + F_contact)/d(e_ξ, e_κ) at fixed velocity [N/m], 2×2.

        For the Newton search on the journal position only: it may use the factorisation of the
        film solve's last Newton step (the matrix one quadratically small step earlier, same
        ruptured set) instead of a new one. The coefficients always use the exact matrix.
        """
        pr = self.problem
        if pr.influence is not None:
            self._ifm_sensitivities(positions_only=True)
        dpe, _ = self.sensitivities(approximate=True)
        nt, rows = pr.grid.n_theta, pr.grid.rows
        ds = (self._ifm_sensitivities(positions_only=True)[1][:, :2].T.reshape(2, nt, rows)
              if pr.influence is not None else np.zeros((2, nt, rows)))
        self._position_sens = (dpe, ds)
        dh = self._film_changes(dpe, ds, normals=True)
        return np.column_stack([self._film_force_change(dpe[j], dh[j]) + pr.contact_force(self.h, dh[j])
                                for j in range(2)])

    def predicted(self, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Film pressure [Pa] and non-local deformation [m] to first order at ``position + dx``.

        The warm start of the position search's trial at x + dx: the solution moved along the
        position sensitivities of the last :meth:`force_jacobian` (ruptured set held), p clipped
        at 0. Without a force Jacobian yet, the solution itself.
        """
        if self._position_sens is None:
            return self.p, self.shift
        dpe, ds = self._position_sens
        p = np.maximum(self.p + dx[0] * dpe[0] + dx[1] * dpe[1], 0.0)
        s = None if self.shift is None else self.shift + dx[0] * ds[0] + dx[1] * ds[1]
        return p, s

    def contact_stiffness(self) -> float:
        """k_c: the Eq. 18 local contact stiffness integrated over the bore [N/m] (sub-cell in y)."""
        pr = self.problem
        if not pr.table.active:
            return 0.0
        return pr.bore_integral(pr.contact_columns(self.h, 2))

    def viscous_friction(self) -> float:
        """Viscous friction force of the film on the journal, opposing rotation [N].

        **[A]** Smooth-film shear on the local gap (no Patir–Cheng shear-stress factors), the
        gap floored at the film model's ``h_floor``: Couette ``η ω R / h`` plus the Poiseuille
        part ``(h / 2) ∂p/∂x``, integrated over the bore. The cavitated zone is taken as full
        of water (Couette shear everywhere), which bounds the friction from above.

        The Poiseuille part is taken per face interval as the film equation sees it: each node's
        gap over its share of the interval, the pressure linear in each share and continuous in
        flux at the step (the series face of ``solver._film_jit.series_face``). So the pressure
        drop at a groove edge falls on the land, and a 2 mm groove bottom adds almost nothing; a
        central difference across the edge, times the groove's depth, gave it −1.4 N of the
        −1.2 N Poiseuille total at 4050 N, 400 r/min.
        """
        pr = self.problem
        g = pr.grid
        h = np.maximum(self.h, pr.h_floor)
        couette = pr.bearing.lubricant.viscosity * self.speed * pr.bearing.geometry.radius / h
        cond = ff.poiseuille_content(self.h, pr.h_floor, pr.sigma, pr.rough)[0]
        a = g.face_weight[:, None]
        hE, pE, cE = (np.roll(x, -1, axis=0) for x in (h, self.p, cond))
        den = cond * (1.0 - a) + cE * a
        pb = np.where(den > 0.0, (cond * (1.0 - a) * self.p + cE * a * pE) / np.where(den > 0.0, den, 1.0),
                      0.5 * (self.p + pE))  # the pressure at the step, by flux continuity
        poiseuille = 0.5 * (h * (pb - self.p) + hE * (pE - pb))  # ∫ (h/2) dp over each interval
        return pr.bore_integral(couette @ g.weights) + float(np.sum(poiseuille @ g.weights))

    def solution(self) -> FilmSolution:
        """Public record of this film (fields on the full width)."""
        g = self.problem.grid
        nu = g.unknown_rows
        return FilmSolution(
            theta=g.theta.copy(), y=g.y.copy(), h=g.full(self.h), p_h=g.full(self.p),
            p_c=g.full(self.pc), film_force=self.film_force, contact_force=self.contact_force,
            iterations=self.iterations, residual=self.residual, success=self.success,
            cavitated_fraction=float(np.count_nonzero(self.cavitated)) / (g.n_theta * nu),
            shift=None if self.shift is None else self.shift.copy(),
        )
