"""Run an FMU in OSP's libcosim (the Open Simulation Platform's co-simulation master) through libcosimpy.

libcosimpy is imported inside :func:`run_in_libcosim`, so this module imports where libcosimpy is absent;
a test module that uses it should call ``pytest.importorskip("libcosimpy")`` first.

libcosim counts time in integer nanoseconds (``cosim_time_point`` / ``cosim_duration`` are ``int64``):
libcosimpy's ``CosimExecution.from_step_size`` and ``simulate_until`` truncate their argument with
``int()``, so a step given in seconds (``1e-3``) becomes 0. Every time here is therefore converted with
:func:`seconds_to_ns` and checked to be positive before it reaches libcosimpy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from os import PathLike
from pathlib import Path

NS_PER_S = 1_000_000_000


def seconds_to_ns(value_s: float, name: str) -> int:
    """Convert a time in seconds to libcosim's integer nanoseconds, rejecting non-positive results.

    Parameters
    ----------
    value_s : float
        Time or duration [s]; must be finite.
    name : str
        Name of the caller's parameter, used in the error message.

    Returns
    -------
    int
        ``int(round(value_s * 1e9))`` [ns], at least 1.

    Raises
    ------
    ValueError
        If `value_s` is not finite, or rounds to 0 ns or less.
    """
    value = float(value_s)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value_s!r}")
    ns = round(value * NS_PER_S)
    if ns <= 0:
        raise ValueError(f"{name} must be positive (at least 1 ns), got {value_s!r} s")
    return ns


def _last_error() -> str:
    """libcosim's last error message, or '' where libcosimpy does not expose it."""
    try:
        from libcosimpy._internal import get_last_error_message
    except ImportError:
        return ""
    return get_last_error_message().strip()


def run_in_libcosim(
    fmu_path: str | PathLike[str],
    inputs: Mapping[str, float],
    step_s: float,
    stop_s: float,
    outputs: Sequence[str],
) -> dict[str, list[float]]:
    """Simulate one FMU alone in a libcosim fixed-step execution and sample real variables at every step.

    The FMU is added as a local slave (instance name: the file's stem) of an execution created with
    ``CosimExecution.from_step_size``. Each input is set by name, through the value reference that
    ``CosimExecution.slave_variables`` reports, as an initial value (``real_initial_value``), so it is held
    constant from initialisation to `stop_s`. The execution then advances one step at a time
    (``CosimExecution.step``) and a last-value observer (``CosimObserver.create_last_value``) is read after
    each step. libcosim's console log level is set to WARNING (process-wide) to silence its debug output.

    Parameters
    ----------
    fmu_path : str or path-like
        FMI 2.0 co-simulation FMU (``.fmu`` file).
    inputs : mapping of str to float
        Real variables to set, variable name → value, in the FMU's own units (for the bearing FMU:
        ``"W"`` [N], ``"n"`` [r/min]). Each must be a real variable of causality input or parameter.
    step_s : float
        Communication step size [s]; converted to integer nanoseconds, must be at least 1 ns.
    stop_s : float
        End time [s], counted from t = 0; must be at least `step_s` and a whole number of steps
        (compared in integer nanoseconds).
    outputs : sequence of str
        Names of the real variables to record (any causality), in the FMU's own units.

    Returns
    -------
    dict of str to list of float
        For each name in `outputs`, the values at the end of steps 1 … N, N = `stop_s` / `step_s`:
        element k is the value at t = (k + 1)·`step_s`, so element -1 is the final value at `stop_s`.
        The value at t = 0 (before the first step) is not included.

    Raises
    ------
    ValueError
        If `step_s` is not finite or rounds to less than 1 ns; if `stop_s` is not finite, is less than
        `step_s` or is not a whole number of steps; if an input value is not finite; if a name in
        `inputs` is not a real input or parameter of the FMU; if a name in `outputs` is not a real
        variable of the FMU.
    FileNotFoundError
        If `fmu_path` is not a file.
    RuntimeError
        If libcosim cannot load the FMU, set an input, or complete a step (the FMU's error is quoted).
    """
    step_ns = seconds_to_ns(step_s, "step_s")
    stop_ns = seconds_to_ns(stop_s, "stop_s")
    if stop_ns < step_ns:
        raise ValueError(f"stop_s must be at least step_s = {step_s!r} s, got {stop_s!r} s")
    n_steps, remainder_ns = divmod(stop_ns, step_ns)
    if remainder_ns:
        raise ValueError(
            f"stop_s = {stop_s!r} s must be a whole number of steps of step_s = {step_s!r} s "
            f"({stop_ns} ns is not a multiple of {step_ns} ns)"
        )
    values_in: dict[str, float] = {}
    for name, value in inputs.items():
        values_in[name] = float(value)
        if not math.isfinite(values_in[name]):
            raise ValueError(f"inputs[{name!r}] must be finite, got {value!r}")
    path = Path(fmu_path)
    if not path.is_file():
        raise FileNotFoundError(f"fmu_path: no FMU file at {path}")

    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=str(path.resolve()), instance_name=path.stem)
    if not slave.ptr():  # a NULL slave must not reach cosim_execution_add_slave
        raise RuntimeError(f"libcosim cannot load {path}: {_last_error()}")
    index = execution.add_local_slave(local_slave=slave)
    if index < 0:
        raise RuntimeError(f"libcosim cannot add {path} to the execution: {_last_error()}")

    variables = {v.name.decode(): v for v in execution.slave_variables(slave_index=index)}
    real = CosimVariableType.REAL.value
    settable = {CosimVariableCausality.INPUT.value, CosimVariableCausality.PARAMETER.value}
    for name in values_in:
        var = variables.get(name)
        if var is None or var.type != real or var.causality not in settable:
            raise ValueError(f"inputs: {name!r} is not a real input or parameter of {path.name}")
    for name in outputs:
        var = variables.get(name)
        if var is None or var.type != real:
            raise ValueError(f"outputs: {name!r} is not a real variable of {path.name}")

    observer = CosimObserver.create_last_value()
    if not execution.add_observer(observer=observer):
        raise RuntimeError(f"libcosim cannot add a last-value observer: {_last_error()}")
    for name, value in values_in.items():
        ref = variables[name].reference
        if not execution.real_initial_value(slave_index=index, variable_reference=ref, value=value):
            raise RuntimeError(f"libcosim cannot set {name} = {value!r}: {_last_error()}")

    names = list(dict.fromkeys(outputs))  # a name given twice is recorded once
    refs = [variables[name].reference for name in names]
    series: dict[str, list[float]] = {name: [] for name in names}
    for k in range(1, n_steps + 1):
        if not execution.step():
            raise RuntimeError(
                f"libcosim step {k} of {n_steps} (t = {(k - 1) * step_ns} ns → {k * step_ns} ns) "
                f"failed: {_last_error()}"
            )
        now_ns = execution.status().current_time
        if now_ns != k * step_ns:
            raise RuntimeError(f"libcosim is at t = {now_ns} ns after step {k}, expected {k * step_ns} ns")
        if refs:
            for name, sample in zip(names, observer.last_real_values(index, refs), strict=True):
                series[name].append(float(sample))
    return series
