"""pythonfmu slave of the wlbfmu water-lubricated bearing (FMI 2.0 co-simulation).

``wlbfmu build`` copies this script into the FMU as ``<module>_impl.py`` (the module named after
the model, so that two FMUs never share a module name in one process), with a small entry script
``<module>.py`` subclassing :class:`WlbfmuBearing` under the model's name, next to
``<module>_runtime.py`` (the NumPy run time, :mod:`wlbfmu.fmu.runtime`) with its siblings
``<module>_numerics.py``, ``_operating.py`` and ``_model.py``, ``<module>_interface.py`` (the
variable table, :mod:`wlbfmu.fmu.interface`) and ``wlbfmu_table.npz`` (the operating table).
At run time the importing process needs Python with NumPy; nothing of wlbfmu or its solver.

Error handling: pythonfmu 0.7 turns a Python exception into fmi2Fatal, so nothing here raises.
Bad inputs (NaN, infinite, negative) or parameters make ``do_step`` log an error and return
False, which pythonfmu reports as fmi2Discard; the state is left as it was, and the next step
with good inputs proceeds. The same goes for a step after ``fmi2Terminate``, and for a step from a
communication point before the FMU's time (the start time or the end of the last step): going
back needs a restored FMU state.

FMU states (``fmi2Get/Set/(De)SerializeFMUstate``) are checked before they are restored. A state
this FMU could not have saved is refused with an fmi2Error log, and the instance keeps its state:
bytes that are not JSON, missing or unknown keys, values of the wrong type or shape, non-finite
numbers. pythonfmu 0.7 still reports both calls as fmi2OK. Its C layer returns another status
only when Python raises, and that is fmi2Fatal: it frees the instance while the importer still
holds it, and fmpy crashes on the next call. After a refused restore the next step must start at
the time of the state that was kept, so a master that did not read the log stops there
(fmi2Discard).
"""

from __future__ import annotations

import importlib
import math
import operator
from pathlib import Path

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

# In a built FMU this module is ``<module>_impl``, imported once per process by the small entry
# script ``<module>.py`` that pythonfmu re-executes at every instantiation; its siblings share the
# module prefix, so FMUs of different names never collide in one process.
_BASE = __name__.removesuffix("_impl")
rt = importlib.import_module(_BASE + "_runtime")
iface = importlib.import_module(_BASE + "_interface")
states = importlib.import_module(_BASE + "_states")
numerics = importlib.import_module(_BASE + "_numerics")
#: Operating tables read in this process: {(path, mtime): RuntimeTable}; read-only once built,
#: so instances share them (an instantiation then costs no file read or slope computation).
_TABLES: dict = {}

TABLE_FILE = "wlbfmu_table.npz"
RPM = math.pi / 30.0
_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
_ZERO = {"Real": 0.0, "Integer": 0, "Boolean": False}
#: Real inputs and parameters checked before each step: (name, lowest, highest) value; inputs first.
CHECKED = iface.checked()
#: The Real outputs, in value-reference order: 9 of the motion, q, then the algebraic ones.
REAL_OUTPUTS = iface.outputs("Real")
#: Integer parameters checked with them: (name, lowest, highest) value.
CHECKED_INTEGERS = iface.checked_integers()
#: The checked parameters of an instance as one tuple (compared at every step).
_PARAMETERS = operator.attrgetter(*(name for name, _, _ in CHECKED[2:] + CHECKED_INTEGERS))
_NUMBER = (float, int)
assert REAL_OUTPUTS[:10] == ("xi", "kappa", "zeta", "v_xi", "v_kappa", "v_zeta", "a_xi", "a_kappa", "a_zeta",
                            "q"), "the interface and the slave disagree on the motion outputs"
assert REAL_OUTPUTS[10:] == rt.ALGEBRAIC, "the interface and the runtime disagree on the outputs"
ALGEBRAIC_OUTPUTS = rt.ALGEBRAIC
#: Relative tolerance on the communication point [-]: a master that computes its time as k·h
#: instead of summing the steps is a few ulps off the FMU's time.
TIME_SNAP = 1e-9


