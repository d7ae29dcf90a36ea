"""The FMU's NumPy-only run time against SciPy and the solver (independent implementations)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.interpolate
import scipy.linalg

from solver import Dynamics
from solver.excitation import ExcitationSpec, asperity_excitation
from solver.response import discretise as solver_discretise
from solver.response import forcing_direction, state_space
from solver.stability import modes, system_matrices
from wlbfmu.fmu import runtime as rt

#: Round-off level for the same algebra done twice (matrices, PCHIP).
SAME_ALGEBRA_RTOL = 1e-12
#: expm by Padé-13 vs SciPy's expm (also Padé-13, other balancing/scaling choices).
EXPM_RTOL = 1e-11

K_T3 = np.array([[0.18e10, 0.561e9], [0.64e8, 0.459e8]])
B_T3 = np.array([[0.268e8, 0.163e7], [0.163e7, 0.232e6]])
KC_T3 = 0.481e9


@pytest.mark.parametrize("coupling", ["eq31", "eq30", "passive"])
def test_system_matrices_and_eigen_match_the_solver(coupling):
    dyn = Dynamics(bush_coupling=coupling)
    for mu, phi in ((0.3, 0.0), (0.05, math.radians(5))):
        ref = system_matrices(K_T3, B_T3, KC_T3, phi, dyn, mu)
        got = rt.system_matrices(K_T3, B_T3, KC_T3, phi, dyn.journal_mass, dyn.bush_mass,
                                 dyn.support_stiffness, dyn.damping_ratio, mu, coupling)
        for a, b in zip(ref, got, strict=True):
            np.testing.assert_allclose(b, a, rtol=SAME_ALGEBRA_RTOL)
        tau, lam, _freq = rt.eigen(*got)
        m = modes(*ref)
        np.testing.assert_allclose(tau, m.eigenvalues, rtol=1e-9)
        assert lam == pytest.approx(m.lambda_max, rel=1e-9)
        np.testing.assert_allclose(rt.forcing(KC_T3, phi, mu, coupling),
                                   forcing_direction(KC_T3, phi, mu, coupling))


def test_eigen_at_rest_matches_the_solver():
    """No film (k = b = 0) and φ at the balance's rounding: both give the free coordinate's exact
    double zero, not the dense solver's ±√(rounding)."""
    dyn = Dynamics()
    zero = np.zeros((2, 2))
    ref = system_matrices(zero, zero, 5e9, 2e-16, dyn, 0.2)
    got = rt.system_matrices(zero, zero, 5e9, 2e-16, dyn.journal_mass, dyn.bush_mass,
                             dyn.support_stiffness, dyn.damping_ratio, 0.2, dyn.bush_coupling)
    tau, lam, _freq = rt.eigen(*got)
    m = modes(*ref)
    assert lam == 0.0
    assert m.lambda_max == 0.0
    np.testing.assert_allclose(tau, m.eigenvalues, rtol=1e-9)


@pytest.mark.parametrize("scale", [1e-3, 1.0, 10.0, 30.0])
def test_expm_matches_scipy(scale):
    rng = np.random.default_rng(7)
    A = rng.normal(size=(8, 8)) * scale / 8
    np.testing.assert_allclose(rt.expm(A), scipy.linalg.expm(A), rtol=EXPM_RTOL,
                               atol=EXPM_RTOL * np.abs(scipy.linalg.expm(A)).max())


@pytest.mark.parametrize("h", [1e-6, 1e-4, 1e-3])
def test_discretisation_matches_the_solver(h):
    """Same Van Loan construction, SciPy's expm + matrix_balance vs ours (stiff Table 3 system)."""
    M, C, K = system_matrices(K_T3, B_T3, KC_T3, 0.0, Dynamics(), 0.3)
    f = forcing_direction(KC_T3, 0.0, 0.3)
    A, b = state_space(M, C, K, f)
    ref = solver_discretise(A, b, h)
    got = rt.discretise(A, b, h)
    for r, g in zip(ref, got, strict=True):
        np.testing.assert_allclose(g, r, rtol=1e-9, atol=1e-9 * np.abs(r).max())


