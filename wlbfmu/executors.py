"""Where sweeps, maps and calibrations run: a local process pool or a Dask scheduler.

Everything that fans work out (:func:`wlbfmu.maps.run_map`, :func:`wlbfmu.speed_sweep.speed_sweep`,
calibration) takes any ``concurrent.futures.Executor``; :func:`executor` makes one.
"""

from __future__ import annotations

import contextlib
import logging
import numbers
import os
from collections.abc import Iterator
from concurrent.futures import Executor

import numpy as np

from solver.errors import InputError

from .errors import MissingDependencyError

logger = logging.getLogger(__name__)

#: Most local worker processes per core (the point solves are single-threaded and CPU-bound).
WORKERS_PER_CORE = 4

__all__ = ["check_workers", "executor"]


@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None) -> Iterator[Executor | None]:
    """The executor a sweep runs on.

    Parameters
    ----------
    workers : int
        Local processes (1: run in this process, no pool).
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://HOST:PORT``); needs the ``dask`` extra.

    Yields
    ------
    concurrent.futures.Executor or None

    Notes
    -----
    The local workers are forked and keep this process's BLAS thread count. The solver is
    single-threaded, so from a script set ``OPENBLAS_NUM_THREADS=1`` (or ``MKL_NUM_THREADS``,
    ``OMP_NUM_THREADS``) before NumPy is imported, as the command line does: with the
    bonded-layer bush, two workers each running several BLAS threads on two cores built the
    default FMU table in 118.6 s instead of 28.2 s. Dask's workers start with one thread.
    """
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise MissingDependencyError("distributed", "dask", "a Dask scheduler") from None
        client = _connect(Client, scheduler)
        with client:
            logger.info("running on the Dask scheduler at %s", scheduler)
            yield client.get_executor()
        return
    workers = check_workers(workers)
    if workers == 1:
        yield None
        return
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=workers, initializer=_quiet_worker)
    logger.info("running on %d local worker processes", workers)
    try:
        yield pool
    except BaseException:
        # Ctrl-C, SIGTERM or an error: the pool's own exit waited for every queued task (a
        # 60 × 60 map ran to its end after Ctrl-C), and SIGTERM left the workers orphaned. Cancel
        # what is queued and stop the workers (the pool keeps them in ``_processes``).
        processes = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        raise
    pool.shutdown(wait=True)


def check_workers(workers: int) -> int:
    """``workers`` as an int in [1, WORKERS_PER_CORE × cores], or an InputError naming it."""
    cores = os.cpu_count() or 1
    most = WORKERS_PER_CORE * cores
    # an integer of any kind (NumPy's too), not a Boolean: 2.7 ran 2 workers and True one
    whole = isinstance(workers, numbers.Integral) and not isinstance(workers, bool | np.bool_)
    if not whole or not 1 <= int(workers) <= most:
        # 100000 forked until the machine stalled: the work is CPU-bound, and processes beyond
        # the cores only compete for them
        raise InputError("workers", workers, f"an integer in [1, {most}] ({WORKERS_PER_CORE} × the {cores} "
                         "cores here; a Dask --scheduler for more machines)")
    return int(workers)


def _connect(client_type, scheduler: str):
    """A Dask client of ``scheduler``; a malformed or unreachable address is an input error."""
    from urllib.parse import urlsplit

    expected = "a Dask scheduler address tcp://HOST:PORT"
    try:
        parts = urlsplit(scheduler)
        port = parts.port
    except ValueError:
        port = None
        parts = None
    if parts is None or parts.scheme != "tcp" or not parts.hostname or port is None:
        raise InputError("scheduler", scheduler, expected)
    try:
        return client_type(scheduler)
    # Dask raises OSError (refused, timed out) or ValueError/TypeError from its address parsing;
    # both mean this address does not lead to a scheduler.
    except (OSError, ValueError, TypeError) as exc:
        raise InputError("scheduler", scheduler, f"{expected} that answers ({exc})") from None


def _quiet_worker() -> None:
    """A worker leaves Ctrl-C to the main process (which cancels the queue and stops the
    workers), and dies quietly on its SIGTERM: both printed a traceback from every worker, and
    a forked worker inherits the command line's SIGTERM handler."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
