"""Forced response of the 3-DOF model (docs/model.md §7, §9) on the paper's Table 3 coefficients."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import Dynamics, InputError
from solver.excitation import ExcitationSpec, asperity_excitation
from solver.response import (
    discretise,
    forcing_direction,
    run_exact,
    run_exact_numpy,
    run_rk4,
    run_rk4_numpy,
    simulate,
    state_space,
)
from solver.stability import modes, system_matrices

# Table 3 of the paper (docs/model.md §7), W = 2500 N, n = 400 r/min (as in tests/test_stability.py)
K_T3 = np.array([[0.18e10, 0.561e9], [0.64e8, 0.459e8]])
B_T3 = np.array([[0.268e8, 0.163e7], [0.163e7, 0.232e6]])
KC_T3 = 0.481e9
STABLE = (0.05, math.radians(5.0))  # (μ_c, φ): stable, docs/model.md §7
UNSTABLE = (0.3, 0.0)  # λ_max ≈ +30 1/s

Q_RATE = 10e3  # Hz, Table 2
SHORT_S = 0.05  # s of forced response: keeps the file fast, covers ~4 periods of the slow mode pair

# Issue requirement: exact vs RK4 at Δt = 1 µs within 1e-6 of each displacement history's max.
EXACT_VS_RK4_RTOL = 1e-6
# Velocity and acceleration carry the fast real root (λΔt ≈ −0.54 at 1 µs), which every kink of the
# piecewise-linear q and the start from rest excite; RK4's amplification factor misses e^{λΔt} by
# ~1e-4 there, so its own error (not a disagreement of the exact path, see the convergence test)
# is ~2e-5 (velocity) and ~4e-4 (acceleration) of the history's max. Bounds with that margin:
RK4_VELOCITY_RTOL = 1e-4
RK4_ACCELERATION_RTOL = 2e-3
# Halving Δt must shrink RK4's distance to the exact path by at least 2^3.5 (fourth order).
RK4_MIN_CONVERGENCE_RATIO = 2.0**3.5
# Issue requirement: fitted growth rate of the free response within 2 % of modes().lambda_max.
GROWTH_RTOL = 0.02
# The exact path at Δt = 1 µs and 100 µs integrates the same piecewise-linear input exactly: only
# round-off of 5e4 vs 500 steps separates them (observed ~3e-13).
STEP_INDEPENDENCE_RTOL = 1e-9
# Numba kernels vs NumPy twins: same arithmetic in another order, round-off growth over 2000 steps.
TWIN_RTOL = 1e-12
SEED = 20261214


def _system(case):
    mu, phi = case
    # the unstable reference growth rate (+30.1 1/s) is Eq. 31's, as the paper prints it
    M, C, K = system_matrices(K_T3, B_T3, KC_T3, phi, Dynamics(bush_coupling="eq31"), friction=mu)
    return M, C, K, forcing_direction(KC_T3, phi, mu, "eq31")


@pytest.fixture(scope="module")
def q_short() -> np.ndarray:
    """First SHORT_S of the Table 2 excitation (seed 0), sampled at 10 kHz [m]."""
    exc = asperity_excitation(ExcitationSpec())
    return exc.q[: round(SHORT_S * Q_RATE) + 1]


def _rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """max |a − b| / max |a| per column."""
    return np.max(np.abs(a - b), axis=0) / np.max(np.abs(a), axis=0)


def test_forcing_direction_and_state_space():
    mu, phi = STABLE
    f = forcing_direction(KC_T3, phi, mu, "eq31")
    c, s = math.cos(phi), math.sin(phi)
    np.testing.assert_allclose(f, KC_T3 * np.array([-c, -(s + mu * c), c]), rtol=1e-15)  # Eq. 30-31
    # passive: q closes the gap as ξ + ζ does, δ = (ξ + ζ + q) cos φ + κ sin φ (docs/model.md §7)
    fp = forcing_direction(KC_T3, phi, mu, "passive")
    np.testing.assert_allclose(fp, KC_T3 * np.array([-c * c, -(c * s + mu * c), -c * c]), rtol=1e-15)
    M, C, K, _ = _system(STABLE)
    A, b = state_space(M, C, K, f)
    np.testing.assert_array_equal(A[:3, :3], 0.0)
    np.testing.assert_array_equal(A[:3, 3:], np.eye(3))
    np.testing.assert_allclose(A[3:, :3], -np.linalg.solve(M, K), rtol=1e-15)
    np.testing.assert_allclose(A[3:, 3:], -np.linalg.solve(M, C), rtol=1e-15)
    np.testing.assert_allclose(b, np.r_[0, 0, 0, f / np.diag(M)], rtol=1e-15)
    # same spectrum as solver.stability.modes
    ev = np.sort_complex(np.linalg.eigvals(A))
    np.testing.assert_allclose(ev, np.sort_complex(modes(M, C, K).eigenvalues), rtol=1e-12)


def test_discretise_scalar_closed_form():
    """ż = −a z + u with u linear over the step: Φ, Γ0, Γ1 in closed form."""
    a, h = 3.0e4, 1e-4
    Phi, g0, g1 = discretise([[-a]], [1.0], h)
    e = math.exp(-a * h)
    assert Phi[0, 0] == pytest.approx(e, rel=1e-14)
    assert g0[0] == pytest.approx((1 - e) / a, rel=1e-13)
    assert g1[0] == pytest.approx((h / a - (1 - e) / a**2) / h, rel=1e-12)


def test_stable_exact_vs_rk4_at_1us(q_short):
    M, C, K, f = _system(STABLE)
    ex = simulate(M, C, K, f, q_short, Q_RATE, dt=1e-6, method="exact")
    rk = simulate(M, C, K, f, q_short, Q_RATE, dt=1e-6, method="rk4")
    assert ex.success
    assert rk.success
    assert ex.bounded
    assert ex.steps == rk.steps == round(SHORT_S / 1e-6)
    np.testing.assert_array_equal(ex.t, rk.t)
    assert np.all(_rel(ex.displacement, rk.displacement) < EXACT_VS_RK4_RTOL)
    assert np.all(_rel(ex.velocity, rk.velocity) < RK4_VELOCITY_RTOL)
    assert np.all(_rel(ex.acceleration, rk.acceleration) < RK4_ACCELERATION_RTOL)
    # acceleration is M⁻¹(F − C v − K x) at the stored samples
    F = np.outer(ex.q, f)
    acc = np.linalg.solve(M, (F - ex.velocity @ C.T - ex.displacement @ K.T).T).T
    np.testing.assert_allclose(ex.acceleration, acc, rtol=0, atol=1e-9 * np.abs(acc).max())


def test_rk4_converges_to_exact_at_fourth_order(q_short):
    """The exact-vs-RK4 gap is RK4's truncation error: it falls ~16× per halving of Δt."""
    M, C, K, f = _system(STABLE)
    q = q_short[: round(0.02 * Q_RATE) + 1]
    gaps = []
    for dt, every in ((1e-6, 2), (5e-7, 4)):
        ex = simulate(M, C, K, f, q, Q_RATE, dt=dt, method="exact", every=every)
        rk = simulate(M, C, K, f, q, Q_RATE, dt=dt, method="rk4", every=every)
        gaps.append(np.concatenate([_rel(ex.displacement, rk.displacement), _rel(ex.velocity, rk.velocity),
                                    _rel(ex.acceleration, rk.acceleration)]))
    ratio = gaps[0] / gaps[1]
    # the Δκ displacement gap is at round-off already (~1e-11 at 1 µs); compare where RK4 errs
    resolved = gaps[0] > 1e-9
    assert resolved.sum() >= 5
    assert np.all(ratio[resolved] > RK4_MIN_CONVERGENCE_RATIO)


