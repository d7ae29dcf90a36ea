"""The bearing FMU through fmpy: validation, ramp, agreement with the library, the FMU2Slave API.

The FMU comes from tests/conftest.py (``bearing_fmu``: coarse grid, table 1–8 kN × 20–2000 r/min).
The OSP/libcosim run is tests/test_fmu_osp.py.
"""

from __future__ import annotations

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from solver import OperatingPoint, solve_point
from solver.stability import point_modes
from solver.sweep import SpeedScanTask, scan_speed
from wlbfmu.fmu.runner import capturing_callbacks

RPM = math.pi / 30
#: Test 3, at table nodes: the FMU evaluates the node's own record; 1 % (the issue's figure).
NODE_RTOL = 0.01
#: Test 3, between nodes (PCHIP in W and ln n on the 8 × 10 test table), measured at 12 seeded
#: points: ε 1e-4, h_min 1.3 %, contact load 0.2 % of W, k_ξξ 2.4 %, λ_max 0.5 % / 1.4 1/s.
BETWEEN = {"eccentricity": 1e-3, "h_min": 0.03, "k_xx": 0.05}
CONTACT_LOAD_TOL = 0.005  # of W
#: λ_max: 2 1/s + 5 % (measured up to 2.4 % where it is ~1e3 1/s, the divergence at 25 r/min).
LAMBDA_ATOL, LAMBDA_RTOL = 2.0, 0.05  # 1/s, -
#: Test 4: the same exact discretisation split differently agrees to round-off (relative to the
#: history's peak).
STEP_SPLIT_TOL = 1e-9
#: k_c falls by decades towards lift-off: relative 15 %, or 1e6 N/m (2e-4 of k_s) absolute.
KC_RTOL, KC_ATOL = 0.15, 1e6


class Slave:
    """An FMU2Slave instance with its log messages captured."""

    def __init__(self, fmu: Path, unzip: str, name: str = "bearing") -> None:
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.log: list[tuple[int, str]] = []
        self._callbacks = capturing_callbacks(self.log)  # alive as long as the instance
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks)

    def start(self, **params) -> Slave:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**params)
        self.fmu.exitInitializationMode()
        return self

    def set(self, **values) -> None:
        for name, v in values.items():
            kind = self.types[name]
            if kind == "Real":
                self.fmu.setReal([self.vr[name]], [float(v)])
            elif kind == "Integer":
                self.fmu.setInteger([self.vr[name]], [int(v)])
            else:
                self.fmu.setBoolean([self.vr[name]], [bool(v)])

    def get(self, *names):
        out = []
        for name in names:
            kind = self.types[name]
            getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                      "Boolean": self.fmu.getBoolean}[kind]
            out.append(getter([self.vr[name]])[0])
        return out if len(out) > 1 else out[0]

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="module")
def unzipped(bearing_fmu, tmp_path_factory):
    return extract(str(bearing_fmu), str(tmp_path_factory.mktemp("unzip")))


@pytest.fixture
def slave(bearing_fmu, unzipped):
    s = Slave(bearing_fmu, unzipped)
    yield s
    s.close()


# --- test 1 -----------------------------------------------------------------------------------


def test_validate_fmu_finds_no_problems(bearing_fmu):
    assert validate_fmu(str(bearing_fmu)) == []


