"""The live view of ``wlbfmu monitor`` and ``wlbfmu replay --realtime`` (on stderr).

On a terminal: one status block refreshed in place (bus time, n, W, λ_max and the verdict, the
alarm state with its hysteresis, frames decoded and skipped by reason, time not watched).
Otherwise: one plain line every ``every`` seconds. Alarm onsets and clearances are printed as
lines as soon as the view sees them, in both modes.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

from wlbfmu.canbridge.decode import SKIP_REASONS


class LiveView:
    """A ``status(replayer)`` callback.

    Parameters
    ----------
    hysteresis : float
        The alarm's hysteresis [1/s], shown beside its state.
    every : float
        Interval of the plain lines when the stream is not a terminal [s].
    stream : text stream, optional
        Default ``sys.stderr``.
    """

    def __init__(self, hysteresis: float, every: float = 5.0, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every = every
        self.hysteresis = hysteresis
        self._next = 0.0
        self._lines = 0  # lines of the block on screen (TTY)
        self._alarms = 0

    def __call__(self, rep: Any) -> None:
        snap = rep.snapshot()
        for event in rep.alarms[self._alarms:]:
            self._clear()
            word = "ON" if event["event"] == "on" else "off"
            self.stream.write(f"alarm {word} at bus time {event['t']:.2f} s: lambda_max = "
                              f"{event['lambda_max']:.4g} 1/s\n")
        self._alarms = len(rep.alarms)
        if self.tty:
            self._block(snap)
        elif time.monotonic() >= self._next:
            self._next = time.monotonic() + self.every
            self.stream.write(self._line(snap) + "\n")
        self.stream.flush()

    @staticmethod
    def _num(x, spec: str) -> str:
        return "-" if x is None else format(x, spec)

    def _verdict(self, snap: dict) -> str:
        if snap["lambda_max"] is None:
            return "waiting for every input" if snap["steps"] == 0 else "NOT WATCHED"
        if not snap["watched"]:
            return f"NOT WATCHED ({snap['reason'] or 'fmu_refused'})"
        return "UNSTABLE (friction-noise risk)" if snap["lambda_max"] > 0 else "stable"

    def _line(self, snap: dict) -> str:
        c = snap["counts"]
        skipped = sum(c.get(r, 0) for r in SKIP_REASONS)
        return (f"bus t {snap['t']:.1f} s | n {self._num(snap['n'], '.1f')} rpm | W "
                f"{self._num(snap['W'], '.0f')} N | lambda_max {self._num(snap['lambda_max'], '.3g')} 1/s "
                f"{self._verdict(snap)} | alarm {'ON' if snap['alarm'] else 'off'} | frames "
                f"{c.get('decoded', 0)} decoded, {skipped} skipped | not watched "
                f"{snap['not_watched_s']:.1f} s")

    def _block(self, snap: dict) -> None:
        c = snap["counts"]
        skipped = ", ".join(f"{r} {c[r]}" for r in SKIP_REASONS if c.get(r)) or "none"
        lines = [
            f"bus time    {snap['t']:10.2f} s",
            f"speed n     {self._num(snap['n'], '10.2f')} rpm    load W {self._num(snap['W'], '10.0f')} N",
            f"lambda_max  {self._num(snap['lambda_max'], '10.4g')} 1/s    {self._verdict(snap)}",
            f"alarm       {'ON' if snap['alarm'] else 'off'} (on above +{self.hysteresis:g}, off below "
            f"-{self.hysteresis:g} 1/s; {snap['alarms']} event(s))",
            f"frames      {c.get('read', 0)} read, {c.get('decoded', 0)} decoded; skipped: {skipped}",
            f"not watched {snap['not_watched_s']:.2f} s",
        ]
        self._clear()
        self.stream.write("\n".join(lines) + "\n")
        self._lines = len(lines)

    def _clear(self) -> None:
        if self.tty and self._lines:
            self.stream.write(f"\x1b[{self._lines}F\x1b[J")  # up to the block's first line, erase below
            self._lines = 0

    def close(self) -> None:
        """Leave the last block on screen; nothing more to do for plain lines."""
        self._lines = 0
