"""Sweeps over operating points and design parameters (docs/model.md §1: "stability maps repeat 1–5").

The unit of work is a :class:`Line`: an ordered chain of cases solved one after another in one
process, each warm-started from its predecessor when they share a bearing (continuation), and
each evaluated at a list of μ_c values — μ_c enters only K of Eq. 31, so the film solve (steps
1–4) is done once per case and reused for every μ_c. Lines are independent of each other and run
on any :class:`concurrent.futures.Executor` (local processes, or a Dask cluster's executor); a
line is computed the same way wherever it runs, so the results do not depend on the executor.

A case that does not converge is kept, flagged (``converged=False`` with the solver's message)
and filled with NaN, never dropped and never passed off as good.

Critical speed (λ_max falls through 0 with rising speed) and lift-off speed (the contact load
fraction falls through the hydrodynamic threshold) are located by root bracketing
(:func:`scipy.optimize.brentq`) between grid points that bracket a sign change.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .errors import ConvergenceError, InputError
from .params import Bearing, OperatingPoint
from .point import solve_point
from .results import PointResult
from .reynolds import FilmProblem
from .stability import point_modes

logger = logging.getLogger(__name__)

__all__ = [
    "Case", "Crossing", "Line", "PointRecord", "SpeedScan", "SpeedScanTask", "run_lines", "scan_speed",
    "solve_line",
]

#: Relative tolerance on the located speed of a crossing [-] (brentq's rtol).
CROSSING_RTOL = 1e-4


@dataclass(frozen=True)
class Case:
    """One operating point of one bearing.

    Attributes
    ----------
    bearing : Bearing
    load : float
        W [N].
    speed : float
        ω_j [rad/s].
    """

    bearing: Bearing
    load: float
    speed: float


@dataclass(frozen=True)
class Line:
    """Cases solved in order with warm starts, each at every μ_c of ``frictions``.

    Attributes
    ----------
    cases : tuple of Case
    frictions : tuple of float
        μ_c values [-]; empty means each bearing's own ``dynamics.friction``.
    tag : object
        Caller's label, returned unchanged (e.g. grid indices).
    """

    cases: tuple[Case, ...]
    frictions: tuple[float, ...] = ()
    tag: object = None


@dataclass(frozen=True, eq=False)
class PointRecord:
    """Compact, picklable result of one case (SI; NaN where the case failed).

    Attributes
    ----------
    load, speed : float
        W [N], ω_j [rad/s].
    frictions : ndarray (m,)
        μ_c values evaluated [-].
    lambda_max : ndarray (m,)
        λ_max per μ_c [1/s].
    frequency : ndarray (m,)
        Frequency of the least-stable mode per μ_c [Hz].
    eccentricity, attitude, h_min, contact_load, contact_fraction, contact_stiffness : float
        ε [-], φ [rad], h_min [m], contact load [N], fraction of W [-], k_c [N/m].
    k, b : ndarray (2, 2)
        Film stiffness [N/m] and damping [N·s/m].
    regime : str
    converged : bool
    message : str
        Empty on success, the solver's error otherwise.
    iterations : int
        Equilibrium Newton iterations.
    seconds : float
        Wall time of the case [s].
    viscous_friction : float
        Film shear force on the journal [N].
    notes : tuple of str
        Where the converged result lies outside the model's assumptions
        (:attr:`solver.results.Equilibrium.notes`; empty: nowhere).
    """

    load: float
    speed: float
    frictions: np.ndarray
    lambda_max: np.ndarray
    frequency: np.ndarray
    eccentricity: float
    attitude: float
    h_min: float
    contact_load: float
    contact_fraction: float
    contact_stiffness: float
    k: np.ndarray
    b: np.ndarray
    regime: str
    converged: bool
    message: str
    iterations: int
    seconds: float
    viscous_friction: float = math.nan
    notes: tuple[str, ...] = ()


def _record(case: Case, frictions: np.ndarray, result: PointResult | None, message: str,
            seconds: float) -> PointRecord:
    nan = math.nan
    if result is None:
        m = frictions.size
        return PointRecord(case.load, case.speed, frictions, np.full(m, nan), np.full(m, nan),
                           nan, nan, nan, nan, nan, nan, np.full((2, 2), nan), np.full((2, 2), nan),
                           "unknown", False, message, 0, seconds)
    lam = np.empty(frictions.size)
    freq = np.empty(frictions.size)
    for i, mu in enumerate(frictions):
        md = point_modes(result, case.bearing.dynamics, float(mu))
        lam[i], freq[i] = md.lambda_max, md.frequency
    eq = result.equilibrium
    return PointRecord(case.load, case.speed, frictions, lam, freq, eq.eccentricity, eq.attitude,
                       eq.h_min, eq.contact_load, eq.contact_fraction, result.contact_stiffness,
                       result.coefficients.k.copy(), result.coefficients.b.copy(), eq.regime, True,
                       message, eq.iterations, seconds, result.viscous_friction, eq.notes)


class _Chain:
    """Solves cases in order, reusing the film discretisation and warm-starting neighbours."""

    def __init__(self) -> None:
        self._problem: FilmProblem | None = None
        self._last: PointResult | None = None

    def solve(self, case: Case) -> PointResult:
        if self._problem is None or self._problem.bearing != case.bearing:
            self._problem = FilmProblem(case.bearing)
            self._last = None
        op = OperatingPoint(case.load, case.speed)
        try:
            result = solve_point(case.bearing, op, self._last, self._problem)
        except ConvergenceError:
            if self._last is None:
                raise
            # A warm start can mislead across a regime change: retry from the cold start.
            logger.info("W=%g N, speed=%g rad/s: warm start failed, retrying from the cold start",
                        case.load, case.speed)
            result = solve_point(case.bearing, op, None, self._problem)
        self._last = result
        return result


def _frictions(line: Line, case: Case) -> np.ndarray:
    return np.asarray(line.frictions if line.frictions else (case.bearing.dynamics.friction,), float)


def solve_line(line: Line) -> list[PointRecord]:
    """Solve a line's cases in order (warm starts), each at every μ_c.

    Parameters
    ----------
    line : Line

    Returns
    -------
    list of PointRecord
        One per case, in order; failed cases flagged, not dropped.
    """
    chain = _Chain()
    out = []
    for case in line.cases:
        t0 = time.perf_counter()
        try:
            result = chain.solve(case)
        except ConvergenceError as exc:
            # Not an error of the sweep: the case stays in the results, flagged with the message.
            logger.info("W=%g N, speed=%g rad/s: no convergence, kept as a failed case: %s",
                        case.load, case.speed, exc)
            out.append(_record(case, _frictions(line, case), None, str(exc), time.perf_counter() - t0))
            chain = _Chain()  # do not warm-start from a failure
            continue
        out.append(_record(case, _frictions(line, case), result, "", time.perf_counter() - t0))
    return out


def run_lines(lines: Sequence[Line], executor: Executor | None = None,
              progress: Callable[[int, int], None] | None = None,
              task: Callable[[Line], object] = solve_line) -> list:
    """Run ``task`` on every line, serially or on an executor, results in input order.

    Parameters
    ----------
    lines : sequence of Line
    executor : concurrent.futures.Executor, optional
        ``None`` runs in this process. Any executor works: a ``ProcessPoolExecutor``, or
        ``distributed.Client(...).get_executor()`` for a Dask cluster.
    progress : callable(done, total), optional
        Called as lines finish (in completion order), for a progress bar.
    task : callable, optional
        A picklable top-level function of one line (default :func:`solve_line`).

    Returns
    -------
    list
        ``task(line)`` for each line, in the order of ``lines``.
    """
    total = len(lines)
    if executor is None:
        out = []
        for i, line in enumerate(lines):
            out.append(task(line))
            if progress is not None:
                progress(i + 1, total)
        return out
    futures: list[Future] = [executor.submit(task, line) for line in lines]
    from concurrent.futures import as_completed  # local: only needed on this branch

    for done, _ in enumerate(as_completed(futures), start=1):
        if progress is not None:
            progress(done, total)
    return [f.result() for f in futures]


# --- speed scans: critical and lift-off speeds -------------------------------------------


@dataclass(frozen=True)
class Crossing:
    """A located crossing of a quantity through its threshold with rising speed.

    Attributes
    ----------
    speed : float
        ω_j [rad/s] of the crossing.
    bracket : tuple of float
        The grid speeds [rad/s] that bracketed it.
    evaluations : int
        Point solves spent by the root finder.
    converged : bool
        Whether brentq converged (``False`` when a solve inside the bracket failed; ``speed`` is
        then the bracket midpoint and must not be trusted).
    """

    speed: float
    bracket: tuple[float, float]
    evaluations: int
    converged: bool


@dataclass(frozen=True, eq=False)
class SpeedScan:
    """λ_max, contact load and k_c over speed at one load, with the located crossings.

    Attributes
    ----------
    load : float
        W [N].
    friction : float
        μ_c [-].
    points : list of PointRecord
        The grid, in rising speed.
    critical : list of Crossing
        Where λ_max falls through 0 (stable above).
    liftoff : list of Crossing
        Where the contact fraction falls through the hydrodynamic threshold.
    """

    load: float
    friction: float
    points: list[PointRecord]
    critical: list[Crossing] = field(default_factory=list)
    liftoff: list[Crossing] = field(default_factory=list)


@dataclass(frozen=True)
class SpeedScanTask:
    """Picklable description of one speed scan (one load): see :func:`scan_speed`."""

    bearing: Bearing
    load: float
    speeds: tuple[float, ...]
    friction: float


def _falling(values: np.ndarray) -> list[int]:
    """Indices i where values[i] > 0 ≥ values[i+1] (NaNs break a bracket)."""
    v = np.asarray(values, float)
    return [i for i in range(v.size - 1) if v[i] > 0.0 and v[i + 1] <= 0.0]


def _locate(fn: Callable[[float], float], lo: float, hi: float) -> Crossing:
    count = [0]

    def f(w: float) -> float:
        count[0] += 1
        return fn(w)

    try:
        w, info = brentq(f, lo, hi, rtol=CROSSING_RTOL, full_output=True, disp=False)
        ok = bool(info.converged)
    except ConvergenceError as exc:
        logger.info("crossing in [%g, %g]: a solve inside the bracket failed (%s); midpoint kept, "
                    "flagged", lo, hi, exc)
        w, ok = 0.5 * (lo + hi), False
    return Crossing(float(w), (lo, hi), count[0], ok)


def scan_speed(task: SpeedScanTask) -> SpeedScan:
    """Speed scan at one load, then root bracketing of the critical and lift-off speeds.

    The grid is solved as one warm-started line. Each bracket [ω_i, ω_{i+1}] with a sign change
    is refined by brentq; every evaluation inside it is a full point solve, warm-started from the
    previous evaluation in that bracket.

    Parameters
    ----------
    task : SpeedScanTask

    Returns
    -------
    SpeedScan
    """
    speeds = np.asarray(task.speeds, float)
    if speeds.size < 2 or np.any(np.diff(speeds) <= 0) or speeds[0] <= 0:
        raise InputError("speeds", task.speeds, "at least two rising positive speeds [rad/s]")
    line = Line(tuple(Case(task.bearing, task.load, float(w)) for w in speeds), (task.friction,))
    points = solve_line(line)
    lam = np.array([p.lambda_max[0] for p in points])
    threshold = task.bearing.regime.hydrodynamic
    frac = np.array([p.contact_fraction for p in points]) - threshold
    problem = FilmProblem(task.bearing)

    def solver() -> Callable[[float], PointResult]:
        guess: list[PointResult | None] = [None]

        def solve(w: float) -> PointResult:
            r = solve_point(task.bearing, OperatingPoint(task.load, w), guess[0], problem)
            guess[0] = r
            return r
        return solve

    def lam_fn() -> Callable[[float], float]:
        solve = solver()
        return lambda w: point_modes(solve(w), task.bearing.dynamics, task.friction).lambda_max

    def frac_fn() -> Callable[[float], float]:
        solve = solver()
        return lambda w: solve(w).equilibrium.contact_fraction - threshold

    critical = [_locate(lam_fn(), speeds[i], speeds[i + 1]) for i in _falling(lam)]
    liftoff = [_locate(frac_fn(), speeds[i], speeds[i + 1]) for i in _falling(frac)]
    return SpeedScan(task.load, task.friction, points, critical, liftoff)
