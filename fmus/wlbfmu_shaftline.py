"""pythonfmu slave of a propulsion shaft line, to co-simulate with the wlbfmu bearing FMU.

Drive motor with a PI speed controller, two inertias (motor side, propeller side) joined by a
torsionally elastic shaft, propeller torque Q = K_Q ρ n² D⁵ and thrust T = K_T ρ n² D⁴
(n in rev/s), and the stern-bearing friction torque (from the bearing FMU) on the propeller side.
The stern-bearing radial load is the weight of the propeller and the shaft overhang plus the
propeller's blade-rate dynamic force, a fraction of the thrust at Z × shaft frequency:

    W = (m_p + m_s) g + f_dyn T sin(Z φ_p)

Outputs ``n`` [rpm] and ``W`` [N] feed the bearing's inputs; its ``friction_torque`` [N·m] comes
back as this FMU's input. Integrated by RK4 on fixed sub-steps of at most ``max_substep``
inside each communication step. Pure Python (math only); the module name is unique
(``wlbfmu_shaftline``), so it loads beside the bearing FMU in one process.
"""

from __future__ import annotations

import json
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

RPM = math.pi / 30.0
G = 9.81
PARAMETERS = (
    ("J_m", 5.0, "motor and gearbox inertia [kg.m2]"),
    ("J_p", 15.0, "propeller inertia with entrained water [kg.m2]"),
    ("k_t", 2.0e5, "torsional stiffness of the shaft [N.m/rad]"),
    ("c_t", 200.0, "torsional damping of the shaft [N.m.s/rad]"),
    ("D", 1.2, "propeller diameter [m]"),
    ("K_Q", 0.03, "propeller torque coefficient [-]"),
    ("K_T", 0.2, "propeller thrust coefficient [-]"),
    ("rho", 1025.0, "sea water density [kg/m3]"),
    ("m_p", 250.0, "propeller mass [kg]"),
    ("m_s", 100.0, "shaft mass carried by the stern bearing [kg]"),
    ("f_dyn", 0.05, "propeller dynamic radial force as a fraction of the thrust [-]"),
    ("Z", 4.0, "propeller blade number [-]"),
    ("n_cruise", 400.0, "speed command after the start-up ramp [rpm]"),
    ("t_start", 1.0, "start of the speed ramp [s]"),
    ("t_ramp", 20.0, "duration of the speed ramp from rest to n_cruise [s]"),
    ("Kp", 200.0, "speed controller proportional gain [N.m.s/rad]"),
    ("Ki", 400.0, "speed controller integral gain [N.m/rad]"),
    ("T_max", 8000.0, "motor torque limit [N.m]"),
    ("max_substep", 1e-3, "largest RK4 sub-step [s]"),
)
OUTPUTS = (
    ("n", "propeller-shaft speed at the stern bearing [rpm]"),
    ("W", "stern-bearing radial load [N]"),
    ("thrust", "propeller thrust [N]"),
    ("motor_torque", "motor torque [N.m]"),
    ("shaft_torque", "torque in the elastic shaft [N.m]"),
    ("n_motor", "motor speed [rpm]"),
    ("n_command", "speed command [rpm]"),
)


