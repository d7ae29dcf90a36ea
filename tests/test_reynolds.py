"""Film solve: complementarity, invariants of docs/model.md §2, convergence data."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from solver import (
    Bearing,
    Bush,
    FilmProblem,
    Grid,
    Grooves,
    OperatingPoint,
    ReynoldsConvergenceError,
    solve_equilibrium,
    solve_film,
)
from solver.reynolds import assemble_numpy

from .helpers import TABLE3_LOAD, TABLE3_RPM, omega, short_bearing

RESIDUAL_TOL = 1e-6  # docs/model.md §1: Reynolds tolerance (relative to the source terms)
FORCE_TOL = 1e-4  # docs/model.md §1: force balance, relative to W
# A half-cell shift of the grid re-samples the groove edges (a 10.5° groove spans 4.7 cells):
# a discretisation-size change. Measured: ε 0.3 %, φ 0.66° (the journal centre moves 1.1 % of C),
# k_ξξ 1 %.
GRID_SHIFT_RTOL = 0.01
GRID_SHIFT_POSITION_TOL = 0.02  # of C
GRID_SHIFT_K_RTOL = 0.03
PSOR_RTOL = 1e-6  # projected SOR run to 1e-12 vs the active-set Newton


def _residual(st):
    """Discrete Reynolds residual at the solution, from the NumPy twin of the assembly."""
    pr = st.problem
    g = pr.grid
    f = st.factor
    R, diag, _, _, _, src, _ = assemble_numpy(pr, st.p, st.h, pr.alpha * f, -g.cos[:, None] * f,
                                       -g.sin[:, None] * f, st.speed, st.velocity)
    return R, diag, src


def test_complementarity_at_table3_point(table3_equilibrium):
    _, st = table3_equilibrium
    nu = st.problem.grid.unknown_rows
    p = st.p[:, 1:1 + nu]
    R, _, src = _residual(st)
    scale = src.max()
    assert np.all(st.p >= 0.0)
    full = p > 0
    assert full.any()
    assert (~full).any()  # the film ruptures somewhere
    assert np.abs(R[full]).max() <= RESIDUAL_TOL * scale
    # ruptured nodes: the film cannot fill, the net outflow is non-negative
    assert R[~full].min() >= -RESIDUAL_TOL * scale


def test_psor_agrees_with_active_set_newton():
    """Independent complementarity solver (projected SOR) on a coarse rigid smooth bearing."""
    b = short_bearing(n_theta=24, n_axial=7)
    pr = FilmProblem(b)
    w = omega(1000.0)
    e = np.array([0.6e-4, 0.2e-4])
    st = pr.solve(e, w)
    assert st.success
    g = pr.grid
    nt, nu = g.n_theta, g.unknown_rows
    zero = np.zeros((nt, g.rows))
    h = pr.rigid_film(e)
    R0, _, J, *_ = assemble_numpy(pr, zero, h, zero, zero, zero, w)
    # rigid: R(p) = A p + R0 with A from the five-point J (constant)
    idx = lambda i, j: (i % nt) * nu + j  # noqa: E731
    A = np.zeros((nt * nu, nt * nu))
    for i in range(nt):
        for j in range(nu):
            r = idx(i, j)
            A[r, r] += J[i, j, 0]
            A[r, idx(i + 1, j)] += J[i, j, 1]
            A[r, idx(i - 1, j)] += J[i, j, 2]
            if j + 1 < nu:
                A[r, idx(i, j + 1)] += J[i, j, 3]
            elif g.mirror:
                pass  # mirrored north already folded into S by the assembly
            if j > 0:
                A[r, idx(i, j - 1)] += J[i, j, 4]
    b_vec = -R0.ravel()
    x = np.zeros(nt * nu)
    for _ in range(20000):
        x_old = x.copy()
        for r in range(nt * nu):
            x[r] = max(0.0, x[r] + 1.6 * (b_vec[r] - A[r] @ x) / A[r, r])
        if np.abs(x - x_old).max() <= 1e-13 * np.abs(x).max():
            break
    np.testing.assert_allclose(st.p[:, 1:1 + nu].ravel(), x, rtol=0, atol=PSOR_RTOL * x.max())


def test_zero_speed_gives_zero_film_force(default_bearing, default_problem):
    sol = solve_film(default_bearing, [0.8e-4, 0.1e-4], 0.0, problem=default_problem)
    assert sol.success
    assert not np.any(sol.p_h)
    np.testing.assert_array_equal(sol.film_force, 0.0)


def test_equilibrium_forces_oppose_load(table3_equilibrium):
    eq, _ = table3_equilibrium
    total = eq.film.film_force + eq.film.contact_force
    np.testing.assert_allclose(total, [-TABLE3_LOAD, 0.0], rtol=0, atol=FORCE_TOL * TABLE3_LOAD)
    assert eq.film.film_force[0] < 0  # the film pushes the journal up, against W
    assert eq.success
    assert eq.residual <= FORCE_TOL


def test_reversed_rotation_mirrors_attitude(default_bearing, default_problem, table3_equilibrium):
    eq, _ = table3_equilibrium
    rev, _ = solve_equilibrium(default_bearing, OperatingPoint.from_rpm(TABLE3_LOAD, -TABLE3_RPM),
                               problem=default_problem)
    assert eq.attitude > 0
    assert rev.attitude == pytest.approx(-eq.attitude, abs=1e-6)
    assert rev.eccentricity == pytest.approx(eq.eccentricity, rel=1e-6)


def test_result_independent_of_grid_start_angle(table3_equilibrium):
    eq, st = table3_equilibrium
    half_cell = math.pi / Grid().n_theta
    b = Bearing(grid=Grid(theta_start=half_cell))
    pr = FilmProblem(b)
    eq2, st2 = solve_equilibrium(b, OperatingPoint.from_rpm(TABLE3_LOAD, TABLE3_RPM), problem=pr)
    assert eq2.eccentricity == pytest.approx(eq.eccentricity, rel=GRID_SHIFT_RTOL)
    C = b.geometry.clearance
    assert np.linalg.norm(eq2.position - eq.position) <= GRID_SHIFT_POSITION_TOL * C
    k1, _ = st.coefficients()
    k2, _ = st2.coefficients()
    assert k2[0, 0] == pytest.approx(k1[0, 0], rel=GRID_SHIFT_K_RTOL)


def test_mid_plane_symmetry_is_exact():
    """Half-width solve (odd n_axial) equals the full-width solve of the same grid."""
    op = OperatingPoint.from_rpm(TABLE3_LOAD, TABLE3_RPM)
    half = Bearing(grid=Grid(64, 21))
    full = Bearing(grid=Grid(64, 21, symmetry=False))
    e1, s1 = solve_equilibrium(half, op)
    e2, s2 = solve_equilibrium(full, op)
    np.testing.assert_allclose(e1.film.p_h, e2.film.p_h, rtol=0, atol=1e-7 * e2.film.p_h.max())
    np.testing.assert_allclose(s1.coefficients()[0], s2.coefficients()[0], rtol=1e-6)


def test_unconverged_solve_is_flagged_and_raised(default_bearing, default_problem):
    st = default_problem.solve([0.9e-4, 0.1e-4], omega(400.0), max_iterations=1)
    assert not st.success
    assert st.iterations == 1
    assert st.residual > RESIDUAL_TOL
    tight = Bearing(tolerances=default_bearing.tolerances.__class__(max_reynolds_iterations=1))
    with pytest.raises(ReynoldsConvergenceError) as info:
        solve_film(tight, [0.9e-4, 0.1e-4], omega(400.0))
    assert info.value.iterations == 1
    assert info.value.reached is not None
    assert not info.value.reached.success


LOOSE_TOL = 1e-2  # the widest Reynolds tolerance a configuration accepts (tolerances.reynolds)
LOOSE_FORCE_RTOL = 0.05  # a success at 1e-2 must still give the film force of a tight solve


@pytest.mark.parametrize("deformation", ["winkler", "ifm"])
def test_loose_tolerance_never_passes_negative_pressures(deformation):
    """Next to the contact (64 × 15, e = (1.05, 0.2) C) the film is below its gap floor and a
    node's conductance is ~1e-12 of the source scale: a free node at −5 MPa used to sit inside a
    1e-2 residual and the solve said success, with a film force a third of the tight solve's.
    Now p ≥ 0 at either tolerance.

    Whether the loose solve's success there agrees with a tight solve cannot be checked at that
    point: from the cold start the tight solve does not converge there, nor at 10 of the 11
    positions around it (e/C = 0.98–1.05 × 0.1–0.3, before and after the upwind content of
    floored faces; docs/validation.md §5). It is checked at the one where it does, (0.98, 0.1) C."""
    b = Bearing(grid=Grid(64, 15), bush=Bush(deformation=deformation))
    pr = FilmProblem(b)
    C = b.geometry.clearance
    for tol in (LOOSE_TOL, None):
        assert pr.solve((1.05 * C, 0.2 * C), 40.0, tol=tol).p.min() >= 0.0
    loose = pr.solve((0.98 * C, 0.1 * C), 40.0, tol=LOOSE_TOL)
    tight = pr.solve((0.98 * C, 0.1 * C), 40.0)
    assert loose.success
    assert tight.success
    assert np.linalg.norm(loose.film_force) == pytest.approx(
        np.linalg.norm(tight.film_force), rel=LOOSE_FORCE_RTOL)


PETROFF_RTOL = 1e-6  # concentric smooth film: uniform h = C, no pressure, exact on any grid


def test_viscous_friction_is_petroff_when_concentric():
    """Petroff: F = η ω R / C · 2π R L for the concentric journal (no pressure gradient)."""
    from .helpers import short_bearing

    b = short_bearing()
    g = b.geometry
    st = FilmProblem(b).solve(np.array([1e-9, 0.0]), 100.0)
    ref = b.lubricant.viscosity * 100.0 * g.radius / g.clearance * 2 * np.pi * g.radius * g.length
    assert st.viscous_friction() == pytest.approx(ref, rel=PETROFF_RTOL)


# A groove bottom 2 mm deep shears the water 2000 times less than a 1 µm land film, and the
# pressure is uniform across it: its depth may move the friction by well under 1 % (measured
# 0.4 % from 2 to 4 mm at 4050 N, 400 r/min); a central difference across the groove edge, times
# the depth, had put −1.4 N of Poiseuille shear in the grooves, more than the total.
GROOVE_FRICTION_RTOL = 0.01


def test_viscous_friction_does_not_depend_on_the_groove_depth():
    """4050 N, 400 r/min (heavy mixed): the film friction with 2 mm and 4 mm deep grooves."""
    out = []
    for depth in (2.0e-3, 4.0e-3):
        b = Bearing(grooves=Grooves(depth=depth))
        _, st = solve_equilibrium(b, OperatingPoint.from_rpm(4050.0, 400.0))
        out.append(st.viscous_friction())
    assert out[0] > 0.0
    assert out[1] == pytest.approx(out[0], rel=GROOVE_FRICTION_RTOL)


# The ordered factorisation eliminates in the same order as SuperLU's own MMD_AT_PLUS_A, so
# the two agree to round-off (measured 5e-16 relative on the Table 3 Jacobian).
ORDERED_LU_RTOL = 1e-12


@pytest.mark.parametrize("deformation", ["winkler", "ifm"])
def test_ordered_lu_is_superlus_minimum_degree_factorisation(deformation, table3_equilibrium):
    """Reference: ``scipy.sparse.linalg.splu(A, permc_spec="MMD_AT_PLUS_A")`` on the same matrix.

    Same fill (the order computed once from the pattern is the one SuperLU computes from the
    matrix), the same solution of one and of four right-hand sides, and the order the same for
    a Jacobian of another point (it depends on the pattern only).
    """
    import scipy.sparse.linalg as spla

    eq, st = table3_equilibrium
    bearing = st.problem.bearing
    bearing = bearing.with_(bush=dataclasses.replace(bearing.bush, deformation=deformation))
    pr = FilmProblem(bearing)
    heavy = pr.solve(np.array([1.02, 0.1]) * bearing.geometry.clearance, omega(100.0))
    for state in (pr.solve(eq.position, omega(TABLE3_RPM)), heavy):
        A = state.jac
        ref = spla.splu(A, permc_spec="MMD_AT_PLUS_A")
        lu = pr.factorise(A)
        assert lu.lu.L.nnz + lu.lu.U.nnz == ref.L.nnz + ref.U.nnz
        b = np.random.default_rng(3).standard_normal((A.shape[0], 4))
        x_ref = ref.solve(b)
        np.testing.assert_allclose(lu.solve(b), x_ref, rtol=0, atol=ORDERED_LU_RTOL * np.abs(x_ref).max())
        np.testing.assert_allclose(lu.solve(b[:, 1]), x_ref[:, 1], rtol=0,
                                   atol=ORDERED_LU_RTOL * np.abs(x_ref).max())


# Couette content along θ over land held at the gap floor: there the Poiseuille conductance is
# the floor's, far below the Couette transport across a cell, so mass conservation makes c vary
# smoothly along θ (a ramp after each groove). Against the mean of its two neighbours, over the
# interior floored nodes: measured 3.1 % at most, 1.5 % at the 90th percentile. The central
# content of the faces had left odd and even nodes decoupled: 61 % and 28 %, and the film solve
# stalling.
FLOORED_CONTENT_MAX = 0.10
FLOORED_CONTENT_P90 = 0.05


def test_land_at_the_gap_floor_carries_a_smooth_couette_content():
    """The rig at 0.2 MPa, 110 r/min, at the dry contact's position: most of the loaded land is
    below the gap floor. Every floored node's content c against the mean of its two floored
    neighbours (the odd–even mode a central scheme leaves free); end rows and the partial cells
    at groove edges excluded."""
    from solver import _film_jit as fj
    from solver import flow_factors as ff
    from solver.start import dry_contact_guess
    from wlbfmu.config import load_config

    bearing = load_config(preset="rig")
    pr = FilmProblem(bearing)
    load = 0.2e6 * 2.0 * bearing.geometry.radius * bearing.geometry.length
    x, s0 = dry_contact_guess(pr, load)[:2]
    st = pr.solve(x, omega(110.0), s0=s0)
    assert st.success
    floored = ff.floor_share(st.h, pr.h_floor)[0] == 1.0
    whole = pr.grid.cell_width == 1.0
    floored &= whole[:, None]
    triple = floored & np.roll(floored, 1, axis=0) & np.roll(floored, -1, axis=0)
    triple[:, 0] = False  # the end row: p = 0 held there
    assert np.count_nonzero(triple) > 300
    c = np.array([fj.node_content(h, pr.h_floor, pr.sigma, True)[0] for h in st.h.ravel()])
    c = c.reshape(st.h.shape)
    odd_even = np.abs(c - 0.5 * (np.roll(c, 1, axis=0) + np.roll(c, -1, axis=0)))[triple]
    rel = odd_even / np.abs(c[triple])
    assert np.max(rel) <= FLOORED_CONTENT_MAX
    assert np.percentile(rel, 90) <= FLOORED_CONTENT_P90
