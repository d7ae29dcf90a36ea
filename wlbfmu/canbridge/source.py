"""CAN log files as frame sources: what counts as a log, and how a log that ends badly is told.

A file yields frames through ``can.LogReader`` (the format from the suffix). Outcomes:

- the reader cannot open it, or it yields no frame (empty file, not a log of its format, a
  header and nothing after it): :class:`~wlbfmu.errors.InputError` naming ``log``;
- frames, then an exception: the frames read are kept and :attr:`LogSource.read_error` says what
  stopped the reading; what followed in the file is unknown;
- a BLF whose header states a larger file size than the file has: :attr:`LogSource.truncated`.
  Only the BLF header states a size, so only there is a cut called a truncation (of an
  uncompressed file: a ``.blf.gz`` cut short fails to decompress, a ``read_error``).

Text logs (``.asc``, ``.trc``, ``.csv``, ``.log``, also gzipped) are read through
:class:`_Lines`, which mends what other tools write and python-can reads wrongly:

- bytes that are not UTF-8 (a cp1252 ``°C`` or ``Prüfstand`` in a comment or header, as German
  Windows tools write them) are replaced: python-can stopped at them, losing the frames after;
- blank lines are dropped (python-can's CSV reader stopped at a trailing one);
- Vector ``.asc``: a ``TxRq`` line (a transmit request, logged before the ``Tx`` frame it
  requests) is not a frame on the bus and is dropped (python-can read each sent frame twice);
  a header with ``timestamps relative`` is refused (python-can reads those times as absolute);
- SocketCAN ``candump -l`` logs: an error frame of any class (the ID's ``CAN_ERR_FLAG``) is
  an error frame (python-can took all but the bus-error class for a 29-bit data frame);
- PEAK ``.trc``: a file version python-can does not read (1.2) is refused by name.
"""

from __future__ import annotations

import contextlib
import gzip
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TextIO

from ..errors import InputError, MissingDependencyError

__all__ = ["LogSource"]

#: Text formats and their python-can readers (read through :class:`_Lines`).
_TEXT_READERS = {".asc": "ASCReader", ".trc": "TRCReader", ".csv": "CSVReader", ".log": "CanutilsLogReader"}
#: PEAK .trc file versions python-can reads (none given: 1.0).
_TRC_VERSIONS = ("1.0", "1.1", "1.3", "2.0", "2.1")
_ASC_RELATIVE = re.compile(r"\s*base\s+(hex|dec)\s+timestamps\s+relative", re.IGNORECASE)
_ASC_TXRQ = re.compile(r"\s*\d+\.\d+\s+\d+\s+\S+\s+TxRq\b", re.IGNORECASE)
_TRC_VERSION = re.compile(r"\s*;\$FILEVERSION=(\S+)")
_CANDUMP_ID = re.compile(r"(\s*\(\S+\)\s+\S+\s+)([0-9A-Fa-f]{8})#")
_CAN_ERR_FLAG, _CAN_ERR_BUSERROR = 0x20000000, 0x80  # linux/can/error.h, as python-can tests them


class _Lines:
    """The lines of a text log, mended for python-can's reader of ``fmt`` (see the module).

    A file object as python-can's text readers take one: they iterate it and close it.
    """

    def __init__(self, fh: TextIO, fmt: str, path: Path) -> None:
        self._fh, self._fmt, self._path = fh, fmt, path

    def __iter__(self) -> _Lines:
        return self

    def __next__(self) -> str:
        while True:
            line = next(self._fh)
            if not line.strip():
                continue
            mended = self._mend(line)
            if mended is not None:
                return mended

    def _mend(self, line: str) -> str | None:
        if self._fmt == ".asc":
            if _ASC_RELATIVE.match(line):
                raise InputError("log", str(self._path), "an .asc log with absolute timestamps (this one "
                                 "says 'timestamps relative', which python-can reads as absolute; export "
                                 "it with absolute timestamps)")
            return None if _ASC_TXRQ.match(line) else line
        if self._fmt == ".trc":
            m = _TRC_VERSION.match(line)
            if m and m.group(1) not in _TRC_VERSIONS:
                raise InputError("log", str(self._path), f"a .trc log of a file version python-can reads "
                                 f"({', '.join(_TRC_VERSIONS)}); this one is {m.group(1)}")
            return line
        if self._fmt == ".log":
            m = _CANDUMP_ID.match(line)
            if m and int(m.group(2), 16) & _CAN_ERR_FLAG:
                can_id = int(m.group(2), 16) | _CAN_ERR_BUSERROR
                return f"{m.group(1)}{can_id:08X}#{line[m.end():]}"
        return line

    def close(self) -> None:
        self._fh.close()

    @property
    def closed(self) -> bool:
        return self._fh.closed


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

    @property
    def _gzipped(self) -> bool:
        return self.path.suffix.lower() == ".gz"

    def _reader(self, can):
        """python-can's reader of the file; text formats through :class:`_Lines`."""
        suffixes = [x.lower() for x in self.path.suffixes]
        fmt = suffixes[-2] if self._gzipped and len(suffixes) >= 2 else self.path.suffix.lower()
        name = _TEXT_READERS.get(fmt)
        if name is None:  # binary formats, and what python-can itself refuses
            return can.LogReader(str(self.path))
        # Closed by the reader's stop() (LogSource.__iter__), or here if the reader refuses it.
        if self._gzipped:
            fh = gzip.open(self.path, "rt", encoding="utf-8", errors="replace")  # noqa: SIM115
        else:
            fh = self.path.open(encoding="utf-8", errors="replace")
        try:
            return getattr(can, name)(_Lines(fh, fmt, self.path))
        except BaseException:
            fh.close()
            raise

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
            reader = self._reader(can)
        except Exception as exc:  # noqa: BLE001 - each reader raises its own (BLFParseError, MdfException…)
            raise self._fail(f"{type(exc).__name__}: {exc}") from None
        try:
            for frame in reader:
                self.frames += 1
                yield frame
        except InputError:  # a log refused by _Lines, before its first frame
            raise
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
        actual = self.path.stat().st_size  # of the file as stored: the header's only if not gzipped
        if isinstance(declared, int) and not self._gzipped and 0 < actual < declared:
            # BLFReader stops quietly at a cut container: the header says how long the file was
            self.truncated = f"truncated: the file has {actual} bytes, its header says {declared}"
            self.read_error = None