def test_pchip_matches_scipy():
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0, 10, 9))
    y = np.column_stack([np.cumsum(rng.uniform(0, 1, 9)), rng.normal(size=9), np.exp(-x)])
    d = rt.pchip_slopes(x, y)
    ref = scipy.interpolate.PchipInterpolator(x, y, axis=0)
    for xq in np.linspace(x[0], x[-1], 37):
        np.testing.assert_allclose(rt.pchip_evaluate(x, y, d, xq), ref(xq), rtol=SAME_ALGEBRA_RTOL,
                                   atol=1e-14)


def test_excitation_is_the_solvers():
    """The FMU regenerates q(t) from the seed: bit-equal to solver.excitation (same algorithm)."""
    for seed in (0, 11):
        ref = asperity_excitation(ExcitationSpec(seed=seed, duration=0.5))
        got = rt.Excitation(seed=seed, duration=0.5)
        np.testing.assert_allclose(got.q, ref.q, rtol=0, atol=1e-20)
        assert got.rms == pytest.approx(ref.rms, rel=1e-12)
        t = np.array([0.0, 1.23e-4, 0.25, 0.4999])
        np.testing.assert_allclose(got.at(t), ref.q_at(t), rtol=1e-12, atol=1e-20)


def test_batched_propagator_equals_stepping_piece_by_piece():
    """z_m = Φᵐ z_0 + G u (doubling powers) against m explicit FOH steps."""
    M, C, K = system_matrices(K_T3, B_T3, KC_T3, 0.0, Dynamics(), 0.3)
    A, b = state_space(M, C, K, forcing_direction(KC_T3, 0.0, 0.3))
    r = rt.BearingRuntime.__new__(rt.BearingRuntime)
    r._op, r._step_cache, r._cache_floats = SimpleNamespace(A=A, b=b), {}, 0
    rng = np.random.default_rng(5)
    z0, u = rng.normal(size=6) * 1e-6, rng.normal(size=8) * 1e-7
    P, G = r._propagator(7e-4, 7)
    Phi, G0, G1 = rt.discretise(A, b, 1e-4)
    z = z0.copy()
    for k in range(7):
        z = Phi @ z + G0 * u[k] + G1 * (u[k + 1] - u[k])
    np.testing.assert_allclose(P @ z0 + G @ u, z, rtol=1e-10, atol=1e-10 * np.abs(z).max())


def test_table_repairs_a_node_by_continuation_in_speed(monkeypatch):
    """A node that failed on its load line is re-solved from its neighbour at the next speed."""
    import wlbfmu.fmu.table as table_mod
    from solver import Bearing, Grid
    from solver.sweep import run_lines as real_run_lines

    bearing = Bearing(grid=Grid(n_theta=48, n_axial=13))
    loads, speeds = table_mod.table_nodes((2000.0, 4000.0, 2), (100.0, 400.0, 2))
    calls = []

    def first_pass_fails_one(lines, pool=None, progress=None, task=None):
        out = real_run_lines(lines, pool, progress)
        calls.append(len(lines))
        if len(calls) == 1:  # the first pass: make (W = 2000 N, n = 400 r/min) fail
            rec = out[1][0]
            out[1][0] = type(rec)(**{**rec.__dict__, "converged": False, "message": "forced failure"})
        return out

    monkeypatch.setattr(table_mod, "run_lines", first_pass_fails_one)
    t = table_mod.build_table(bearing, loads, speeds)
    assert calls == [2, 1]  # one repair line
    monkeypatch.setattr(table_mod, "run_lines", real_run_lines)
    ref = table_mod.build_table(bearing, loads, speeds)
    # the repaired node is a warm-started equilibrium, the reference a cold one: both meet the force
    # tolerance 1e-4 W, not at the same point (as tests/test_sweep.py measures, ≤ 3e-4 relative)
    np.testing.assert_allclose(t.data, ref.data, rtol=1e-3, atol=1e-9)
