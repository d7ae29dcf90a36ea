"""Journal position at which film and contact forces balance the load (docs/model.md §1 step 2).

Newton's method on the journal centre (e_ξ, e_κ), in Cartesian coordinates (no singularity at
ε = 0, and ε ≥ 1 is allowed once the bush deforms and the asperities touch). The Jacobian is the
exact derivative of film + contact force from the linearised film (the same solve that gives
the water-film coefficients), so the iteration converges quadratically near the solution; steps
are limited to a fraction of C and backtracked when the force residual grows.

Start (:mod:`solver.start`). The short-bearing (Ocvirk) position, unless the bush is soft:
where the asperity contact of the dry bearing alone needs the journal more than MAX_STEP × C
beyond the clearance (the rig's rubber: e/C ≈ 1.3–4.9), that dry-contact position is the start
(the film then carries 10–25 % of the load, and the balance is one or two Newton steps away).
From there the film solve may stall (a few nodes at the gap floor, where the conductance has a
kink, hold the trust-region steps of the film Newton); it is then reached by continuation in
speed from 4⁴ times below, every stage warm-started from the last
(:func:`_film_with_speed_continuation`).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from .errors import EquilibriumConvergenceError
from .params import Bearing, OperatingPoint
from .results import Equilibrium
from .reynolds import FilmProblem, FilmState
from .start import dry_contact_guess, ocvirk_guess

logger = logging.getLogger(__name__)

__all__ = ["solve_equilibrium", "validity_notes"]

MAX_STEP = 0.25  # largest Newton step, in units of C
MAX_BACKTRACK = 6
# A Newton step of the balance whose MAX_BACKTRACK halvings all fail to lower the force residual
# is taken anyway (it may leave a kink of the force behind), but BALANCE_STALLS of them in a row
# end the attempt as failed: the cold start's fallbacks take over, or the error is raised. On
# the rig at 500 N, 1000 r/min (below the preset's range) every step was such a step (the
# bonded layer's film solve fails at every trial beyond e/C 1.035, docs/validation.md §14), the
# residual stayed at 0.39 and the 60 iterations took over 10 minutes.
BALANCE_STALLS = 3
# ... and so does a search whose force residual has fallen by less than BALANCE_MIN_PROGRESS
# (relative) over the last BALANCE_PROGRESS_WINDOW steps: there the steps did lower the residual,
# by 0.1-1 % each, the position cycling between e/C 1.028 and 1.032 for 13 steps and 85 s. A
# search that converges lowers it by far more: the Newton steps are full or capped at 0.25 C.
BALANCE_PROGRESS_WINDOW = 6
BALANCE_MIN_PROGRESS = 0.1
# Speed continuation of a soft bush's film solve when it fails from the dry start or from its
# neighbour: from 4⁴ times below the speed, by factors of 4, refined (square roots) where a
# stage does not converge in SPEED_STAGE_ITERATIONS (a warm-started stage normally takes 3–8;
# measured on the rig grid, 12 with refinement costs less than 20 without). A direct solve from
# the dry start or a neighbour gets DIRECT_ITERATIONS before the continuation takes over.
SPEED_RATIO = 4.0
SPEED_STAGES = 4
SPEED_RATIO_MIN = 1.05
SPEED_STAGE_ITERATIONS = 12
DIRECT_ITERATIONS = 20
# A trial position of the balance search (warm from the last accepted one, or its cold restart)
# gets TRIAL_ITERATIONS: a film solve that converges does so in 10–14 iterations, and one that
# has not by 20 is almost always one that will not (on the heavy half of the Table 1 grid,
# 4000–8000 N × 250–2000 r/min, 335 of 960 film solves failed and took 87 % of the iterations;
# with this budget in place of the full 60 every point still converges, in 58 % fewer film
# iterations). A failed trial halves the step, as before.
TRIAL_ITERATIONS = 20
# Continuation in load that rescues a failed cold start (_load_continuation): first stage as a
# fraction of W, smallest step, most stages (each a warm-started equilibrium, ~1 iteration).
LOAD_FIRST_STAGE = 0.5
LOAD_MIN_STEP = 1.0 / 64.0
LOAD_MAX_STAGES = 16
# Continuation in speed of the balance (_speed_continuation), the last resort of a cold start:
# from a quarter of the speed, by factors of 2, refined where a stage fails; at most this many
# stages after the first.
BALANCE_SPEED_RATIO = 2.0
BALANCE_SPEED_STAGES = 2
BALANCE_SPEED_MAX_STAGES = 12


def _film_with_speed_continuation(pr: FilmProblem, x: np.ndarray, speed: float,
                                  s0: np.ndarray | None) -> tuple[FilmState, int]:
    """Film at position ``x`` reached by continuation in speed from (nearly) the dry bearing.

    At a speed 4⁴ times lower the film pressure is small and the dry deformation is nearly the
    solution; each stage starts from the last converged one. A stage that fails is retried at
    the geometric mean of its speed and the last converged one (down to a ratio of
    SPEED_RATIO_MIN). Returns the film at ``speed``, or the stage that failed (``success``
    False), and the film iterations spent.
    """
    ratio = SPEED_RATIO
    w = speed / ratio**SPEED_STAGES
    p = None
    s = s0
    its = 0
    done = 0.0
    while True:
        trial = pr.solve(x, w, p0=p, s0=s, max_iterations=SPEED_STAGE_ITERATIONS)
        its += trial.iterations
        if trial.success:
            if w == speed:
                return trial, its
            p, s, done = trial.p, trial.shift, w
            w = speed if abs(w * ratio) >= abs(speed) else w * ratio
        else:
            if done == 0.0 or ratio < SPEED_RATIO_MIN:
                # The failed stage, never the last converged one: that film is at a lower speed
                # and, returned with success True, would pass as the film at ``speed``.
                return trial, its
            ratio = math.sqrt(ratio)
            w = done * ratio
            if abs(w) >= abs(speed):
                w = speed


def _residual(st: FilmState, load: float) -> np.ndarray:
    return st.film_force + st.contact_force + np.array([load, 0.0])


def solve_equilibrium(bearing: Bearing, op: OperatingPoint, guess: Equilibrium | None = None,
                      problem: FilmProblem | None = None) -> tuple[Equilibrium, FilmState]:
    """Find the journal position where film + contact forces balance the load W.

    From no guess, a start that fails is retried by continuation in load (:func:`_load_continuation`):
    heavy mixed points, where the Newton path from the Ocvirk start meets a film solve that does
    not converge (the active set cycles where the film is below its gap floor; seen on coarse
    grids, e.g. 64 × 15 at 8 kN, 399 r/min with the local bush). Only
    a failure of that as well is raised, as the direct attempt's error.

    Parameters
    ----------
    bearing : Bearing
    op : OperatingPoint
    guess : Equilibrium, optional
        A nearby solution (warm start: its position and, on the same grid, its pressure).
    problem : FilmProblem, optional
        Reuse a discretisation of ``bearing``.

    Returns
    -------
    Equilibrium, FilmState
        The record and the final film state (for coefficients).

    Raises
    ------
    EquilibriumConvergenceError
        With the last :class:`Equilibrium` (``success=False``) as ``reached``.
    """
    pr = problem if problem is not None else FilmProblem(bearing)
    try:
        return _solve_from(bearing, op, guess, pr)
    except EquilibriumConvergenceError:
        if guess is None and op.load > 0.0:
            try:
                return _cold_fallbacks(bearing, op, pr)
            except EquilibriumConvergenceError:
                pass
        raise


def _cold_fallbacks(bearing: Bearing, op: OperatingPoint,
                    pr: FilmProblem) -> tuple[Equilibrium, FilmState]:
    """A failed cold start retried by continuation in load, then in speed (raises the last error)."""
    logger.info("equilibrium at W=%g N, speed=%g rad/s: no convergence from the cold start, "
                "continuation in load", op.load, op.speed)
    try:
        return _load_continuation(bearing, op, pr)
    except EquilibriumConvergenceError:
        if op.speed == 0.0:
            raise
    logger.info("equilibrium at W=%g N, speed=%g rad/s: continuation in speed", op.load, op.speed)
    return _speed_continuation(bearing, op, pr)


def _speed_continuation(bearing: Bearing, op: OperatingPoint,
                        pr: FilmProblem) -> tuple[Equilibrium, FilmState]:
    """The balance at n reached from one at a lower speed, in steps up, each warm from the last.

    The first stage, at n / BALANCE_SPEED_RATIO**BALANCE_SPEED_STAGES, is solved cold (with its
    continuation in load); a failed stage is retried at the geometric mean of its speed and the
    last balanced one, down to a ratio of SPEED_RATIO_MIN. On the rig at 0.15 MPa the bonded
    layer's balance fails from the cold start above 110 r/min and not below.
    """
    ratio = BALANCE_SPEED_RATIO
    done = op.speed / ratio**BALANCE_SPEED_STAGES
    stage = OperatingPoint(op.load, done)
    try:
        last = _solve_from(bearing, stage, None, pr)[0]
    except EquilibriumConvergenceError:
        last = _load_continuation(bearing, stage, pr)[0]
    for _ in range(BALANCE_SPEED_MAX_STAGES):
        w = op.speed if abs(done * ratio) >= abs(op.speed) else done * ratio
        try:
            result = _solve_from(bearing, OperatingPoint(op.load, w), last, pr, stage=True)
        except EquilibriumConvergenceError:
            ratio = math.sqrt(ratio)
            if ratio < SPEED_RATIO_MIN:
                raise
            continue
        if w == op.speed:
            return result
        last, done = result[0], w
    raise EquilibriumConvergenceError(
        f"equilibrium at W={op.load:g} N, speed={op.speed:g} rad/s: continuation in speed stopped "
        f"at {done:g} rad/s", BALANCE_SPEED_MAX_STAGES, math.nan)


def _load_continuation(bearing: Bearing, op: OperatingPoint,
                       pr: FilmProblem) -> tuple[Equilibrium, FilmState]:
    """The balance at W reached from a cold solve at a fraction of it, in adaptive load steps.

    The first stage is ``LOAD_FIRST_STAGE`` W from the cold start; each next one adds the step
    and warm-starts from the last balance; a failed stage halves the step (down to
    ``LOAD_MIN_STEP``), a successful one doubles it. At most ``LOAD_MAX_STAGES`` stages.
    """
    f, step, last, result = 0.0, LOAD_FIRST_STAGE, None, None
    for _ in range(LOAD_MAX_STAGES):
        fn = min(1.0, f + step)
        try:
            result = _solve_from(bearing, OperatingPoint(fn * op.load, op.speed), last, pr,
                                  stage=last is not None)
        except EquilibriumConvergenceError:
            step *= 0.5
            if step < LOAD_MIN_STEP:
                raise
            continue
        f, last = fn, result[0]
        if f >= 1.0:
            return result
        step = 2.0 * step
    raise EquilibriumConvergenceError(
        f"equilibrium at W={op.load:g} N, speed={op.speed:g} rad/s: load continuation stopped at "
        f"{f:.3g} W", LOAD_MAX_STAGES, math.nan)


def _solve_from(bearing: Bearing, op: OperatingPoint, guess: Equilibrium | None,
                pr: FilmProblem, stage: bool = False) -> tuple[Equilibrium, FilmState]:
    """One attempt of :func:`solve_equilibrium` from ``guess`` (or the cold start).

    ``stage``: the guess is the last stage of this solve's own continuation (in load or speed),
    not a neighbour of a map, and on a soft bush its film is tried before the dry start.
    """
    C = bearing.geometry.clearance
    W = op.load
    tol = bearing.tolerances.force
    p0 = s0 = None
    dry = False
    if guess is not None:
        x = np.array(guess.position, dtype=float)
        ph = guess.film.p_h
        if ph.shape[0] == pr.grid.n_theta and ph.shape[1] == pr.grid.y.size:
            p0 = ph[:, :pr.grid.rows]
    else:
        x = ocvirk_guess(bearing, op)
    soft = guess is not None and float(np.hypot(*guess.position)) > (1.0 + MAX_STEP) * C
    # The guess's own start, kept for when the dry start below fails.
    guess_x, guess_p = x.copy(), p0
    guess_s = guess.film.shift if p0 is not None else None
    # A continuation's stage is a step away from its guess: on the rig the guess's own film
    # converges where the dry start fails at 0.1-0.15 MPa, and trying the dry start first cost
    # ~1 s per stage there. A map's neighbour keeps the dry start first (comment below).
    guess_first = stage and soft and p0 is not None
    if guess_first:
        s0 = guess_s
    elif guess is None or soft:
        # A soft bush: where the dry contact alone needs the journal well beyond the clearance,
        # the film carries a small share and the dry position is the nearer start. Nearer also
        # than a neighbour's solution out there (on the rig, warm starts from the next load down
        # failed 4 times in 6 and took 2 s where this start takes 0.5 s); a neighbour inside
        # 1.25 C (a stiff bush, the warm starts of maps) is kept without the dry search's cost.
        dry_start = _soft_dry_start(pr, W)
        if dry_start is not None:
            x, s0, dry, p0 = dry_start[0], dry_start[1], True, None
    total_film_its = 0
    # The configuration's film budget stays the ceiling of the shorter budgets below.
    budget = bearing.tolerances.max_reynolds_iterations
    direct_its = min(DIRECT_ITERATIONS, budget)
    trial_its = min(TRIAL_ITERATIONS, budget)
    # From the dry start a direct solve either converges quickly or not at all (the speed
    # continuation below then takes over): do not spend the full iteration budget on it.
    st = pr.solve(x, op.speed, p0=p0, s0=s0,
                  max_iterations=direct_its if s0 is not None or dry or guess_first else None)
    total_film_its += st.iterations
    if not st.success and guess_first:
        logger.debug("equilibrium at W=%g N, speed=%g rad/s: the last stage's film failed, "
                     "trying the dry start", W, op.speed)
        dry_start = _soft_dry_start(pr, W)
        if dry_start is not None:
            x, s0, dry, p0 = dry_start[0], dry_start[1], True, None
            st = pr.solve(x, op.speed, s0=s0, max_iterations=direct_its)
            total_film_its += st.iterations
    if not st.success and p0 is None and op.speed != 0.0:
        logger.debug("equilibrium at W=%g N, speed=%g rad/s: first film solve failed, "
                     "continuation in speed", W, op.speed)
        st, its = _film_with_speed_continuation(pr, x, op.speed, s0)
        total_film_its += its
    if not st.success and dry and guess_p is not None and not guess_first:
        # The dry start failed (direct and by continuation in speed): the neighbour's own film,
        # where there is one (the stages of the continuation in load). On the rig at 0.1 MPa the
        # dry start fails at every speed, and each load stage starting from the last one's
        # balance does not.
        logger.debug("equilibrium at W=%g N, speed=%g rad/s: dry start failed, starting from "
                     "the guess", W, op.speed)
        x = guess_x
        st = pr.solve(x, op.speed, p0=guess_p, s0=guess_s, max_iterations=direct_its)
        total_film_its += st.iterations
    if not st.success and p0 is not None:
        logger.debug("equilibrium at W=%g N, speed=%g rad/s: warm-started film solve failed, "
                     "solving from the cold start", W, op.speed)
        st = pr.solve(x, op.speed)
        total_film_its += st.iterations
    r = _residual(st, W)
    res = float(np.linalg.norm(r)) / W
    it = 0
    maxit = bearing.tolerances.max_equilibrium_iterations
    # A soft bush's trials (from the dry start or a stage's film) get the direct budget and the
    # speed continuation; the others the trial budget and a cold restart.
    soft_start = dry or guess_first
    stalls = 0
    history = [res]
    while st.success and res > tol and it < maxit and not _stalled(stalls, history):
        it += 1
        jac = st.force_jacobian()
        try:
            dx = -np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            dx = np.full(2, np.nan)
        if not np.all(np.isfinite(dx)):
            # No stiffness yet (e.g. zero speed, journal clear of the bush): move along the
            # unbalanced force, towards where the bearing pushes back.
            logger.debug("equilibrium at W=%g N, speed=%g rad/s, iteration %d: singular force "
                         "Jacobian, stepping along the unbalanced force", W, op.speed, it)
            dx = r / np.linalg.norm(r) * MAX_STEP * C
        n = float(np.linalg.norm(dx))
        if n > MAX_STEP * C:
            dx *= MAX_STEP * C / n
        for _ in range(MAX_BACKTRACK + 1):
            # Warm start: the last solution moved to x + dx along its position sensitivities.
            p0, s0 = st.predicted(dx)
            trial = pr.solve(x + dx, op.speed, p0=p0, s0=s0,
                             max_iterations=direct_its if soft_start else trial_its)
            total_film_its += trial.iterations
            if not trial.success and soft_start and op.speed != 0.0:
                # The soft bush's film may stall from a neighbour's pressure (a few nodes at the
                # gap floor, where the conductance has a kink): the speed continuation does not.
                trial, its = _film_with_speed_continuation(pr, x + dx, op.speed, st.shift)
                total_film_its += its
            elif not trial.success:
                trial = pr.solve(x + dx, op.speed, max_iterations=trial_its)
                total_film_its += trial.iterations
            r_t = _residual(trial, W)
            res_t = float(np.linalg.norm(r_t)) / W
            if trial.success and res_t < res:
                stalls = 0
                break
            dx *= 0.5
        else:
            stalls += 1
        logger.debug("equilibrium it %d: e/C = (%.4f, %.4f), residual %.3g -> %.3g, film %s (%d its, %.2g)",
                     it, *(trial.position / C), res, res_t, trial.success, trial.iterations, trial.residual)
        if not trial.success:
            st = trial
            break
        # The film's own position: after an exhausted line search dx has been halved once more
        # than the last trial's step.
        x, st, r, res = np.array(trial.position, dtype=float), trial, r_t, res_t
        history.append(res)
    eq = _record(bearing, op, st, it, total_film_its, res, bool(st.success and res <= tol))
    if not eq.success:
        why = ("film solve failed" if not st.success else
               "load balance stalled" if _stalled(stalls, history) else "load balance not reached")
        raise EquilibriumConvergenceError(
            f"equilibrium at W={W:g} N, speed={op.speed:g} rad/s: {why}", it, res, eq)
    return eq, st


def _soft_dry_start(pr: FilmProblem, load: float) -> tuple[np.ndarray, np.ndarray | None] | None:
    """:func:`dry_contact_guess` beyond (1 + MAX_STEP) C, where a contact table is active; else None."""
    if not pr.table.active:
        return None
    return dry_contact_guess(pr, load, beyond=(1.0 + MAX_STEP) * pr.bearing.geometry.clearance)


def _stalled(stalls: int, history: list[float]) -> bool:
    """Whether the balance search has stalled: BALANCE_STALLS exhausted line searches in a row,
    or less than BALANCE_MIN_PROGRESS off the residual over the last BALANCE_PROGRESS_WINDOW steps."""
    if stalls >= BALANCE_STALLS:
        return True
    n = BALANCE_PROGRESS_WINDOW
    return len(history) > n and history[-1] > (1.0 - BALANCE_MIN_PROGRESS) * history[-1 - n]


def _record(bearing: Bearing, op: OperatingPoint, st: FilmState, it: int, film_its: int,
            res: float, success: bool) -> Equilibrium:
    C = bearing.geometry.clearance
    x = st.position
    fc = st.contact_force
    contact = float(np.linalg.norm(fc))
    frac = contact / op.load
    sol = st.solution()
    p_c_max = float(sol.p_c.max())
    return Equilibrium(
        position=x.copy(), eccentricity=float(np.hypot(*x) / C), attitude=float(math.atan2(x[1], x[0])),
        film=sol, h_min=float(sol.h.min()), contact_load=contact, contact_fraction=frac,
        max_contact_pressure=p_c_max, max_film_pressure=float(sol.p_h.max()),
        regime=bearing.regime.classify(frac), iterations=it, reynolds_iterations=film_its,
        residual=res, success=success, notes=validity_notes(bearing, p_c_max),
    )


def validity_notes(bearing: Bearing, max_contact_pressure: float) -> tuple[str, ...]:
    """Where a converged equilibrium lies outside the model's assumptions.

    The nominal contact pressure is the hardness times the real contact-area fraction where the
    summits are fully plastic (Kogut–Etsion: P = 2π β H ω on an area 2π β ω), and less than that
    where they are elastic (mean pressure below H). A nominal pressure p_c ≥ H_B therefore
    means a real contact area at least the whole nominal area: the rough surface is flattened,
    and the Greenwood–Williamson statistics (sparse, independent summits; docs/model.md §6) no
    longer describe it. The solve may still converge there, e.g. with a bearing so short that
    the film carries nothing (``geometry.length = 1e-6`` m: e/C = 17, p_c = 46 GPa).

    Returns
    -------
    tuple of str
        One sentence per violated assumption, with the numbers (empty: none).
    """
    H = bearing.bush.hardness
    if max_contact_pressure >= H:
        return (f"the contact pressure ({max_contact_pressure:.3g} Pa) is at or above the bush hardness "
                f"({H:.3g} Pa): the real contact area would be the whole nominal area, outside the "
                "rough-contact model (Greenwood-Williamson), so the result is not a prediction",)
    return ()
