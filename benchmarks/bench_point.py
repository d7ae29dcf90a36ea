"""Wall time of one steady operating point: equilibrium + 8 film coefficients + k_c.

What it measures, at W = 2500 N, n = 400 r/min on the default bearing (``table1`` preset,
default grid), on one core (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``
and ``NUMBA_NUM_THREADS`` are set to 1 before NumPy is imported):

* cold: the first :func:`solver.solve_point` call in a fresh Python process (a subprocess),
  once with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new temporary directory: a true
  JIT compile) and once with the cache the package writes next to its sources (cache load);
* warm: the median over ``--repeat`` calls once the JIT is warm, building the
  :class:`solver.FilmProblem` in every call (what ``wlbfmu point`` does) and reusing one
  problem (what a sweep does);
* the split of one warm call: film (Reynolds) solves, Newton iterations, equilibrium
  iterations, time in the sparse LU (factorisation + solves), in the local film (bush
  deformation + contact) and the finite-volume assembly, the coefficient step and k_c. The
  split comes from separate, instrumented calls (the solver's functions wrapped with timers,
  in this process only); the warm figures above are taken without the wrappers.

Run from the repository root::

    python benchmarks/bench_point.py [--repeat N] [--json-only]

It prints a table and, as its last line, one JSON object (``warm_median_s``, ``cold_s``, ...).

(Over 450 lines: one benchmark whose rows, cold, warm, the split of a warm call and the model
rows, share one timing harness and one JSON record.)
"""

from __future__ import annotations

import argparse
import functools
import json
import platform
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from solver import Bearing, OperatingPoint, PointResult

# Benchmark this checkout, also when the installed copy is another one.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks._harness import ROOT, THREAD_VARS, fresh_run  # pins the threads to 1
from benchmarks._options import positive_int

LOAD_N = 2500.0
SPEED_RPM = 400.0
TARGET_S = 0.25
#: For scale, quoted from the issue (measured there, not here): one point on this grid.
ROSS_FIGURES_S = (
    ("ROSS 2.3.0 PlainJournal, thermo-hydrodynamic", 655.0),
    ("ROSS unreleased banded-LU solver", 1.6),
)

#: Runs in a fresh interpreter: import, one solve_point, numba cache statistics (one JSON line).
COLD_SCRIPT = """
import json, time
t0 = time.perf_counter()
import solver, solver._contact_jit, solver._film_jit
from numba.core.registry import CPUDispatcher
t1 = time.perf_counter()
r = solver.solve_point(solver.Bearing(), solver.OperatingPoint.from_rpm({load!r}, {speed!r}))
t2 = time.perf_counter()
hits = misses = 0
for mod in (solver._film_jit, solver._contact_jit):
    for obj in vars(mod).values():
        if isinstance(obj, CPUDispatcher):
            hits += sum(obj.stats.cache_hits.values())
            misses += sum(obj.stats.cache_misses.values())
print(json.dumps({{"import_s": t1 - t0, "first_call_s": t2 - t1, "success": bool(r.success),
                  "cache_hits": hits, "cache_misses": misses}}))
"""


# ---- cold ------------------------------------------------------------------------------------
@dataclass
class ColdRun:
    """One fresh-process run of :data:`COLD_SCRIPT`."""

    first_call_s: float
    import_s: float
    process_s: float
    cache_hits: int
    cache_misses: int
    success: bool


def cold_run(cache_dir: str | None = None) -> ColdRun:
    """Solve the point once in a new interpreter (``cache_dir``: ``NUMBA_CACHE_DIR``)."""
    d, process_s = fresh_run(COLD_SCRIPT.format(load=LOAD_N, speed=SPEED_RPM), cache_dir)
    return ColdRun(first_call_s=d["first_call_s"], import_s=d["import_s"], process_s=process_s,
                   cache_hits=d["cache_hits"], cache_misses=d["cache_misses"], success=d["success"])


def package_cache_present() -> bool:
    """Whether numba index files of the solver's kernels exist in ``solver/__pycache__``."""
    return any((ROOT / "solver" / "__pycache__").glob("_*_jit.*.nbi"))


