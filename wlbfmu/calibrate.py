"""Calibration: fit configuration keys to observed targets (``wlbfmu calibrate``).

The targets (:mod:`wlbfmu.calibrate_targets`) are grouped by operating point: targets sharing
load, speed and configuration overrides share one point solve, and μ_c only enters the
eigen-analysis, so a group costs one film solve whatever its μ_c values. Every evaluation of
the model at a set of parameter vectors (the trial point and the finite-difference columns of
the Jacobian) is one batch of groups on an executor (:func:`wlbfmu.sweep.executor`: this
process, local processes or a Dask cluster).

The fit is :func:`scipy.optimize.least_squares` (trust-region reflective, bounds from the free
keys) on the dimensionless residuals, in normalised coordinates: ``x = ln(p / p0)`` for a
positive key, ``x = (p − p0) / scale`` otherwise, both shifted by :data:`X_START`. The
Jacobian is by forward differences of :data:`FD_STEP` in x, computed in one parallel batch;
each group is warm-started from its latest solution. The uncertainty is the linearised
``cov = (JᵀJ)⁻¹ s²`` at the solution with ``s² = Σr² / (m − n)`` over the targets that could
be evaluated.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from solver.params import Bearing
from solver.sweep import run_lines

from .calibrate_targets import (
    FAILED_RESIDUAL,
    FreeKey,
    Target,
    model_value,
    residual,
)
from .config import config_to_dict, load_config
from .errors import ConvergenceError, InputError

logger = logging.getLogger(__name__)

__all__ = ["FD_STEP", "CalibrationResult", "Evaluation", "Problem", "TargetOutcome", "calibrate"]

#: Forward-difference step in the normalised coordinate (2 % of a log-space key): the point
#: solve converges to far below this, but the contact integral on the grid is only piecewise
#: smooth in the parameters, and a step of a few per cent averages over its kinks.
FD_STEP = 0.02
#: The start's normalised coordinate. Not 0: scipy's trust-region-reflective method sizes its
#: first trust region by |x0| (and moves a start on a bound inside by ~1e-10, which with x0 = 0
#: gives a trust region of 1e-10 and a fit that stops at once on xtol); at 1 the first region is
#: a factor e on a log-space key, and xtol is relative to a coordinate of order 1.
X_START = 1.0
#: Relative tolerances of the optimiser (cost, step, gradient): the targets themselves are read
#: off the paper's figures to a few per cent, so chasing the cost below 1e-3 relative is noise.
FIT_TOL = 1e-3


@dataclass(frozen=True)
class GroupTask:
    """Picklable unit of work: one point of one bearing, evaluated at several μ_c."""

    bearing: Bearing | None
    load: float
    speed: float
    mus: tuple[float | None, ...]
    message: str = ""
    """Non-empty: the bearing could not be built (a trial value out of its range)."""
    guess: Any = None
    """A solution of the same group at a nearby parameter vector (a :class:`PointResult`) to
    start the equilibrium search from; a failed warm start is retried cold."""


def evaluate_group(task: GroupTask) -> tuple[dict[str, Any] | str, Any]:
    """Solve one group.

    Returns
    -------
    values : dict or str
        :func:`wlbfmu.point.point_to_dict` values with ``lambda_max`` and ``frequency_hz`` as
        ``{mu: value}``; or the message of the failure.
    result : PointResult or None
        The solution (a warm start for the next evaluation of this group).
    """
    from .point import operating_point, operating_point_modes, point_to_dict

    if task.bearing is None:
        return task.message, None
    try:
        try:
            result = operating_point(task.load, task.speed, task.bearing, task.guess)
        except ConvergenceError:
            if task.guess is None:
                raise
            # a warm start can mislead across a regime change: retry from the cold start
            result = operating_point(task.load, task.speed, task.bearing)
    except ConvergenceError as exc:
        return f"did not converge: {exc}", None
    if not result.success:
        return "did not converge (solver reported no success)", None
    d = point_to_dict(result)
    d["lambda_max"], d["frequency_hz"] = {}, {}
    for mu in task.mus:
        m = operating_point_modes(result, task.bearing, mu)
        d["lambda_max"][mu] = float(m.lambda_max)
        d["frequency_hz"][mu] = float(m.frequency)
    return d, result


def _run_group(line: Any) -> tuple[dict[str, Any] | str, Any]:
    return evaluate_group(line)


@dataclass(frozen=True)
class TargetOutcome:
    """A target evaluated at one parameter vector."""

    model: float | None
    residual: float
    met: bool
    note: str
    frequency_hz: float | None = None


@dataclass(frozen=True)
class Evaluation:
    """The model at one parameter vector."""

    params: dict[str, float]
    outcomes: tuple[TargetOutcome, ...]

    @property
    def residuals(self) -> np.ndarray:
        return np.array([o.residual for o in self.outcomes])

    @property
    def cost(self) -> float:
        """½ Σ r² (scipy's convention)."""
        return 0.5 * float(np.sum(self.residuals ** 2))


@dataclass
class Problem:
    """Targets, free keys and base configuration; evaluates parameter vectors in batches.

    Parameters
    ----------
    targets : sequence of Target
    free : sequence of FreeKey
    preset, config, overrides :
        The base configuration (:func:`wlbfmu.config.load_config`).
    pool : Executor, optional
    progress : callable(label) -> callable(done, total), optional
        Makes a progress callback per batch.
    """

    targets: Sequence[Target]
    free: Sequence[FreeKey]
    preset: str | None = None
    config: str | None = None
    overrides: Sequence[str] = ()
    pool: Executor | None = None
    progress: Callable[[str], Callable[[int, int], None]] | None = None
    evaluations: int = 0
    point_solves: int = 0
    _cache: dict[tuple, Evaluation] = field(default_factory=dict)
    _guess: dict[tuple, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        base = config_to_dict(load_config(self.preset, self.config, self.overrides))
        self.start = {f.key: float(base[f.key]) for f in self.free}
        self.groups: dict[tuple, list[int]] = {}
        for t in self.targets:
            self.groups.setdefault((t.load, t.speed, t.overrides), []).append(t.index)
            self._bearing(t.overrides, self.start, check=t)  # bad overrides: InputError now

    # --- coordinates -------------------------------------------------------------------
    def scale(self, f: FreeKey) -> float:
        if f.log:
            return 1.0
        if math.isfinite(f.hi - f.lo):
            return f.hi - f.lo
        return max(abs(self.start[f.key]), 1.0)

    def to_params(self, x: np.ndarray) -> dict[str, float]:
        out = {}
        for f, xi in zip(self.free, np.asarray(x, float) - X_START, strict=True):
            p0 = self.start[f.key]
            out[f.key] = float(p0 * math.exp(xi)) if f.log else float(p0 + xi * self.scale(f))
        return out

    def to_x(self, params: dict[str, float]) -> np.ndarray:
        return X_START + np.array([math.log(params[f.key] / self.start[f.key]) if f.log
                                   else (params[f.key] - self.start[f.key]) / self.scale(f)
                                   for f in self.free])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = [], []
        for f in self.free:
            for bound, out in ((f.lo, lo), (f.hi, hi)):
                if not math.isfinite(bound):
                    out.append(bound)
                else:
                    out.append(self.to_x({**self.start, f.key: bound})[self.free.index(f)])
        return np.array(lo), np.array(hi)

    # --- evaluation --------------------------------------------------------------------
    def _bearing(self, overrides: tuple, params: dict[str, float], check: Target | None = None) -> Bearing:
        items = [*self.overrides, *(f"{k}={v!r}" for k, v in params.items())]
        items += [f"{k}={v!r}" if not isinstance(v, str) else f"{k}={v}" for k, v in overrides]
        try:
            return load_config(self.preset, self.config, items)
        except InputError as exc:
            if check is not None:
                raise InputError(f"target[{check.index}]: set", dict(overrides),
                                 f"valid values ({exc})") from None
            raise

    def evaluate(self, xs: Sequence[np.ndarray], label: str = "evaluation") -> list[Evaluation]:
        """Evaluate parameter vectors (normalised coordinates), in one batch of point solves."""
        keys = [tuple(np.round(np.asarray(x, float), 12)) for x in xs]
        todo = [k for k in dict.fromkeys(keys) if k not in self._cache]
        tasks, where = [], []
        for k in todo:
            params = self.to_params(np.array(k))
            for gkey, members in self.groups.items():
                mus = tuple(dict.fromkeys(self.targets[i].mu for i in members))
                try:
                    bearing, msg = self._bearing(gkey[2], params), ""
                except InputError as exc:
                    bearing, msg = None, f"configuration refused: {exc}"
                tasks.append(GroupTask(bearing, gkey[0], gkey[1], mus, msg, self._guess.get(gkey)))
                where.append((k, gkey))
        if tasks:
            progress = self.progress(label) if self.progress else None
            t0 = time.perf_counter()
            results = run_lines(tasks, self.pool, progress, task=_run_group)  # type: ignore[arg-type]
            logger.info("%s: %d parameter vectors, %d point solves, %.1f s; first vector %s", label,
                        len(todo), len(tasks), time.perf_counter() - t0,
                        {k: f"{v:.4g}" for k, v in self.to_params(np.array(todo[0])).items()})
            self.point_solves += len(tasks)
            by_key: dict[tuple, dict[tuple, Any]] = {}
            for (k, gkey), (res, solution) in zip(where, results, strict=True):
                by_key.setdefault(k, {})[gkey] = res
                if solution is not None and k == todo[0]:
                    # warm starts come from the group's latest solution at the batch's first
                    # vector (the trial point, or x of a Jacobian): the nearest known solution;
                    # the equilibrium converges to its tolerance from any guess
                    self._guess[gkey] = solution
            for k, groups in by_key.items():
                self._cache[k] = self._outcomes(self.to_params(np.array(k)), groups)
                self.evaluations += 1
        return [self._cache[k] for k in keys]

    def _outcomes(self, params: dict[str, float], groups: dict[tuple, Any]) -> Evaluation:
        out = []
        for t in self.targets:
            res = groups[(t.load, t.speed, t.overrides)]
            values = res if isinstance(res, dict) else None
            r, met, note = residual(t, values)
            if values is None:
                note = res
            elif values.get("notes"):  # outside the model's assumptions: scored as no result
                r, met, note = FAILED_RESIDUAL, False, "not a prediction: " + "; ".join(values["notes"])
            model = model_value(t, values) if values is not None else None
            freq = values["frequency_hz"].get(t.mu) if values is not None and t.is_stable else None
            out.append(TargetOutcome(model, float(r), bool(met), note, freq))
        return Evaluation(params, tuple(out))


@dataclass(frozen=True)
class CalibrationResult:
    """What :func:`calibrate` found.

    Attributes
    ----------
    free : tuple of FreeKey
    start, fitted : dict
        Parameter values [key's unit] before and after.
    sigma : dict
        Linearised 1-σ uncertainty [key's unit] (NaN where undetermined).
    sigma_log : dict
        For log-space keys, σ of ln(value) [-] (the value is known to a factor exp(σ)).
    correlations : ndarray (n, n)
    before, after : Evaluation
    converged : bool
        The optimiser stopped on a tolerance (not on the evaluation limit).
    message : str
        The optimiser's message.
    evaluations, point_solves : int
    seconds : float
    at_bound : dict
        key -> "lower" / "upper" / "".
    """

    targets: tuple[Target, ...]
    free: tuple[FreeKey, ...]
    start: dict[str, float]
    fitted: dict[str, float]
    sigma: dict[str, float]
    sigma_log: dict[str, float]
    correlations: np.ndarray
    before: Evaluation
    after: Evaluation
    converged: bool
    message: str
    evaluations: int
    point_solves: int
    seconds: float
    at_bound: dict[str, str]
    nfev: int = 0
    derived_before: dict[str, float] = field(default_factory=dict)
    derived_after: dict[str, float] = field(default_factory=dict)


def _uncertainty(problem: Problem, x: np.ndarray, jac: np.ndarray, ev: Evaluation
                 ) -> tuple[dict[str, float], dict[str, float], np.ndarray]:
    ok = np.array([o.note == "" for o in ev.outcomes])
    r = ev.residuals[ok]
    J = jac[ok]
    m, n = J.shape
    s2 = float(np.sum(r ** 2) / (m - n)) if m > n else math.nan
    cov = np.linalg.pinv(J.T @ J) * s2
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    params = problem.to_params(x)
    sigma, sigma_log = {}, {}
    for i, f in enumerate(problem.free):
        if f.log:
            sigma_log[f.key] = float(sd[i])
            sigma[f.key] = float(params[f.key] * sd[i])
        else:
            sigma[f.key] = float(sd[i] * problem.scale(f))
    return sigma, sigma_log, corr


def calibrate(problem: Problem, max_nfev: int = 20) -> CalibrationResult:
    """Fit the free keys of ``problem`` to its targets.

    Parameters
    ----------
    problem : Problem
    max_nfev : int
        Limit on the optimiser's trial points (each Jacobian costs one more batch of n points).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    ConvergenceError
        No target could be evaluated at the start (every point failed): nothing to fit.
    """
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    n = len(problem.free)
    x_start = np.full(n, X_START)
    before = problem.evaluate([x_start], "before")[0]
    if all(o.note for o in before.outcomes):
        raise ConvergenceError("calibration: no target could be evaluated at the start "
                               f"({before.outcomes[0].note})", 0, math.inf)
    lo, hi = problem.bounds()
    x0 = np.clip(x_start, lo, hi)
    if not np.array_equal(x0, x_start):
        logger.warning("start values outside the bounds were moved onto them: %s",
                       problem.to_params(x0))
    steps = np.array([FD_STEP] * n)
    jacs = [0]

    def fun(x: np.ndarray) -> np.ndarray:
        return problem.evaluate([x], "trial")[0].residuals

    def jac(x: np.ndarray) -> np.ndarray:
        h = np.where(x + steps <= hi, steps, -steps)
        cols = [x + h[i] * np.eye(n)[i] for i in range(n)]
        jacs[0] += 1
        evs = problem.evaluate([x, *cols], f"Jacobian {jacs[0]}")
        f0 = evs[0].residuals
        return np.column_stack([(e.residuals - f0) / h[i] for i, e in enumerate(evs[1:])])

    fit = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", ftol=FIT_TOL, xtol=FIT_TOL,
                        gtol=FIT_TOL, max_nfev=max_nfev, x_scale=1.0)
    after = problem.evaluate([fit.x], "after")[0]
    sigma, sigma_log, corr = _uncertainty(problem, fit.x, jac(fit.x), after)
    fitted = problem.to_params(fit.x)
    at_bound = {}
    for i, f in enumerate(problem.free):
        at_bound[f.key] = "lower" if fit.x[i] <= lo[i] + 1e-9 else "upper" if fit.x[i] >= hi[i] - 1e-9 else ""
    return CalibrationResult(tuple(problem.targets), tuple(problem.free), dict(problem.start), fitted,
                             sigma, sigma_log, corr, before, after, bool(fit.status > 0),
                             str(fit.message), problem.evaluations, problem.point_solves,
                             time.perf_counter() - t0, at_bound, int(fit.nfev),
                             derived_groups(problem._bearing((), problem.start)),
                             derived_groups(problem._bearing((), fitted)))


def derived_groups(bearing: Bearing) -> dict[str, float]:
    """The Greenwood–Williamson groups of a configuration: σβD [-] (0.03–0.05 for most
    engineering surfaces), σ/β [-] (0.01–0.1 for machined and polymer surfaces) and σ_s/σ."""
    s = bearing.surface
    return {"sigma_beta_D": s.roughness * s.asperity_radius * s.asperity_density,
            "sigma_over_beta": s.roughness / s.asperity_radius,
            "summit_std_ratio": s.summit_std_ratio}


def failed_count(ev: Evaluation) -> int:
    """Targets of an evaluation that could not be evaluated (residual :data:`FAILED_RESIDUAL`)."""
    return sum(1 for o in ev.outcomes if o.note and o.residual == FAILED_RESIDUAL)
