"""Replay a log or monitor a live bus through the bearing FMU: the two entry points."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

from ..errors import InputError, MappingError
from ..fmu.runner import FmuRunner
from .decode import SKIP_REASONS, FrameDecoder
from .mapping import DEFAULT_MAPS, parse_map, resolve_maps
from .publish import result_message
from .replay import BLOCK_RUN, Replayer, ReplaySettings, replay_frames
from .result import ReplayResult
from .source import LogSource

logger = logging.getLogger(__name__)

__all__ = ["DEFAULT_PARAMS", "load_dbc", "monitor_bus", "open_bus", "parse_bus", "prepare", "replay_log"]

#: FMU parameters the bridge sets unless given: hold the operating point while W and n stay within
#: 2 % of where it was computed. Rig sensor noise (±0.3 r/min at 20 r/min is 1.5 %) would
#: otherwise force a new interpolation, eigen-analysis and discretisation at every step (≈ 0.8 ms
#: against ≈ 0.06 ms); 2 % is the order of the table's own interpolation error.
DEFAULT_PARAMS = {"update_tolerance": 0.02}


def load_dbc(path: str | Path, strict: bool = True):
    """Read a DBC (errors name the file).

    Parameters
    ----------
    path : path
    strict : bool
        cantools' strict loading, which refuses overlapping signals and signals beyond their
        message's length. Many DBCs in use (opendbc's ``vw_mqb.dbc``, ``mazda_3_2019.dbc`` …) need
        ``strict=False``; the error says so when that alone would load the file.
    """
    import cantools

    path = Path(path)
    if not path.is_file():
        raise InputError("dbc", str(path), "an existing DBC file")
    try:
        return cantools.database.load_file(str(path), database_format="dbc", strict=strict)
    except Exception as exc:  # noqa: BLE001 - cantools raises several parse error types
        why = " ".join(str(exc).split())
    if strict:
        try:
            cantools.database.load_file(str(path), database_format="dbc", strict=False)
        except Exception:  # noqa: BLE001 - not loadable either way: the first error stands
            pass
        else:
            raise InputError("dbc", str(path), f"a DBC that passes cantools' strict checks ({why}); "
                             "dbc_strict=False loads it without them")
    raise InputError("dbc", str(path), f"a valid DBC ({why})")


def parse_bus(text: str) -> tuple[str, str]:
    """``INTERFACE:CHANNEL`` (e.g. ``virtual:results``, ``socketcan:vcan0``)."""
    interface, sep, channel = text.partition(":")
    if not sep or not interface or not channel:
        raise InputError("publish", text, "INTERFACE:CHANNEL, e.g. virtual:results or socketcan:vcan0")
    return interface, channel


def open_bus(interface: str, channel: str, name: str = "bus", **kwargs):
    """A python-can bus, or an :class:`~wlbfmu.errors.InputError` naming ``name`` and the bus.

    Parameters
    ----------
    interface, channel : str
        python-can interface (``socketcan``, ``virtual``, ``udp_multicast`` …) and channel.
    name : str
        The parameter the bus came from, for the error (``bus`` or ``publish``).
    **kwargs
        Passed to ``can.Bus``.

    Raises
    ------
    InputError
        Unknown interface, missing device or kernel support, a bad channel (python-can raises
        ``CanInterfaceNotImplementedError``, ``CanInitializationError``, ``OSError`` …).
    """
    import can

    # A bus whose constructor failed half-way still warns "... was not properly shut down" when
    # it is collected; it was never ours to shut down, so that line is dropped here.
    quiet = _NotShutDown()
    log = logging.getLogger("can.bus")
    log.addFilter(quiet)
    try:
        try:
            return can.Bus(interface=interface, channel=channel, **kwargs)
        except (can.CanError, OSError, ImportError, NotImplementedError, ValueError, TypeError) as exc:
            why = f"{type(exc).__name__}: {exc}"
    finally:
        log.removeFilter(quiet)
    raise InputError(name, f"{interface}:{channel}", f"an available python-can interface and channel ({why})")


class _NotShutDown(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return "not properly shut down" not in record.getMessage()


def prepare(dbc, maps: Sequence[str] | None, fmu: str | Path, params: dict | None,
            publish: bool, dbc_strict: bool = True) -> tuple[FmuRunner, FrameDecoder, object]:
    """Load and check everything before any frame is read (mapping errors come first)."""
    db = load_dbc(dbc, dbc_strict) if not hasattr(dbc, "messages") else dbc
    parsed = [parse_map(m) for m in (maps or DEFAULT_MAPS)]
    inputs = {m.input for m in parsed}
    if inputs != {"W", "n"}:
        got = ", ".join(sorted(inputs)) or "none"
        raise MappingError(f"both FMU inputs W and n must be mapped; got {got}")
    result = result_message(db) if publish else None
    for sm in parsed:  # message/signal names, before the FMU is even loaded
        resolve_maps([sm], db, area=1.0)
    runner = FmuRunner(fmu, {**DEFAULT_PARAMS, **(params or {})})
    try:
        decoder = FrameDecoder(db, resolve_maps(parsed, db, runner.area))
    except MappingError:
        runner.close()
        raise
    return runner, decoder, result


def replay_log(log: str | Path, dbc, fmu: str | Path, maps: Sequence[str] | None = None,
               params: dict | None = None, settings: ReplaySettings | None = None, publish=None,
               pace: float | None = None, progress: Callable[[int, float], None] | None = None,
               dbc_strict: bool = True, status: Callable[[Replayer], None] | None = None,
               status_every: float = 0.5) -> ReplayResult:
    """Replay a log file through the FMU.

    Parameters
    ----------
    log : path or iterable of can.Message
        Any format ``can.LogReader`` reads (.blf .asc .trc .csv .log; .mf4 with asammdf), or the
        frames themselves.
    dbc : path or cantools Database
    fmu : path
    maps : sequence of str, optional
        ``INPUT=Message.Signal[*scale][+offset]`` (default :data:`DEFAULT_MAPS`).
    params : dict, optional
        FMU parameters.
    settings : ReplaySettings, optional
    publish : python-can bus, optional
        Result frames are sent on it.
    pace : float, optional
        Follow the log's clock at this speed factor (1 = real time).
    progress : callable(frames, log_time), optional
    dbc_strict : bool
        cantools' strict DBC checks (see :func:`load_dbc`).
    status : callable(Replayer), optional
        Called at most every ``status_every`` [s] of wall time (a live view with ``pace``).
    """
    runner, decoder, result = prepare(dbc, maps, fmu, params, publish is not None, dbc_strict)
    source = LogSource(log) if isinstance(log, str | Path) else log
    send = publish.send if publish is not None else None
    try:
        again = isinstance(source, LogSource | Sequence)  # can be read a second time
        rep = Replayer(decoder, runner, settings, send, result, reorder=again)
        replay_frames(source, rep, progress, pace, status, status_every)
        if rep.block_ordered:  # written by blocks: again from the start, in timestamp order
            runner.close()
            runner = FmuRunner(fmu, {**DEFAULT_PARAMS, **(params or {})})
            frames = sorted(source, key=lambda m: m.timestamp)  # stable: the log's order at equal times
            rep = Replayer(decoder, runner, settings, send, result)
            rep.reordered = (f"{BLOCK_RUN} or more frames in a row went back in time (a log written by "
                             f"blocks): its {len(frames)} frames were sorted by timestamp and replayed")
            replay_frames(frames, rep, progress, pace, status, status_every)
        _check_decoded(rep, log, decoder)
        return rep.finish(getattr(source, "truncated", None), getattr(source, "read_error", None))
    finally:
        runner.close()


def _check_decoded(rep: Replayer, log, decoder: FrameDecoder) -> None:
    """A log without one decodable frame of a mapped message is not a log of this DBC's rig."""
    c = rep.counts
    if c["decoded"]:
        return
    skipped = ", ".join(f"{r} {c[r]}" for r in SKIP_REASONS if c[r]) or "none"
    wanted = ", ".join(sorted({m.map.message for m in decoder.maps}))
    name = str(log) if isinstance(log, str | Path) else "frames"
    raise InputError("log", name, f"frames of the mapped messages ({wanted}); its {c['read']} frames gave "
                     f"no value ({skipped})")


