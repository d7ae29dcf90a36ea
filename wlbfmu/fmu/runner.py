"""The bearing FMU stepped through fmpy's ``FMU2Slave``: one instance, inputs W and n held over
each communication step, every output recorded.

The recorded outputs are the FMU's own (:data:`wlbfmu.fmu.interface.VARIABLES`): the Real ones,
then the Boolean, then the Integer ones, each in value-reference order (:data:`OUTPUTS`), so that an
output added to the table is recorded, written to CSV and MF4, without another list to edit.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import FmuRunError, InputError, MappingError
from . import interface

__all__ = ["FLAGS", "OUTPUTS", "FmuRunner", "capturing_callbacks", "columns", "output_index"]

#: Types of the recorded outputs, in the order they are read each step (one fmpy call per type).
_TYPES = ("Real", "Boolean", "Integer")
#: Outputs recorded every step: the table's Real outputs, then its Boolean and Integer ones.
OUTPUTS: tuple[str, ...] = tuple(name for kind in _TYPES for name in interface.outputs(kind))
#: The Boolean outputs (flags), a part of :data:`OUTPUTS`.
FLAGS: tuple[str, ...] = interface.outputs("Boolean")


def output_index(name: str) -> int:
    """Position of output ``name`` in a step's values (:data:`OUTPUTS`)."""
    return OUTPUTS.index(name)


def columns(rows: list) -> dict:
    """Steps' values (each a list in :data:`OUTPUTS` order) as one array per output, typed as the
    FMU declares it (Real: float, Boolean: bool, Integer: int)."""
    import numpy as np

    table = np.array(rows, float).reshape(-1, len(OUTPUTS))  # bools and ints are exact in a float
    kinds = interface.by_name()
    dtype = {"Real": float, "Boolean": bool, "Integer": np.int64}
    return {name: table[:, i].astype(dtype[kinds[name].type]) for i, name in enumerate(OUTPUTS)}


#: Unpacked FMUs kept in the cache (the least recently used beyond this are removed).
CACHE_KEEP = 8


def cache_root() -> Path:
    """Where unpacked FMUs are kept: ``$WLBFMU_CACHE_DIR`` or ``$XDG_CACHE_HOME/wlbfmu`` or
    ``~/.cache/wlbfmu``, then ``fmu/``."""
    base = os.environ.get("WLBFMU_CACHE_DIR") or Path(os.environ.get("XDG_CACHE_HOME") or
                                                      Path.home() / ".cache") / "wlbfmu"
    return Path(base) / "fmu"


def unpacked(path: Path) -> tuple[str, bool]:
    """The FMU unpacked into the cache, by the SHA-256 of its bytes: ``(folder, cached)``.

    A fresh temporary folder each run made Python compile the FMU's sources (≈ 75 kB) at every
    start (≈ 0.2 s); a folder kept per FMU content keeps their bytecode. A folder is unpacked
    beside its final name and renamed into place, so concurrent runs never see half an FMU.
    Without a writable cache, ``cached`` is False and the folder is temporary (the caller
    removes it).
    """
    from fmpy import extract

    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:24]
    root = cache_root()
    target = root / digest
    if (target / "modelDescription.xml").is_file():
        with contextlib.suppress(OSError):
            os.utime(target)  # recently used
        return str(target), True
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=f".{digest}.", dir=root)
    except OSError:
        tmp = tempfile.mkdtemp(prefix="wlbfmu_fmu_")
        return extract(str(path), tmp), False
    extract(str(path), tmp)
    try:
        os.rename(tmp, target)
    except OSError:  # another run put it there first
        shutil.rmtree(tmp, ignore_errors=True)
    _prune(root, keep=target)
    return str(target), True