def cold_cached_run() -> tuple[ColdRun, bool, bool]:
    """Cold run on the package's numba cache, populating it first if it is missing or stale.

    Returns the run, whether index files were present beforehand, and whether a populating run
    was needed.
    """
    present = package_cache_present()
    run = cold_run()
    if run.cache_misses == 0:
        return run, present, False
    return cold_run(), present, True


# ---- warm ------------------------------------------------------------------------------------
def warm_times(bearing: Bearing, op: OperatingPoint, repeat: int, reuse: bool) -> list[float]:
    """Wall times of ``repeat`` warm calls (after one untimed call) [s]."""
    from solver import FilmProblem, solve_point

    problem = FilmProblem(bearing) if reuse else None
    solve_point(bearing, op, problem=problem)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        solve_point(bearing, op, problem=problem)
        times.append(time.perf_counter() - t0)
    return times


# ---- split -------------------------------------------------------------------------------------
@dataclass
class Tally:
    """Calls and seconds per instrumented step, plus Newton iterations of the film solves.

    ``stack`` holds the instrumented steps under way, so that a sparse LU is booked to the step
    that asked for it (``lu_factor@film_solve``, ``lu_solve@force_jacobian``, ...).
    """

    calls: dict[str, int] = field(default_factory=lambda: defaultdict(int))
    seconds: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    newton_iterations: int = 0
    stack: list[str] = field(default_factory=list)

    def add(self, name: str, dt: float) -> None:
        self.calls[name] += 1
        self.seconds[name] += dt

    @property
    def scope(self) -> str:
        return self.stack[-1] if self.stack else "top"


class _TimedLU:
    """Proxy of a ``SuperLU`` factorisation that times its ``solve``."""

    def __init__(self, lu: Any, tally: Tally) -> None:
        self._lu = lu
        self._tally = tally

    def solve(self, *args: Any, **kwargs: Any) -> Any:
        name = f"lu_solve@{self._tally.scope}"
        t0 = time.perf_counter()
        try:
            return self._lu.solve(*args, **kwargs)
        finally:
            self._tally.add(name, time.perf_counter() - t0)


@contextmanager
def instrumented(tally: Tally) -> Iterator[None]:
    """Wrap the solver's steps with timers (restored on exit)."""
    import solver.point
    import solver.reynolds
    import solver.sparse_lu
    from solver import _film_jit
    from solver.reynolds import FilmProblem, FilmState

    def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            tally.stack.append(name)
            t0 = time.perf_counter()
            try:
                out = fn(*args, **kwargs)
            finally:
                tally.add(name, time.perf_counter() - t0)
                tally.stack.pop()
            if name == "film_solve":
                tally.newton_iterations += out.iterations
            return out
        return wrapper

    spla = solver.sparse_lu.spla  # scipy.sparse.linalg, as solver.sparse_lu calls it
    orig_splu = spla.splu

    @functools.wraps(orig_splu)
    def splu(*args: Any, **kwargs: Any) -> _TimedLU:
        name = f"lu_factor@{tally.scope}"
        t0 = time.perf_counter()
        lu = orig_splu(*args, **kwargs)
        tally.add(name, time.perf_counter() - t0)
        return _TimedLU(lu, tally)

    patches: list[tuple[Any, str, Any]] = [
        (FilmProblem, "__init__", timed("setup", FilmProblem.__init__)),
        (FilmProblem, "solve", timed("film_solve", FilmProblem.solve)),
        (FilmProblem, "_evaluate", timed("evaluate", FilmProblem._evaluate)),
        (solver.reynolds, "local_film", timed("local_film", solver.reynolds.local_film)),
        (_film_jit, "assemble", timed("assemble", _film_jit.assemble)),
        (spla, "splu", splu),
        (FilmState, "force_jacobian", timed("force_jacobian", FilmState.force_jacobian)),
        (FilmState, "contact_stiffness", timed("k_c", FilmState.contact_stiffness)),
        (solver.point, "solve_equilibrium", timed("equilibrium", solver.point.solve_equilibrium)),
        (solver.point, "film_coefficients", timed("coefficients", solver.point.film_coefficients)),
    ]
    saved = [(obj, name, getattr(obj, name)) for obj, name, _ in patches]
    try:
        for obj, name, new in patches:
            setattr(obj, name, new)
        yield
    finally:
        for obj, name, old in saved:
            setattr(obj, name, old)


