"""Kogut–Etsion asperity contact and the rough-surface integrals (docs/model.md §6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import Bearing, asperity_load, asperity_stiffness, build_contact_table
from solver.contact import AsperityModel, rough_surface_integrals, table_eval

from .helpers import axial_flux_profile

# Kogut & Etsion (2003) fits meet at the regime bounds only approximately; the jumps implied by
# their published constants are computed in the test from those constants (not from the code)
# and must be small: at most these (3.0 %, 2.1 %, 10.6 % in load; 2.2 %, 11.0 %, 12.7 % in stiffness).
KE_LOAD_JUMP_MAX = 0.11
KE_STIFFNESS_JUMP_MAX = 0.13
DERIV_RTOL = 1e-6  # central difference vs analytic stiffness inside one regime
FIELD_RTOL = 0.01  # contact stiffness vs numerical derivative of the load: quadrature and table error
QUADRATURE_RTOL = 1e-7  # 8 vs 24 Gauss points per σ/4 panel (the far tail, H = 5, sets it)
# Contact load per column, 8 vs 32 Gauss points per axial interval (docs/model.md §6): the
# steep tail of p_c(h) across an end cell.
SUBCELL_RTOL = 1e-4
# The profile integral against its trapezoid reference on 20 001 points (both ~1e-6 accurate).
PROFILE_RTOL = 1e-4
# Analytic derivative vs central differences at a step of 1e-5 (truncation ~1e-10, round-off ~1e-9).
DERIVATIVE_RTOL = 1e-6
TABLE_VALUE_RTOL = 1e-6  # cubic Hermite on a 0.01σ grid: O(Δ⁴) in the value
TABLE_SLOPE_RTOL = 1e-3  # its derivative, and linear interpolation of k: O(Δ²)


@pytest.fixture(scope="module")
def model():
    return AsperityModel.from_bearing(Bearing())


def test_constants_follow_kogut_etsion(model):
    b = Bearing()
    K = 0.454 + 0.41 * b.bush.poisson
    Ec = 1 / ((1 - 0.27**2) / 2.32e9 + (1 - 0.3**2) / 210e9)
    wc = (math.pi * K * b.bush.hardness / (2 * Ec)) ** 2 * 20e-6
    assert model.critical_interference == pytest.approx(wc)
    # P_c is the Hertz load at ω_c (definition of the critical interference)
    hertz = 4 / 3 * Ec * math.sqrt(20e-6) * model.critical_interference**1.5
    assert model.critical_load == pytest.approx(hertz, rel=1e-12)


def test_elastic_range_is_hertz(model):
    w = np.linspace(0.01, 0.99, 7) * model.critical_interference
    hertz = 4 / 3 * model.modulus * math.sqrt(model.radius) * w**1.5
    np.testing.assert_allclose(asperity_load(w, model), hertz, rtol=1e-14)


def _ke_jumps(K: float, bound: float) -> tuple[float, float]:
    """Relative load and stiffness jumps of KE's fits at a bound, from their constants alone.

    Loads in units of P_c and stiffnesses in units of P_c/ω_c, x = ω/ω_c; the plastic law
    2πβHω equals (3/K) x P_c since P_c/ω_c = (2/3)πKHβ.
    """
    laws = {  # (load below, load above, stiffness below, stiffness above)
        1.0: (1.0, 1.03, 1.5, 1.03 * 1.425),
        6.0: (1.03 * 6**1.425, 1.40 * 6**1.263, 1.03 * 1.425 * 6**0.425, 1.40 * 1.263 * 6**0.263),
        110.0: (1.40 * 110**1.263, 3 / K * 110, 1.40 * 1.263 * 110**0.263, 3 / K),
    }
    lb, la, kb, ka = laws[bound]
    return la / lb - 1.0, ka / kb - 1.0


@pytest.mark.parametrize("bound", [1.0, 6.0, 110.0])
def test_load_and_stiffness_nearly_continuous_at_bounds(model, bound):
    wc = model.critical_interference
    lo, hi = bound * wc * (1 - 1e-12), bound * wc * (1 + 1e-12)
    pl, ph = asperity_load(np.array([lo, hi]), model)
    kl, kh = asperity_stiffness(np.array([lo, hi]), model)
    load_jump, stiff_jump = _ke_jumps(model.k_factor, bound)
    assert ph / pl - 1 == pytest.approx(load_jump, abs=1e-9)
    assert kh / kl - 1 == pytest.approx(stiff_jump, abs=1e-9)
    assert abs(load_jump) < KE_LOAD_JUMP_MAX
    assert abs(stiff_jump) < KE_STIFFNESS_JUMP_MAX


@pytest.mark.parametrize("x", [0.3, 0.9, 1.5, 4.0, 8.0, 50.0, 100.0, 200.0])
def test_stiffness_is_derivative_of_load(model, x):
    w = x * model.critical_interference
    d = 1e-6 * w
    fd = (asperity_load(w + d, model) - asperity_load(w - d, model)) / (2 * d)
    assert float(asperity_stiffness(w, model)) == pytest.approx(float(fd), rel=DERIV_RTOL)


def test_rough_surface_stiffness_is_derivative_of_pressure():
    """Eq. 18 stiffness vs −dp_c/dh by central differences of the quadrature, H = −1 … 3.

    At deeper interference the KE load jumps (10.6 % at 110 ω_c ≈ 4σ) make −dp_c/dh exceed the
    Eq. 18 integral: 2 % at H = −2, 14 % at H = −4 (reported in docs/validation.md).
    """
    b = Bearing()
    m = AsperityModel.from_bearing(b)
    s = b.surface.roughness
    H = np.array([-1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0])
    d = 1e-4 * s
    p_hi, _, _ = rough_surface_integrals(H * s + d, m, s, b.surface.asperity_density)
    p_lo, _, _ = rough_surface_integrals(H * s - d, m, s, b.surface.asperity_density)
    _, dp, k = rough_surface_integrals(H * s, m, s, b.surface.asperity_density)
    fd = -(p_hi - p_lo) / (2 * d)
    np.testing.assert_allclose(k, fd, rtol=FIELD_RTOL)
    np.testing.assert_allclose(-dp, fd, rtol=1e-6)  # the exact derivative kept for Newton


def test_quadrature_converged():
    b = Bearing()
    m = AsperityModel.from_bearing(b)
    s = b.surface.roughness
    h = np.array([-3.0, 0.0, 2.0, 5.0]) * s
    a = rough_surface_integrals(h, m, s, b.surface.asperity_density, n_gauss=8)
    c = rough_surface_integrals(h, m, s, b.surface.asperity_density, n_gauss=24)
    for x, y in zip(a, c, strict=True):
        np.testing.assert_allclose(x, y, rtol=QUADRATURE_RTOL)


def test_table_interpolation_matches_quadrature():
    b = Bearing()
    t = build_contact_table(b)
    s = b.surface.roughness
    rng = np.random.default_rng(7)
    h = rng.uniform(-6, 5, 50) * s
    p, dp, k = table_eval(t, h)
    pq, dpq, kq = rough_surface_integrals(h, AsperityModel.from_bearing(b), s, b.surface.asperity_density)
    np.testing.assert_allclose(p, pq, rtol=TABLE_VALUE_RTOL)
    np.testing.assert_allclose(dp, dpq, rtol=TABLE_SLOPE_RTOL)
    np.testing.assert_allclose(k, kq, rtol=TABLE_SLOPE_RTOL)


def _profile_columns(pr, h, points: int, shift: float = 0.0, which: int = 0) -> np.ndarray:
    """∫ f dy per θ column, written here from the definition, independently of the solver's
    vectorised quadrature: in each axial interval, the mean of f over the segment [h_l, h_r]
    weighted by the axial conductance φ_p h³ of the unshifted film (the axial-flux profile),
    f evaluated at the film minus ``shift``, ``points`` Gauss–Legendre points."""
    from solver.flow_factors import pressure_factor

    x, w = np.polynomial.legendre.leggauss(points)
    t, w = 0.5 * (x + 1.0), 0.5 * w
    g = pr.grid
    cols = np.zeros(g.n_theta)
    for j in range(g.rows - 1):
        num, den = np.zeros(g.n_theta), np.zeros(g.n_theta)
        for tk, wk in zip(t, w, strict=True):
            hq = (1 - tk) * h[:, j] + tk * h[:, j + 1]
            hc = np.maximum(hq, pr.h_floor)
            weight = pressure_factor(hc / pr.sigma)[0] * hc**3
            num += wk * weight * table_eval(pr.table, hq - shift)[which]
            den += wk * weight
        cols += g.dy * num / den
    return 2.0 * cols if g.mirror else cols


def test_bore_contact_stiffness_is_derivative_of_contact_load(table3_equilibrium):
    """k_c (Eq. 16: local stiffness over the bore) vs −dW_c/dδ for a uniform approach δ of the
    film's profile (the profile held: k_c is the local stiffness summed over the film as it is)."""
    _, st = table3_equilibrium
    pr = st.problem
    scale = pr.bearing.geometry.radius * 2 * math.pi / pr.grid.n_theta

    def load(delta: float) -> float:
        return float(scale * np.dot(pr.grid.cell_width, _profile_columns(pr, st.h, 8, delta)))

    d = 1e-4 * pr.bearing.surface.roughness
    fd = (load(d) - load(-d)) / (2 * d)
    assert st.contact_stiffness() == pytest.approx(fd, rel=FIELD_RTOL)
    assert st.contact_stiffness() > 0