@pytest.mark.parametrize(("method", "dt", "every"), [("exact", 1e-4, 1), ("rk4", 1e-6, 100)])
def test_unstable_growth_rate_matches_lambda_max(method, dt, every):
    M, C, K, f = _system(UNSTABLE)
    lam = modes(M, C, K).lambda_max
    assert lam == pytest.approx(30.1, rel=0.01)  # docs/model.md §7 (φ = 0°, μ_c = 0.3)
    q = np.zeros(round(0.5 * Q_RATE) + 1)  # free response over 0.5 s
    r = simulate(M, C, K, f, q, Q_RATE, dt=dt, method=method, x0=[1e-6, 0.0, 0.0], every=every)
    assert r.success
    assert not r.bounded
    assert "without bound" in r.message
    assert r.lambda_max == pytest.approx(lam, rel=1e-12)
    # late window: the next-slowest mode (−71 ± 6855j 1/s) has decayed by e^{−101·0.25} ≈ 1e-11
    late = r.t >= 0.25
    slope = np.polyfit(r.t[late], np.log(np.linalg.norm(r.state[late], axis=1)), 1)[0]
    assert slope == pytest.approx(lam, rel=GROWTH_RTOL)


def test_exact_discretisation_is_step_size_independent(q_short):
    """q is linear between its 10 kHz samples: Δt = 1 µs and 100 µs both integrate it exactly."""
    M, C, K, f = _system(STABLE)
    fine = simulate(M, C, K, f, q_short, Q_RATE, dt=1e-6, method="exact", every=100)
    coarse = simulate(M, C, K, f, q_short, Q_RATE, dt=1e-4, method="exact")
    np.testing.assert_allclose(fine.t, coarse.t, rtol=1e-12)
    for a, b in ((fine.displacement, coarse.displacement), (fine.velocity, coarse.velocity),
                 (fine.acceleration, coarse.acceleration)):
        assert np.all(_rel(a, b) < STEP_INDEPENDENCE_RTOL)