def test_model_description_has_units_and_calculated_outputs(bearing_fmu):
    with zipfile.ZipFile(bearing_fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    units = {u.get("name") for u in root.iter("Unit")}
    assert {"N", "rpm", "m", "1/s", "Hz"} <= units
    rpm = next(u for u in root.iter("Unit") if u.get("name") == "rpm").find("BaseUnit")
    assert float(rpm.get("factor")) == pytest.approx(math.pi / 30)
    variables = {sv.get("name"): sv for sv in root.iter("ScalarVariable")}
    assert variables["W"].find("Real").get("unit") == "N"
    assert variables["n"].find("Real").get("unit") == "rpm"
    assert variables["lambda_max"].find("Real").get("unit") == "1/s"
    outputs = [sv for sv in variables.values() if sv.get("causality") == "output"]
    assert all(sv.get("initial") == "calculated" for sv in outputs)  # computed at the current inputs
    assert root.find("DefaultExperiment") is not None


def test_osp_description_groups_load_and_speed(fmu_build):
    root = ET.parse(fmu_build.osp_description).getroot()
    ns = {"osp": "https://open-simulation-platform.com/OspModelDescription/1.0.0"}
    speed = root.find("osp:VariableGroups/osp:AngularVelocity", ns)
    assert speed.find("osp:Variable", ns).get("ref") == "n"
    assert root.find("osp:VariableGroups/osp:Force/osp:Variable", ns).get("ref") == "W"


# --- test 2: start-up ramp vs the critical speed of `wlbfmu sweep` --------------------------


def test_ramp_crosses_lambda_zero_at_the_critical_speed(bearing_fmu, fmu_bearing, fmu_table):
    """20 → 1000 r/min at 4050 N over 2 s: λ_max changes sign where scan_speed puts it."""
    load = 4050.0
    t = np.linspace(0.0, 2.0, 201)
    rpm = np.geomspace(20.0, 1000.0, t.size)  # exponential ramp: even resolution in ln n
    signal = np.array(list(zip(t, np.full(t.size, load), rpm, strict=True)),
                      dtype=[("time", float), ("W", float), ("n", float)])
    res = simulate_fmu(str(bearing_fmu), stop_time=2.0, step_size=1e-3, output_interval=1e-3,
                       input=signal, output=["lambda_max", "stable"], start_values={"excitation_on": False})
    lam = res["lambda_max"]
    n_at = np.interp(res["time"], t, rpm)
    falls = np.flatnonzero((lam[:-1] > 0) & (lam[1:] <= 0))
    assert falls.size == 1
    n_fmu = float(n_at[falls[0] + 1])
    mu = fmu_bearing.dynamics.friction
    scan = scan_speed(SpeedScanTask(fmu_bearing, load, tuple(fmu_table.speeds), mu))
    assert len(scan.critical) == 1
    n_crit = scan.critical[0].speed / RPM
    # within the table's resolution: the FMU's crossing lies in the same node interval
    lo, hi = (s / RPM for s in scan.critical[0].bracket)
    assert lo <= n_fmu <= hi
    assert n_fmu == pytest.approx(n_crit, rel=(hi - lo) / n_crit)
    assert not res["stable"][0]
    assert res["stable"][-1]


# --- test 3: the FMU against the library -----------------------------------------------------


def _fmu_point(slave: Slave, load: float, rpm: float) -> dict:
    slave.set(W=load, n=rpm)
    slave.fmu.doStep(currentCommunicationPoint=slave.t, communicationStepSize=1e-3)
    slave.t += 1e-3
    names = ("lambda_max", "eccentricity", "h_min", "contact_load", "k_c")
    return dict(zip(names, slave.get(*names), strict=True))


@pytest.fixture
def steady(slave):
    slave.start(excitation_on=False)
    slave.t = 0.0
    return slave


@pytest.mark.parametrize(("i", "j"), [(0, 0), (3, 2), (5, 6), (7, 9)])
def test_outputs_equal_the_library_at_nodes(steady, fmu_bearing, fmu_table, i, j):
    load, rpm = fmu_table.loads[i], fmu_table.speeds[j] / RPM
    got = _fmu_point(steady, load, rpm)
    p = solve_point(fmu_bearing, OperatingPoint.from_rpm(load, rpm))
    lam = point_modes(p, fmu_bearing.dynamics).lambda_max
    eq = p.equilibrium
    assert got["eccentricity"] == pytest.approx(eq.eccentricity, rel=NODE_RTOL)
    assert got["h_min"] == pytest.approx(eq.h_min, rel=NODE_RTOL)
    assert got["contact_load"] == pytest.approx(eq.contact_load, rel=NODE_RTOL, abs=1e-3)
    assert got["k_c"] == pytest.approx(p.contact_stiffness, rel=NODE_RTOL, abs=1.0)
    assert got["lambda_max"] == pytest.approx(lam, rel=NODE_RTOL)


def test_outputs_follow_the_library_between_nodes(steady, fmu_bearing):
    rng = np.random.default_rng(20261213)
    for _ in range(6):
        load = rng.uniform(1000.0, 8000.0)
        rpm = math.exp(rng.uniform(math.log(20.0), math.log(2000.0)))
        got = _fmu_point(steady, load, rpm)
        p = solve_point(fmu_bearing, OperatingPoint.from_rpm(load, rpm))
        lam = point_modes(p, fmu_bearing.dynamics).lambda_max
        eq = p.equilibrium
        where = f"W = {load:.0f} N, n = {rpm:.1f} rpm"
        assert got["eccentricity"] == pytest.approx(eq.eccentricity, rel=BETWEEN["eccentricity"]), where
        assert got["h_min"] == pytest.approx(eq.h_min, rel=BETWEEN["h_min"]), where
        assert abs(got["contact_load"] - eq.contact_load) <= CONTACT_LOAD_TOL * load, where
        assert got["k_c"] == pytest.approx(p.contact_stiffness, rel=KC_RTOL, abs=KC_ATOL), where
        assert abs(got["lambda_max"] - lam) <= LAMBDA_ATOL + LAMBDA_RTOL * abs(lam), where


# --- test 4: the FMU2Slave API ---------------------------------------------------------------


def _run(slave: Slave, steps, t0=0.0):
    t, out = t0, []
    for h in steps:
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        out.append(slave.get("xi", "v_kappa", "a_zeta", "q"))
    return t, np.array(out)


def _two_runs_from_the_start(slave: Slave, first, second):
    """Outputs of the steps ``first`` from the start, then of ``second`` after ``fmi2Reset``."""
    slave.start()
    _, a = _run(slave, first)
    slave.fmu.reset()
    slave.start()
    _, b = _run(slave, second)
    return a, b


def test_variable_step_sizes_follow_the_exact_discretisation(slave):
    """8 × 1 ms or 32 × 0.25 ms (off the 0.1 ms q grid: split at its samples) agree."""
    a, b = _two_runs_from_the_start(slave, [1e-3] * 8, [0.25e-3] * 32)
    scale = np.abs(a).max(axis=0)  # per output: the pieces are exact, so only round-off differs
    np.testing.assert_allclose(b[3::4] / scale, a / scale, rtol=0, atol=STEP_SPLIT_TOL)


def test_state_rollback_reproduces_the_trajectory(slave):
    slave.start()
    t, _ = _run(slave, [1e-3] * 5)
    state = slave.fmu.getFMUState()
    _, first = _run(slave, [1e-3] * 10, t)
    slave.fmu.setFMUState(state)
    _, again = _run(slave, [1e-3] * 10, t)
    np.testing.assert_array_equal(again, first)
    blob = slave.fmu.serializeFMUstate(state)
    slave.fmu.setFMUState(slave.fmu.deSerializeFMUstate(blob))
    _, third = _run(slave, [1e-3] * 10, t)
    np.testing.assert_array_equal(third, first)
    slave.fmu.freeFMUState(state)


def test_reset_restarts_from_the_equilibrium(slave):
    first, again = _two_runs_from_the_start(slave, [1e-3] * 5, [1e-3] * 5)
    np.testing.assert_array_equal(again, first)


def test_two_instances_with_different_parameters(bearing_fmu, unzipped):
    a = Slave(bearing_fmu, unzipped, "a").start(mu_c=0.0)
    b = Slave(bearing_fmu, unzipped, "b").start(mu_c=0.4)
    try:
        for s in (a, b):
            s.set(W=7000.0, n=100.0)
            s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        lam_a, lam_b = a.get("lambda_max"), b.get("lambda_max")
        assert lam_b > lam_a  # more friction, less stable (the paper's finding), each its own parameter
        assert a.get("mu_c") == 0.0
        assert b.get("mu_c") == 0.4
    finally:
        a.close()
        b.close()


def test_a_parameter_or_input_set_between_steps_applies_at_the_next_step(bearing_fmu, unzipped):
    """The slave reuses the last step's checks and operating point until something is set: a
    tunable parameter (μ_c) or a new input value set in step mode must still take effect.
    Reference: instances started with those values (the state is then driven alike)."""
    a = Slave(bearing_fmu, unzipped, "changed").start()
    b = Slave(bearing_fmu, unzipped, "mu04").start(mu_c=0.4)
    c = Slave(bearing_fmu, unzipped, "w5000").start(mu_c=0.4, W=5000.0)
    try:
        _run(a, [1e-3] * 3)
        before = a.get("lambda_max")
        a.set(W=2500.0)  # the same input value again: nothing changes
        _run(a, [1e-3], 3e-3)
        assert a.get("lambda_max") == before
        a.set(mu_c=0.4)
        _run(a, [1e-3] * 2, 4e-3)
        _run(b, [1e-3] * 6)
        assert a.get("lambda_max") == b.get("lambda_max") != before
        a.set(W=5000.0)
        _run(a, [1e-3], 6e-3)
        _run(c, [1e-3] * 7)
        assert a.get("lambda_max", "k_c") == c.get("lambda_max", "k_c")
    finally:
        for s in (a, b, c):
            s.close()


@pytest.mark.parametrize(("name", "value"), [("W", math.nan), ("W", -10.0), ("n", math.inf), ("n", -1.0),
                                             ("mu_c", -0.1)])
def test_bad_input_is_refused_with_a_log_and_the_instance_survives(slave, name, value):
    slave.start()
    _run(slave, [1e-3])
    before = slave.get("xi", "v_xi")
    slave.set(**{name: value})
    with pytest.raises(FMICallException, match="discard"):
        slave.fmu.doStep(currentCommunicationPoint=1e-3, communicationStepSize=1e-3)
    assert any(status == 3 and name in msg for status, msg in slave.log)  # logged as fmi2Error
    assert slave.get("xi", "v_xi") == before  # nothing lost
    slave.set(W=2500.0, n=400.0, mu_c=0.2)
    slave.fmu.doStep(currentCommunicationPoint=1e-3, communicationStepSize=1e-3)
    assert math.isfinite(slave.get("xi"))


def test_out_of_range_is_clamped_flagged_and_warned_once(slave):
    slave.start()
    slave.set(W=9500.0)
    _run(slave, [1e-3] * 3)
    assert slave.get("out_of_range")
    warnings = [m for s, m in slave.log if s == 1 and "outside the table" in m]
    assert len(warnings) == 1
    slave.set(W=5000.0)
    _run(slave, [1e-3], 3e-3)
    assert not slave.get("out_of_range")


def test_unstable_run_stays_finite_and_flags_saturation(slave):
    """λ_max > 0 (8 kN, 50 r/min, μ_c = 2: the most unstable corner of the table with the passive
    bush row, λ_max ≈ +4 1/s): over 20 s the linear motion grows e^80-fold, is bounded, says so."""
    slave.start(saturation_limit=1e-5, mu_c=2.0)
    slave.set(W=8000.0, n=50.0)
    _, out = _run(slave, [0.05] * 400)
    assert slave.get("lambda_max") > 0
    assert np.isfinite(out).all()
    assert abs(slave.get("xi")) <= 1e-5 * (1 + 1e-12)
    assert slave.get("saturated")
    assert sum("saturated" in m for s, m in slave.log if s == 1) == 1


# --- test 5: a fresh environment with only numpy and fmpy ---------------------------------------


@pytest.mark.slow
def test_fmu_runs_with_only_numpy_and_fmpy(bearing_fmu, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    pip = subprocess.run([str(py), "-m", "pip", "install", "-q", "numpy", "fmpy"], capture_output=True,
                         text=True, timeout=600, check=False)
    if pip.returncode != 0:
        pytest.skip(f"cannot install numpy and fmpy into a fresh venv here: {pip.stderr[-300:]}")
    script = (
        "import sys, importlib.util\n"
        "for mod in ('wlbfmu', 'solver', 'scipy', 'numba', 'pythonfmu'):\n"
        "    assert importlib.util.find_spec(mod) is None, mod\n"
        "from fmpy import simulate_fmu\n"
        "r = simulate_fmu(sys.argv[1], stop_time=0.05, step_size=1e-3, output=['lambda_max', 'xi'])\n"
        "print(r['lambda_max'][-1], r['xi'][-1])\n"
    )
    proc = subprocess.run([str(py), "-c", script, str(bearing_fmu)], capture_output=True, text=True,
                          timeout=300, check=False, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lam, xi = (float(v) for v in proc.stdout.split())
    assert math.isfinite(lam)
    assert math.isfinite(xi)
