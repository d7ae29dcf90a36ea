"""The bonded-layer influence coefficients (`bush.deformation = "ifm"`, docs/model.md §14).

Every expected value comes from outside ``solver.deformation``: the laterally constrained flat
layer and Lamé's thick tube (closed forms), Boussinesq/Love's uniformly loaded rectangle on a
half-space (checked here against a numerical quadrature of the point-load kernel), an independent
plane-strain finite-element solution of the layer (scikit-fem, 9-node quadrilaterals) and a
quadrature of the plane-strain layer compliance over a strip's spectrum.

(Over 450 lines: most of it is the finite-element reference itself, its graded meshes and its
boundary conditions, which belong beside the checks that use them.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import dblquad, quad

from solver.deformation import (
    box_displacement,
    constrained_layer_compliance,
    influence_operator,
    lame_bonded_tube_compliance,
    layer_compliance,
    rectangle_halfspace_displacement,
)

# (name, E_B [Pa], ν_B, h_1 [m], R_B [m], L [m]): Table 1 and the rig (docs/model.md §10)
PRESETS = [
    ("table1", 2.32e9, 0.27, 3e-3, 45e-3, 90e-3),
    ("rig", 10e6, 0.47, 10e-3, 40e-3, 320e-3),
]
PRESET_IDS = [p[0] for p in PRESETS]
N_THETA, N_AXIAL = 160, 41  # the solver's default film grid
SEED = 20261215

# Uniform pressure against the constrained flat layer: the 1 %. The bush is 30 (Table 1)
# and 32 (rig) layer thicknesses long, so the free ends' influence at the mid-plane, which decays
# exponentially over a few h_1, is far below that.
UNIFORM_RTOL = 0.01
# Lamé against the flat layer: the first-order expansion in h/R of Lamé's bonded tube gives
# u_Lamé/u_flat − 1 = (h/R) [1/2 − (1 − 2ν)/(1 − ν)] + O((h/R)²); the remainder is bounded here
# by (h/R)² (it is 0.1 % for Table 1 and 0.65 % for the rig, against 0.44 % and 6.25 %).
LAME_SECOND_ORDER = 1.0
# Thick layer against the half-space: the 2 %. A layer of thickness h differs from the
# half-space by a nearly uniform offset ~ P/(E h) near the load, i.e. by O(r/h) relatively at a
# distance r; at h = 400 cell widths and r ≤ 2 widths that is ≤ 1.2 %.
HALFSPACE_RTOL = 0.02
HALFSPACE_THICKNESS = 400.0  # h / cell width
# Richardson extrapolation in 1/h from h = 200 and 400 widths removes the O(1/h) offset: what is
# left is O(1/h²) plus the quadratures (measured ≤ 1e-5).
HALFSPACE_EXTRAPOLATED_RTOL = 1e-4
# Love's closed form against an adaptive quadrature of the point-load kernel: dblquad asked for
# epsrel 1e-10 reports an error estimate up to ~6e-9 of the value; the check is 1e-7, with the
# estimate required below a tenth of it.
LOVE_QUADRATURE_RTOL = 1e-7
# Model against the finite-element strip solution: the 5 %, at every surface node where
# the displacement is at least STRIP_SIGNIFICANT of its peak; elsewhere 5 % of the peak.
FE_RTOL = 0.05
STRIP_SIGNIFICANT = 0.1
# The finite-element solution is a reference only if it is mesh-converged: doubling the mesh
# (both directions) must change the surface displacement by less than this (of its peak).
FE_MESH_RTOL = 5e-3
# Quadrature of the plane-strain compliance (scipy quad, epsrel 1e-11 and QAWF tail) against
# the finite elements: both are near-exact, so a tight third opinion.
SPECTRAL_RTOL = 5e-3
# Symmetry, linearity and mirror folding are exact in exact arithmetic: round-off only.
ROUNDOFF_RTOL = 1e-10
# Limits of C(k): for kh ≥ 20 the deviation from the half-space is ~ (kh)² e^{−2kh} < 1e-14.
HALFSPACE_LIMIT_RTOL = 1e-12
# For kh → 0, C(kh)/C(0) = 1 + β(ν) (kh)² + …; β is 0.02 (ν = 0.27), 4.3 (ν = 0.47) and 165
# (ν = 0.499): bound the departure by 200 (kh)², and by round-off around the switch to the
# closed-form limit at kh = 1e-5 inside layer_compliance.
SMALL_KH_BETA = 200.0
SWITCH_RTOL = 1e-9


def _operator(preset, mirror, n_theta=N_THETA, n_axial=N_AXIAL):
    _, E, nu, h, R, L = preset
    return influence_operator(E, nu, h, R, L, n_theta, n_axial, mirror)


# --- 1. uniform pressure: the constrained flat layer (and Lamé's tube beside it) ---------------

@pytest.mark.parametrize("mirror", [True, False])
@pytest.mark.parametrize("preset", PRESETS, ids=PRESET_IDS)
def test_uniform_pressure_is_the_constrained_layer(preset, mirror):
    """Reference: the laterally constrained flat layer (1 + ν)(1 − 2ν) h_1 p / ((1 − ν) E_B).

    Measured at the mid-plane: −1.9e-4 (Table 1) and −1.2e-3 (rig) relative, against 1 %.
    """
    _, E, nu, h, R, _ = preset
    op = _operator(preset, mirror)
    rows = op.blocks.shape[1]
    mid = N_AXIAL // 2 if not mirror else rows - 1
    p = 1.0e6  # [Pa]
    u = op.apply(np.full((N_THETA, rows), p))
    flat = (1.0 + nu) * (1.0 - 2.0 * nu) * h * p / ((1.0 - nu) * E)  # written out, not the module's
    assert u[:, mid] == pytest.approx(np.full(N_THETA, flat), rel=UNIFORM_RTOL)
    assert op.uniform_compliance[mid] * p == pytest.approx(flat, rel=UNIFORM_RTOL)
    assert constrained_layer_compliance(E, nu, h) * p == pytest.approx(flat, rel=1e-14)

    # What the flattening costs: Lamé's tube bonded at its outer radius (plane strain) is the
    # curved bush's exact answer. Its ratio to the flat layer is 1 − 1.0 % for Table 1 (slightly
    # stiffer) and 1 + 9.0 % for the rig (more compliant, ν = 0.47), in line with the expansion
    # (h/R) [1/2 − (1 − 2ν)/(1 − ν)] = −0.87 % and +9.7 %.
    lame = lame_bonded_tube_compliance(E, nu, R, h) * p
    ratio = lame / flat - 1.0
    first_order = h / R * (0.5 - (1.0 - 2.0 * nu) / (1.0 - nu))
    assert abs(ratio - first_order) <= LAME_SECOND_ORDER * (h / R) ** 2
    assert np.sign(ratio) == np.sign(first_order)


def test_lame_tube_against_its_equations():
    """Reference: Lamé, u = A r + B/r with σ_r(a) = −p and u(b) = 0, solved as a 2 × 2 system."""
    E, nu, a, h = 10e6, 0.47, 40e-3, 10e-3
    b = a + h
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    # σ_r = (λ + 2μ) u' + λ u/r = 2(λ + μ) A − 2μ B/r²
    M = np.array([[2 * (lam + mu), -2 * mu / a**2], [b, 1.0 / b]])
    A, B = np.linalg.solve(M, [-1.0, 0.0])
    assert lame_bonded_tube_compliance(E, nu, a, h) == pytest.approx(A * a + B / a, rel=1e-12)
    assert A * a + B / a > 0  # the pressure pushes the bore outwards: the film opens


# --- 2. thick layer: Boussinesq/Love's uniformly loaded rectangle ------------------------------

@pytest.mark.parametrize(("x0", "y0", "half_a", "half_b"),
                         [(2.5e-3, 0.7e-3, 1e-3, 2e-3), (0.3e-3, 3.1e-3, 1.5e-3, 0.5e-3)])
def test_love_rectangle_against_point_load_quadrature(x0, y0, half_a, half_b):
    """Reference: ∫∫ (1 − ν²)/(π E r) over the rectangle by scipy dblquad, at points outside it."""
    E, nu = 1e9, 0.3

    def kernel(eta, xi):
        return (1 - nu**2) / (math.pi * E) / math.hypot(x0 - xi, y0 - eta)

    ref, err = dblquad(kernel, -half_a, half_a, -half_b, half_b, epsabs=0.0, epsrel=1e-10)
    assert err < 0.1 * LOVE_QUADRATURE_RTOL * ref
    got = rectangle_halfspace_displacement(x0, y0, half_a, half_b, E, nu)
    assert float(got) == pytest.approx(ref, rel=LOVE_QUADRATURE_RTOL)


def _thick_layer_field(nu, thickness_in_widths):
    """Displacement of a layer h = n cell widths thick under one unit square cell [m/Pa].

    Called as the operator builder calls box_displacement, with a circumferential period and an
    axial quadrature period of 20 h: the layer's response decays exponentially beyond a few h, so
    the periodic copies of the load do not see each other. c = 0.3 h (the module's choice).
    """
    E, w = 1e9, 1e-3
    h = thickness_in_widths * w
    n_x = round(20 * h / w)
    y_t = np.arange(4) * w
    boxes = np.array([[-0.5 * w, 0.5 * w]])
    blocks = box_displacement((E, nu, h), n_x * w, n_x, w, y_t, boxes, 0.3 * h, 20 * h)
    field = np.fft.irfft(blocks, n=n_x, axis=0)[:4, :, 0]  # (x = 0..3 w, y = 0..3 w)
    X, Y = np.meshgrid(np.arange(4) * w, y_t, indexing="ij")
    love = rectangle_halfspace_displacement(X, Y, 0.5 * w, 0.5 * w, E, nu)
    return field, love


@pytest.mark.parametrize("nu", [0.27, 0.47])
def test_thick_layer_is_the_halfspace(nu):
    """Reference: Love's closed form for a uniformly loaded rectangle on a half-space.

    Measured at h = 400 cell widths: −0.10 % under the cell, −1.2 % two widths away (ν = 0.47);
    the error halves with each doubling of h (the O(1/h) offset of a finite layer), and the
    Richardson extrapolation from 200 and 400 widths meets Love's value to ≤ 1e-5 at all 16 points.
    """
    field, love = _thick_layer_field(nu, HALFSPACE_THICKNESS)
    near = slice(0, 3)  # r ≤ 2 widths
    np.testing.assert_allclose(field[near, near], love[near, near], rtol=HALFSPACE_RTOL)
    half, _ = _thick_layer_field(nu, HALFSPACE_THICKNESS / 2)
    err_h, err_2h = half / love - 1.0, field / love - 1.0
    # a finite layer is stiffer than a half-space
    assert np.all(err_h < 0)
    assert np.all(err_2h < 0)
    np.testing.assert_allclose(err_2h / err_h, 0.5, atol=0.05)
    np.testing.assert_allclose(2.0 * field - half, love, rtol=HALFSPACE_EXTRAPOLATED_RTOL)


# --- 3. an independent finite-element solution of the layer ------------------------------------

def _fe_strip(E, nu, h, a, x_out, refine=1, span=20.0):
    """Plane-strain FE (scikit-fem, 9-node quads) of a bonded layer under a strip |x| < a, p = 1.

    Half domain 0 ≤ x ≤ ~span·h (symmetry u_x = 0 at x = 0, roller at the far side, where the
    bonded layer's response has long decayed), 0 ≤ z ≤ h with u = 0 at z = 0 (the housing), unit
    pressure on the face z = h for x < a, free elsewhere. Returns the inward displacement of the
    face at x_out [m/Pa] and the number of unknowns.
    """
    from skfem import (
        Basis,
        ElementQuad2,
        ElementVector,
        FacetBasis,
        LinearForm,
        MeshQuad,
        asm,
        condense,
        solve,
    )
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    fine = min(a, h) / (4 * refine)
    xs = list(np.arange(0.0, x_out[-1] + 2 * a + 0.5 * fine, fine))
    step = fine
    while xs[-1] < span * h:  # graded, capped at h/2 so the decaying field stays resolved
        step = min(step * 1.15, h / (2 * refine))
        xs.append(xs[-1] + step)
    xg = np.unique(np.concatenate([xs, x_out, [a]]))
    zg = np.linspace(0.0, h, 12 * refine + 1)
    mesh = MeshQuad.init_tensor(xg, zg)
    elem = ElementVector(ElementQuad2())
    basis = Basis(mesh, elem, intorder=4)
    K = asm(linear_elasticity(*lame_parameters(E, nu)), basis)
    loaded = mesh.facets_satisfying(lambda x: (x[1] > h * (1 - 1e-9)) & (x[0] < a),
                                    boundaries_only=True)

    @LinearForm
    def pressure(v, w):
        return -1.0 * v[1]  # unit pressure pushes the face towards the housing (−z)

    f = asm(pressure, FacetBasis(mesh, elem, facets=loaded, intorder=4))
    fixed = np.concatenate([
        basis.get_dofs(lambda x: np.isclose(x[1], 0.0)).all(),
        basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all("u^1"),
        basis.get_dofs(lambda x: np.isclose(x[0], xg[-1])).all("u^1"),
    ])
    u = solve(*condense(K, f, D=fixed))
    out = np.empty(len(x_out))
    for i, x0 in enumerate(x_out):
        node = np.flatnonzero(np.isclose(mesh.p[0], x0, rtol=0, atol=1e-9 * h)
                              & np.isclose(mesh.p[1], h))[0]
        out[i] = -u[basis.nodal_dofs[1, node]]
    return out, basis.N


def _spectral_strip(E, nu, h, a, x):
    """Plane-strain layer under a strip |x| < a, p = 1: (1/π) ∫_0^∞ C(k) (2 sin ka / k) cos kx dk.

    C at k_y = 0 from layer_compliance; split at k = 200/h into a finite quad and a QAWF tail.
    """
    def compliance(k):
        return float(layer_compliance(np.array(k), E, nu, h))

    k_split = 200.0 / h
    total = 0.0
    for s in (a + x, a - x):  # 2 sin ka cos kx = sin k(a + x) + sin k(a − x)
        if s == 0.0:
            continue
        sign, s = math.copysign(1.0, s), abs(s)
        head = quad(lambda k, s=s: compliance(k) * math.sin(k * s) / k if k > 0 else compliance(0.0) * s,
                    0.0, k_split, limit=2000, epsabs=0.0, epsrel=1e-11)[0]
        tail = quad(lambda k: compliance(k) / k, k_split, np.inf, weight="sin", wvar=s)[0]
        total += sign * (head + tail)
    return total / math.pi


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS, ids=PRESET_IDS)
def test_strip_load_against_plane_strain_finite_elements(preset):
    """Reference: plane-strain finite elements of the layer (scikit-fem), mesh-converged.

    A strip three cells wide, uniform over the whole bearing width, far from the ends (15 h_1 at
    the mid-plane) is a plane-strain problem: the model's answer is the sum of the influence of
    all cells in those three axial lines, read at the mid-plane. Measured at the six nodes
    x = 0 … 5 Δx: model − FE within 4e-5 (Table 1) and 6e-5 (rig) of the peak, −1e-5 and −3e-5
    under the strip's centre, against 5 %; the spectral quadrature of C(k_x, 0) within 2e-5 and
    2.1e-4 of the peak; doubling the mesh changes the FE by at most 4.6e-4 and 1.7e-3 of the peak.
    """
    _, E, nu, h, R, _ = preset
    op = _operator(preset, mirror=False)
    dx = 2.0 * math.pi * R / N_THETA
    a = 1.5 * dx
    q = np.zeros((N_THETA, N_AXIAL))
    q[[-1, 0, 1], :] = 1.0  # [Pa]
    model = op.apply(q)[:6, N_AXIAL // 2]
    x_out = np.arange(6) * dx
    fe, _ = _fe_strip(E, nu, h, a, x_out, refine=2)
    fe_coarse, _ = _fe_strip(E, nu, h, a, x_out, refine=1)
    peak = fe[0]
    np.testing.assert_allclose(fe_coarse, fe, rtol=0, atol=FE_MESH_RTOL * peak)

    significant = np.abs(fe) >= STRIP_SIGNIFICANT * peak
    np.testing.assert_allclose(model[significant], fe[significant], rtol=FE_RTOL)
    np.testing.assert_allclose(model, fe, rtol=0, atol=FE_RTOL * peak)

    spectral = np.array([_spectral_strip(E, nu, h, a, x) for x in x_out])
    np.testing.assert_allclose(spectral, fe, rtol=0, atol=SPECTRAL_RTOL * peak)

    # Not a local (Winkler) answer: the node beside the loaded cell is dragged in with it (FE:
    # 0.87 and 0.86 of the peak), the node one cell outside the strip too (0.12 and 0.32).
    assert fe[2] > STRIP_SIGNIFICANT * peak


def _graded(cell, n_sub, n_cells, cap, span):
    """Grid lines 0 … span: n_sub per cell over n_cells cells (model nodes on lines), then × 1.3."""
    fine = cell / n_sub
    lines = list(np.arange(n_cells * n_sub + 1) * fine)
    step = fine
    while lines[-1] < span:
        step = min(step * 1.3, cap)
        lines.append(lines[-1] + step)
    return np.array(lines)


def _through_thickness(h, top, growth=1.35):
    """Grid lines 0 … h, fine (top) under the loaded face, growing × growth towards the housing."""
    lines, step = [h], top
    while lines[-1] - step > 0.5 * step:
        lines.append(lines[-1] - step)
        step = min(step * growth, h / 3)
    lines.append(0.0)
    return np.array(lines[::-1])


def _blocked_elasticity(basis, E, nu):
    """Stiffness of isotropic elasticity on a scalar basis, unknowns ordered (u_x, u_y, u_z) blocks.

    K_ij = λ G_ij + μ G_ji + μ δ_ij ΣG_kk with G_ij = ∫ ∂_j φ_b ∂_i φ_a: the same matrix as
    skfem.models.elasticity.linear_elasticity on ElementVector (checked below), assembled from
    nine scalar forms, which is ~40 times faster for 20-node hexahedra.
    """
    import scipy.sparse as sparse
    from skfem import BilinearForm, asm
    from skfem.models.elasticity import lame_parameters

    lam, mu = lame_parameters(E, nu)
    d = basis.mesh.dim()
    G = [[asm(BilinearForm(lambda u, v, w, i=i, j=j: u.grad[j] * v.grad[i]), basis) for j in range(d)]
         for i in range(d)]
    trace = sum(G[i][i] for i in range(d))
    return sparse.bmat([[lam * G[i][j] + mu * G[j][i] + (mu if i == j else 0.0) * trace
                         for j in range(d)] for i in range(d)]).tocsr()


def test_blocked_elasticity_is_scikit_fem_linear_elasticity():
    """Reference: skfem.models.elasticity.linear_elasticity on ElementVector(ElementHexS2)."""
    from skfem import Basis, ElementHexS2, ElementVector, MeshHex, asm
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    mesh = MeshHex.init_tensor(np.linspace(0, 1, 4), np.linspace(0, 1.3, 3) ** 1.3, np.linspace(0, 1, 3))
    E, nu = 2.0, 0.47
    blocked = _blocked_elasticity(Basis(mesh, ElementHexS2()), E, nu)
    vector = asm(linear_elasticity(*lame_parameters(E, nu)), Basis(mesh, ElementVector(ElementHexS2())))
    n = blocked.shape[0] // 3
    order = np.concatenate([3 * np.arange(n) + i for i in range(3)])  # ElementVector interleaves
    diff = abs(vector[order][:, order] - blocked).max()
    assert diff <= ROUNDOFF_RTOL * abs(blocked).max()


def _fe_patch(E, nu, h, dx, dy, span=5.0):
    """3-D FE (20-node hexahedra) of the bonded layer under a 3 × 3-cell patch, unit pressure.

    Quarter domain (symmetry planes x = 0, y = 0), lateral rollers span·h beyond the patch,
    u = 0 on the housing z = 0. Two elements per cell in x and y over the patch and its
    neighbours, graded outwards; through the thickness graded from half a cell under the face.
    Returns the inward face displacement at the model nodes (i Δx, j Δy), i < 4, j < 3 [m/Pa].
    """
    import scipy.sparse.linalg as sla
    from skfem import Basis, ElementHexS2, FacetBasis, LinearForm, MeshHex, asm

    a, b = 1.5 * dx, 1.5 * dy
    xg = _graded(dx, 2, 4, h / 2, a + span * h)
    yg = _graded(dy, 2, 3, h / 2, b + span * h)
    mesh = MeshHex.init_tensor(xg, yg, _through_thickness(h, 0.5 * min(dx, dy)))
    basis = Basis(mesh, ElementHexS2())
    n = basis.N
    K = _blocked_elasticity(basis, E, nu)
    loaded = mesh.facets_satisfying(lambda x: (x[2] > h * (1 - 1e-9)) & (x[0] < a) & (x[1] < b),
                                    boundaries_only=True)
    f = np.zeros(3 * n)
    f[2 * n:] = asm(LinearForm(lambda v, w: -1.0 * v), FacetBasis(mesh, ElementHexS2(), facets=loaded))

    def dofs(test):
        return basis.get_dofs(test).all()

    fixed = np.concatenate([
        *(dofs(lambda x: np.isclose(x[2], 0.0)) + i * n for i in range(3)),
        dofs(lambda x: np.isclose(x[0], 0.0)), dofs(lambda x: np.isclose(x[0], xg[-1])),
        dofs(lambda x: np.isclose(x[1], 0.0)) + n, dofs(lambda x: np.isclose(x[1], yg[-1])) + n,
    ])
    free = np.setdiff1d(np.arange(3 * n), fixed)
    u = np.zeros(3 * n)
    u[free] = sla.splu(K[free][:, free].tocsc()).solve(f[free])
    out = np.empty((4, 3))
    for i in range(4):
        for j in range(3):
            node = np.flatnonzero(np.isclose(mesh.p[0], i * dx, rtol=0, atol=1e-6 * h)
                                  & np.isclose(mesh.p[1], j * dy, rtol=0, atol=1e-6 * h)
                                  & np.isclose(mesh.p[2], h))[0]
            out[i, j] = -u[2 * n + basis.nodal_dofs[0, node]]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS, ids=PRESET_IDS)
def test_patch_load_against_3d_finite_elements(preset):
    """Reference: 3-D finite elements of the layer (scikit-fem, 20-node hexahedra).

    A 3 × 3-cell patch at the mid-plane of each preset's bush on the 160 × 41 grid. Measured on
    this mesh (two elements per cell): model/FE − 1 = −7e-4 under the patch centre for both
    presets; at the nodes carrying ≥ 10 % of the peak within 3.4 % (Table 1, two cells out in
    x) and 2.0 % (rig, one cell out in y). Mesh study (outside the test, as it costs minutes):
    with four elements per cell in x and y (Table 1, 31884 unknowns) the model agrees within 0.3 %
    at every node ≥ 10 % of the peak and 2e-5 at the centre; for the rig, four per cell in x
    (49131 unknowns) moves nothing by more than 0.2 %, four per cell in y (38280 unknowns) brings
    every node ≥ 10 % of the peak within 0.25 % and the centre to −2e-4. The percent-level
    differences on this mesh are the FE's own error near the patch edges.
    """
    _, E, nu, h, R, L = preset
    op = _operator(preset, mirror=False)
    dx, dy = 2.0 * math.pi * R / N_THETA, L / (N_AXIAL - 1)
    mid = N_AXIAL // 2
    q = np.zeros((N_THETA, N_AXIAL))
    q[np.ix_([-1, 0, 1], [mid - 1, mid, mid + 1])] = 1.0  # [Pa]
    model = op.apply(q)[:4, mid:mid + 3]
    fe = _fe_patch(E, nu, h, dx, dy)
    peak = fe[0, 0]
    significant = np.abs(fe) >= STRIP_SIGNIFICANT * peak
    np.testing.assert_allclose(model[significant], fe[significant], rtol=FE_RTOL)
    np.testing.assert_allclose(model, fe, rtol=0, atol=FE_RTOL * peak)


# --- 4. reciprocity, linearity, mirror folding -------------------------------------------------

SMALL = (32, 9)  # n_theta, n_axial


@pytest.mark.parametrize("preset", PRESETS, ids=PRESET_IDS)
def test_influence_matrix_is_symmetric_between_equal_cells(preset):
    """Reference: Betti's reciprocity; equal cells centred on their nodes give A_ab = A_ba.

    The end rows carry half cells (not centred on their node), so only interior rows are tested.
    """
    nt, na = SMALL
    A = _operator(preset, False, nt, na).dense()
    A4 = A.reshape(nt, na, nt, na)
    interior = A4[:, 1:-1, :, 1:-1].reshape(nt * (na - 2), nt * (na - 2))
    scale = np.abs(interior).max()
    np.testing.assert_allclose(interior, interior.T, rtol=0, atol=ROUNDOFF_RTOL * scale)
    # and the dense matrix is the operator
    rng = np.random.default_rng(SEED)
    q = rng.uniform(0.0, 1e6, (nt, na))
    op = _operator(preset, False, nt, na)
    np.testing.assert_allclose(op.apply(q).ravel(), A @ q.ravel(), rtol=0,
                               atol=ROUNDOFF_RTOL * np.abs(A @ q.ravel()).max())
    # a pressure pushes its own cell in further than any other cell does
    diag = np.diagonal(A4[:, 1:-1, :, 1:-1].reshape(interior.shape))
    assert np.all(diag > 0)
    assert np.all(interior <= diag[:, None] * (1 + ROUNDOFF_RTOL))


@pytest.mark.parametrize("preset", PRESETS, ids=PRESET_IDS)
def test_operator_is_linear(preset):
    """Reference: linear elasticity: A(a q1 + b q2) = a A q1 + b A q2."""
    nt, na = SMALL
    op = _operator(preset, False, nt, na)
    rng = np.random.default_rng(SEED)
    q1, q2 = rng.uniform(0.0, 1e6, (2, nt, na))
    a, b = 2.7, -0.35
    lhs = op.apply(a * q1 + b * q2)
    rhs = a * op.apply(q1) + b * op.apply(q2)
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=ROUNDOFF_RTOL * np.abs(rhs).max())
    # a stack of fields (the stacked GMRES of solver.film_ifm) is applied field by field
    stacked = op.apply(np.stack([q1, q2]))
    np.testing.assert_allclose(stacked, np.stack([op.apply(q1), op.apply(q2)]), rtol=0,
                               atol=ROUNDOFF_RTOL * np.abs(rhs).max())


@pytest.mark.parametrize("preset", PRESETS, ids=PRESET_IDS)
def test_mirror_folding_matches_the_full_bush(preset):
    """Reference: the full bush (mirror=False) under the mirror-symmetric pressure."""
    nt, na = SMALL
    full = _operator(preset, False, nt, na)
    half = _operator(preset, True, nt, na)
    rows = na // 2 + 1
    rng = np.random.default_rng(SEED)
    q_half = rng.uniform(0.0, 1e6, (nt, rows))
    q_full = np.concatenate([q_half, q_half[:, -2::-1]], axis=1)  # q(y) = q(L − y)
    assert q_full.shape == (nt, na)
    ref = full.apply(q_full)[:, :rows]
    np.testing.assert_allclose(half.apply(q_half), ref, rtol=0, atol=ROUNDOFF_RTOL * np.abs(ref).max())
    np.testing.assert_allclose(half.uniform_compliance, full.uniform_compliance[:rows],
                               rtol=ROUNDOFF_RTOL)


# --- 5. the limits of C(k) ---------------------------------------------------------------------

@pytest.mark.parametrize("nu", [0.0, 0.27, 0.47, 0.499])
def test_layer_compliance_limits(nu):
    """References: Boussinesq's half-space 2(1 − ν²)/(E k) for kh → ∞; the constrained layer
    (1 + ν)(1 − 2ν) h/((1 − ν) E) for kh → 0; finite, without overflow, for kh up to 1e4."""
    E, h = 3.0e9, 2e-3
    kh = np.array([20.0, 50.0, 100.0, 1e3, 1e4])
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        c = layer_compliance(kh / h, E, nu, h)
    assert np.all(np.isfinite(c))
    np.testing.assert_allclose(c, 2 * (1 - nu**2) / (E * kh / h), rtol=HALFSPACE_LIMIT_RTOL)

    flat = (1 + nu) * (1 - 2 * nu) * h / ((1 - nu) * E)
    small = np.array([0.0, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2])
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        c0 = layer_compliance(small / h, E, nu, h)
    assert c0[0] == pytest.approx(flat, rel=1e-14)
    assert np.all(np.abs(c0 / flat - 1) <= SMALL_KH_BETA * small**2 + 1e-14)
    # continuous across the switch to the closed-form limit
    lo, hi = layer_compliance(np.array([0.999e-5, 1.001e-5]) / h, E, nu, h)
    assert hi == pytest.approx(lo, rel=SWITCH_RTOL)
    # C k rises monotonically to its half-space value: a bonded layer is stiffer than the
    # half-space at every wavelength (tested to kh = 10: beyond, C k equals it to round-off)
    k = np.geomspace(1e-3, 10.0, 400) / h
    ck = layer_compliance(k, E, nu, h) * k
    assert np.all(np.diff(ck) > 0)
    assert np.all(ck < 2 * (1 - nu**2) / E)