def _prune(root: Path, keep: Path) -> None:
    entries = sorted((p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")),
                     key=lambda p: p.stat().st_mtime, reverse=True)
    for old in entries[CACHE_KEEP:]:
        if old != keep:
            shutil.rmtree(old, ignore_errors=True)


def capturing_callbacks(log: list[tuple[int, str]]):
    """fmpy FMI 2 callbacks whose logger appends ``(status, message)`` to ``log``.

    Keep the returned structure referenced for as long as the FMU instance lives (ctypes).
    """
    from fmpy.fmi2 import (
        calloc,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        free,
    )

    def logger(_env, _inst, status, _cat, message):
        log.append((int(status), message.decode(errors="replace")))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


class FmuRunner:
    """Load, initialise and step the bearing FMU.

    Parameters
    ----------
    path : path
        The ``.fmu`` (from ``wlbfmu build``).
    params : dict, optional
        FMU parameters by name (``mu_c``, ``seed``, ``excitation_on`` ...), set during
        initialisation.

    Raises
    ------
    InputError
        The file is missing, unreadable, or not a wlbfmu bearing FMU.
    FmuRunError
        It fails to initialise.
    MappingError
        A parameter name the FMU does not have.
    """

    def __init__(self, path: str | Path, params: dict | None = None) -> None:
        from fmpy import read_model_description
        from fmpy.fmi1 import FMICallException
        from fmpy.fmi2 import FMU2Slave

        self._refused = FMICallException  # what a refused step raises (imported once, not per step)

        path = Path(path)
        if not path.is_file():
            raise InputError("fmu", str(path), "an existing FMU file (build one with `wlbfmu build`)")
        try:
            self.md = read_model_description(str(path))
        except Exception as exc:  # noqa: BLE001 - fmpy raises zip, XML and validation errors alike
            raise InputError("fmu", str(path), f"a readable FMU ({exc})") from None
        self.variables = {v.name: v for v in self.md.modelVariables}
        missing = [n for n in ("W", "n", *OUTPUTS) if n not in self.variables]
        if missing:
            lacks = ", ".join(missing)
            raise InputError("fmu", str(path), f"a wlbfmu bearing FMU (this one lacks {lacks})")
        self.unzip, cached = unpacked(path)
        self._dir = None if cached else self.unzip  # a temporary folder is removed on close
        self.meta = self._table_meta()
        self.log: list[tuple[int, str]] = []
        cb = self._callbacks = capturing_callbacks(self.log)  # alive as long as the instance
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="replay")
        self.fmu.instantiate(loggingOn=True, callbacks=cb)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        try:
            for name, value in (params or {}).items():
                self._set_parameter(name, value)
        except MappingError:
            self.close()
            raise
        try:
            self.fmu.exitInitializationMode()
        except Exception as exc:  # noqa: BLE001 - fmpy's FMICallException
            self.close()
            raise FmuRunError(f"the FMU failed to initialise: {exc}; {self.last_message()}") from None
        self._in = [self.variables["W"].valueReference, self.variables["n"].valueReference]
        self._vrs = [[self.variables[n].valueReference for n in interface.outputs(kind)] for kind in _TYPES]
        self._closed = False

    def _table_meta(self) -> dict:
        import numpy as np

        npz = Path(self.unzip) / "resources" / "wlbfmu_table.npz"
        if not npz.is_file():
            return {}
        with np.load(npz, allow_pickle=False) as z:
            return json.loads(str(z["meta"]))

    @property
    def area(self) -> float | None:
        """Projected bearing area 2 R_B L [m²] from the FMU's table (None if unknown)."""
        g = self.meta.get("geometry")
        return 2.0 * g["radius"] * g["length"] if g else None

    def _set_parameter(self, name: str, value) -> None:
        v = self.variables.get(name)
        if v is None or v.causality != "parameter":
            params = sorted(n for n, x in self.variables.items() if x.causality == "parameter")
            raise MappingError(f"parameter {name}: the FMU has no parameter {name!r}; "
                               f"it has {', '.join(params)}")
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            if isinstance(value, str):
                value = value.strip().lower() in ("1", "true", "yes", "on")
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        else:
            raise MappingError(f"parameter {name}: type {v.type} is not supported")

    def last_message(self) -> str:
        return self.log[-1][1] if self.log else "(no log message)"

    def step(self, t: float, h: float, load: float, speed: float) -> list | None:
        """One communication step with inputs held at (W [N], n [rpm]).

        Returns
        -------
        list or None
            The outputs after the step, in the order of :data:`OUTPUTS` (floats, then bools, then
            ints; :func:`output_index` finds one); None when the FMU refused the step (its log
            says why; the state is unchanged).
        """
        self.fmu.setReal(self._in, [load, speed])
        try:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except self._refused:
            return None
        reals, bools, ints = self._vrs
        return self.fmu.getReal(reals) + self.fmu.getBoolean(bools) + self.fmu.getInteger(ints)

    def close(self) -> None:
        if getattr(self, "_closed", False):
            return
        self._closed = True
        # best effort: the instance may be half-initialised (fmpy raises FMICallException)
        with contextlib.suppress(Exception):
            self.fmu.terminate()
        self.fmu.freeInstance()
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> FmuRunner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

