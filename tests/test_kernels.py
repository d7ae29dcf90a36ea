"""Numba kernels against their pure-NumPy twins."""

from __future__ import annotations

import numpy as np
import pytest

from solver import Bearing, FilmProblem, Grid, OperatingPoint, Surface, solve_equilibrium
from solver import _film_jit as fj
from solver import flow_factors as ff
from solver.contact import local_film, local_film_numpy
from solver.film_ifm import _stencil_apply
from solver.reynolds import assemble_numpy

from .helpers import omega, short_bearing

TWIN_RTOL = 1e-12  # same arithmetic in a different order: agreement to round-off
SEED = 20261213
SLOPE_RTOL = 1e-10  # Jh against the difference of two assemblies: |Jh| · 1 m/Pa dwarfs J, no cancellation
FD_RTOL = 1e-7  # central differences of step 1e-6 on an O(1) smooth law: error ~1e-12 + round-off


def test_flow_factor_scalars_match_numpy():
    H = np.concatenate([np.linspace(-2, 8, 401), [0.0, 3.0, 5.0, 50.0, 2000.0]])
    for h in H:
        v, d = fj.contact_factor(h)
        vn, dn = ff.contact_factor(np.array(h))
        assert (v, d) == pytest.approx((float(vn), float(dn)), rel=TWIN_RTOL, abs=1e-15)
        assert fj.mean_gap(h) == pytest.approx(float(ff.mean_gap(np.array(h))), rel=TWIN_RTOL, abs=1e-15)
        if h > 0:
            v, d = fj.shear_factor(h)
            vn, dn = ff.shear_factor(np.array(h))
            assert (v, d) == pytest.approx((float(vn), float(dn)), rel=TWIN_RTOL, abs=1e-300)


# The gap floor's blend (GAP_FLOOR_BLEND): a central difference of step 1e-6 h_f on a C¹ quadratic
# join; its second derivative jumps at the blend's ends, so the error there is O(step), 1e-6.
FLOOR_FD_RTOL = 1e-5


@pytest.mark.parametrize("rough", [True, False])
def test_face_conductance_floor_is_c1_and_matches_its_twin(rough):
    """Kernel against the NumPy twin across the floor's blend, and the slope against finite
    differences of the value (the slope is continuous: no jump at h_f or at the blend's ends)."""
    from solver.constants import GAP_FLOOR_BLEND

    hf, sigma, k = 0.5e-6, 1e-6, 1.0 / 12e-3
    b = GAP_FLOOR_BLEND
    h = hf * np.concatenate([np.linspace(0.5, 1.5, 201), [1 - b, 1 + b, 1.0, 2.0]])
    step = 1e-6 * hf
    scale = fj.face_conductance((1 + b) * hf, hf, sigma, k, rough)[1]  # the slope's size
    for x in h:
        g, dg = fj.face_conductance(x, hf, sigma, k, rough)
        gn, dgn = ff.poiseuille_content(np.array(x), hf, sigma, rough)
        assert (g, dg) == pytest.approx((float(gn) * k, float(dgn) * k), rel=TWIN_RTOL, abs=1e-300)
        up = fj.face_conductance(x + step, hf, sigma, k, rough)[0]
        down = fj.face_conductance(x - step, hf, sigma, k, rough)[0]
        assert dg == pytest.approx((up - down) / (2 * step), rel=FLOOR_FD_RTOL, abs=FLOOR_FD_RTOL * scale)
    # held at the floor below the blend, the gap itself above it: φ_p(h/σ) h³/(12 η) at h = 2 h_f
    low = fj.face_conductance(0.5 * hf, hf, sigma, k, rough)
    assert low[1] == 0.0
    assert fj.face_conductance(hf, hf, sigma, k, rough)[0] > low[0]
    phi = float(ff.pressure_factor(np.array(2 * hf / sigma))[0]) if rough else 1.0
    assert fj.face_conductance(2 * hf, hf, sigma, k, rough)[0] == pytest.approx(
        phi * (2 * hf) ** 3 * k, rel=TWIN_RTOL, abs=0.0)


