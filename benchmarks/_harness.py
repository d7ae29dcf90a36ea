"""What the timing benchmarks share: one core, this checkout, and a run in a fresh interpreter.

Import it before NumPy, SciPy or numba, with the checkout first on ``sys.path``::

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks._harness import ROOT, THREAD_VARS, fresh_run

The import sets :data:`THREAD_VARS` to 1 in ``os.environ`` (so in this process and in every child
it starts): the benchmarks' figures are one core's.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

#: Thread-count variables pinned to 1 before NumPy, SciPy or numba are imported.
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
for _var in THREAD_VARS:
    os.environ[_var] = "1"

ROOT = Path(__file__).resolve().parents[1]


def fresh_run(code: str, cache_dir: str | None) -> tuple[dict, float]:
    """Run ``code`` in a new interpreter on this checkout (the cold start of a user's first call).

    Parameters
    ----------
    code : str
        Python source that prints one JSON object as its last line.
    cache_dir : str or None
        ``NUMBA_CACHE_DIR`` of the child (an empty folder: a true JIT compile); None: the cache
        the package writes next to its sources.

    Returns
    -------
    dict
        The child's JSON line.
    float
        Wall time of the whole child process [s].
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    if cache_dir is None:
        env.pop("NUMBA_CACHE_DIR", None)
    else:
        env["NUMBA_CACHE_DIR"] = cache_dir
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1]), time.perf_counter() - t0
