"""Replay a log or monitor a live bus through the bearing FMU: the two entry points."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

from ..errors import InputError, MappingError, Terminated
from ..fmu.runner import FmuRunner
from .decode import SKIP_REASONS, FrameDecoder
from .mapping import DEFAULT_MAPS, parse_map, resolve_maps
from .params import parse_params
from .publish import result_message
from .replay import BLOCK_RUN, Replayer, ReplaySettings, replay_frames
from .result import ReplayResult
from .source import LogSource

logger = logging.getLogger(__name__)

__all__ = ["DEFAULT_PARAMS", "TABLE_MEMBER", "check_fmu_table", "fmu_params", "load_dbc", "monitor_bus",
           "open_bus", "parse_bus", "prepare", "replay_log", "shared_frame_ids"]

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
    # cantools logs its own "Overwriting message ..." warning for a frame ID used twice; the
    # check below says it in the bridge's words (or refuses the file), so its line is dropped
    quiet = _NoOverwriting()
    log = logging.getLogger("cantools.database.can.database")
    log.addFilter(quiet)
    try:
        db = cantools.database.load_file(str(path), database_format="dbc", strict=strict)
    except Exception as exc:  # noqa: BLE001 - cantools raises several parse error types
        why = " ".join(str(exc).split())
    else:
        _check_frame_ids(db, path, strict)
        return db
    finally:
        log.removeFilter(quiet)
    if strict:
        try:
            cantools.database.load_file(str(path), database_format="dbc", strict=False)
        except Exception:  # noqa: BLE001 - not loadable either way: the first error stands
            pass
        else:
            raise InputError("dbc", str(path), f"a DBC that passes cantools' strict checks ({why}); "
                             "dbc_strict=False loads it without them")
    raise InputError("dbc", str(path), f"a valid DBC ({why})")


class _NoOverwriting(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Overwriting message")


def shared_frame_ids(db) -> list[tuple[int, bool, list[str]]]:
    """Frame IDs that more than one message of ``db`` has: ``(id, extended, [names])``.

    The ID is masked as cantools and :class:`~wlbfmu.canbridge.decode.FrameDecoder` look it up
    (``frame_id_mask``); a standard and an extended message of one number do not share it.
    """
    mask = getattr(db, "_frame_id_mask", None) or 0xFFFFFFFF
    by_id: dict[tuple[int, bool], list[str]] = {}
    for m in db.messages:
        by_id.setdefault((m.frame_id & mask, bool(m.is_extended_frame)), []).append(m.name)
    return [(fid, ext, names) for (fid, ext), names in by_id.items() if len(names) > 1]


def _check_frame_ids(db, path: Path, strict: bool) -> None:
    """A frame ID that two messages share: an error (strict), else a warning naming both.

    The frames of that ID can only decode as one of them (cantools and the decoder take the
    last one defined): if the other is mapped, its values never reach the FMU.
    """
    shared = shared_frame_ids(db)
    if not shared:
        return
    what = "; ".join(f"0x{fid:X} ({'29' if ext else '11'}-bit) is {' and '.join(names)}"
                     for fid, ext, names in shared)
    if strict:
        raise InputError("dbc", str(path), f"a DBC in which every frame ID names one message ({what}); "
                         "dbc_strict=False loads it, and each shared ID's frames decode as its last message")
    for fid, _ext, names in shared:
        logger.warning("%s: frame ID 0x%X is defined by %s: its frames decode as %s only", path.name, fid,
                       " and ".join(names), names[-1])


#: The operating table inside a bearing FMU (``wlbfmu build`` writes it, the FMU reads it at
#: instantiation).
TABLE_MEMBER = "resources/wlbfmu_table.npz"


def check_fmu_table(fmu: str | Path) -> None:
    """Refuse, before any work, a bearing FMU whose operating table is missing or unreadable.

    Such a file is a bad input (exit 2), like an FMU that is not a wlbfmu bearing FMU at all,
    not a run that failed: without the table the FMU instantiates and then refuses every step
    (the run ended with nothing watched), and a truncated table stopped the runner with a
    traceback. A file that is not an FMU archive is left to :class:`~wlbfmu.fmu.runner.FmuRunner`,
    which says what is wrong with it.

    Raises
    ------
    InputError
        ``fmu``: the table is missing, or is not a readable NumPy archive with its ``meta``.
    """
    import io
    import json
    import zipfile

    import numpy as np

    path = Path(fmu)
    if not (path.is_file() and zipfile.is_zipfile(path)):
        return
    expected = f"a bearing FMU from `wlbfmu build` with a readable operating table {TABLE_MEMBER}"
    try:
        with zipfile.ZipFile(path) as z:
            data = z.read(TABLE_MEMBER)
    except KeyError:
        raise InputError("fmu", str(path), f"{expected} (this one has none)") from None
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:  # a bad CRC, a cut member
        raise InputError("fmu", str(path), f"{expected} ({type(exc).__name__}: {exc})") from None
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as table:
            for name in table.files:  # every array: a damaged one fails only when it is read
                table[name]
            json.loads(str(table["meta"]))
    except Exception as exc:  # noqa: BLE001 - zip, zlib, NumPy format, JSON and key errors alike
        raise InputError("fmu", str(path), f"{expected} ({type(exc).__name__}: {exc})") from None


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


def fmu_params(params: dict | None) -> dict:
    """:data:`DEFAULT_PARAMS` updated with ``params``, each typed and inside its declared range
    (:func:`~wlbfmu.canbridge.params.parse_params`; an :class:`~wlbfmu.errors.InputError` else)."""
    return parse_params({**DEFAULT_PARAMS, **(params or {})})


def prepare(dbc, maps: Sequence[str] | None, fmu: str | Path, params: dict | None,
            publish: bool, dbc_strict: bool = True) -> tuple[FmuRunner, FrameDecoder, object]:
    """Load and check everything before any frame is read (mapping errors come first, then the
    FMU parameters, then the FMU's table, before the FMU is loaded)."""
    db = load_dbc(dbc, dbc_strict) if not hasattr(dbc, "messages") else dbc
    parsed = [parse_map(m) for m in (maps or DEFAULT_MAPS)]
    inputs = {m.input for m in parsed}
    if inputs != {"W", "n"}:
        got = ", ".join(sorted(inputs)) or "none"
        raise MappingError(f"both FMU inputs W and n must be mapped; got {got}")
    result = result_message(db) if publish else None
    for sm in parsed:  # message/signal names, before the FMU is even loaded
        resolve_maps([sm], db, area=1.0)
    typed = fmu_params(params)
    check_fmu_table(fmu)
    runner = FmuRunner(fmu, typed)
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
               status_every: float = 0.5, channel: str | None = None) -> ReplayResult:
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
    channel : str, optional
        Only the frames of this channel (see :class:`~wlbfmu.canbridge.replay.Replayer`).
    """
    runner, decoder, result = prepare(dbc, maps, fmu, params, publish is not None, dbc_strict)
    source = LogSource(log) if isinstance(log, str | Path) else log
    send = publish.send if publish is not None else None
    try:
        again = isinstance(source, LogSource | Sequence)  # can be read a second time
        rep = Replayer(decoder, runner, settings, send, result, reorder=again, channel=channel)
        replay_frames(source, rep, progress, pace, status, status_every)
        if rep.block_ordered:  # written by blocks: again from the start, in timestamp order
            runner.close()
            runner = FmuRunner(fmu, fmu_params(params))
            frames = sorted(source, key=lambda m: m.timestamp)  # stable: the log's order at equal times
            rep = Replayer(decoder, runner, settings, send, result, channel=channel)
            rep.reordered = (f"{BLOCK_RUN} or more frames in a row went back in time (a log written by "
                             f"blocks): its {len(frames)} frames were sorted by timestamp and replayed")
            replay_frames(frames, rep, progress, pace, status, status_every)
        _check_decoded(rep, log, decoder)
        out = rep.finish(getattr(source, "truncated", None), getattr(source, "read_error", None))
        if status is not None:  # the last events: a fast replay can end within one status_every
            status(rep)
        return out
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
                status: Callable[[Replayer], None] | None = None, status_every: float = 0.5,
                channel: str | None = None) -> ReplayResult:
    """Listen to a live bus until ``stop`` is set, ``duration`` (wall s) passes, Ctrl-C or SIGTERM.

    The results are flushed in every case (a KeyboardInterrupt, or the :class:`~wlbfmu.errors.Terminated`
    the command line raises on SIGTERM, ends the loop cleanly: a monitor run as a service is
    stopped with SIGTERM), and the FMU is closed on every path.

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
    channel : str, optional
        Only the frames of this channel, for a bus object that carries several (see
        :class:`~wlbfmu.canbridge.replay.Replayer`).
    """
    import time

    runner, decoder, result = prepare(dbc, maps, fmu, params, publish is not None, dbc_strict)
    own = None if result is None else (result.frame_id, bool(result.is_extended_frame))
    try:
        rep = Replayer(decoder, runner, settings, publish.send if publish is not None else None, result,
                       channel=channel)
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
        except (KeyboardInterrupt, Terminated):  # Ctrl-C, or SIGTERM (a service's stop) via the CLI
            pass
        out = rep.finish()
        if status is not None:  # the events since the last call
            status(rep)
        if not out.counts["read"]:  # no bus time exists: the silence in wall time
            out.not_watched = [{"start": 0.0, "end": time.monotonic() - start, "reason": "missing_input",
                                "detail": "no frame received on the bus (wall time)"}]
        return out
    finally:
        runner.close()  # on every path: a bus error, Ctrl-C, a failing callback
