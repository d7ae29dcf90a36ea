"""The bearing FMU stepped through fmpy's ``FMU2Slave`` (one instance, fixed inputs W and n)."""

from __future__ import annotations

import contextlib
import json
import shutil
import tempfile
from pathlib import Path

from ..errors import FmuRunError, InputError, MappingError

__all__ = ["OUTPUTS", "FmuRunner", "capturing_callbacks"]

#: Real outputs recorded every step, then the Boolean ones.
OUTPUTS = ("lambda_max", "frequency", "xi", "kappa", "zeta", "v_xi", "v_kappa", "v_zeta", "eccentricity",
           "h_min", "contact_load", "friction_torque")
FLAGS = ("stable", "out_of_range", "saturated")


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
        from fmpy import extract, read_model_description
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
        missing = [n for n in ("W", "n", *OUTPUTS, *FLAGS) if n not in self.variables]
        if missing:
            lacks = ", ".join(missing)
            raise InputError("fmu", str(path), f"a wlbfmu bearing FMU (this one lacks {lacks})")
        self._dir = tempfile.mkdtemp(prefix="wlbfmu_fmu_")
        self.unzip = extract(str(path), self._dir)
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
        self._out = [self.variables[n].valueReference for n in OUTPUTS]
        self._flags = [self.variables[n].valueReference for n in FLAGS]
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

    def step(self, t: float, h: float, load: float, speed: float):
        """One communication step with inputs held at (W [N], n [rpm]).

        Returns
        -------
        (reals, flags) or None
            Outputs after the step (:data:`OUTPUTS`, :data:`FLAGS`); None when the FMU refused
            the step (its log says why; the state is unchanged).
        """
        self.fmu.setReal(self._in, [load, speed])
        try:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except self._refused:
            return None
        return self.fmu.getReal(self._out), self.fmu.getBoolean(self._flags)

    def close(self) -> None:
        if getattr(self, "_closed", False):
            return
        self._closed = True
        # best effort: the instance may be half-initialised (fmpy raises FMICallException)
        with contextlib.suppress(Exception):
            self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> FmuRunner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

