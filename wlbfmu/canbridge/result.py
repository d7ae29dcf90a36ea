"""What a replay or monitor run produced (:class:`ReplayResult`) and its JSON-ready summary.

Watched and not-watched steps are defined in :mod:`wlbfmu.canbridge.replay`.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..fmu.interface import by_name
from .decode import SKIP_REASONS

__all__ = ["NOT_WATCHED_REASONS", "ReplayResult", "intervals"]

#: Why an interval of the log was not watched.
NOT_WATCHED_REASONS = (
    "missing_input",  # an input had no value, or none younger than input_timeout
    "fmu_refused",  # the FMU refused the step (its log message is the detail)
    "out_of_table",  # the inputs were outside the FMU's table (it clamped them)
    "no_step",  # the log ended before the first FMU step did: nothing was evaluated
)


@dataclass
class ReplayResult:
    """Everything a replay produced.

    Attributes
    ----------
    t : ndarray
        End time of each FMU step, log time [s].
    load, speed : ndarray
        Inputs held over each step: W [N], n [rpm].
    outputs : dict of ndarray
        Every FMU output per step (:data:`~wlbfmu.fmu.runner.OUTPUTS`), typed as declared.
    counts : Counter
        ``read``, ``decoded`` and every skip reason; ``fmu_refused`` steps.
    unstable_intervals : list of [t_start, t_end]
        Where λ_max > 0 (log time, s).
    alarms : list of dict
        λ_max alarm events with hysteresis: ``{"t", "event": "on"|"off", "lambda_max"}``.
    gaps : list of [t_start, t_end]
        Silences longer than ``settings.gap``.
    t0 : float
        Absolute timestamp of the first frame [s].
    truncated : str or None
        The BLF header says the file was longer (see :mod:`wlbfmu.canbridge.source`).
    published : int
        Result frames sent.
    not_watched : list of dict
        ``{"start", "end", "reason", "detail"}`` (log time, s; reason in
        :data:`NOT_WATCHED_REASONS`), in time order.
    watched : ndarray of bool
        Per step: watched (see :mod:`wlbfmu.canbridge.replay`).
    read_error : str or None
        What stopped the reading of the log before its end (the rest of it is unknown).
    last_t : float
        Log time of the last frame accepted [s].
    reordered : str or None
        Set when the log was written by blocks and replayed in timestamp order (says so).
    """

    t: np.ndarray
    load: np.ndarray
    speed: np.ndarray
    outputs: dict
    counts: Counter
    unstable_intervals: list
    alarms: list
    gaps: list
    t0: float
    truncated: str | None = None
    published: int = 0
    messages: list = field(default_factory=list)
    seconds: float = 0.0
    not_watched: list = field(default_factory=list)
    watched: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    read_error: str | None = None
    last_t: float = 0.0
    reordered: str | None = None

    @property
    def watched_fully(self) -> bool:
        """Every part of the log was watched and the whole file was read: at least one step was
        watched (a log of no duration has nothing not watched, and nothing watched either)."""
        return (not self.not_watched and self.truncated is None and self.read_error is None
                and bool(np.any(self.watched)))

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (log time in s)."""
        c = self.counts
        lam = self.outputs.get("lambda_max", np.empty(0))
        return {
            "unstable_intervals": [[round(a, 6), round(b, 6)] for a, b in self.unstable_intervals],
            "alarms": self.alarms,
            "gaps": [[round(a, 6), round(b, 6)] for a, b in self.gaps],
            "frames": {"read": c["read"], "decoded": c["decoded"], **{r: c[r] for r in SKIP_REASONS}},
            **{r: c[r] for r in SKIP_REASONS},
            "steps": int(self.t.size),
            "watched_steps": int(np.sum(self.watched)),
            "fmu_refused": c["fmu_refused"],
            "out_of_range_steps": int(np.sum(self.outputs.get("out_of_range", np.zeros(0, bool)))),
            "saturated_steps": int(np.sum(self.outputs.get("saturated", np.zeros(0, bool)))),
            "lambda_max_range": [float(lam.min()), float(lam.max())] if lam.size else None,
            "log_seconds": float(self.t[-1]) if self.t.size else 0.0,
            "truncated": self.truncated,
            "read_error": self.read_error,
            "reordered": self.reordered,
            "not_watched": [{**iv, "start": round(iv["start"], 6), "end": round(iv["end"], 6)}
                            for iv in self.not_watched],
            "not_watched_seconds": round(sum(iv["end"] - iv["start"] for iv in self.not_watched), 6),
            "watched_fully": self.watched_fully,
            "published": self.published,
            "result_frames_ignored": c["result_frames_ignored"],
            "fmu_messages": self.messages[-20:],
            "wall_seconds": self.seconds,
            "units": {"unstable_intervals": "s", "alarms.t": "s", "gaps": "s", "not_watched": "s",
                      "lambda_max": by_name()["lambda_max"].unit},
        }


def intervals(t: np.ndarray, mask: np.ndarray, span) -> list:
    """[start, end] of runs of True; step i's interval is (t[i] − span[i], t[i]].

    ``span`` is each step's length [s], or one length for all.
    """
    out = []
    if t.size == 0:
        return out
    span = np.broadcast_to(np.asarray(span, float), t.shape)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        out.append([float(t[a] - span[a]), float(t[b - 1])])
    return out