def test_contact_load_derivative_is_exact(table3_equilibrium):
    """The contact force's derivative along a film change (the Newton Jacobian's contact part,
    profile weights included) against central differences of the contact force itself."""
    _, st = table3_equilibrium
    pr = st.problem
    rng = np.random.default_rng(3)
    dh = rng.uniform(0.5, 1.5, st.h.shape) * pr.bearing.surface.roughness
    e = 1e-5
    fd = (pr.contact_force(st.h + e * dh) - pr.contact_force(st.h - e * dh)) / (2 * e)
    np.testing.assert_allclose(pr.contact_force(st.h, dh), fd, rtol=DERIVATIVE_RTOL, atol=0.0)


def test_contact_profile_follows_the_axial_flux(default_problem):
    """Inside an axial interval the film follows the 1-D axial-flux profile of the local bush.

    Reference (independent of the quadrature): with dh = α dp and a constant flux
    q = −φ_p h³/(12 η) ∂p/∂y, Φ(h) = ∫ φ_p h³ dh is linear in y. Φ by the trapezoid rule on
    20 001 gaps, inverted by interpolation, and ∫ p_c(h(y)) dy by the trapezoid rule on 20 001
    points of y, for an end interval whose film rises from 1.5 σ to 3.3 σ (the 4050 N lift-off).
    """
    pr = default_problem
    s = pr.bearing.surface.roughness
    hl, hr = 1.5 * s, 3.3 * s
    h = np.full((pr.grid.n_theta, pr.grid.rows), hr)
    h[:, 0] = hl
    cols = pr.contact_columns(h, 0)
    fac = 2.0 if pr.grid.mirror else 1.0
    first = cols[0] / (fac * pr.grid.dy) - (pr.grid.rows - 2) * table_eval(pr.table, np.array(hr))[0]
    y, hy = axial_flux_profile(hl, hr, s)
    ref = np.trapezoid(table_eval(pr.table, hy)[0], y)
    assert first == pytest.approx(ref, rel=PROFILE_RTOL)
    # and it is far from the straight line in y it replaces (the reason for it)
    straight = np.trapezoid(table_eval(pr.table, hl + y * (hr - hl))[0], y)
    assert abs(straight / ref - 1.0) > 10 * PROFILE_RTOL