class WlbfmuShaftline(Fmi2Slave):
    """Propulsion shaft line: motor, speed controller, elastic shaft, propeller, stern-bearing load."""

    author = "wlbfmu"
    description = ("Propulsion shaft line for co-simulation with the wlbfmu bearing FMU: outputs the "
                   "stern-bearing load W [N] and speed n [rpm], takes its friction torque [N.m].")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, value, _ in PARAMETERS:
            setattr(self, name, value)
        self.friction_torque = 0.0
        self._x = [0.0, 0.0, 0.0, 0.0]  # ω_m, ω_p [rad/s], twist θ [rad], ∫e [rad], at rest
        self._phase = 0.0  # propeller angle φ_p [rad]
        for name, _ in OUTPUTS:
            setattr(self, name, 0.0)
        self._update(0.0)
        self.register_variable(Real("friction_torque", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous,
                                    description="stern-bearing friction torque, opposing rotation [N.m]"))
        for name, _, desc in PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=desc))
        for name, desc in OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                        description=desc))

    def _command(self, t: float) -> float:
        """Speed command [rad/s]: a linear ramp from rest to n_cruise."""
        if self.t_ramp <= 0:
            return self.n_cruise * RPM * float(t >= self.t_start)
        return min(max((t - self.t_start) / self.t_ramp, 0.0), 1.0) * self.n_cruise * RPM

    def _motor(self, x, t: float) -> float:
        e = self._command(t) - x[0]
        return min(max(self.Kp * e + self.Ki * x[3], 0.0), self.T_max)

    def _rhs(self, x, t: float):
        wm, wp, th, _ = x
        ns = wp / (2 * math.pi)
        q = self.K_Q * self.rho * ns * abs(ns) * self.D**5
        tf = self.friction_torque * (1.0 if wp > 0 else (-1.0 if wp < 0 else 0.0))
        shaft = self.k_t * th + self.c_t * (wm - wp)
        return [(self._motor(x, t) - shaft) / self.J_m, (shaft - q - tf) / self.J_p, wm - wp,
                self._command(t) - wm]

    def _update(self, t: float) -> None:
        wm, wp, th, _ = self._x
        ns = wp / (2 * math.pi)
        self.n, self.n_motor, self.n_command = wp / RPM, wm / RPM, self._command(t) / RPM
        self.thrust = self.K_T * self.rho * ns * abs(ns) * self.D**4
        self.motor_torque = self._motor(self._x, t)
        self.shaft_torque = self.k_t * th + self.c_t * (wm - wp)
        dyn = self.f_dyn * abs(self.thrust) * math.sin(self.Z * self._phase)
        self.W = max((self.m_p + self.m_s) * G + dyn, 0.0)

    def do_step(self, current_time, step_size):
        values = [getattr(self, p) for p, _, _ in PARAMETERS] + [self.friction_torque]
        if not all(isinstance(v, float | int) and math.isfinite(v) for v in values) or step_size <= 0:
            self.log(f"t = {current_time:g} s: non-finite input or parameter, or step {step_size!r}; "
                     "step refused", Fmi2Status.error)
            return False
        m = max(1, math.ceil(step_size / self.max_substep - 1e-9))
        h = step_size / m
        x, t = self._x, current_time
        for _ in range(m):  # classical RK4; the sub-step is far below 2.8 / ω_torsion
            k1 = self._rhs(x, t)
            k2 = self._rhs([a + 0.5 * h * b for a, b in zip(x, k1, strict=True)], t + 0.5 * h)
            k3 = self._rhs([a + 0.5 * h * b for a, b in zip(x, k2, strict=True)], t + 0.5 * h)
            k4 = self._rhs([a + h * b for a, b in zip(x, k3, strict=True)], t + h)
            x = [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4, strict=True)]
            self._phase += h * x[1]
            t += h
        self._x = x
        self._update(current_time + step_size)
        return True

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_x"] = list(self._x)
        state["_phase"] = self._phase
        return state

    # pythonfmu 0.7 turns a Python exception in the state calls into fmi2Fatal, which frees the
    # instance while the importer still holds it: a state that is not one of this FMU's is
    # refused with a log instead, and the instance keeps its own (as the bearing FMU does).
    def _set_fmu_state(self, state):
        problem = _state_problem(state, self._get_fmu_state())
        if problem:
            self.log(f"fmi2SetFMUstate refused: {problem}; the instance keeps its state", Fmi2Status.error)
            return
        super()._set_fmu_state(state)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        try:
            return json.loads(state.decode("utf-8"))
        except Exception as exc:  # noqa: BLE001 - the FMI boundary: a raise here is fmi2Fatal
            return {"_refused": f"the serialized state is not JSON text ({type(exc).__name__})"}


def _finite(x) -> bool:
    return isinstance(x, float | int) and not isinstance(x, bool) and math.isfinite(x)


def _state_problem(state, own: dict) -> str:
    """Why ``state`` is not a state of this FMU ("" when it is one): the same keys as ``own``,
    finite numbers, and a state vector of four."""
    if not isinstance(state, dict):
        return f"expected a JSON object, got {type(state).__name__}"
    if "_refused" in state:
        return str(state["_refused"])
    if set(state) != set(own):
        return f"expected the keys {sorted(own)}, got {sorted(state)}"
    for key, value in state.items():
        ok = (isinstance(value, list) and len(value) == 4 and all(map(_finite, value))) if key == "_x" \
            else _finite(value)
        if not ok:
            expected = "four finite numbers" if key == "_x" else "a finite number"
            return f"{key!r} = {value!r:.60}: expected {expected}"
    return ""
