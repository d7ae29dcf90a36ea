"""Frames in, FMU steps out: the replay/monitor engine, and its results.

The time base is the log's (or bus's) own: t = timestamp − timestamp of the first frame. The
FMU starts once every mapped input has a value and is stepped at a fixed communication step,
with each input held at its latest value (zero-order hold); a frame's value acts from the next
step boundary. The log's tail after the last whole step, up to its last frame, is one shorter
step (:meth:`Replayer._step_tail`). A silence longer than ``gap`` is recorded (the FMU steps
through it on the held values, and the inputs go missing after ``input_timeout``; from there
to the silence's end, it is one FMU step: :meth:`Replayer._silence`).

**Frame order.** A frame whose timestamp jumps back is skipped (``time_reversal``). A frame that
jumps forward by more than ``gap`` is held until the next frame: if that one comes back to
before it (by more than ``gap``), the jump was an isolated glitch of that frame alone, skipped
as ``time_glitch``; otherwise it was a real silence. A jump in the last frame has no next frame
to confirm it and counts as a glitch. A log in which :data:`BLOCK_RUN` frames in a row go back in
time is written by blocks (per ID, as some PCAN ``.trc`` exports): :func:`~wlbfmu.canbridge.api.replay_log`
reads it into memory, sorts it by timestamp (stable) and replays it from the start.

**Watched or not.** A step is *watched* when the FMU took it, every input had a value younger
than ``input_timeout`` and the inputs were inside the FMU's table. Every other step belongs to a
*not-watched* interval with its reason (:data:`NOT_WATCHED_REASONS`), and so does the start of
the log before every input has a value (when longer than ``input_timeout``). A log that ends
before the first step does (it spans less than one ``step`` once every input has a value) has
nothing watched: a ``no_step`` interval says so. Unstable intervals are found on watched steps
only: a held or clamped output is no verdict.
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..fmu.runner import FmuRunner, columns, output_index
from .decode import FrameDecoder
from .outputs import write_csv, write_mf4, write_plot, write_summary  # re-exported: the CLI imports them here
from .publish import result_message, status_frame
from .result import NOT_WATCHED_REASONS, ReplayResult, intervals

__all__ = ["BLOCK_RUN", "NOT_WATCHED_REASONS", "ReplayResult", "ReplaySettings", "Replayer", "replay_frames",
           "result_message", "write_csv", "write_mf4", "write_plot", "write_summary"]

#: Positions of the outputs the replay itself reads in a step's values.
_LAMBDA, _FREQUENCY, _V_XI, _V_KAPPA, _STABLE, _OUT_OF_RANGE = (
    output_index(n) for n in ("lambda_max", "frequency", "v_xi", "v_kappa", "stable", "out_of_range"))
logger = logging.getLogger(__name__)

#: A tail after the last whole step shorter than this [s] is round-off of the step boundaries,
#: not log time (timestamps are µs at best).
_TAIL_MIN = 1e-9

#: Frames in a row going back in time that mark a log written by blocks, not a glitch.
BLOCK_RUN = 20


@dataclass(frozen=True)
class ReplaySettings:
    """Replay parameters (SI).

    Attributes
    ----------
    step : float
        Communication step of the FMU [s]. 0.02 s samples the quasi-static λ_max at 50 Hz, above
        every rig signal's bandwidth here (10–100 Hz messages of slowly changing load and speed);
        the vibration states are exact at any step (exact discretisation inside the FMU).
    gap : float
        A silence longer than this is recorded as a gap [s]; a frame jumping forward by more is
        held until the next frame tells a silence from a timestamp glitch.
    hysteresis : float
        Alarm on when λ_max > +hysteresis, off when λ_max < −hysteresis [1/s].
    publish_every : float
        Interval of the published result frames [s] of log time.
    rms_window : float
        Window of the vibration RMS (journal velocity) [s].
    input_timeout : float
        An input whose latest value is older than this is missing [s]: the steps after it are
        not watched (``missing_input``). 0.5 s is 25 periods of the rig's slowest mapped message
        (BearingLoad, 50 Hz).
    filter : float
        Time constant of a first-order low-pass on each mapped input [s] (0: none). The FMU is a
        quasi-static table model; sensor noise passed through unfiltered only makes it
        re-evaluate its operating point at every step. The gain at frequency f is
        1/√(1 + (2π f τ)²): with 0.1 s a 1 Hz load or speed change passes at 0.85 of its
        amplitude (−15 %), delayed by about 0.09 s (phase atan(2π f τ) = 32°); a 0.1 Hz change
        passes at 0.998. Rig load and speed programmes change over seconds.
    """

    step: float = 0.02
    gap: float = 0.5
    hysteresis: float = 0.5
    publish_every: float = 0.1
    rms_window: float = 1.0
    filter: float = 0.1
    input_timeout: float = 0.5

    def __post_init__(self) -> None:
        from solver.errors import check_finite

        check_finite("step", self.step, 1e-6, 10.0, unit="s")
        check_finite("gap", self.gap, 0.0, 1e6, lo_open=True, unit="s")
        check_finite("hysteresis", self.hysteresis, 0.0, 1e6, unit="1/s")
        check_finite("publish_every", self.publish_every, 0.0, 1e6, lo_open=True, unit="s")
        check_finite("rms_window", self.rms_window, 0.0, 1e6, lo_open=True, unit="s")
        check_finite("filter", self.filter, 0.0, 1e3, unit="s")
        check_finite("input_timeout", self.input_timeout, 0.0, 1e6, lo_open=True, unit="s")


class Replayer:
    """Feed frames one at a time (log or live bus); ``finish`` returns the :class:`ReplayResult`.

    Parameters
    ----------
    decoder : FrameDecoder
    runner : FmuRunner
    settings : ReplaySettings
    publish : callable(can.Message), optional
        Sends a result frame (e.g. ``bus.send``); frames are encoded with ``result`` (the DBC's
        ``BearingStatus``) every ``settings.publish_every`` of log time.
    result : cantools Message, optional
    reorder : bool
        The source can be read again in timestamp order: on :data:`BLOCK_RUN` frames in a row
        going back in time, set :attr:`block_ordered` and stop taking frames.
    channel : str, optional
        Take only the frames of this channel (``str(msg.channel)``, as python-can reads it), the
        others counted as ``other_channel``. Without it the mapped messages must all come on one
        channel: a log of two buses carrying the same IDs is refused (:class:`InputError` naming
        ``channel`` and the channels found), since their values would be mixed into one input.
    """

    def __init__(self, decoder: FrameDecoder, runner: FmuRunner, settings: ReplaySettings | None = None,
                 publish: Callable[[Any], None] | None = None, result=None, reorder: bool = False,
                 channel: str | None = None) -> None:
        self.decoder = decoder
        self.runner = runner
        self.s = settings or ReplaySettings()
        self.publish = publish
        self.result = result
        self.inputs = [m.map.input for m in decoder.maps]
        self.held: dict[str, float] = {}
        self._seen: dict[str, float] = {}  # log time of each input's latest value
        self._first: dict[str, float] = {}  # ... and of its first
        self.counts: Counter = Counter()
        self.t0: float | None = None
        self.last_t = -math.inf
        self.sim_start: float | None = None  # log time at which the FMU starts
        self.k = 0  # steps done
        self._t: list[float] = []
        self._span: list[float] = []  # each step's length [s]
        self._load: list[float] = []
        self._speed: list[float] = []
        self._rows: list = []  # each step's outputs, in OUTPUTS order
        self.gaps: list = []
        self.alarms: list = []
        self._alarm = False
        self._last_out = None
        self._vel = deque()
        self._vel_sum = 0.0
        self._next_publish = 0.0
        self.published = 0
        self._messages: list[str] = []
        self._wall = time.perf_counter()
        self._watched: list[bool] = []
        self._nw: list[dict] = []  # not-watched intervals, merged as they grow
        self._pending = None  # (t, msg): a frame that jumped forward, until the next one says why
        self._back_run = 0  # frames in a row that went back in time
        self.reorder = reorder
        self.channel = channel
        self._channels: set = set()  # channels of the frames that gave input values
        self.block_ordered = False
        self.reordered: str | None = None

    # -- frames ---------------------------------------------------------------------------------
    def feed(self, msg) -> None:
        """Process one ``can.Message``."""
        self.counts["read"] += 1
        if self.channel is not None and str(getattr(msg, "channel", None)) != self.channel:
            self.counts["other_channel"] += 1
            return
        if self.t0 is None:
            self.t0 = float(msg.timestamp)
        t = float(msg.timestamp) - self.t0
        if self._pending is not None:
            pt, pmsg = self._pending
            self._pending = None
            if t < pt - self.s.gap:  # back to before the jump: the jump was that frame's alone
                self.counts["time_glitch"] += 1
            else:
                self._accept(pt, pmsg)
        if t < self.last_t - 1e-9:
            self.counts["time_reversal"] += 1
            self._back_run += 1
            if self.reorder and self._back_run >= BLOCK_RUN:
                self.block_ordered = True
            return
        self._back_run = 0
        if t - self.last_t > self.s.gap and self.last_t > -math.inf:
            self._pending = (t, msg)
            return
        self._accept(t, msg)

    def _accept(self, t: float, msg) -> None:
        if t - self.last_t > self.s.gap and self.last_t > -math.inf:
            self.gaps.append([self.last_t, t])
        d = self.decoder.decode(msg)
        if d.reason is not None:
            self.counts[d.reason] += 1
            self.last_t = max(self.last_t, t)
            return
        self._one_channel(msg)
        self.counts["decoded"] += 1
        self.advance_to(t)
        self.last_t = t
        tau = self.s.filter
        for name, v in d.values.items():
            y = self.held.get(name)
            if y is None or tau == 0.0:
                self.held[name] = v
            else:  # first-order low-pass, exact for a value held since the previous sample
                a = 1.0 - math.exp(-(t - self._seen.get(name, t)) / tau)
                self.held[name] = y + a * (v - y)
            self._seen[name] = t
            self._first.setdefault(name, t)
        if self.sim_start is None and all(i in self.held for i in self.inputs):
            self.sim_start = t

    def _one_channel(self, msg) -> None:
        """Refuse input values from a second channel when no ``channel`` was chosen."""
        ch = getattr(msg, "channel", None)
        if ch in self._channels:
            return
        self._channels.add(ch)
        if self.channel is None and len(self._channels) > 1:
            from ..errors import InputError

            found = ", ".join(sorted(repr(c) for c in self._channels))
            raise InputError("channel", "not given", f"one, since the mapped messages come on channels "
                             f"{found} (as python-can numbers them: .asc and .blf from 0, .trc from 1, "
                             "candump by name): their values would be mixed into one input")

    # -- stepping -------------------------------------------------------------------------------
    def advance_to(self, t: float) -> None:
        """Step the FMU through every step that ends at or before log time ``t``.

        No input changes before ``t`` (the caller is about to apply the frame at ``t``), so once
        every input is older than ``input_timeout`` the rest of the way to ``t`` is a silence
        whose steps would all be not watched (``missing_input``): it is taken as one FMU step
        (see :meth:`_silence`).
        """
        if self.sim_start is None:
            return
        h = self.s.step
        while self.sim_start + (self.k + 1) * h <= t + 1e-12:
            self._step(self._silence(t))

    def _silence(self, t: float) -> int:
        """Steps to take as one: all those left up to ``t`` when every input is already stale
        at the end of the next step, else 1.

        A long bus silence was stepped at ``step`` all through (10⁵ s took 5·10⁶ FMU steps). The
        FMU's step is exact for any length on held inputs (exact discretisation, whole
        excitation periods in closed form), so one long step leaves its state where the short
        ones would have; the results then have one not-watched row for the silence, not one per
        step. One input stale while another still arrives is no silence: its steps are taken one
        by one, at the frames of the other.
        """
        h = self.s.step
        end = self.sim_start + (self.k + 1) * h
        if not all(end - self._seen[i] > self.s.input_timeout for i in self.inputs):
            return 1
        last = math.floor((t + 1e-12 - self.sim_start) / h)  # the last step boundary at or before t
        while self.sim_start + last * h > t + 1e-12:  # round-off of the division, either way
            last -= 1
        while self.sim_start + (last + 1) * h <= t + 1e-12:
            last += 1
        return max(1, last - self.k)

    def _step(self, m: int = 1, tail: float | None = None) -> None:
        """One FMU step over ``m`` communication steps (m > 1: a silence, see :meth:`_silence`),
        or the log's last ``tail`` seconds, shorter than one step (:meth:`finish`)."""
        h = self.s.step
        t_fmu = self.k * h
        load, speed = self.held.get("W", math.nan), self.held.get("n", math.nan)
        span = m * h if tail is None else tail  # this step's length
        out = self.runner.step(t_fmu, span, load, speed)
        if tail is None:
            self.k += m
            t_end = self.sim_start + self.k * h
        else:  # the last step of all: k stays the count of whole steps
            t_end = self.sim_start + t_fmu + tail
        if out is None:
            self.counts["fmu_refused"] += 1
            msg = self.runner.last_message()
            if not self._messages or self._messages[-1] != msg:
                self._messages.append(f"t = {t_end:.3f} s: {msg}")
            self._not_watched(t_end - span, t_end, "fmu_refused", msg)
            if self._last_out is None:
                return
            out = self._last_out
            watched = False
        else:
            stale = [i for i in self.inputs if t_end - self._seen[i] > self.s.input_timeout]
            if stale:
                self._not_watched(t_end - span, t_end, "missing_input",
                                  f"no value of {', '.join(stale)} for more than {self.s.input_timeout:g} s")
                watched = False
            elif out[_OUT_OF_RANGE]:  # out_of_range: the FMU clamped the inputs to its table
                self._not_watched(t_end - span, t_end, "out_of_table",
                                  f"W = {load:.6g} N, n = {speed:.6g} rpm outside the FMU's table")
                watched = False
            else:
                watched = True
        self._last_out = out
        self._t.append(t_end)
        self._span.append(span)
        self._load.append(load)
        self._speed.append(speed)
        self._rows.append(out)
        self._watched.append(watched)
        v2 = out[_V_XI] ** 2 + out[_V_KAPPA] ** 2  # journal velocity² (ξ, κ)
        self._vel.append(v2)
        self._vel_sum += v2
        if len(self._vel) > max(1, round(self.s.rms_window / h)):
            self._vel_sum -= self._vel.popleft()
        if not watched:  # no alarm change and no result frame from a held or clamped output
            return
        lam = out[_LAMBDA]
        if not self._alarm and lam > self.s.hysteresis:
            self._alarm = True
            self.alarms.append({"t": round(t_end, 6), "event": "on", "lambda_max": lam})
            logger.info("alarm on at t = %.2f s: lambda_max = %.4g 1/s > %g", t_end, lam, self.s.hysteresis)
        elif self._alarm and lam < -self.s.hysteresis:
            self._alarm = False
            self.alarms.append({"t": round(t_end, 6), "event": "off", "lambda_max": lam})
            logger.info("alarm off at t = %.2f s: lambda_max = %.4g 1/s < %g", t_end, lam, -self.s.hysteresis)
        if self.publish is not None and t_end >= self._next_publish:
            self._publish(t_end, out)
            self._next_publish = t_end + self.s.publish_every

    def _not_watched(self, start: float, end: float, reason: str, detail: str) -> None:
        last = self._nw[-1] if self._nw else None
        if last is not None and last["reason"] == reason and abs(last["end"] - start) < 1e-9:
            last["end"] = end
        else:
            self._nw.append({"start": start, "end": end, "reason": reason, "detail": detail})

    def snapshot(self) -> dict[str, Any]:
        """The state now, for a live view: bus time ``t`` [s], held ``W`` [N] and ``n`` [rpm],
        the last step's ``lambda_max`` [1/s] and whether it was ``watched`` (else the current
        not-watched ``reason``), the ``alarm`` state, frame ``counts`` and ``not_watched_s``."""
        watched = bool(self._watched[-1]) if self._watched else False
        last_nw = self._nw[-1] if self._nw else None
        current = last_nw is not None and self._t and abs(last_nw["end"] - self._t[-1]) < 1e-9
        return {"t": max(self.last_t, 0.0), "W": self.held.get("W"), "n": self.held.get("n"),
                "lambda_max": self._rows[-1][_LAMBDA] if self._rows else None, "watched": watched,
                "reason": last_nw["reason"] if (current and not watched) else None,
                "alarm": self._alarm, "alarms": len(self.alarms), "counts": dict(self.counts),
                "not_watched_s": sum(iv["end"] - iv["start"] for iv in self._nw), "steps": self.k}

    def vibration_rms(self) -> float:
        """RMS journal velocity over the last window [m/s]."""
        return math.sqrt(max(self._vel_sum, 0.0) / max(len(self._vel), 1))

    def _publish(self, t_end: float, out: list) -> None:
        self.publish(status_frame(self.result, (self.t0 or 0.0) + t_end, out[_LAMBDA], out[_STABLE],
                                  out[_FREQUENCY], self.vibration_rms()))
        self.published += 1

    def _step_tail(self) -> None:
        """Step the log's tail after the last whole step, up to the last frame, as one shorter step.

        Without it, a tail shorter than one step was never evaluated, yet the log was reported
        watched to its end (with ``--step 5`` on a 9 s log, its last 4 s). The FMU's step is exact
        for any length (see :meth:`_silence`). A log shorter than one step takes none: it has no
        whole step, and ``no_step`` says nothing was evaluated.
        """
        if self.sim_start is None or self.k == 0:
            return
        tail = self.last_t - (self.sim_start + self.k * self.s.step)
        if tail > _TAIL_MIN:
            self._step(tail=tail)

    def finish(self, truncated: str | None = None, read_error: str | None = None) -> ReplayResult:
        """Results so far (call once the source is exhausted or the bus is closed)."""
        if self._pending is not None:  # a jump with no later frame to confirm it
            self._pending = None
            self.counts["time_glitch"] += 1
        if self.last_t > -math.inf:
            self.advance_to(self.last_t)
            self._step_tail()
        outputs = columns(self._rows)
        t = np.array(self._t)
        watched = np.array(self._watched, bool)
        last_t = max(self.last_t, 0.0)
        nw = [dict(iv) for iv in self._nw]
        missing = [i for i in self.inputs if i not in self.held]
        if missing:  # the FMU never started
            nw = [{"start": 0.0, "end": last_t, "reason": "missing_input",
                   "detail": f"no value of {', '.join(missing)} in the whole log"}]
        else:
            if self.sim_start > self.s.input_timeout:
                late = ", ".join(i for i in self.inputs if self._first[i] > self.s.input_timeout)
                nw.insert(0, {"start": 0.0, "end": self.sim_start, "reason": "missing_input",
                              "detail": f"no value of {late} yet"})
            if self.k == 0:  # every input came, but the log ended before the first step did
                nw.append({"start": self.sim_start, "end": last_t, "reason": "no_step",
                           "detail": f"the log ends {last_t - self.sim_start:.6g} s after every input has a "
                                     f"value, before the first FMU step ({self.s.step:g} s) ends: nothing "
                                     "was evaluated"})
        unstable = intervals(t, (outputs["lambda_max"] > 0) & watched, np.array(self._span))
        return ReplayResult(t, np.array(self._load), np.array(self._speed), outputs, self.counts,
                            unstable, self.alarms, self.gaps, self.t0 or 0.0, truncated, self.published,
                            list(self._messages), time.perf_counter() - self._wall, nw, watched, read_error,
                            last_t, self.reordered)


def replay_frames(frames: Iterable, replayer: Replayer, progress: Callable[[int, float], None] | None = None,
                  pace: float | None = None, status: Callable[[Replayer], None] | None = None,
                  status_every: float = 0.5) -> None:
    """Feed every frame; with ``pace`` (speed factor) sleep to follow the log's clock; ``status``
    is called at most every ``status_every`` [s] of wall time (live view)."""
    start_wall = time.perf_counter()
    next_status = start_wall
    for i, msg in enumerate(frames):
        if status is not None and time.perf_counter() >= next_status:
            status(replayer)
            next_status = time.perf_counter() + status_every
        if pace:
            t_log = float(msg.timestamp) - (replayer.t0 if replayer.t0 is not None else float(msg.timestamp))
            delay = t_log / pace - (time.perf_counter() - start_wall)
            if delay > 0:
                time.sleep(delay)
        replayer.feed(msg)
        if replayer.block_ordered:
            return
        if progress is not None and i % 2000 == 0:
            progress(i, replayer.last_t)