@pytest.mark.parametrize(("load", "rpm"), [(2500.0, 400.0), (4050.0, 1150.0)])
def test_contact_load_sub_cell_quadrature_is_converged(default_problem, load, rpm):
    """The contact integrals' 8 points per axial interval against 32, at the Table 3 point and
    near the 4050 N lift-off, where the last contact sits in the end cells."""
    from solver import OperatingPoint, solve_equilibrium
    from solver.reynolds import CONTACT_GAUSS_POINTS

    _, st = solve_equilibrium(default_problem.bearing, OperatingPoint.from_rpm(load, rpm),
                              problem=default_problem)
    ours = default_problem.contact_columns(st.h, 0)
    assert CONTACT_GAUSS_POINTS == 8
    np.testing.assert_allclose(ours, _profile_columns(default_problem, st.h, 8), rtol=1e-12, atol=0.0)
    ref = _profile_columns(default_problem, st.h, 32)
    assert np.sum(ours) == pytest.approx(np.sum(ref), rel=SUBCELL_RTOL)
    # and the node quadrature it replaced is far off there (the reason for it)
    nodal = default_problem.grid.weights @ table_eval(default_problem.table, st.h)[0].T
    assert abs(np.sum(nodal) / np.sum(ref) - 1.0) > 10 * SUBCELL_RTOL


def test_smooth_surface_has_no_contact():
    from solver import Surface

    t = build_contact_table(Bearing(surface=Surface(roughness=0.0)))
    assert not t.active
    p, dp, k = table_eval(t, np.array([-1e-6, 0.0, 1e-6]))
    assert not np.any(p)
    assert not np.any(dp)
    assert not np.any(k)