@dataclass
class Split:
    """How one instrumented warm call divides."""

    total_s: float
    tally: Tally
    result: PointResult


def split_run(bearing: Bearing, op: OperatingPoint) -> Split:
    """One instrumented warm call with a fresh :class:`FilmProblem` (as ``wlbfmu point``)."""
    from solver import solve_point

    tally = Tally()
    with instrumented(tally):
        t0 = time.perf_counter()
        result = solve_point(bearing, op)
        total = time.perf_counter() - t0
    return Split(total_s=total, tally=tally, result=result)


def median_split(bearing: Bearing, op: OperatingPoint, repeat: int) -> Split:
    """The instrumented run of median total time among ``repeat`` runs."""
    runs = sorted((split_run(bearing, op) for _ in range(repeat)), key=lambda s: s.total_s)
    return runs[len(runs) // 2]


# ---- report ------------------------------------------------------------------------------------
#: The rig's programme point of the benchmark: 0.2 MPa (W = p · 2 R_B L = 5120 N), 110 r/min.
RIG_LOAD_N, RIG_SPEED_RPM = 5120.0, 110.0


def model_rows(op: OperatingPoint, repeat: int) -> dict[str, Any]:
    """Warm medians per deformation model, Table 1 and rig, one FilmProblem per call [s].

    The influence operator of ``ifm`` is built once per configuration and process (cached);
    its build time is reported apart as ``ifm_setup_s`` (a fresh ``wlbfmu point`` pays it).
    """
    import dataclasses

    from solver import ConvergenceError, FilmProblem, OperatingPoint
    from solver.deformation import _cached
    from wlbfmu.config import load_config

    out: dict[str, Any] = {}
    _cached.cache_clear()
    t0 = time.perf_counter()
    FilmProblem(load_config(overrides={"bush.deformation": "ifm"}))
    out["ifm_setup_s"] = time.perf_counter() - t0
    rig_op = OperatingPoint.from_rpm(RIG_LOAD_N, RIG_SPEED_RPM)
    for preset, point, prefix in (("table1", op, "warm_median_s"), ("rig", rig_op, "rig_warm_median_s")):
        base = load_config(preset=preset)
        for model in ("winkler", "ifm"):
            b = base.with_(bush=dataclasses.replace(base.bush, deformation=model))
            key = f"{prefix}_{model}"
            try:
                out[key] = statistics.median(warm_times(b, point, repeat, reuse=False))
            except ConvergenceError as exc:
                out[key] = None
                out[key.replace("_s_", "_error_")] = str(exc)[:160]
    default = load_config().bush.deformation
    out["rig_warm_median_s"] = out[f"rig_warm_median_s_{load_config(preset='rig').bush.deformation}"]
    out["warm_median_s_default_model"] = out[f"warm_median_s_{default}"]
    return out


def _ms(s: float) -> str:
    return f"{1e3 * s:9.1f}"


def _versions() -> str:
    import numba
    import numpy
    import scipy

    cpu = ""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return (f"Python {platform.python_version()}, NumPy {numpy.__version__}, SciPy {scipy.__version__}, "
            f"numba {numba.__version__}; {platform.machine()} {cpu}".rstrip())


def split_rows(sp: Split) -> tuple[list[tuple[str, str, str, str]], dict[str, Any]]:
    """Table rows (label, calls, ms, share) and the figures for the JSON line."""
    c, s = sp.tally.calls, sp.tally.seconds

    def lu(scope: str) -> float:
        return s[f"lu_factor@{scope}"] + s[f"lu_solve@{scope}"]

    lu_total = sum(v for k, v in s.items() if k.startswith("lu_"))
    top = s["setup"] + s["equilibrium"] + s["coefficients"] + s["k_c"]

    def row(label: str, calls: int | str, sec: float) -> tuple[str, str, str, str]:
        return label, str(calls), _ms(sec), f"{sec / sp.total_s:6.1%}"

    def lu_rows(scope: str, what: str) -> list[tuple[str, str, str, str]]:
        return [row(f"    sparse LU factorise ({what})", c[f"lu_factor@{scope}"], s[f"lu_factor@{scope}"]),
                row(f"    sparse LU solve ({what})", c[f"lu_solve@{scope}"], s[f"lu_solve@{scope}"])]

    rows = [
        row("problem setup (FilmProblem: grid, contact table)", c["setup"], s["setup"]),
        row("equilibrium (Newton on the journal centre)", c["equilibrium"], s["equilibrium"]),
        row("  film (Reynolds) solves", c["film_solve"], s["film_solve"]),
        row("    local film: bush deformation + contact", c["local_film"], s["local_film"]),
        row("    finite-volume assembly (numba)", c["assemble"], s["assemble"]),
        row("    residual, active set (rest of _evaluate)", c["evaluate"],
            s["evaluate"] - s["local_film"] - s["assemble"]),
        *lu_rows("film_solve", "Newton steps"),
        row("    other (line search, CSC build, state)", "",
            s["film_solve"] - s["evaluate"] - lu("film_solve")),
        row("  force Jacobian (linearised film, 4 RHS)", c["force_jacobian"], s["force_jacobian"]),
        *lu_rows("force_jacobian", "linearisation"),
        row("    other (integrals)", "", s["force_jacobian"] - lu("force_jacobian")),
        row("  other (step control, equilibrium record)", "",
            s["equilibrium"] - s["film_solve"] - s["force_jacobian"]),
        row("coefficients k, b (8, linearised film)", c["coefficients"], s["coefficients"]),
        *lu_rows("coefficients", "linearisation"),
        row("contact stiffness k_c", c["k_c"], s["k_c"]),
        row("other (PointResult)", "", sp.total_s - top),
        row("total (instrumented call)", 1, sp.total_s),
        row("  of which sparse LU, all", sum(v for k, v in c.items() if k.startswith("lu_")), lu_total),
        row("  of which _evaluate (local film + assembly)", c["evaluate"], s["evaluate"]),
    ]
    figures = {
        "split_total_s": sp.total_s,
        "setup_s": s["setup"],
        "equilibrium_s": s["equilibrium"],
        "film_solve_s": s["film_solve"],
        "lu_s": lu_total,
        "lu_film_solves_s": lu("film_solve"),
        "lu_linearisation_s": lu("force_jacobian") + lu("coefficients"),
        "lu_factorisations": sum(v for k, v in c.items() if k.startswith("lu_factor")),
        "assembly_s": s["evaluate"],
        "local_film_s": s["local_film"],
        "fv_assembly_s": s["assemble"],
        "force_jacobian_s": s["force_jacobian"],
        "coefficients_s": s["coefficients"],
        "k_c_s": s["k_c"],
        "other_s": sp.total_s - lu_total - s["evaluate"],
    }
    return rows, figures


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table and the JSON line."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--repeat", type=positive_int, default=15, metavar="N",
                    help="warm calls per median (default 15)")
    ap.add_argument("--json-only", action="store_true", help="print only the JSON line")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")

    def say(text: str = "") -> None:
        if not args.json_only:
            print(text, flush=True)

    say(f"wlbfmu point benchmark: W = {LOAD_N:g} N, n = {SPEED_RPM:g} r/min, default bearing (table1)")
    say(f"one core: {', '.join(f'{v}=1' for v in THREAD_VARS)} (set before importing NumPy)")

    with tempfile.TemporaryDirectory(prefix="wlbfmu-numba-") as empty:
        cold = cold_run(empty)
    cached, present, populated = cold_cached_run()

    from solver import Bearing, FilmProblem, OperatingPoint

    bearing = Bearing()
    op = OperatingPoint.from_rpm(LOAD_N, SPEED_RPM)
    grid = FilmProblem(bearing).grid
    fresh = warm_times(bearing, op, args.repeat, reuse=False)
    reused = warm_times(bearing, op, args.repeat, reuse=True)
    sp = median_split(bearing, op, args.repeat)
    rows, figures = split_rows(sp)
    eq = sp.result.equilibrium
    warm = statistics.median(fresh)
    warm_reused = statistics.median(reused)

    models = model_rows(op, max(3, args.repeat // 3))

    say(_versions())
    say(f"grid: {grid.n_theta} x {grid.y.size} nodes (n_theta x n_axial), "
        f"{grid.n_theta * grid.unknown_rows} unknowns; eccentricity {eq.eccentricity:.4f}, "
        f"regime {eq.regime}, converged {'yes' if sp.result.success else 'NO'}")
    say()
    w = 50
    verdict = "PASS" if warm < TARGET_S else "FAIL"
    timing = [
        ("cold, empty JIT cache (numba compiles)", cold.first_call_s,
         f"first call; import {cold.import_s:.2f} s, whole process {cold.process_s:.2f} s, "
         f"{cold.cache_misses} cache misses"),
        ("cold, cached JIT (numba loads its cache)", cached.first_call_s,
         f"first call; import {cached.import_s:.2f} s, whole process {cached.process_s:.2f} s, "
         f"{cached.cache_hits} cache hits"),
        ("warm, new FilmProblem per call (wlbfmu point)", warm,
         f"median of {args.repeat}; min {min(fresh):.3f}, max {max(fresh):.3f}"),
        ("warm, one FilmProblem reused (sweep)", warm_reused,
         f"median of {args.repeat}; min {min(reused):.3f}, max {max(reused):.3f}"),
        ("target (warm, new FilmProblem per call)", TARGET_S, verdict),
    ]
    say(f"{'one operating point':<{w}} {'[s]':>9}")
    for label, sec, note in timing:
        say(f"{label:<{w}} {sec:9.3f}   {note}")
    say(f"numba cache in solver/__pycache__ before the cached run: {'present' if present else 'absent'}"
        + ("; written by an extra run first" if populated else ""))
    say()
    say(f"{'split of one warm call (instrumented, median run)':<{w}} {'calls':>6} {'[ms]':>9}   share")
    for label, calls, ms, share in rows:
        say(f"{label:<{w}} {calls:>6} {ms}  {share}")
    say()
    say(f"equilibrium iterations {eq.iterations}, film solves {sp.tally.calls['film_solve']}, "
        f"Newton iterations of the film solves {sp.tally.newton_iterations} "
        f"(result.reynolds_iterations {eq.reynolds_iterations})")
    say()
    say(f"{'bush deformation models (warm, same run)':<{w}} {'[s]':>9}")
    for key, val in models.items():
        if key.endswith("_s"):
            say(f"{key:<{w}} {val:9.3f}" if val is not None else f"{key:<{w}} {'failed':>9}   "
                + str(models.get(key.replace('_s', '_error'), "")))
    say()
    say("for scale, quoted from the issue (measured there, not here), one point on this grid:")
    for label, sec in ROSS_FIGURES_S:
        say(f"{'  ' + label:<{w}} {sec:9.1f}   s")

    out: dict[str, Any] = {
        **models,
        "default_deformation": bearing.bush.deformation,
        "warm_median_s": warm,
        "warm_median_reused_problem_s": warm_reused,
        "cold_s": cold.first_call_s,
        "cold_cached_jit_s": cached.first_call_s,
        "cold_import_s": cold.import_s,
        "cold_process_s": cold.process_s,
        "cold_cached_process_s": cached.process_s,
        "cold_jit_cache_misses": cold.cache_misses,
        "cold_cached_jit_cache_hits": cached.cache_hits,
        "jit_cache_present": present,
        "target_s": TARGET_S,
        "pass": warm < TARGET_S,
        "repeat": args.repeat,
        "warm_min_s": min(fresh),
        "warm_max_s": max(fresh),
        "film_solves": sp.tally.calls["film_solve"],
        "newton_iterations": sp.tally.newton_iterations,
        "equilibrium_iterations": eq.iterations,
        "reynolds_iterations": eq.reynolds_iterations,
        **figures,
        "grid": [grid.n_theta, int(grid.y.size)],
        "threads": 1,
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
