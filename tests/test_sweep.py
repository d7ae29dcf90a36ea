"""Sweeps: equal to point-by-point results, executor-independent, crossings located."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import Bearing, Grid, OperatingPoint, Tolerances, solve_point
from solver.stability import point_modes
from solver.sweep import Case, Line, SpeedScanTask, scan_speed, solve_line
from wlbfmu.sweep import Axis, MapSpec, executor, parse_axis, parse_values, run_map

#: A warm-started and a cold-started equilibrium both meet the force tolerance (1e-4 W, docs/model.md §1)
#: but not at the same point: allow twice that on the contact load [fraction of W] ...
FORCE_TOL = 2e-4
#: ... 1e-3 relative on k_c (measured ≤ 3e-4 at 5000 N, where k_c is steepest in h) ...
KC_RTOL = 1e-3
#: ... and 0.05 1/s on λ_max (measured ≤ 7e-3 1/s; the bush mode is −72 1/s).
LAMBDA_ATOL = 0.05
# Round-off of another BLAS thread count, amplified by the solves (test_dask_local_cluster_...).
BLAS_THREADS_RTOL = 1e-9
#: A coarse grid keeps map tests quick; the equivalence tests do not depend on resolution.
COARSE = ("grid.n_theta=64", "grid.n_axial=15")
RPM = math.pi / 30


@pytest.fixture(scope="module")
def coarse_bearing() -> Bearing:
    return Bearing(grid=Grid(n_theta=64, n_axial=15))


def test_line_equals_point_by_point(coarse_bearing):
    """Warm-started chain along load, two μ_c per point vs cold single points."""
    loads, mus = (1000.0, 3000.0, 5000.0, 7000.0), (0.1, 0.3)
    recs = solve_line(Line(tuple(Case(coarse_bearing, w, 400 * RPM) for w in loads), mus))
    for w, rec in zip(loads, recs, strict=True):
        assert rec.converged
        p = solve_point(coarse_bearing, OperatingPoint(w, 400 * RPM))
        assert rec.contact_load == pytest.approx(p.equilibrium.contact_load, abs=FORCE_TOL * w)
        assert rec.contact_stiffness == pytest.approx(p.contact_stiffness, rel=KC_RTOL, abs=1.0)
        for i, mu in enumerate(mus):
            ref = point_modes(p, coarse_bearing.dynamics, mu).lambda_max
            assert rec.lambda_max[i] == pytest.approx(ref, abs=LAMBDA_ATOL)


def test_mu_sweep_reuses_the_film_solution(coarse_bearing):
    """μ_c enters only K: every μ of a record comes from one film solve, exactly point_modes."""
    mus = tuple(np.linspace(0.0, 0.4, 5))
    rec = solve_line(Line((Case(coarse_bearing, 6000.0, 400 * RPM),), mus))[0]
    p = solve_point(coarse_bearing, OperatingPoint(6000.0, 400 * RPM))
    for i, mu in enumerate(mus):
        ref = point_modes(p, coarse_bearing.dynamics, mu).lambda_max
        assert rec.lambda_max[i] == pytest.approx(ref, abs=LAMBDA_ATOL)
    # and larger μ_c raises the risk here (the paper's first finding, docs/model.md §11): from
    # μ_c = 0.1 on, λ_max rises with μ_c. Not from 0: with the passive bush row the least-stable
    # mode at μ_c = 0 is another one, damped a little more by a small friction (measured on this
    # coarse grid, bonded-layer bush: −73.3, −73.9, −58.3, −34.5, −20.6 1/s for μ_c = 0 … 0.4,
    # still stable at 0.6 (−2.3); the softer local Winkler bush crosses zero before 0.4: −59.3,
    # −67.7, −37.5, −12.8, +1.6).
    assert np.all(np.diff(rec.lambda_max[1:]) > 0)
    assert rec.lambda_max[-1] - rec.lambda_max[1] > 0.5 * abs(rec.lambda_max[1])


def test_failed_point_is_kept_and_flagged():
    """A point that cannot converge (1 iteration allowed) stays in the output, NaN, with a message."""
    b = Bearing(grid=Grid(n_theta=64, n_axial=15), tolerances=Tolerances(max_equilibrium_iterations=1))
    recs = solve_line(Line((Case(b, 5000.0, 100 * RPM),), (0.2,)))
    assert len(recs) == 1
    assert not recs[0].converged
    assert np.isnan(recs[0].lambda_max).all()
    assert "iterations" in recs[0].message


def _spec() -> MapSpec:
    return MapSpec((Axis("speed", (100.0, 400.0)), Axis("mu", (0.0, 0.3)),
                    Axis("load", (2000.0, 6000.0))), overrides=COARSE)


@pytest.fixture(scope="module")
def serial_map():
    return run_map(_spec())


def test_map_equals_its_lines(serial_map, coarse_bearing):
    """The map's λ_max at (speed, μ, load) equals a cold point solve there."""
    m = serial_map
    assert m.converged.all()
    for i, n in enumerate((100.0, 400.0)):
        for k, w in enumerate((2000.0, 6000.0)):
            p = solve_point(coarse_bearing, OperatingPoint(w, n * RPM))
            for j, mu in enumerate((0.0, 0.3)):
                ref = point_modes(p, coarse_bearing.dynamics, mu).lambda_max
                assert m.lambda_max[i, j, k] == pytest.approx(ref, abs=LAMBDA_ATOL)


