"""Sub-cell quadrature of the film: the lands' true width in θ, the axial-flux profile in y.

Two discretisation details that decide the heavy mixed point's mesh convergence
(docs/validation.md §3, 8000 N, 100 r/min, 40 % of the load on the asperities):

- each node's cell reaches the true groove edge (``FilmGrid.cell_width``), in the cell balance
  and in the θ quadratures, so that a land keeps its width whatever the grid;
- the film force's axial integral follows the film's axial-flux profile inside each interval
  (``FilmProblem.film_columns``), as the contact integrals do.

References: the groove geometry (Table 1: count × width of the grooves), the profile built
independently from the 1-D axial flux, central differences, and the finer grid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver import Bearing, Bush, Grid, OperatingPoint, solve_point
from solver.geometry import make_grid

from .helpers import axial_flux_profile

# Land widths are sums of face shares: exact to round-off.
WIDTH_ATOL = 1e-12
# The profile integral against the profile built by 20 001-point trapezoid rules (their error).
PROFILE_RTOL = 1e-4
# Directional derivative against central differences of step 1e-5 (O(step²) and round-off).
DERIVATIVE_RTOL = 1e-6
# The required mesh criterion of the film force and k_ξξ (docs/validation.md §3).
MESH_RTOL = 0.01


@pytest.mark.parametrize("n_theta", [64, 160, 173, 320, 640])
def test_cell_widths_keep_the_lands_true_width(n_theta):
    """Σ over land nodes of the cell width is the land angle 2π − count · width, on any grid;
    a node's own value (1/2 of each face interval) missed up to half a cell at every edge."""
    b = Bearing(grid=Grid(n_theta, 41))
    g = make_grid(b)
    dth = 2.0 * math.pi / n_theta
    land = g.groove == 0.0
    true_land = 2.0 * math.pi - b.grooves.count * b.grooves.width
    assert np.sum(g.cell_width[land]) * dth == pytest.approx(true_land, abs=WIDTH_ATOL)
    assert np.sum(g.cell_width) == pytest.approx(n_theta, abs=WIDTH_ATOL)
    assert np.all(g.cell_width > 0.0)


def test_film_columns_are_the_trapezoid_on_a_rigid_film(default_problem):
    """With the film constant along y (a rigid bush) the profile is the straight line and the
    axial integral is the trapezoid rule of the grid's weights."""
    pr = default_problem
    rng = np.random.default_rng(11)
    p = rng.uniform(0.0, 1e6, (pr.grid.n_theta, pr.grid.rows))
    p[:, 0] = 0.0
    h = np.repeat(rng.uniform(1e-6, 1e-4, (pr.grid.n_theta, 1)), pr.grid.rows, axis=1)
    np.testing.assert_allclose(pr.film_columns(p, h), p @ pr.grid.weights, rtol=1e-12, atol=0.0)


@pytest.fixture(scope="module")
def winkler_problem():
    """The default bearing with the local (Winkler) bush, the one the film's profile assumes."""
    from solver import FilmProblem

    return FilmProblem(Bearing(bush=Bush(deformation="winkler")))


def test_pressure_profile_follows_the_axial_flux(winkler_problem):
    """In an end interval where the film rises from 1.5 σ to 3.3 σ (the 4050 N lift-off), the
    pressure follows the film as the local bush and the constant axial flux make it (the
    influence bush keeps the trapezoid rule: ``FilmProblem.film_columns``).

    Reference (independent of the quadrature): Φ(h) = ∫ φ_p h³ dh by the trapezoid rule on
    20 001 gaps, linear in y, inverted by interpolation; p = (h − h_l)/α from dh = α dp; ∫ p dy by
    the trapezoid rule on 20 001 points of y.
    """
    pr = winkler_problem
    s = pr.bearing.surface.roughness
    hl, hr = 1.5 * s, 3.3 * s
    alpha = pr.alpha
    pr_end = (hr - hl) / alpha
    h = np.full((pr.grid.n_theta, pr.grid.rows), hr)
    h[:, 0] = hl
    p = np.full_like(h, pr_end)
    p[:, 0] = 0.0
    cols = pr.film_columns(p, h)
    fac = 2.0 if pr.grid.mirror else 1.0
    first = cols[0] / (fac * pr.grid.dy) - (pr.grid.rows - 2) * pr_end
    y, hy = axial_flux_profile(hl, hr, s)
    ref = np.trapezoid((hy - hl) / alpha, y)
    assert first == pytest.approx(ref, rel=PROFILE_RTOL)
    # and the trapezoid rule it replaces is far off there (the reason for it)
    assert abs(0.5 * pr_end / ref - 1.0) > 10 * PROFILE_RTOL


def test_film_force_derivative_is_exact(table3_equilibrium, winkler_problem):
    """The film force's derivative along a pressure and film change (coefficients and the
    Newton Jacobian), profile weights included (the local bush's film at the Table 3 position),
    against central differences of the force."""
    eq, _ = table3_equilibrium
    pr = winkler_problem
    st = pr.solve(eq.position, OperatingPoint.from_rpm(2500.0, 400.0).speed)
    assert st.success
    rng = np.random.default_rng(5)
    dp = rng.uniform(0.5, 1.5, st.p.shape) * 1e5
    dp[:, 0] = 0.0
    dh = rng.uniform(0.5, 1.5, st.h.shape) * pr.bearing.surface.roughness
    e = 1e-5

    def force(k: float) -> np.ndarray:
        return pr.bore_force(pr.film_columns(st.p + k * dp, st.h + k * dh))

    fd = (force(e) - force(-e)) / (2 * e)
    np.testing.assert_allclose(st._film_force_change(dp, dh), fd, rtol=DERIVATIVE_RTOL, atol=0.0)


@pytest.mark.slow
def test_heavy_point_converges_along_the_axis():
    """8000 N, 100 r/min: film force and k_ξξ on 41 axial nodes within 1 % of 161 (the default
    160 circumferential nodes). Measured 0.16 % and 0.50 %; with the trapezoid rule in y they
    were 0.6 % and 2.0 % (docs/validation.md §3)."""
    op = OperatingPoint.from_rpm(8000.0, 100.0)
    out = []
    for n_axial in (41, 161):
        r = solve_point(Bearing(grid=Grid(160, n_axial), bush=Bush(deformation="winkler")), op)
        out.append((np.linalg.norm(r.equilibrium.film.film_force), r.coefficients.k[0, 0]))
    (f41, k41), (f161, k161) = out
    assert f41 == pytest.approx(f161, rel=MESH_RTOL)
    assert k41 == pytest.approx(k161, rel=MESH_RTOL)
