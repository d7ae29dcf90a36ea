"""What is neither a result nor an error goes to ``logging.getLogger(__name__)``: the retries and
flagged failures of a sweep, and the executor a sweep runs on."""

from __future__ import annotations

import logging

import pytest

import solver.sweep as sweep
from solver.errors import ConvergenceError
from wlbfmu.config import load_config


class _Result:
    """Stands in for a PointResult: the chain only keeps it as the next warm start."""


def _flaky_solve_point(calls):
    """solve_point that fails whenever it is warm-started, and fails outright at W = 666 N."""

    def solve_point(bearing, op, guess, problem):
        calls.append(guess is not None)
        if guess is not None or op.load == 666.0:
            raise ConvergenceError("film solve did not converge", 3, 1e-2)
        return _Result()

    return solve_point


def test_warm_start_retry_is_logged(monkeypatch, caplog):
    calls: list[bool] = []
    monkeypatch.setattr(sweep, "solve_point", _flaky_solve_point(calls))
    chain = sweep._Chain()
    bearing = load_config()
    with caplog.at_level(logging.INFO, logger="solver.sweep"):
        chain.solve(sweep.Case(bearing, 1000.0, 40.0))
        chain.solve(sweep.Case(bearing, 2000.0, 40.0))  # warm start fails, then the cold start works
    assert calls == [False, True, False]
    [rec] = caplog.records
    assert rec.name == "solver.sweep"
    assert rec.levelno == logging.INFO
    assert "W=2000 N" in rec.getMessage()
    assert "retrying from the cold start" in rec.getMessage()


def test_failed_case_is_logged_and_kept(monkeypatch, caplog):
    calls: list[bool] = []
    monkeypatch.setattr(sweep, "solve_point", _flaky_solve_point(calls))
    monkeypatch.setattr(sweep, "_record", lambda case, mu, result, message, seconds: (case.load, message))
    line = sweep.Line((sweep.Case(load_config(), 666.0, 40.0),), (0.2,))
    with caplog.at_level(logging.INFO, logger="solver.sweep"):
        out = sweep.solve_line(line)
    assert out == [(666.0, "film solve did not converge (iterations=3, residual=1.000e-02)")]
    assert any("kept as a failed case" in r.getMessage() and "W=666 N" in r.getMessage()
               for r in caplog.records)


@pytest.mark.parametrize("workers", [1, 2])
def test_executor_says_where_it_runs(workers, caplog):
    from wlbfmu.executors import executor

    with caplog.at_level(logging.INFO, logger="wlbfmu.executors"), executor(workers) as pool:
        assert (pool is None) == (workers == 1)
    messages = [r.getMessage() for r in caplog.records if r.name == "wlbfmu.executors"]
    assert messages == ([] if workers == 1 else ["running on 2 local worker processes"])
