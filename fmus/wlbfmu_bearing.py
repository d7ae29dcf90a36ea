"""pythonfmu slave of the wlbfmu water-lubricated bearing (FMI 2.0 co-simulation).

``wlbfmu build`` copies this script into the FMU (renamed when ``--name`` is given, so that two
FMUs never share a module name in one process), next to ``<module>_runtime.py`` (the NumPy run
time, :mod:`wlbfmu.fmu.runtime`) and ``wlbfmu_table.npz`` (the operating table). At run time the
importing process needs Python with NumPy; nothing of wlbfmu or its solver.

Error handling: pythonfmu 0.7 turns a Python exception into fmi2Fatal, so nothing here raises.
Bad inputs (NaN, infinite, negative) or parameters make ``do_step`` log an error and return
False, which pythonfmu reports as fmi2Discard; the state is left as it was, and the next step
with good inputs proceeds.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

rt = importlib.import_module(__name__ + "_runtime")

TABLE_FILE = "wlbfmu_table.npz"
RPM = math.pi / 30.0
OUT = {"causality": Fmi2Causality.output, "initial": Fmi2Initial.exact}
#: Boolean and Integer outputs change only at communication points.
DISCRETE = {**OUT, "variability": Fmi2Variability.discrete}
#: Inputs (the first two) and parameters checked before each step: (name, lowest, highest) value.
CHECKED = (("W", 0.0, 1e8), ("n", 0.0, 1e6), ("mu_c", 0.0, 2.0), ("m_j", 1e-9, 1e9), ("m_b", 1e-9, 1e9),
           ("k_s", 1e-9, 1e15), ("delta", 0.0, 10.0), ("excitation_scale", 0.0, 1e6),
           ("excitation_period", 1e-3, 1e4), ("saturation_limit", 0.0, 1.0), ("update_tolerance", 0.0, 0.1))
#: (name, description, start) of the Real parameters; the starts are replaced from the table.
PARAMETERS = (
    ("mu_c", "boundary friction coefficient mu_c [-] (enters only K of Eq. 31)", 0.2, "tunable"),
    ("m_j", "journal mass [kg]", 50.0, "fixed"),
    ("m_b", "bush mass [kg]", 100.0, "fixed"),
    ("k_s", "bush support stiffness [N/m]", 5.18e9, "fixed"),
    ("delta", "bush support damping ratio [-] (c_s = 2 delta sqrt(k_s m_b))", 0.01, "fixed"),
    ("excitation_scale", "factor on the asperity excitation q(t) [-]", 1.0, "tunable"),
    ("excitation_period", "length of the periodic q(t) record [s]", 2.0, "fixed"),
    ("saturation_limit", "bound on |xi|, |kappa|, |zeta| of the linear model [m] (0: radial clearance)",
     0.0, "fixed"),
    ("update_tolerance", "relative change of W or n that triggers a new operating point [-] "
     "(0: any change; noise below it is held)", 0.0, "tunable"),
)
REAL_OUTPUTS = (
    ("xi", "journal displacement along the load (down) about the equilibrium [m]"),
    ("kappa", "journal horizontal displacement about the equilibrium [m]"),
    ("zeta", "bush vertical displacement (up) about the equilibrium [m]"),
    ("v_xi", "journal velocity along the load [m/s]"),
    ("v_kappa", "journal horizontal velocity [m/s]"),
    ("v_zeta", "bush vertical velocity [m/s]"),
    ("a_xi", "journal acceleration along the load [m/s2]"),
    ("a_kappa", "journal horizontal acceleration [m/s2]"),
    ("a_zeta", "bush vertical acceleration [m/s2]"),
    ("q", "asperity excitation q(t) [m]"),
    ("lambda_max", "largest real part of the eigenvalues [1/s]; > 0: friction-induced vibration risk"),
    ("frequency", "frequency of the least-stable mode [Hz]"),
    ("eccentricity", "eccentricity ratio epsilon [-]"),
    ("attitude", "attitude angle phi [rad]"),
    ("h_min", "minimum film thickness [m]"),
    ("contact_load", "asperity contact load [N]"),
    ("k_c", "asperity contact stiffness [N/m]"),
    ("friction_force", "friction force on the journal: film shear + mu_c x contact load [N]"),
    ("friction_torque", "friction torque on the shaft, friction force x radius [N.m]"),
)


class WlbfmuBearing(Fmi2Slave):
    """Water-lubricated stern-tube bearing: friction-induced vibration and stability index."""

    author = "wlbfmu"
    description = ("Water-lubricated stern-tube bearing (Xiang et al., Friction 2026): interpolated "
                   "mixed-lubrication state, 3-DOF journal/bush vibration driven by asperity "
                   "excitation, stability index lambda_max. Host needs Python with NumPy.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.W = 2500.0
        self.n = 400.0
        self.seed = 0
        self.excitation_on = True
        for name, _, start, _ in PARAMETERS:
            setattr(self, name, start)
        for name, _ in REAL_OUTPUTS:
            setattr(self, name, 0.0)
        self.stable = True
        self.regime = 0
        self.out_of_range = False
        self.saturated = False
        self._runtime = None
        self._warned_range = False
        self._warned_saturation = False
        self._checked = None
        self._real_getters = None
        self._real_setters = None
        self._mode = "instantiated"  # FMI 2.0 CS: instantiated, initialization, step
        self._dirty = False  # an input or parameter changed since the outputs were computed
        self._logged = set()  # (call, value reference) of wrong calls already logged
        table = Path(self.resources or ".") / TABLE_FILE
        if table.is_file():  # read-only: at build time the resources folder is pythonfmu's temp copy
            self._runtime = rt.BearingRuntime(rt.OperatingTable.from_npz(table))
            d = self._runtime.table.meta["dynamics"]
            self.mu_c, self.m_j, self.m_b, self.k_s, self.delta = (
                d["mu_c"], d["m_j"], d["m_b"], d["k_s"], d["delta"])
            self._update_outputs(0.0)

        inp = {"causality": Fmi2Causality.input, "variability": Fmi2Variability.continuous}
        self.register_variable(Real("W", description="radial load on the bearing [N]", **inp))
        self.register_variable(Real("n", description="shaft speed [rpm]", **inp))
        for name, desc, _, var in PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=getattr(Fmi2Variability, var), description=desc))
        self.register_variable(Integer("seed", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed,
                                       description="seed of the excitation phases (same seed, same q(t))"))
        self.register_variable(Boolean("excitation_on", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.tunable,
                                       description="drive the vibration with the asperity excitation q(t)"))
        for name, desc in REAL_OUTPUTS:
            self.register_variable(Real(name, description=desc, **OUT))
        self.register_variable(Boolean("stable", description="lambda_max <= 0", **DISCRETE))
        self.register_variable(Integer("regime", description="0 hydrodynamic, 1 mixed, 2 boundary",
                                       **DISCRETE))
        self.register_variable(Boolean("out_of_range", description=(
            "W or n outside the table: evaluated at the nearest edge (warning logged once per excursion)"),
            **DISCRETE))
        self.register_variable(Boolean("saturated", description=(
            "the linear motion reached saturation_limit and was scaled back (not physical; warning logged)"),
            **DISCRETE))

    # -- checks --------------------------------------------------------------------------------------
    def _check(self) -> str:
        # the inputs change every step: check them directly; the parameters only when they change
        w, n = self.W, self.n
        if not (isinstance(w, float | int) and isinstance(n, float | int) and 0.0 <= w <= 1e8
                and 0.0 <= n <= 1e6):  # also False for NaN
            return self._check_values()
        key = tuple(getattr(self, name) for name, _, _ in CHECKED[2:])
        if key == self._checked:
            return ""  # unchanged since the last good check
        problem = self._check_values()
        self._checked = None if problem else key
        return problem

    def _check_values(self) -> str:
        for name, lo, hi in CHECKED:
            v = getattr(self, name)
            if not (isinstance(v, float | int) and math.isfinite(v) and lo <= v <= hi):
                return f"{name} = {v!r} is invalid: expected a finite number in [{lo:g}, {hi:g}]"
        if self._runtime is None:
            return f"the operating table {TABLE_FILE} is missing from the FMU resources"
        return ""

    # -- outputs -------------------------------------------------------------------------------------
    def _prepare(self, hold: bool = True) -> dict:
        return self._runtime.prepare(float(self.W), float(self.n) * RPM, float(self.m_j), float(self.m_b),
                                     float(self.k_s), float(self.delta), float(self.mu_c),
                                     self.update_tolerance, hold)

    def _update_outputs(self, q: float, hold: bool = True) -> bool:
        """Set every output from the state and the operating point; False (nothing set) if any
        value would be non-finite. ``hold=False``: at the current inputs without making them the
        held operating point (a read must not change the next step)."""
        r = self._runtime
        op = self._prepare(hold)
        st = op["state"]
        v = st.values
        contact = max(v["contact_load"], 0.0)
        friction = v["viscous_friction"] + self.mu_c * contact
        values = (*r.outputs(q), q, op["lambda_max"], op["frequency"], v["eccentricity"], v["attitude"],
                  v["h_min"], contact, max(v["k_c"], 0.0), friction,
                  friction * r.table.meta["geometry"]["radius"])
        if not all(math.isfinite(x) for x in values):
            return False
        (self.xi, self.kappa, self.zeta, self.v_xi, self.v_kappa, self.v_zeta, self.a_xi, self.a_kappa,
         self.a_zeta, self.q, self.lambda_max, self.frequency, self.eccentricity, self.attitude, self.h_min,
         self.contact_load, self.k_c, self.friction_force, self.friction_torque) = values
        self.stable = self.lambda_max <= 0.0
        reg = r.table.meta["regime"]
        frac = v["contact_fraction"]
        self.regime = 0 if frac < reg["hydrodynamic"] else (2 if frac > reg["boundary"] else 1)
        self.out_of_range = st.clamped
        return True

    def _refresh(self) -> None:
        """Outputs at the current inputs, before a read (calculated outputs; direct feedthrough)."""
        self._dirty = False
        if self._runtime is not None and not self._check():
            with np.errstate(all="ignore"):
                self._update_outputs(self.q, hold=False)

    # -- the FMI 2.0 state machine ------------------------------------------------------------------
    def enter_initialization_mode(self):
        self._mode = "initialization"
        self._real_setters = None

    def exit_initialization_mode(self):
        self._mode = "step"
        self._real_setters = None
        self._dirty = False
        if not self._check():
            self._update_outputs(0.0)

    def do_step(self, current_time, step_size):
        if self._mode != "step":
            self.log(f"t = {current_time:g} s: doStep in the {self._mode} state is refused: FMI 2.0 allows "
                     "doStep only after exitInitializationMode", Fmi2Status.error)
            return False
        self._dirty = False
        problem = self._check()
        if not problem and not (math.isfinite(step_size) and step_size > 0):
            problem = f"step size {step_size!r} is invalid: expected > 0 s"
        if not problem and not math.isfinite(current_time + step_size):
            problem = f"step end {current_time!r} + {step_size!r} s is not a finite time"
        if problem:
            self.log(f"t = {current_time:g} s: {problem}; step refused, state kept", Fmi2Status.error)
            return False
        r = self._runtime
        z0 = r.z.copy()
        try:
            with np.errstate(all="ignore"):  # a non-finite result is caught below, not warned
                done = self._advance(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - the FMI boundary: a raise here is fmi2Fatal
            done = f"{type(exc).__name__}: {exc}"
        if done is not True:
            r.z = z0
            self.log(f"t = {current_time:g} s: the state cannot be advanced by {step_size!r} s ({done}); "
                     "step refused, state kept", Fmi2Status.error)
            return False
        return True

    def _advance(self, current_time: float, step_size: float):
        """The step proper: True, or why the state cannot be advanced (nothing has been set)."""
        r = self._runtime
        op = self._prepare()
        clamped = op["state"].clamped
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
        q, ratio = r.advance(current_time, step_size, scale, limit)
        if not np.isfinite(r.z).all():
            return "non-finite state"
        saturated = self.saturated
        if current_time + step_size != current_time:  # a step that does not move time keeps the flags
            saturated = ratio > 1.0
            if saturated and not self._warned_saturation:
                self.log(f"t = {current_time:g} s: the linear vibration reached {limit:g} m (lambda_max = "
                         f"{op['lambda_max']:.4g} 1/s); motion scaled back, output 'saturated' set",
                         Fmi2Status.warning)
                self._warned_saturation = True
            elif self._warned_saturation and ratio < 0.5 and op["lambda_max"] <= 0.0:
                # the excursion is over (stable again and the motion has decayed): warn again next time;
                # while unstable, an oscillation passes through zero without ending the excursion
                self._warned_saturation = False
        if not self._update_outputs(q):
            return "non-finite output"
        self.saturated = saturated
        return True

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

    def get_real(self, vrs):
        if self._dirty:
            self._refresh()
        getters = self._real_getters
        if getters is None:
            getters = {vr: v.getter for vr, v in self.vars.items() if isinstance(v, Real)}
            self._real_getters = getters
        try:
            return [float(getters[vr]()) for vr in vrs]
        except KeyError:  # not a Real, or unknown: the checked path
            return self._get("getReal", Real, float, 0.0, vrs)

    def get_integer(self, vrs):
        return self._get("getInteger", Integer, int, 0, vrs)

    def get_boolean(self, vrs):
        return self._get("getBoolean", Boolean, bool, False, vrs)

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
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        z = state.pop("_z", None)
        held = state.pop("_held", None)
        super()._set_fmu_state(state)
        self._real_setters = None
        self._checked = None
        if z is not None and self._runtime is not None:
            self._runtime.z = np.array(z, dtype=float)
            self._runtime.hold(held)