@pytest.mark.parametrize("a", [0.5, 0.0, 1.0 / 3.0, 0.8, 1.0])
def test_series_face_is_two_resistances_in_series(a):
    """series_face against an independent statement of the same physics and its derivatives.

    Reference: two film segments of conductance g_l (share a) and g_r (share 1 − a) carry the
    same flux q = −g ∂p/∂x + (U/2) c; eliminating the pressure at the step gives
    q = G Δp/Δx + (U/2) c_f with 1/G = a/g_l + (1 − a)/g_r. Derivatives against central finite
    differences in h_l and h_r (g = h³, c = h + h², a smooth test law).
    """
    def law(h):
        return h**3, 3 * h**2, h + h**2, 1 + 2 * h

    def face(hl, hr):
        gl, dgl, cl, dcl = law(hl)
        gr, dgr, cr, dcr = law(hr)
        return np.array(fj.series_face(gl, gr, dgl, dgr, cl, cr, dcl, dcr, a))

    hl, hr = 0.7, 1.9
    G, _, _, cf, _, _ = face(hl, hr)
    (gl, _, cl, _), (gr, _, cr, _) = law(hl), law(hr)
    # the pressure drop over each segment at a flux q and unit U/2, Δx: Δp_k = share (c_k − q)/g_k;
    # the q at which the two drops add to a total drop of −1 (p falls by 1 along x):
    q = (1.0 + a * cl / gl + (1 - a) * cr / gr) / (a / gl + (1 - a) / gr)
    assert G * 1.0 + cf == pytest.approx(q, rel=TWIN_RTOL)
    assert 1.0 / G == pytest.approx(a / gl + (1 - a) / gr, rel=TWIN_RTOL)
    step = 1e-6
    fd_l = (face(hl + step, hr) - face(hl - step, hr)) / (2 * step)
    fd_r = (face(hl, hr + step) - face(hl, hr - step)) / (2 * step)
    d = face(hl, hr)
    np.testing.assert_allclose(d[[1, 4]], fd_l[[0, 3]], rtol=FD_RTOL, atol=FD_RTOL * abs(d).max())
    np.testing.assert_allclose(d[[2, 5]], fd_r[[0, 3]], rtol=FD_RTOL, atol=FD_RTOL * abs(d).max())


def _compare_assembly(bearing: Bearing, rpm: float, velocity=(0.02, -0.01), load: float = 2500.0):
    pr = FilmProblem(bearing)
    _, st = solve_equilibrium(bearing, OperatingPoint.from_rpm(load, rpm), problem=pr)
    rng = np.random.default_rng(SEED)
    p = st.p * (1.0 + 0.2 * rng.standard_normal(st.p.shape))  # off the solution, signs mixed
    hr = pr.rigid_film(st.position)
    h, pc, dpc, _ = local_film(pr.table, hr, p, pr.alpha, pr.htol)
    h2, pc2, dpc2, _ = local_film_numpy(pr.table, hr, p, pr.alpha, pr.htol)
    np.testing.assert_allclose(h, h2, rtol=TWIN_RTOL, atol=1e-18)
    np.testing.assert_allclose(pc, pc2, rtol=TWIN_RTOL, atol=1e-9)
    np.testing.assert_allclose(dpc, dpc2, rtol=TWIN_RTOL, atol=1e-3)
    f = 1.0 / (1.0 - pr.alpha * dpc)
    g = pr.grid
    args = (p, h, pr.alpha * f, -g.cos[:, None] * f, -g.sin[:, None] * f)
    jit = fj.assemble(*args, g.cos, g.sin, velocity[0], velocity[1], g.dx, g.dy,
                      0.5 * omega(rpm) * bearing.geometry.radius,
                      1.0 / (12.0 * bearing.lubricant.viscosity), pr.sigma, pr.h_floor, pr.rough, g.mirror,
                      g.face_weight, g.cell_width)
    ref = assemble_numpy(pr, *args, omega(rpm), velocity)
    for name, a, b in zip(("R", "diag", "J", "Ge", "Gv", "src", "Jh"), jit, ref, strict=True):
        scale = np.abs(b).max()
        assert scale > 0, name
        np.testing.assert_allclose(a, b, rtol=0, atol=TWIN_RTOL * 10 * scale, err_msg=name)
    # Jh is ∂R/∂h: the slope of J in each stencil node's ∂h/∂p (J is affine in it), so a second
    # assembly with ∂h/∂p raised by 1 m/Pa everywhere differs from the first by exactly Jh; and
    # Ge (∂R/∂e at fixed p) is the same stencil applied to ∂h/∂e.
    raised = fj.assemble(p, h, pr.alpha * f + 1.0, *args[3:], g.cos, g.sin, velocity[0], velocity[1],
                         g.dx, g.dy, 0.5 * omega(rpm) * bearing.geometry.radius,
                         1.0 / (12.0 * bearing.lubricant.viscosity), pr.sigma, pr.h_floor, pr.rough,
                         g.mirror, g.face_weight, g.cell_width)
    slope = raised[2] - jit[2]
    np.testing.assert_allclose(jit[6], slope, rtol=0, atol=SLOPE_RTOL * np.abs(slope).max())
    for k, dhde in enumerate((args[3], args[4])):
        ge = _stencil_apply(pr, jit[6], dhde)
        np.testing.assert_allclose(jit[3][..., k], ge, rtol=0, atol=SLOPE_RTOL * np.abs(ge).max())