def test_process_pool_gives_the_identical_map(serial_map):
    with executor(workers=2) as pool:
        m = run_map(_spec(), pool)
    np.testing.assert_array_equal(m.lambda_max, serial_map.lambda_max)
    np.testing.assert_array_equal(m.contact_stiffness, serial_map.contact_stiffness)


def test_dask_local_cluster_gives_the_identical_map(serial_map):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            executor(scheduler=cluster.scheduler_address) as pool:
        m = run_map(_spec(), pool)
    # Not bit-equal: distributed's nanny starts its workers with OMP/OPENBLAS/MKL_NUM_THREADS=1,
    # and the bonded-layer operator's dense products (built once per worker) round differently
    # with one BLAS thread than with this process's several (1.9e-16 relative in the operator,
    # measured; 2e-11 in λ_max). The process pool's workers inherit this process's threads.
    np.testing.assert_allclose(m.lambda_max, serial_map.lambda_max, rtol=BLAS_THREADS_RTOL)
    np.testing.assert_allclose(m.contact_stiffness, serial_map.contact_stiffness, rtol=BLAS_THREADS_RTOL)


def test_speed_scan_locates_critical_and_liftoff(coarse_bearing):
    """brentq crossings: λ_max(n_crit) ≈ 0 and contact fraction(n_lift) ≈ threshold, bracketed."""
    speeds = tuple(np.geomspace(10, 2000, 10) * RPM)
    scan = scan_speed(SpeedScanTask(coarse_bearing, 4050.0, speeds, 0.2))
    assert len(scan.critical) >= 1
    assert len(scan.liftoff) == 1
    for c in scan.critical:
        assert c.converged
        assert c.bracket[0] < c.speed < c.bracket[1]
        p = solve_point(coarse_bearing, OperatingPoint(4050.0, c.speed))
        lam = point_modes(p, coarse_bearing.dynamics, 0.2).lambda_max
        assert abs(lam) < 0.5  # |dλ/dn| ~ 1 1/s per r/min near the crossing; brentq rtol 1e-4
    lift = scan.liftoff[0]
    p = solve_point(coarse_bearing, OperatingPoint(4050.0, lift.speed))
    assert p.equilibrium.contact_fraction == pytest.approx(coarse_bearing.regime.hydrodynamic, rel=0.01)
    # docs/model.md §11: the critical speed is below the lift-off speed
    assert max(c.speed for c in scan.critical) < lift.speed


@pytest.mark.parametrize(("text", "named"), [
    ("load:1:2", "axis"), ("load:a:2:3", "axis"), ("load:1:2:1", "load: N"), ("nosuch:1:2:3", "nosuch"),
])
def test_bad_axis_names_the_problem(text, named):
    with pytest.raises(ValueError, match=named):
        parse_axis(text)


def test_values_axis_and_units():
    a = parse_values("grooves.width_deg=8,10.5")
    assert a.values == (8.0, 10.5)
    assert a.unit == "deg"
    assert parse_axis("friction.mu:0:0.4:5").key == "mu"
    assert parse_axis("speed:100:400:2").label == "speed [r/min]"
