"""Wall time of a 2 s forced response at Δt = 1 µs (docs/model.md §9): exact discretisation vs RK4.

What it measures, on the paper's Table 3 coefficients in the stable case (μ_c = 0.05, φ = 5°,
Table 1 masses and support) forced by q(t) from the default :class:`solver.excitation.ExcitationSpec`
(Table 2: 2 s at 10 kHz, seed 0), on one core (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
``MKL_NUM_THREADS`` and ``NUMBA_NUM_THREADS`` are set to 1 before NumPy is imported):

* cold: the first :func:`solver.response.simulate` call (exact path) in a fresh Python process,
  once with an empty numba cache (``NUMBA_CACHE_DIR`` a new temporary directory: a true JIT
  compile) and once with the cache the package writes next to its sources (cache load);
* warm: the median over ``--repeat`` end-to-end ``simulate`` calls of the exact path (state space,
  one matrix exponential, interpolation of q to the 2e6-step grid, the recurrence) once the JIT is
  warm, and the kernel alone; RK4 over ``--rk4-repeat`` calls (median);
* a sanity line: the largest difference of the two displacement histories relative to their max.

Output is stored every ``EVERY`` = 100 steps (20001 samples of the 2e6 steps, ~0.5 MB per array
instead of ~48 MB): the march itself runs at 1 µs either way.

Run from the repository root::

    python benchmarks/bench_response.py [--repeat N] [--rk4-repeat N] [--no-cold]

It prints human-readable lines and, as its last line, one JSON object with ``exact_median_s``,
``rk4_s``, ``ratio`` (RK4 / exact) and ``target_s`` (0.5) among others.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

# Benchmark this checkout, also when the installed copy is another one.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks._harness import fresh_run  # pins the threads to 1: before NumPy

# isort: split
import numpy as np

TARGET_S = 0.5
DT = 1e-6  # s, the paper's step (docs/model.md §9)
EVERY = 100  # steps between stored samples
MU_C = 0.05
PHI_DEG = 5.0
# Table 3 of the paper (docs/model.md §7), W = 2500 N, n = 400 r/min
K_T3 = [[0.18e10, 0.561e9], [0.64e8, 0.459e8]]
B_T3 = [[0.268e8, 0.163e7], [0.163e7, 0.232e6]]
KC_T3 = 0.481e9

#: Runs in a fresh interpreter: import, one exact simulate call (one JSON line).
COLD_SCRIPT = """
import json, sys, time
sys.argv = ["bench"]
t0 = time.perf_counter()
from benchmarks.bench_response import problem
from solver import response
from solver import _response_jit as rj
args = problem()
t1 = time.perf_counter()
r = response.simulate(*args, dt={dt!r}, method="exact", every={every!r})
t2 = time.perf_counter()
st = rj.exact_recurrence.stats
print(json.dumps({{"import_s": t1 - t0, "first_call_s": t2 - t1, "success": bool(r.success),
                  "cache_hits": sum(st.cache_hits.values()), "cache_misses": sum(st.cache_misses.values())}}))
