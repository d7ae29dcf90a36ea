"""3-DOF eigenvalues from the paper's Table 3 coefficients (docs/model.md §7; Eq. 39–40)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import Dynamics, FilmProblem
from solver.stability import lund_threshold, modes, system_matrices

from .helpers import ocvirk, omega, short_bearing

# Table 3 of the paper (docs/model.md §7), W = 2500 N, n = 400 r/min
K_T3 = np.array([[0.18e10, 0.561e9], [0.64e8, 0.459e8]])
B_T3 = np.array([[0.268e8, 0.163e7], [0.163e7, 0.232e6]])
KC_T3 = 0.481e9
LOW_MODE_RTOL = 0.10  # low modes vs Eq. 39–40: φ is not printed, so no φ fits all to better

# Eq. 39–40 are the paper's eigenvalues of Eq. 31's K: checked with that bush row as printed.
EQ31 = Dynamics(bush_coupling="eq31")


def _low(tau: np.ndarray) -> np.ndarray:
    """Eigenvalues slower than 1e4 1/s and outside the bush mode (|Im| < 1000)."""
    return tau[(np.abs(tau.real) < 1e4) & (np.abs(tau.imag) < 1000)]


def test_mu_03_unstable_at_phi_0():
    """Eq. 40 (μ_c = 0.3): real low modes −2596.9, −167.3, +29.4; fitted at φ = 0° (docs/model.md §7)."""
    M, C, K = system_matrices(K_T3, B_T3, KC_T3, 0.0, EQ31, friction=0.3)
    m = modes(M, C, K)
    assert not m.stable
    low = np.sort(_low(m.eigenvalues).real)
    np.testing.assert_allclose(low, [-2596.9, -167.3, 29.4], rtol=LOW_MODE_RTOL)
    assert m.lambda_max == pytest.approx(29.4, rel=LOW_MODE_RTOL)


def test_mu_005_stable_at_phi_5():
    """Eq. 39 (μ_c = 0.05): −2556.4, −86.5 ± 26.9j; fitted at φ = 5° (docs/model.md §7)."""
    M, C, K = system_matrices(K_T3, B_T3, KC_T3, math.radians(5.0), EQ31, friction=0.05)
    m = modes(M, C, K)
    assert m.stable
    low = _low(m.eigenvalues)
    real = low[np.abs(low.imag) < 1e-9].real
    pair = low[low.imag > 1e-9]
    assert real == pytest.approx([-2556.4], rel=LOW_MODE_RTOL)
    assert pair.real == pytest.approx([-86.5], rel=LOW_MODE_RTOL)
    assert pair.imag == pytest.approx([26.9], rel=LOW_MODE_RTOL)


@pytest.mark.parametrize("phi_deg", [0.0, 2.0, 5.0])
def test_verdicts_hold_for_phi_0_to_5(phi_deg):
    """docs/model.md §7: stable at μ_c = 0.05, unstable at 0.3, for any φ in 0–5°."""
    for mu, stable in ((0.05, True), (0.3, False)):
        m = modes(*system_matrices(K_T3, B_T3, KC_T3, math.radians(phi_deg), EQ31, friction=mu))
        assert m.stable is stable


def test_journal_film_mode_is_the_fast_real_root():
    """−536949.5 1/s of Eq. 39–40 ≈ −b_ξξ/m_j = −536000 (docs/model.md §9)."""
    m = modes(*system_matrices(K_T3, B_T3, KC_T3, 0.0, EQ31, friction=0.05))
    fastest = m.eigenvalues.real.min()
    assert fastest == pytest.approx(-536949.5, rel=0.01)


# --- hydrodynamic limit: Lund's threshold (docs/model.md §12) ------------------------------------

LUND_LAMBDA_TOL = 1e-6  # λ_max = 0 at the critical mass, relative to the whirl rate (round-off)
LUND_MASS_RTOL = 0.10  # solver's smooth short bearing vs Ocvirk: finite L/D and Reynolds cavitation


def _film_only(k, b, mass):
    """Journal on the film alone: k_c = 0, μ_c = 0 decouple the bush (docs/model.md §7)."""
    dyn = Dynamics(journal_mass=mass)
    return modes(*system_matrices(k, b, 0.0, 0.0, dyn, friction=0.0))


@pytest.mark.parametrize("eps", [0.3, 0.5, 0.7])
def test_lambda_max_is_zero_at_lunds_critical_mass(eps):
    """Ocvirk coefficients (dimensional, C = 0.1 mm, W from Ocvirk): λ_max(m_c) = 0."""
    w = omega(400.0)
    W, _, Kd, Bd = ocvirk(eps, 45e-3, 90e-3 / 8, 0.1e-3, 1e-3, w)
    k, b = Kd * W / 0.1e-3, Bd * W / (0.1e-3 * w)
    lt = lund_threshold(k, b)
    assert lt.whirl_squared > 0  # below ε ≈ 0.756 the short bearing has a finite threshold
    m = _film_only(k, b, lt.critical_mass)
    whirl = math.sqrt(lt.whirl_squared)
    assert abs(m.lambda_max) < LUND_LAMBDA_TOL * whirl
    assert m.frequency == pytest.approx(whirl / (2 * math.pi), rel=1e-6)
    # and the threshold separates stable from unstable
    assert _film_only(k, b, 0.9 * lt.critical_mass).stable
    assert not _film_only(k, b, 1.1 * lt.critical_mass).stable


def test_short_bearing_has_no_threshold_above_eps_0756():
    """docs/model.md §12: γ² = 0 near ε ≈ 0.756; above it the film is stable for any mass."""
    for eps, positive in ((0.74, True), (0.77, False)):
        _, _, Kd, Bd = ocvirk(eps, 45e-3, 90e-3 / 8, 0.1e-3, 1e-3, 1.0)
        assert (lund_threshold(Kd, Bd).whirl_squared > 0) is positive


@pytest.fixture(scope="module")
def short_problem():
    return FilmProblem(short_bearing())


@pytest.mark.parametrize("eps", [0.3, 0.5, 0.7])
def test_solver_critical_mass_matches_ocvirk(short_problem, eps):
    """The solver's own coefficients of the smooth L/D = 1/8 bearing vs Ocvirk's (measured: −1 %,
    −1 %, −5 % at ε = 0.3, 0.5, 0.7; Reynolds vs half-Sommerfeld cavitation)."""
    problem = short_problem
    g = problem.bearing.geometry
    w = omega(400.0)
    st = problem.solve(np.array([eps * g.clearance, 0.0]), w)
    assert st.success
    k, b = st.coefficients()
    W, _, Kd, Bd = ocvirk(eps, g.radius, g.length, g.clearance, problem.bearing.lubricant.viscosity, w)
    ref = lund_threshold(Kd * W / g.clearance, Bd * W / (g.clearance * w)).critical_mass
    assert lund_threshold(k, b).critical_mass == pytest.approx(ref, rel=LUND_MASS_RTOL)