@pytest.mark.parametrize("grid", [Grid(48, 13), Grid(48, 12), Grid(48, 13, symmetry=False)],
                         ids=["mirror", "full-even", "full-odd"])
def test_assembly_rough_soft_bush(grid):
    _compare_assembly(Bearing(grid=grid), 400.0)


def test_assembly_smooth_rigid():
    _compare_assembly(short_bearing(n_theta=48, n_axial=13), 400.0, load=100.0)


# Directional derivative of R in h against a central difference of step 1e-3 σ: the gap floor's
# blend (±0.05 σ) has a jump in its second derivative, so a node within a step of a blend end
# carries an O(step/blend) error on its own term; measured 1e-3 of the largest entry.
FLOOR_SLOPE_RTOL = 1e-2


@pytest.mark.parametrize("rpm", [110.0, -110.0], ids=["forward", "reverse"])
def test_assembly_with_faces_at_the_gap_floor(rpm):
    """The rig at 0.2 MPa, where the soft bush's contact holds most of the land below the gap
    floor. Kernel against its twin (the upwind content of faces whose two gaps are floored, in
    both senses of rotation), at the solution and with the contact land's gaps spread across the
    floor's blend; and ∂R/∂h (Jh) against central differences of R in h there."""
    from wlbfmu.config import load_config

    bearing = load_config(preset="rig", overrides={"grid.n_theta": 80, "grid.n_axial": 21})
    pr = FilmProblem(bearing)
    load = 0.2e6 * 2.0 * bearing.geometry.radius * bearing.geometry.length
    _, st = solve_equilibrium(bearing, OperatingPoint.from_rpm(load, rpm), problem=pr)
    share = ff.floor_share(st.h, pr.h_floor)[0]
    assert np.count_nonzero(share * np.roll(share, -1, axis=0) == 1.0) > 50  # the branch is taken
    _compare_assembly(bearing, rpm, load=load)
    g = pr.grid
    rng = np.random.default_rng(SEED)
    land = st.h < 2.0 * pr.h_floor
    h = np.where(land, pr.h_floor * rng.uniform(0.8, 1.2, st.h.shape), st.h)
    share = ff.floor_share(h, pr.h_floor)[0]
    assert np.count_nonzero((share > 0.0) & (share < 1.0)) > 50  # inside the blend too
    dhdp = np.full_like(h, pr.alpha)
    zero = np.zeros_like(h)
    u_half = 0.5 * omega(rpm) * bearing.geometry.radius

    def residual(hh):
        return fj.assemble(st.p, hh, dhdp, zero, zero, g.cos, g.sin, 0.0, 0.0, g.dx, g.dy, u_half,
                           1.0 / (12.0 * bearing.lubricant.viscosity), pr.sigma, pr.h_floor,
                           pr.rough, g.mirror, g.face_weight, g.cell_width)

    jit = residual(h)
    ref = assemble_numpy(pr, st.p, h, dhdp, zero, zero, omega(rpm))
    for name, a, b in zip(("R", "diag", "J", "Ge", "Gv", "src", "Jh"), jit, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=TWIN_RTOL * 10 * np.abs(b).max(), err_msg=name)
    # ∂R/∂h along a random direction v at fixed p
    v = rng.standard_normal(h.shape)
    step = 1e-3 * pr.sigma
    fd = (residual(h + step * v)[0] - residual(h - step * v)[0]) / (2 * step)
    lin = _stencil_apply(pr, jit[6], v)
    np.testing.assert_allclose(lin, fd, rtol=0, atol=FLOOR_SLOPE_RTOL * np.abs(fd).max())


def test_assembly_rough_rigid_without_grooves():
    from solver import Bush, Grooves

    _compare_assembly(Bearing(grid=Grid(40, 11), grooves=Grooves(count=0), bush=Bush(deformation="rigid"),
                              surface=Surface(roughness=2e-6)), 100.0)
