"""The paper's qualitative findings (docs/model.md §11) on the default bearing, each its own test.

Where this model does not reproduce a finding the test is ``xfail(strict=True)`` with the measured
numbers in its reason: the disagreement is recorded (docs/validation.md §8), not hidden, and the
test turns into a failure the day the model starts to agree, so the mark cannot go stale.
All at μ_c = 0.2 ([A], the paper's §3.5 value) unless stated.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import OperatingPoint, solve_point
from solver.stability import point_modes
from solver.sweep import Case, Line, SpeedScanTask, scan_speed, solve_line
from wlbfmu import load_config

MU = 0.2
RPM = math.pi / 30
#: "nearly independent of speed": λ_max within 5 % over a hydrodynamic speed range.
HYDRO_SPREAD = 0.05


def _lams(key: str, values, load: float, rpm: float, mu: float = MU,
          deformation: str | None = None) -> list[float]:
    """λ_max at each value of a configuration key, each solve warm-started from the previous."""
    out, guess = [], None
    extra = [] if deformation is None else [f"bush.deformation={deformation}"]
    for v in values:
        b = load_config(None, None, [f"{key}={v}", *extra])
        guess = solve_point(b, OperatingPoint.from_rpm(load, rpm), guess)
        assert guess.success
        out.append(point_modes(guess, b.dynamics, mu).lambda_max)
    return out


def _loads_line(load_values, rpm: float, mu: float = MU, preset: str | None = None) -> np.ndarray:
    b = load_config(preset)
    recs = solve_line(Line(tuple(Case(b, w, rpm * RPM) for w in load_values), (mu,)))
    assert all(r.converged for r in recs)
    return np.array([r.lambda_max[0] for r in recs])


#: The bonded-layer bush (the default) against the local one: where the two disagree on a
#: finding, the bonded layer's case is a strict xfail with its numbers.
def _bushes(ifm_reason: str | None = None) -> list:
    ifm = (pytest.param("ifm", marks=pytest.mark.xfail(strict=True, reason=ifm_reason))
           if ifm_reason else "ifm")
    return [ifm, "winkler"]


@pytest.mark.parametrize("deformation", _bushes(
    "measured with the bonded-layer bush: λ_max = −63.0, −70.8, −37.2, −16.8, −4.2 1/s for "
    "μ_c = 0 … 0.4: it rises with μ_c from 0.1 on but stays stable (the local bush: unstable "
    "by 0.4), and at μ_c = 0 another mode is the least stable one, damped a little by a small "
    "friction (as on the coarse grid of tests/test_sweep.py)"))
def test_larger_friction_raises_risk(deformation):
    """At 7000 N, 400 r/min (mixed; with the local bush the journal mode is the least stable at
    every μ_c)."""
    b = load_config(overrides=[f"bush.deformation={deformation}"])
    p = solve_point(b, OperatingPoint.from_rpm(7000.0, 400.0))
    lam = [point_modes(p, b.dynamics, mu).lambda_max for mu in (0.0, 0.1, 0.2, 0.3, 0.4)]
    assert np.all(np.diff(lam) > 0)
    assert lam[0] < 0 < lam[-1]


_FLAT_AT_6KN = ("at 6000 N, 400 r/min with the bonded-layer bush λ_max is another mode's, "
                "flat near −73 1/s, until the journal mode overtakes it: ")


@pytest.mark.parametrize("deformation", _bushes())
@pytest.mark.parametrize(("load", "rpm"), [(6000.0, 400.0), (4000.0, 100.0)])
def test_larger_roughness_raises_risk(load, rpm, deformation, request):
    if deformation == "ifm" and load == 6000.0:
        request.applymarker(pytest.mark.xfail(strict=True, reason=_FLAT_AT_6KN + (
            "−72.1, −73.3, −41.3 1/s at σ = 0.8, 1.0, 1.2 µm (the local bush rises throughout)")))
    lam = _lams("surface.roughness", (0.8e-6, 1.0e-6, 1.2e-6), load, rpm, deformation=deformation)
    assert np.all(np.diff(lam) > 0)


@pytest.mark.xfail(strict=True, reason=(
    "measured (bonded-layer bush): λ_max falls with C (6000 N, 400 r/min: −36.9, −73.3, −73.3 "
    "1/s at C = 0.08, 0.10, 0.12 mm; the last two another mode's). A larger clearance here lowers "
    "the contact fraction (0.039 → 0.030): the film carries the load at a larger h_min/σ, and k_c "
    "falls faster than the film damping; the paper's trend needs its k_c, ~10× ours at Table 3 "
    "(docs/validation.md). The local bush: +7.6, −46.5, −73.5 1/s."))
@pytest.mark.parametrize(("load", "rpm"), [(6000.0, 400.0)])
def test_larger_clearance_raises_risk(load, rpm):
    lam = _lams("geometry.clearance", (0.08e-3, 0.10e-3, 0.12e-3), load, rpm)
    assert np.all(np.diff(lam) > 0)


@pytest.mark.parametrize("deformation", _bushes())
@pytest.mark.parametrize(("load", "rpm"), [(6000.0, 400.0), (4000.0, 100.0)])
def test_wider_grooves_raise_risk(load, rpm, deformation, request):
    """Widths 6°, 10.5°, 15° (steps of 2 grid cells of 2.25°; the groove edges sit at their true
    angle, so narrower steps are resolved as well: tests/test_mesh.py)."""
    if deformation == "ifm" and load == 6000.0:
        request.applymarker(pytest.mark.xfail(strict=True, reason=_FLAT_AT_6KN + (
            "−72.6, −73.3, +31.0 1/s at θ_gro = 6, 10.5, 15° (the local bush rises throughout)")))
    lam = _lams("grooves.width_deg", (6.0, 10.5, 15.0), load, rpm, deformation=deformation)
    assert np.all(np.diff(lam) > 0)


LOADS = (500.0, 1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0)


@pytest.mark.xfail(strict=True, reason=(
    "measured at 100 r/min with the passive bush row (the default) and the bonded-layer bush: "
    "λ_max = −36.3, −10.5, −4.2, −4.2, −3.6, −2.8, −0.4, +1.9, +2.7 1/s for 500…8000 N: weakly "
    "unstable from 7 kN upwards, not only in an intermediate range; the film damping does not "
    "close the zone at high load. With Eq. 31's row it is −0.4, +133, +2464 1/s at 6, 7, 8 kN: "
    "our k_c (5.9e9 N/m at 8 kN) exceeds k_s (5.18e9 N/m), and k_s − k_c cosφ < 0 makes the bush "
    "diverge. (The local bush: from 6 kN upwards, +2.2, +3.2, +3.2 1/s.)"))
def test_instability_only_at_intermediate_load():
    lam = _loads_line(LOADS, 100.0)
    unstable = np.flatnonzero(lam > 0)
    assert unstable.size > 0
    assert lam[0] < 0
    assert lam[-1] < 0


def test_unstable_zone_shrinks_as_speed_rises():
    """Count of unstable loads on 500–8000 N at 100, 400, 1000 r/min falls with speed."""
    counts = [int((_loads_line(LOADS, n) > 0).sum()) for n in (100.0, 400.0, 1000.0)]
    assert counts[0] > counts[1] >= counts[2]
    assert counts[0] > counts[2]


@pytest.fixture(scope="module")
def fig16_scans():
    b = load_config()
    speeds = tuple(np.geomspace(10.0, 2000.0, 10) * RPM)
    return [scan_speed(SpeedScanTask(b, w, speeds, MU)) for w in (2025.0, 4050.0)]


def test_critical_speed_exists_below_liftoff(fig16_scans):
    for scan in fig16_scans:
        assert len(scan.critical) == 1
        assert len(scan.liftoff) == 1
        assert scan.critical[0].speed < scan.liftoff[0].speed
        assert all(p.lambda_max[0] < 0 for p in scan.points if p.speed > scan.critical[0].speed)


@pytest.mark.xfail(strict=True, reason=(
    "measured with the passive bush row (the default, docs/model.md §7) and the bonded-layer "
    "bush, μ_c = 0.2, 160 × 41: critical speed 84.8 r/min at 2025 N and 65.6 r/min at 4050 N "
    "(lift-off 457 and 871 r/min), both loads weakly unstable (λ_max +0.4 … +4.7 1/s) below "
    "~90 r/min. With Eq. 31's row it rises, 17.7 → 48.9 r/min, but at 4050 N only because "
    "k_c cos φ > k_s there makes the bush diverge without friction (λ_max = +3965 1/s at "
    "10 r/min). The local bush: 81.9 and 77.4 r/min. Our k_c is 3–10× below the paper's "
    "(docs/validation.md §14)."))
def test_critical_speed_rises_with_load(fig16_scans):
    low, high = fig16_scans
    assert high.critical[0].speed > low.critical[0].speed


def test_liftoff_speed_rises_with_load(fig16_scans):
    low, high = fig16_scans
    assert high.liftoff[0].speed > low.liftoff[0].speed


def test_hydrodynamic_lambda_nearly_independent_of_speed():
    """1000 N at 600–2000 r/min is hydrodynamic; λ_max there is the lightly damped bush mode."""
    b = load_config()
    recs = solve_line(Line(tuple(Case(b, 1000.0, n * RPM) for n in (600.0, 1000.0, 1500.0, 2000.0)),
                           (MU,)))
    assert all(r.regime == "hydrodynamic" for r in recs)
    lam = np.array([r.lambda_max[0] for r in recs])
    assert np.ptp(lam) < HYDRO_SPREAD * abs(lam.mean())


@pytest.mark.xfail(strict=True, reason=(
    "measured on the rig preset (bonded-layer bush, passive bush row; 64 × 15 grid) at 10, 63, "
    "400 r/min: λ_max = +0.026, +0.032, +0.034 1/s at 5.12 kN (μ_c = 0.298) and +0.019, +0.030, "
    "+0.035 at 7.68 kN (μ_c = 0.271): weakly unstable at every speed and rising with speed, no "
    "critical speed (Winkler bush: +0.007 … +0.014; both re-measured since the film at its floor "
    "takes the upwind Couette content). With Eq. 31's row the rig diverged at +7900 1/s "
    "(k_c ≫ k_s = 2.2e7 N/m). The rig's masses, hardness and asperity data are [A] guesses "
    "(docs/model.md §10)."))
def test_rig_noise_stops_above_a_critical_speed_rising_with_pressure():
    b = load_config("rig", overrides=["grid.n_theta=64", "grid.n_axial=15"])
    speeds = tuple(np.geomspace(10.0, 400.0, 3) * RPM)
    scans = [scan_speed(SpeedScanTask(b, w, speeds, mu)) for w, mu in ((5120.0, 0.298), (7680.0, 0.271))]
    assert all(s.points[0].lambda_max[0] > 0 for s in scans)  # noise at low speed
    assert all(len(s.critical) == 1 for s in scans)
    assert scans[1].critical[0].speed > scans[0].critical[0].speed
