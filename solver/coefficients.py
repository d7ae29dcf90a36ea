"""Water-film stiffness and damping coefficients (docs/model.md §5, Eq. 5–9).

``k_ij = −∂F_i/∂x_j`` and ``b_ij = −∂F_i/∂ẋ_j`` for i, j ∈ {ξ, κ}, at the equilibrium, film force
only (the asperity contact enters the dynamics through k_c).

Two independent ways:

* ``"linear"`` (fast path): the linearised film equation at the solution — the Jacobian of the
  discrete Reynolds equation with the ruptured set held (p' = 0 where p_h = 0, Eq. 5–7), four
  right-hand sides on one LU factorisation. The local bush deformation is linearised with it.
  (Eq. 9 as printed repeats Eq. 8's integrands; the damping uses the velocity perturbations.)
* ``"fd"`` (check): central differences of the full nonlinear film solve, displacement step
  1e-3·C and velocity step 1e-3·C·ω, the ruptured set free to move.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError, ReynoldsConvergenceError, check_finite
from .results import Coefficients
from .reynolds import FilmState

__all__ = ["film_coefficients"]

FD_STEP = 1e-3  # relative step of the finite differences (docs/model.md §5)
FD_STEP_MAX = 0.1  # largest step accepted (relative to C): beyond it the difference is not linear
# The perturbed solves must resolve force changes of order FD_STEP, far below the 1e-6
# complementarity tolerance of a plain solve: they are converged to this instead.
FD_TOLERANCE = 1e-12


def film_coefficients(state: FilmState, method: str = "linear", step: float = FD_STEP) -> Coefficients:
    """Stiffness [N/m] and damping [N·s/m] of the film about a solved state.

    Parameters
    ----------
    state : FilmState
        A converged film solve (usually the equilibrium's).
    method : {"linear", "fd"}
    step : float
        Relative finite-difference step (``"fd"`` only).

    Raises
    ------
    ReynoldsConvergenceError
        If a perturbed solve (``"fd"``) does not converge.
    """
    if method == "linear":
        k, b = state.coefficients()
        return Coefficients(k=k, b=b, method="linear")
    if method != "fd":
        raise InputError("method", method, "'linear' or 'fd'")
    # A central difference of a smooth force: 0 divides by zero (NaN coefficients), and a step
    # of a tenth of C or more leaves the linear range (the perturbed solves stop converging).
    step = check_finite("step", step, 0.0, FD_STEP_MAX, lo_open=True, unit="(relative to C)")
    pr = state.problem
    C = pr.bearing.geometry.clearance
    de = step * C
    dv = step * C * max(abs(state.speed), 1.0)
    k = np.zeros((2, 2))
    b = np.zeros((2, 2))
    for j in range(2):
        for target, delta in ((k, de), (b, dv)):
            forces = []
            for sign in (1.0, -1.0):
                pos = state.position.copy()
                vel = state.velocity.copy()
                if target is k:
                    pos[j] += sign * delta
                else:
                    vel[j] += sign * delta
                st = pr.solve(pos, state.speed, vel, p0=state.p, tol=FD_TOLERANCE)
                if not st.success:
                    raise ReynoldsConvergenceError("perturbed film solve (finite differences)",
                                                   st.iterations, st.residual, st.solution())
                forces.append(st.film_force)
            target[:, j] = -(forces[0] - forces[1]) / (2.0 * delta)
    return Coefficients(k=k, b=b, method="fd")