"""


from _options import positive_int  # noqa: E402 - beside this script (run as a file)


def problem():
    """(M, C, K, force, q, q_rate) of the benchmark case; q covers [0, 2 s] (q_closed)."""
    from solver import Dynamics
    from solver.excitation import ExcitationSpec, asperity_excitation
    from solver.response import forcing_direction
    from solver.stability import system_matrices

    phi = math.radians(PHI_DEG)
    M, C, K = system_matrices(np.array(K_T3), np.array(B_T3), KC_T3, phi, Dynamics(), friction=MU_C)
    exc = asperity_excitation(ExcitationSpec())
    return M, C, K, forcing_direction(KC_T3, phi, MU_C), exc.q_closed, exc.spec.rate


def cold_run(cache_dir: str | None) -> dict:
    """First exact simulate call in a new interpreter (``cache_dir``: ``NUMBA_CACHE_DIR``)."""
    return fresh_run(COLD_SCRIPT.format(dt=DT, every=EVERY), cache_dir)[0]


def timed(fn, repeat: int) -> tuple[list[float], object]:
    """Wall times of ``repeat`` calls of ``fn()`` [s] and the last result."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return times, result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=positive_int, default=7, help="warm runs of the exact path (median)")
    ap.add_argument("--rk4-repeat", type=int, default=3, help="runs of RK4 (median)")
    ap.add_argument("--no-cold", action="store_true", help="skip the fresh-process cold runs")
    args = ap.parse_args(argv)

    from solver import response
    from solver.stability import modes

    M, C, K, f, q, rate = problem()
    steps = round((q.size - 1) / rate / DT)
    print(f"case: Table 3 coefficients, mu_c = {MU_C}, phi = {PHI_DEG} deg, "
          f"lambda_max = {modes(M, C, K).lambda_max:+.2f} 1/s; q: Table 2 PSD, seed 0, "
          f"rms = {np.sqrt(np.mean(q[:-1] ** 2)):.4g} m")
    print(f"run: {(q.size - 1) / rate:g} s at dt = {DT:g} s = {steps} steps, stored every {EVERY} steps; "
          f"python {platform.python_version()}, numpy {np.__version__}, 1 thread")

    cold = {}
    if not args.no_cold:
        with tempfile.TemporaryDirectory() as tmp:
            cold["compile"] = cold_run(tmp)
        cold_run(None)  # populate the package cache if it is missing or stale
        cold["cached"] = cold_run(None)
        for key, label in (("compile", "empty numba cache (JIT compile)"), ("cached", "package numba cache")):
            d = cold[key]
            print(f"cold, {label}: first simulate call {d['first_call_s']:.3f} s "
                  f"(import + setup {d['import_s']:.3f} s; cache hits {d['cache_hits']}, "
                  f"misses {d['cache_misses']})")

    t0 = time.perf_counter()
    response.simulate(M, C, K, f, q, rate, dt=DT, method="exact", every=EVERY)
    first_in_process = time.perf_counter() - t0
    print(f"first exact call in this process (numba cache load or compile): {first_in_process:.3f} s")

    times, ex = timed(lambda: response.simulate(M, C, K, f, q, rate, dt=DT, method="exact", every=EVERY),
                      args.repeat)
    exact_median = statistics.median(times)
    print(f"exact, warm, end to end: median {exact_median:.4f} s over {args.repeat} runs "
          f"(min {min(times):.4f}, max {max(times):.4f}); target < {TARGET_S} s: "
          f"{'met' if exact_median < TARGET_S else 'NOT met'}")

    A, b = response.state_space(M, C, K, f)
    Phi, g0, g1 = response.discretise(A, b, DT)
    u = np.interp(np.arange(steps + 1) * DT, np.arange(q.size) / rate, q)
    z0 = np.zeros(A.shape[0])
    ktimes, _ = timed(lambda: response.run_exact(Phi, g0, g1, z0, u, EVERY), args.repeat)
    print(f"exact, kernel alone (recurrence over {steps} steps): median {statistics.median(ktimes):.4f} s")

    response.simulate(M, C, K, f, q[:11], rate, dt=DT, method="rk4")  # JIT warm-up of the RK4 kernel
    rtimes, rk = timed(lambda: response.simulate(M, C, K, f, q, rate, dt=DT, method="rk4", every=EVERY),
                       args.rk4_repeat)
    rk4_s = statistics.median(rtimes)
    ratio = rk4_s / exact_median
    print(f"rk4, warm, end to end: median {rk4_s:.4f} s over {args.rk4_repeat} runs; "
          f"rk4 / exact = {ratio:.2f}")

    diff = np.max(np.abs(ex.displacement - rk.displacement), axis=0) / np.max(np.abs(ex.displacement), axis=0)
    print(f"sanity: success exact={ex.success} rk4={rk.success}; max |X_exact - X_rk4| / max |X_exact| "
          f"per DOF = {', '.join(f'{d:.2e}' for d in diff)}; max |X| = "
          f"{', '.join(f'{d:.3e}' for d in np.max(np.abs(ex.displacement), axis=0))} m")

    summary = {
        "exact_median_s": exact_median, "rk4_s": rk4_s, "ratio": ratio, "target_s": TARGET_S,
        "exact_min_s": min(times), "exact_kernel_median_s": statistics.median(ktimes),
        "first_call_in_process_s": first_in_process, "steps": steps, "every": EVERY,
        "cold_compile_s": cold.get("compile", {}).get("first_call_s"),
        "cold_cached_s": cold.get("cached", {}).get("first_call_s"),
        "max_rel_displacement_diff": float(diff.max()), "success": bool(ex.success and rk.success),
    }
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