def monitor_bus(bus, dbc, fmu: str | Path, maps: Sequence[str] | None = None, params: dict | None = None,
                settings: ReplaySettings | None = None, publish=None, stop: threading.Event | None = None,
                duration: float | None = None, on_step: Callable[[Replayer], None] | None = None,
                dbc_strict: bool = True, warn_after: float = 5.0,
                status: Callable[[Replayer], None] | None = None, status_every: float = 0.5
                ) -> ReplayResult:
    """Listen to a live bus until ``stop`` is set, ``duration`` (wall s) passes, or Ctrl-C.

    The results are flushed in every case (a KeyboardInterrupt ends the loop cleanly), and the
    FMU is closed on every path.

    Parameters
    ----------
    bus : python-can bus
        ``virtual`` buses reach only buses of the same process; across processes on one machine
        use ``udp_multicast`` (every group shares the port).
    publish : python-can bus, optional
        Result frames (``BearingStatus``) are sent on it. Frames of the result message received
        on ``bus`` are never inputs: they are counted in ``result_frames_ignored``, not ``read``
        (with ``udp_multicast`` every group on the port reaches every socket, our own included).
    warn_after : float
        Log a warning when no frame has come for this long [s] of wall time.
    status : callable(Replayer), optional
        Called at most every ``status_every`` [s] of wall time, with or without frames (live view).
    on_step : callable(Replayer), optional
        Called after every frame.
    """
    import time

    runner, decoder, result = prepare(dbc, maps, fmu, params, publish is not None, dbc_strict)
    own = None if result is None else (result.frame_id, bool(result.is_extended_frame))
    try:
        rep = Replayer(decoder, runner, settings, publish.send if publish is not None else None, result)
        start = last_frame = next_status = time.monotonic()
        end = None if duration is None else start + duration
        warned = False
        try:
            while not (stop is not None and stop.is_set()) and (end is None or time.monotonic() <= end):
                msg = bus.recv(timeout=0.05)
                now = time.monotonic()
                if status is not None and now >= next_status:
                    status(rep)
                    next_status = now + status_every
                if msg is None:
                    if not warned and now - last_frame > warn_after:
                        warned = True
                        logger.warning("no frame received on the bus for %g s (a virtual bus is in-process "
                                       "only: across processes on one machine use udp_multicast)", warn_after)
                    continue
                if own is not None and (msg.arbitration_id, bool(msg.is_extended_id)) == own:
                    rep.counts["result_frames_ignored"] += 1
                    continue
                last_frame, warned = now, False
                rep.feed(msg)
                if on_step is not None:
                    on_step(rep)
        except KeyboardInterrupt:
            pass
        out = rep.finish()
        if not out.counts["read"]:  # no bus time exists: the silence in wall time
            out.not_watched = [{"start": 0.0, "end": time.monotonic() - start, "reason": "missing_input",
                                "detail": "no frame received on the bus (wall time)"}]
        return out
    finally:
        runner.close()  # on every path: a bus error, Ctrl-C, a failing callback
