"""CAN log files as frame sources: what counts as a log, and how a log that ends badly is told.

A file yields frames through ``can.LogReader`` (the format from the suffix). Outcomes:

- the reader cannot open it, or it yields no frame (empty file, not a log of its format, a
  header and nothing after it): :class:`~wlbfmu.errors.InputError` naming ``log``;
- frames, then an exception: the frames read are kept and :attr:`LogSource.read_error` says what
  stopped the reading; what followed in the file is unknown;
- a BLF whose header states a larger file size than the file has: :attr:`LogSource.truncated`.
  Only the BLF header states a size, so only there is a cut called a truncation.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import InputError, MissingDependencyError

__all__ = ["LogSource"]


class LogSource:
    """Frames of a log file; iterate it (again, for a second pass) to read it.

    Parameters
    ----------
    path : path
        Any format ``can.LogReader`` reads (.blf .asc .trc .csv .log; .mf4 with asammdf).

    Attributes
    ----------
    frames : int
        Frames read by the last pass.
    read_error : str or None
        Why reading stopped before the end of the file (None: it ended cleanly).
    truncated : str or None
        The BLF header says the file was longer (None otherwise).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.frames = 0
        self.read_error: str | None = None
        self.truncated: str | None = None

    @property
    def error(self) -> str | None:
        """``truncated`` or ``read_error`` (the older single field)."""
        return self.truncated or self.read_error

    def _fail(self, why: str) -> InputError:
        return InputError("log", str(self.path), f"a CAN log in the {self.path.suffix or 'unknown'} "
                          f"format that python-can reads ({why})")

    def __iter__(self) -> Iterator[Any]:
        import can

        if not self.path.is_file():
            raise InputError("log", str(self.path), "an existing log file")
        self.frames, self.read_error, self.truncated = 0, None, None
        if self.path.suffix.lower() == ".mf4":
            try:
                import asammdf  # noqa: F401 - python-can reads MF4 through it
            except ImportError:
                raise MissingDependencyError("asammdf", "mf4", "reading an MF4 log") from None
        try:
            reader = can.LogReader(str(self.path))
        except Exception as exc:  # noqa: BLE001 - each reader raises its own (BLFParseError, MdfException…)
            raise self._fail(f"{type(exc).__name__}: {exc}") from None
        try:
            for frame in reader:
                self.frames += 1
                yield frame
        except Exception as exc:  # noqa: BLE001 - struct, zlib, Unicode, Value… errors of any reader
            self.read_error = f"{type(exc).__name__}: {exc}"
        finally:
            with contextlib.suppress(Exception):
                reader.stop()
        if self.frames == 0:
            size = self.path.stat().st_size
            why = self.read_error or ("the file is empty" if size == 0 else "no CAN frame in it")
            raise self._fail(why)
        declared = getattr(reader, "file_size", None)  # BLF headers state the file's size
        actual = self.path.stat().st_size
        if isinstance(declared, int) and 0 < actual < declared:
            # BLFReader stops quietly at a cut container: the header says how long the file was
            self.truncated = f"truncated: the file has {actual} bytes, its header says {declared}"
            self.read_error = None
