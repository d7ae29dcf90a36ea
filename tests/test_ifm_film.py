"""The film solve with the influence-coefficient bush (``bush.deformation = "ifm"``).

The operator itself (limits, Boussinesq, finite elements, reciprocity) is tested in
tests/test_deformation.py; here: the coupled solve keeps the guarantees of the Winkler path.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from solver import Bearing, FilmProblem, OperatingPoint, film_coefficients, solve_equilibrium, solve_point
from solver.deformation import constrained_layer_compliance

# The converged film obeys its discrete equations to the solver's tolerances (Reynolds 1e-6
# relative, forces 1e-4 relative; the paper's choice): checked against them, independently
# recomputed from the returned fields.
FORCE_RTOL = 1e-4
# The deformation h − h_r = A (p_h + p_c), recomputed with the operator, to this many σ: the
# Newton stops at 1e-6 σ on the non-local part (the local part is exact to 1e-9 C).
DEFORMATION_TOL_SIGMA = 1e-5
# Linearised vs finite-difference coefficients: within 2 % (the paper's check of Eq. 5–9).
FD_RTOL = 0.02
# A layer much thinner than a cell is a local (constrained) layer: the influence bush then has
# to reproduce a Winkler bush whose compliance is the constrained layer's. The kernel is not
# exactly local on the 160 × 41 grid (row sum 0.4 % below the self term at h = 0.2 mm), which
# the film quantities feel at the 1e-3 level: 2 % on ε, k_ξξ, b_ξξ.
THIN_LAYER_RTOL = 0.02


def _ifm(b: Bearing, **bush) -> Bearing:
    return b.with_(bush=dataclasses.replace(b.bush, deformation="ifm", **bush))


@pytest.fixture(scope="module")
def table3_ifm():
    b = _ifm(Bearing())
    pr = FilmProblem(b)
    eq, st = solve_equilibrium(b, OperatingPoint.from_rpm(2500.0, 400.0), problem=pr)
    return b, pr, eq, st


def test_complementarity_balance_and_deformation(table3_ifm):
    b, pr, eq, st = table3_ifm
    assert eq.success
    assert st.success
    assert st.p.min() >= 0.0  # Swift–Stieber: never a negative pressure
    assert np.all(st.p[:, 1:1 + pr.grid.unknown_rows][st.cavitated] == 0.0)
    total = st.film_force + st.contact_force + np.array([2500.0, 0.0])
    assert np.linalg.norm(total) / 2500.0 <= FORCE_RTOL
    # h − h_r is the bonded layer's response to the whole bore pressure, through the operator:
    # each node's load over its cell's width w (to the true groove edge), the self part α over
    # the full cell (FilmProblem.nonlocal_deformation)
    q = st.p + st.pc
    w = pr.grid.cell_width[:, None]
    assert np.any(w != 1.0)  # the default grooves put edges inside cells: the weights are tested
    u = pr.influence.apply(w * q) + pr.alpha * (1.0 - w) * q
    h_expected = pr.rigid_film(st.position) + u
    assert np.abs(st.h - h_expected).max() <= DEFORMATION_TOL_SIGMA * b.surface.roughness


def test_linearised_coefficients_match_finite_differences(table3_ifm):
    _, _, _, st = table3_ifm
    lin = film_coefficients(st, "linear")
    fd = film_coefficients(st, "fd")
    scale_k, scale_b = np.abs(fd.k).max(), np.abs(fd.b).max()
    assert np.abs(lin.k - fd.k).max() / scale_k < FD_RTOL
    assert np.abs(lin.b - fd.b).max() / scale_b < FD_RTOL


@pytest.mark.parametrize(("load", "rpm"), [(2500.0, 400.0), (4050.0, 100.0)])
def test_thin_layer_is_a_constrained_winkler_layer(load, rpm):
    E, nu, h = 200e6, 0.27, 0.2e-3
    base = Bearing()
    ifm = _ifm(base, modulus=E, poisson=nu, thickness=h)
    # Winkler's (1 − ν²) h / E' equal to the constrained layer's (1 + ν)(1 − 2ν) h / ((1 − ν) E)
    e_w = (1 - nu**2) * h / constrained_layer_compliance(E, nu, h)
    wink = base.with_(bush=dataclasses.replace(base.bush, modulus=e_w, poisson=nu, thickness=h,
                                               deformation="winkler"))
    op = OperatingPoint.from_rpm(load, rpm)
    ri, rw = solve_point(ifm, op), solve_point(wink, op)
    assert ri.equilibrium.eccentricity == pytest.approx(rw.equilibrium.eccentricity, rel=THIN_LAYER_RTOL)
    assert ri.coefficients.k[0, 0] == pytest.approx(rw.coefficients.k[0, 0], rel=THIN_LAYER_RTOL)
    assert ri.coefficients.b[0, 0] == pytest.approx(rw.coefficients.b[0, 0], rel=THIN_LAYER_RTOL)


def test_ifm_is_accepted_by_the_configuration():
    from wlbfmu.config import load_config

    b = load_config(overrides={"bush.deformation": "ifm"})
    assert b.bush.deformation == "ifm"
    assert FilmProblem(b).influence is not None


def test_stencil_matrix_is_the_stencil_product(table3_ifm):
    """The sparse B of the Newton–Krylov solve equals the stencil product it replaces (twins)."""
    from solver.film_ifm import _stencil_apply, _stencil_matrix

    _, pr, _, st = table3_ifm
    rng = np.random.default_rng(7)
    x = rng.standard_normal(st.h.shape)
    keep = ~st.cavitated
    direct = np.where(keep, _stencil_apply(pr, st.jh, st.factor * x), 0.0).ravel()
    sparse = _stencil_matrix(pr, st.jh, st.factor, keep) @ x.ravel()
    np.testing.assert_allclose(sparse, direct, rtol=1e-12, atol=1e-12 * np.abs(direct).max())


def test_stacked_gmres_meets_every_columns_tolerance(table3_ifm):
    """The coefficient solve's four right-hand sides share one GMRES (``two_block_solve``).

    Reference: the two-block system itself, each column's residual recomputed from the sparse L,
    the stencil matrix B and the influence operator; the columns differ in scale by two to three
    orders (position against velocity perturbations), so each must meet the tolerance on its own, not
    only their sum. And each column equals its own single-column solve to the tolerance.
    """
    from solver.film_ifm import _stencil_matrix, two_block_solve

    _, pr, _, st = table3_ifm
    g = pr.grid
    nt, rows, nu = g.n_theta, g.rows, g.unknown_rows
    rtol = 1e-7
    r_phi, r_psi = st._ifm_right_hand_sides()
    lu = spla.splu(st.jac, permc_spec="MMD_AT_PLUS_A")
    dp, ds, _, ok = two_block_solve(pr, lu, st.jh, st.factor, st.dpc, st.cavitated, r_phi, r_psi, rtol)
    assert ok
    scales = np.linalg.norm(r_phi, axis=0)
    assert scales.max() / scales.min() > 100.0  # the test means something only if they differ
    bmat = _stencil_matrix(pr, st.jh, st.factor, ~st.cavitated)
    for c in range(4):
        row1 = st.jac @ dp[:, c] + bmat @ ds[:, c] + r_phi[:, c]
        assert np.linalg.norm(row1) <= 1e-9 * np.linalg.norm(r_phi[:, c])  # direct: round-off
        pdp = np.zeros((nt, rows))
        pdp[:, 1:1 + nu] = dp[:, c].reshape(nt, nu)
        x = ds[:, c].reshape(nt, rows)
        row2 = (x - pr.nonlocal_deformation(st.factor * (pdp + st.dpc * x))
                + r_psi[:, c].reshape(nt, rows))
        # the Schur right-hand side GMRES saw for this column, the measure of its tolerance
        lphi = np.zeros((nt, rows))
        lphi[:, 1:1 + nu] = lu.solve(r_phi[:, c]).reshape(nt, nu)
        rhs = -r_psi[:, c].reshape(nt, rows) - pr.nonlocal_deformation(st.factor * lphi)
        assert np.linalg.norm(row2) <= rtol * np.linalg.norm(rhs), c
        single = two_block_solve(pr, lu, st.jh, st.factor, st.dpc, st.cavitated, r_phi[:, c:c + 1],
                                 r_psi[:, c:c + 1], rtol)
        np.testing.assert_allclose(ds[:, c], single[1][:, 0], rtol=0,
                                   atol=100 * rtol * np.abs(single[1][:, 0]).max())