class WlbfmuBearing(Fmi2Slave):
    """Water-lubricated stern-tube bearing: friction-induced vibration and stability index."""

    author = "wlbfmu"
    description = ("Water-lubricated stern-tube bearing (Xiang et al., Friction 2026): interpolated "
                   "mixed-lubrication state, 3-DOF journal/bush vibration driven by asperity "
                   "excitation, stability index lambda_max. Host needs Python with NumPy.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for v in iface.VARIABLES:
            setattr(self, v.name, v.start if v.start is not None else _ZERO[v.type])
        self.stable = True
        self._runtime = None
        self._warned_range = False
        self._warned_saturation = False
        self._checked = None
        self._real_setters = None
        self._mode = "instantiated"  # FMI 2.0 CS: instantiated, initialization, step
        self._dirty = False  # an input or parameter changed since the outputs were computed
        self._logged = set()  # (call, value reference) of wrong calls already logged
        self._shown = None  # the operating point whose algebraic outputs are set
        self._prepared = self._prepared_with = None  # inputs and parameters of the held point
        self._readers = {}  # {(type, value references): attrgetter} of the selections read
        # (operating point, excitation scale, saturation bound) of the last good step; None once a
        # parameter is set, the inputs change or a state is restored: the next step then checks and
        # prepares again
        self._ctx = None
        # the FMU's time: the start time, then the end of the last good step (None: not set up)
        self._time = None
        self._restore_refused = False  # the last fmi2SetFMUstate was refused: the next step must be at _time
        table = Path(self.resources or ".") / TABLE_FILE
        if table.is_file():  # read-only: at build time the resources folder is pythonfmu's temp copy
            key = (str(table.resolve()), table.stat().st_mtime_ns)
            if key not in _TABLES:
                _TABLES[key] = rt.RuntimeTable.from_npz(table)
            self._runtime = rt.BearingRuntime(_TABLES[key])
            d = self._runtime.table.meta["dynamics"]
            for name in iface.DYNAMICS:
                setattr(self, name, d[name])
            self._update_outputs(0.0)
        for v in iface.VARIABLES:
            kind = {"causality": getattr(Fmi2Causality, v.causality),
                    "variability": getattr(Fmi2Variability, v.variability)}
            if v.causality == "output":
                # exact for pythonfmu's start attribute; the builder declares them calculated
                kind["initial"] = Fmi2Initial.exact
            self.register_variable(_TYPES[v.type](v.name, description=v.description, **kind))
        # setting only these (W, n) keeps the step context while their values do not change
        self._input_vrs = frozenset(vr for vr, v in self.vars.items() if v.causality == Fmi2Causality.input)

    # -- checks --------------------------------------------------------------------------------------
    def _check(self) -> str:
        # the inputs change every step: check them directly; the parameters only when they change
        w, n = self.W, self.n
        if not (isinstance(w, _NUMBER) and isinstance(n, _NUMBER) and 0.0 <= w <= 1e8
                and 0.0 <= n <= 1e6):  # also False for NaN
            return self._check_values()
        key = _PARAMETERS(self)
        if key == self._checked:
            return ""  # unchanged since the last good check
        problem = self._check_values()
        self._checked = None if problem else key
        return problem

    def _check_values(self) -> str:
        for name, lo, hi in CHECKED:
            v = getattr(self, name)
            if not (isinstance(v, _NUMBER) and math.isfinite(v) and lo <= v <= hi):
                return f"{name} = {v!r} is invalid: expected a finite number in [{lo:g}, {hi:g}]"
        for name, _, _ in CHECKED_INTEGERS:  # setInteger takes any 32-bit value
            valid, expected = states.STATE_KEYS[name]  # the test a restored state's value passes
            v = getattr(self, name)
            if not valid(v):
                return f"{name} = {v!r} is invalid: expected {expected}"
        problem = numerics.record_problem(self.excitation_period)  # in range, yet between two samples
        if problem:
            return problem
        if self._runtime is None:
            return f"the operating table {TABLE_FILE} is missing from the FMU resources"
        return ""

    # -- outputs -------------------------------------------------------------------------------------
    def _prepare(self, hold: bool = True):
        return self._runtime.prepare(float(self.W), float(self.n) * RPM, float(self.m_j), float(self.m_b),
                                     float(self.k_s), float(self.delta), float(self.mu_c),
                                     self.update_tolerance, hold)

    def _update_outputs(self, q: float, hold: bool = True, op=None, motion=None) -> bool:
        """Set every output from the state and the operating point; False (nothing set) if any
        value would be non-finite. ``hold=False``: at the current inputs without making them the
        held operating point (a read must not change the next step)."""
        if op is None:
            op = self._prepare(hold)
        if motion is None:
            motion = self._runtime.outputs(q, op)
        if not (op.finite and math.isfinite(q + sum(motion))):  # NaN and ±inf propagate into the sum
            return False
        (self.xi, self.kappa, self.zeta, self.v_xi, self.v_kappa, self.v_zeta, self.a_xi, self.a_kappa,
         self.a_zeta) = motion
        self.q = q
        if op is not self._shown:  # the algebraic outputs change with the operating point only
            for name, x in zip(ALGEBRAIC_OUTPUTS, op.algebraic, strict=True):
                setattr(self, name, x)
            self.stable = op.lambda_max <= 0.0
            self.regime = op.regime
            self.out_of_range = op.state.clamped
            self._shown = op
        return True

    def _not_computed(self, problem: str) -> None:
        """Before the first step the outputs cannot be computed at the values set: they are still
        those of the start values (the build's default point), which a read would take for the
        values set. ``stable`` reads false (no verdict), and the reason is logged once. (After a
        good step a bad value leaves the outputs of that step, which are what they say.)"""
        self.stable = False
        if ("outputs", problem) not in self._logged:
            self._logged.add(("outputs", problem))
            self.log(f"the outputs are not computed: {problem}; they keep their start values (the "
                     "build's default point) and stable reads false until the values are valid",
                     Fmi2Status.error)

    def _refresh(self) -> None:
        """Outputs at the current inputs, before a read (calculated outputs; direct feedthrough)."""
        self._dirty = False
        problem = self._check() if self._runtime is not None else "no operating table"
        if not problem:
            with np.errstate(all="ignore"):
                self._update_outputs(self.q, hold=False)
        elif self._mode != "step":
            self._not_computed(problem)

    # -- the FMI 2.0 state machine ------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        # FMI 2.0: the first step starts at startTime (a non-finite one sets no reference)
        self._time = start_time if math.isfinite(start_time) else None

    def terminate(self):
        # pythonfmu 0.7 tracks no state, and FMI 2.0 allows no step after fmi2Terminate (only
        # fmi2Reset leads back): do_step refuses from here on
        self._mode = "terminated"
        self._ctx = None

    def enter_initialization_mode(self):
        self._mode = "initialization"
        self._real_setters = None
        self._ctx = None

    def exit_initialization_mode(self):
        self._mode = "step"
        self._real_setters = None
        self._ctx = None
        self._dirty = False
        problem = self._check()
        if not problem:
            self._update_outputs(self._q_start())
        else:
            self._not_computed(problem)

    def _q_start(self) -> float:
        """q at the start time [m]: the first step is driven from it, so the outputs before it
        show it (they read q = 0 and a = 0, where q(0) of the default record is 7.5e-9 m)."""
        scale = self.excitation_scale if self.excitation_on else 0.0
        if not scale:
            return 0.0
        self._runtime.excitation_for(self.seed, self.excitation_period)
        return self._runtime.q_at(self._time or 0.0, scale)

    def do_step(self, current_time, step_size):
        if self._mode != "step":
            rule = ("FMI 2.0 allows no doStep after fmi2Terminate (fmi2Reset starts over)" if self._mode
                    == "terminated" else "FMI 2.0 allows doStep only after exitInitializationMode")
            self.log(f"t = {current_time:g} s: doStep in the {self._mode} state is refused: {rule}",
                     Fmi2Status.error)
            return False
        if self._time is not None and current_time != self._time:
            problem = self._time_problem(current_time)
            if problem:
                self.log(f"t = {current_time:g} s: {problem}; step refused, state kept", Fmi2Status.error)
                return False
        self._dirty = False
        if self._ctx is not None and (self.W, self.n) != self._prepared:
            self._ctx = None  # the inputs moved (or are NaN): check and prepare again
        # nothing else set or restored since the last good step: its checks still hold
        problem = "" if self._ctx is not None else self._check()
        if not problem and not (math.isfinite(step_size) and step_size > 0):
            problem = f"step size {step_size!r} is invalid: expected > 0 s"
        if not problem and not math.isfinite(current_time + step_size):
            problem = f"step end {current_time!r} + {step_size!r} s is not a finite time"
        if problem:
            self.log(f"t = {current_time:g} s: {problem}; step refused, state kept", Fmi2Status.error)
            return False
        if current_time + step_size == current_time:
            self._time, self._restore_refused = current_time, False
            return True  # the step does not move time: nothing changes
        r = self._runtime
        z0 = r.z  # the run time replaces its state vector, never writes into it
        try:
            done = self._advance(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - the FMI boundary: a raise here is fmi2Fatal
            done = f"{type(exc).__name__}: {exc}"
        if done is not True:
            r.z = z0
            self._ctx = None
            self.log(f"t = {current_time:g} s: the state cannot be advanced by {step_size!r} s ({done}); "
                     "step refused, state kept", Fmi2Status.error)
            return False
        self._time, self._restore_refused = current_time + step_size, False
        return True

    def _time_problem(self, t: float) -> str:
        """Why a step from ``t`` [s] does not fit the FMU's time ("" when it does).

        FMI 2.0: the communication point follows the FMU's state (the start time, the end of the
        last step or the time of a restored state). A step back would integrate a second time from
        a later state, so it is refused. A step ahead is taken, skipping the interval in between: a
        master moves on after a refused step (the CAN bridge does), and FMI 2.0 lets a slave follow
        the master's time. After a refused restore both are refused, because the master then
        believes the FMU is at the time of the state it tried to restore.
        """
        end = self._time
        slack = TIME_SNAP * abs(end)
        if self._restore_refused and abs(t - end) > slack:
            return (f"the last fmi2SetFMUstate was refused, so the FMU is still at t = {end!r} s: expected "
                    f"a step from there, got currentCommunicationPoint = {t!r} s")
        if end - t > slack:
            return (f"currentCommunicationPoint = {t!r} s is before the FMU's time, {end!r} s (the start "
                    f"time or the end of the last step): expected {end!r} s; to step again from an earlier "
                    "time, restore an FMU state saved there")
        return ""

    def _advance(self, current_time: float, step_size: float):
        """The step proper: True, or why the state cannot be advanced (nothing has been set)."""
        r = self._runtime
        ctx = self._ctx
        if ctx is None:
            ctx = self._context(current_time)
        op, scale, limit = ctx
        # A non-finite result is refused below with a log line; NumPy's overflow warnings (extreme
        # parameters: masses of 1e-9 kg with k_s = 1e15 N/m) would only reach the importer's stderr.
        with np.errstate(all="ignore"):
            motion, q, ratio = r.step(current_time, step_size, scale, limit)
        saturated = ratio > 1.0
        if saturated and not self._warned_saturation:
            self.log(f"t = {current_time:g} s: the linear vibration reached {limit:g} m (lambda_max = "
                     f"{op.lambda_max:.4g} 1/s); motion scaled back, output 'saturated' set",
                     Fmi2Status.warning)
            self._warned_saturation = True
        elif self._warned_saturation and ratio < 0.5 and op.lambda_max <= 0.0:
            # the excursion is over (stable again and the motion has decayed): warn again next time;
            # while unstable, an oscillation passes through zero without ending the excursion
            self._warned_saturation = False
        if not self._update_outputs(q, True, op, motion):
            return "non-finite state or output"
        self.saturated = saturated
        self._ctx = ctx
        return True

    def _context(self, current_time: float):
        """(operating point, excitation scale, saturation bound [m]) at the inputs and parameters."""
        r = self._runtime
        inputs = (self.W, self.n)
        if inputs == self._prepared and self._checked is self._prepared_with:
            op = r.held_point  # same inputs and parameters: prepare would return the held point
        else:
            op = self._prepare()
            self._prepared, self._prepared_with = inputs, self._checked
        clamped = op.state.clamped
        if clamped and not self._warned_range:
            lo, hi = r.table.load_range
            slo, shi = (s / RPM for s in r.table.speed_range)
            self.log(f"t = {current_time:g} s: W = {self.W:g} N, n = {self.n:g} rpm is outside the table "
                     f"(W {lo:g}-{hi:g} N, n {slo:g}-{shi:g} rpm); evaluating at the nearest edge",
                     Fmi2Status.warning)
        self._warned_range = clamped
        scale = self.excitation_scale if self.excitation_on else 0.0
        if scale:
            r.excitation_for(self.seed, self.excitation_period)
        limit = self.saturation_limit or r.table.meta["geometry"]["clearance"]
        return op, scale, limit

    # -- access: never raise (a Python exception is fmi2Fatal in pythonfmu 0.7) -------------------
    def _wrong(self, call: str, vr, rule: str) -> None:
        """Log a refused access once per (call, value reference) at fmi2Error."""
        if (call, vr) not in self._logged:
            self._logged.add((call, vr))
            var = self.vars.get(vr) if isinstance(vr, int) else None
            what = f"'{var.name}' (value reference {vr})" if var is not None else f"value reference {vr}"
            self.log(f"{call} of {what} refused: {rule}", Fmi2Status.error)

    def _get(self, call, kind, convert, default, vrs):
        if self._dirty:
            self._refresh()
        out = []
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None:
                self._wrong(call, vr, "no such variable")
                out.append(default)
                continue
            if not isinstance(var, kind):
                self._wrong(call, vr, f"it is a {type(var).__name__}, not a {kind.__name__} (FMI 2.0 "
                            "requires the getter of the variable's type); its value is returned converted")
            try:
                out.append(convert(var.getter()))
            except (TypeError, ValueError):
                out.append(default)
        return out

    def _reader(self, vrs, kind):
        """A cached getter of the selection ``vrs`` when all of it is of ``kind`` (else None)."""
        key = (kind, tuple(vrs))
        read = self._readers.get(key)
        if read is None:
            if not all(isinstance(self.vars.get(vr), kind) for vr in key[1]):
                return None
            names = [self.vars[vr].name for vr in key[1]]
            if len(self._readers) > 64:
                self._readers.clear()
            get = operator.attrgetter(*names)
            read = self._readers[key] = (lambda o: [get(o)]) if len(names) == 1 else get
        return read

    def get_real(self, vrs):
        if self._dirty:
            self._refresh()
        read = self._reader(vrs, Real)
        return list(read(self)) if read else self._get("getReal", Real, float, 0.0, vrs)

    def get_integer(self, vrs):
        if self._dirty:
            self._refresh()
        read = self._reader(vrs, Integer)
        return list(read(self)) if read else self._get("getInteger", Integer, int, 0, vrs)

    def get_boolean(self, vrs):
        if self._dirty:
            self._refresh()
        read = self._reader(vrs, Boolean)
        return list(read(self)) if read else self._get("getBoolean", Boolean, bool, False, vrs)

    def get_string(self, vrs):
        return self._get("getString", String, str, "", vrs)

    def _settable(self, var) -> str:
        """Why ``var`` cannot be set now ("" when it can)."""
        if var.causality not in (Fmi2Causality.input, Fmi2Causality.parameter):
            return f"it is an {var.causality.name}: only inputs and parameters can be set"
        if var.variability == Fmi2Variability.fixed and self._mode == "step":
            return "it is a fixed parameter: it can be set only before exitInitializationMode"
        return ""

    def _set(self, call, kind, vrs, values):
        for vr, value in zip(vrs, values, strict=False):
            var = self.vars.get(vr)
            if var is None:
                self._wrong(call, vr, "no such variable")
            elif not isinstance(var, kind):
                self._wrong(call, vr, f"it is a {type(var).__name__}, not a {kind.__name__}")
            elif rule := self._settable(var):
                self._wrong(call, vr, rule)
            else:
                var.setter(value)
                self._dirty = True
                self._ctx = None

    def set_real(self, vrs, values):
        setters = self._real_setters
        if setters is None:  # the Reals that may be set in the current state
            setters = {vr: v.setter for vr, v in self.vars.items()
                       if isinstance(v, Real) and not self._settable(v)}
            self._real_setters = setters
        try:
            for vr, value in zip(vrs, values, strict=False):
                setters[vr](value)
        except KeyError:
            self._set("setReal", Real, vrs, values)
        self._dirty = True
        if not self._input_vrs.issuperset(vrs):
            self._ctx = None  # a parameter (inputs alone: do_step compares their values)

    def set_integer(self, vrs, values):
        self._set("setInteger", Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set("setBoolean", Boolean, vrs, values)

    def set_string(self, vrs, values):
        self._set("setString", String, vrs, values)

    # -- FMU state: the registered variables plus the NumPy state vector -----------------------------
    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        if self._runtime is not None:
            state["_z"] = [float(x) for x in self._runtime.z]
            # the held operating point decides the next step when update_tolerance > 0
            state["_held"] = self._runtime.held
        state["_warned_range"] = self._warned_range
        state["_warned_saturation"] = self._warned_saturation
        state["_mode"] = self._mode
        state["_time"] = self._time
        return state

    def _set_fmu_state(self, state):
        """Restore ``state``, or refuse it with an fmi2Error log and keep the instance as it was.

        Never raises (a Python exception is fmi2Fatal in pythonfmu 0.7). What is refused:
        :func:`wlbfmu.fmu.states.state_problem`, and a held operating point that cannot be analysed.
        """
        r = self._runtime
        problem = states.state_problem(state, r is not None)
        if not problem and r is not None:
            try:  # the eigen-analysis of the held point: the one part that can fail (changing nothing)
                r.hold(state["_held"])
            except Exception as exc:  # noqa: BLE001 - the FMI boundary: a raise here is fmi2Fatal
                problem = (f"'_held' = {states.show(state['_held'])} cannot be analysed "
                           f"({type(exc).__name__}: {exc})")
        if problem:
            self._restore_refused = True
            self.log(f"fmi2SetFMUstate refused: {problem}; the instance keeps its state "
                     f"(t = {self._time!r} s)", Fmi2Status.error)
            return
        state = dict(state)
        z = state.pop("_z", None)
        state.pop("_held", None)
        # A state restores values, not the calling sequence: the importer is where it is (a
        # state saved in initialization mode, restored in step mode, left every doStep refused
        # with no legal call out; fmi2Terminate is final).
        state.pop("_mode")
        for v in iface.VARIABLES:
            if v.type == "Real":
                state[v.name] = float(state[v.name])
        super()._set_fmu_state(state)
        self._restore_refused = False
        self._real_setters = None
        self._checked = None
        self._ctx = None
        self._shown = None
        self._prepared = None
        if r is not None:
            r.z = np.array(z, dtype=float)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        """The FMU state in fmi2DeSerializeFMUstate's bytes; never raises
        (:func:`wlbfmu.fmu.states.from_bytes`)."""
        return states.from_bytes(state)