@pytest.mark.parametrize("case", [STABLE, UNSTABLE])
def test_kernels_match_numpy_twins(case):
    M, C, K, f = _system(case)
    A, b = state_space(M, C, K, f)
    rng = np.random.default_rng(SEED)
    u = 1e-7 * rng.standard_normal(2001)
    z0 = np.r_[1e-7 * rng.standard_normal(3), 1e-4 * rng.standard_normal(3)]
    dt, every = 1e-6, 7
    Phi, g0, g1 = discretise(A, b, dt)
    for fast, slow in (
        (run_exact(Phi, g0, g1, z0, u, every), run_exact_numpy(Phi, g0, g1, z0, u, every)),
        (run_rk4(A, b, z0, u, dt, every), run_rk4_numpy(A, b, z0, u, dt, every)),
    ):
        assert fast[1]
        assert slow[1]
        assert fast[0].shape == slow[0].shape == (2000 // every + 1, 6)
        assert np.all(_rel(slow[0], fast[0]) < TWIN_RTOL)


def test_kernels_and_twins_stop_at_the_same_overflow():
    M, C, K, f = _system(UNSTABLE)
    A, b = state_space(M, C, K, f)
    Phi, g0, g1 = discretise(A, b, 1e-3)
    u = np.zeros(200)
    # exact: from x = 1e305 the state overflows after ~60 steps of 1 ms (one step turns x into a
    # velocity of ~500 x per second); RK4 at 10 µs, outside its stability region (|R| ≈ 19 a
    # step on the fast root), takes 1e290 there in under 10 steps
    z_ex, z_rk = np.r_[1e305, 0, 0, 0, 0, 0], np.r_[1e290, 0, 0, 0, 0, 0]
    for fast, slow in ((run_exact(Phi, g0, g1, z_ex, u, 3), run_exact_numpy(Phi, g0, g1, z_ex, u, 3)),
                       (run_rk4(A, b, z_rk, u, 1e-5, 3), run_rk4_numpy(A, b, z_rk, u, 1e-5, 3))):
        assert not fast[1]
        assert not slow[1]
        assert np.all(np.isfinite(fast[0]))
        # Next to the overflow threshold the summation order decides between 1.7e308 and inf:
        # the two may stop one stored row apart, and agree on the rows they share.
        rows = min(fast[0].shape[0], slow[0].shape[0])
        assert abs(fast[0].shape[0] - slow[0].shape[0]) <= 1
        assert rows >= 2
        assert np.all(_rel(slow[0][:rows], fast[0][:rows]) < TWIN_RTOL)


def test_overflow_is_flagged_never_nan():
    M, C, K, f = _system(UNSTABLE)
    q = np.zeros(round(1.0 * Q_RATE) + 1)
    r = simulate(M, C, K, f, q, Q_RATE, dt=1e-4, x0=[1e300, 0.0, 0.0])
    assert not r.success
    assert "overflowed" in r.message
    assert r.steps < 10000
    assert r.t.size == r.displacement.shape[0] == r.acceleration.shape[0]
    for a in (r.t, r.displacement, r.velocity, r.acceleration, r.q):
        assert np.all(np.isfinite(a))


def test_rk4_beyond_its_stability_limit_is_flagged(q_short):
    M, C, K, f = _system(STABLE)
    r = simulate(M, C, K, f, q_short[:11], Q_RATE, dt=1e-5, method="rk4")
    assert not r.success
    assert "numerically unstable" in r.message
    assert all(np.all(np.isfinite(a)) for a in (r.displacement, r.velocity, r.acceleration))


def test_initial_state_and_duration(q_short):
    M, C, K, f = _system(STABLE)
    x0, v0 = [1e-6, -2e-6, 3e-7], [1e-3, 0.0, -1e-3]
    r = simulate(M, C, K, f, q_short, Q_RATE, dt=1e-5, x0=x0, v0=v0, every=10, duration=0.01)
    np.testing.assert_array_equal(r.displacement[0], x0)
    np.testing.assert_array_equal(r.velocity[0], v0)
    assert r.steps == 1000
    assert r.t[-1] == pytest.approx(0.01)
    assert r.q[0] == q_short[0]


def _good():
    M, C, K, f = _system(STABLE)
    return {"M": M, "C": C, "K": K, "force": f, "q": np.zeros(11), "q_rate": Q_RATE}


@pytest.mark.parametrize(("change", "name"), [
    ({"dt": 0.0}, "dt"), ({"dt": -1e-6}, "dt"), ({"dt": math.nan}, "dt"), ({"dt": 1e-2}, "dt"),
    ({"q": np.r_[0.0, math.nan, 0.0]}, "q"), ({"q": np.zeros((3, 2))}, "q"), ({"q": [0.0]}, "q"),
    ({"q_rate": 0.0}, "q_rate"), ({"q_rate": math.inf}, "q_rate"),
    ({"M": np.ones((3, 2))}, "M"), ({"M": np.zeros((3, 3))}, "M"), ({"C": np.eye(2)}, "C"),
    ({"K": np.full((3, 3), math.nan)}, "K"), ({"force": np.ones(2)}, "force"),
    ({"method": "euler"}, "method"), ({"every": 0}, "every"), ({"every": True}, "every"),
    ({"every": 2.0}, "every"), ({"x0": np.ones(2)}, "x0"), ({"v0": [0.0, math.inf, 0.0]}, "v0"),
    ({"duration": -1.0}, "duration"), ({"duration": 1.0}, "duration"), ({"q": ["a", "b"]}, "q"),
    ({"K": "stiff"}, "K"),
])
def test_bad_input_raises_input_error_naming_parameter(change, name):
    kw = _good() | change
    with pytest.raises(InputError) as err:
        simulate(**kw)
    assert err.value.name == name


@pytest.mark.parametrize(("call", "name"), [
    (lambda: forcing_direction(KC_T3, 0.0, -0.1), "mu_c"),
    (lambda: forcing_direction(-1.0, 0.0, 0.1), "k_c"),
    (lambda: forcing_direction(KC_T3, 4.0, 0.1), "attitude"),
    (lambda: discretise(np.eye(2), [1.0, 0.0], 0.0), "dt"),
    (lambda: discretise(np.eye(2), [1.0], 1e-6), "b"),
    (lambda: run_exact(np.eye(2), [0, 0], [0, 0], [0, 0], [0.0, 1.0], 0), "every"),
    (lambda: run_rk4(np.eye(2), [0, 0], [0, 0], [[0.0, 1.0]], 1e-6), "u"),
])
def test_helpers_validate(call, name):
    with pytest.raises(InputError) as err:
        call()
    assert err.value.name == name
