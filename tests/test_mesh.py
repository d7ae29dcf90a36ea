"""Mesh convergence on the default bearing with the Winkler bush: 160 × 41 (the paper's grid)
against 320 × 81. The bush model is pinned so that the measured values quoted here stay the
ones tested. The bonded-layer bush (``ifm``, the default) is tested on the same four points
for film force and k_ξξ, and for its critical and lift-off speeds with the default bush row.

Reference: the same model on the finer grid (mesh convergence is the only outside reference for
discretisation error). Groove edges are placed at their true angle inside the face interval
(``FilmGrid.face_weight``), and each node's cell reaches that edge (``FilmGrid.cell_width``);
before that the edges snapped to the mid-face, half a cell of 2.25°, and k_ξξ moved by 3.5–3.8 %
at the hydrodynamic points, 22 % at 8000 N. What still fails is marked
``xfail(strict=True)`` with its measured value and cause (docs/validation.md §3), so that a fix
shows up as an unexpected pass.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from solver import Bearing, Bush, Dynamics, Grid, Grooves, OperatingPoint, solve_point
from solver.sweep import SpeedScanTask, scan_speed

from .helpers import omega

MESH_RTOL = 0.01  # film force and k_ξξ within 1 % of the 320 × 81 solution (required)
CROSSING_RTOL = 0.05  # critical and lift-off speeds within 5 % of 320 × 81 (required)
COARSE, FINE = Grid(160, 41), Grid(320, 81)
BUSH = Bush(deformation="winkler")
# A third-of-a-cell change of the groove width must move k_ξξ by more than the solver's own
# noise (1e-6 complementarity tolerance): ≥ 0.1 % (measured ~0.8 % per 0.75°).
WIDTH_STEP_MIN = 1e-3
# The Table 3 point, two hydrodynamic points (minimum film next to a groove edge) and a heavy
# mixed point (40 % of W on the asperities).
POINTS = [(2500.0, 400.0), (1000.0, 1000.0), (500.0, 2000.0), (8000.0, 100.0)]
HEAVY_K_REASON = (
    "8000 N, 100 r/min: k_xx -1.35 % against 320 x 81 (F -0.61 %; -1.43 % before the gap floor's "
    "blend), and 320 x 81 is not a converged "
    "reference there: 160 / 320 / 640 x 81 give 5.016 / 5.065 / 5.034 e8 N/m (the groove edge's "
    "position in its cell, 2/3, 1/3, 2/3), so the default grid is -0.8 % from 640 x 81; it was "
    "-4.5 % before the cells reached the true groove edges and the film force followed the axial "
    "profile: docs/validation.md §3"
)
# Fig. 16: μ_c = 0.2, the speed grid of examples/paper_figures.py.
SCAN_MU = 0.2
SCAN_RPM = np.geomspace(10.0, 2000.0, 20)


@functools.cache
def _point(grid: Grid, load: float, rpm: float, bush: Bush = BUSH):
    return solve_point(Bearing(grid=grid, bush=bush), OperatingPoint.from_rpm(load, rpm))


def _pair(load: float, rpm: float, bush: Bush = BUSH):
    return _point(COARSE, load, rpm, bush), _point(FINE, load, rpm, bush)


# The bonded-layer bush, the default: the same two criteria at the same four points. Its film
# force takes the trapezoid rule along the axis (FilmProblem.film_columns). At 8000 N its k_ξξ
# on the default grid is +4.8 % from 320 × 81, which is itself settled there (the test below).
IFM_BUSH = Bush(deformation="ifm")
IFM_HEAVY_K_REASON = (
    "8000 N, 100 r/min, bonded-layer bush: k_xx +4.8 % against 320 x 81 (7.60 / 7.24 e8 N/m; "
    "F -0.5 %; 7.26 and 7.26e8 on 640 and 800 x 81), circumferential (before the gap floor's blend: "
    "160 x 81 7.82e8, 320 x 41 7.31e8); before the bush's loads took their cells' widths the default "
    "grid read 7.41e8, inside a scatter of 7.14-7.55e8 over 320-960 x 81. As an edge shift the "
    "+4.8 % is 0.062 deg (k_xx -78 %/deg of groove offset there; the test below): docs/validation.md §3"
)


def _cases(heavy_xfail: dict[str, str]) -> list:
    """(bush, load, rpm) for both bushes at the four points; the heavy point of a bush named in
    ``heavy_xfail`` is a strict xfail with that reason."""
    out = []
    for bush in (BUSH, IFM_BUSH):
        name = bush.deformation
        for point in POINTS:
            reason = heavy_xfail.get(name) if point == POINTS[3] else None
            marks = pytest.mark.xfail(strict=True, reason=reason) if reason else ()
            out.append(pytest.param(bush, *point, marks=marks, id=f"{name}-{point[0]:g}-{point[1]:g}"))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("bush", "load", "rpm"), _cases({}))
def test_film_force_mesh_converged(bush, load, rpm):
    coarse, fine = _pair(load, rpm, bush)
    fc = np.linalg.norm(coarse.equilibrium.film.film_force)
    ff = np.linalg.norm(fine.equilibrium.film.film_force)
    assert fc == pytest.approx(ff, rel=MESH_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize(("bush", "load", "rpm"),
                         _cases({"winkler": HEAVY_K_REASON, "ifm": IFM_HEAVY_K_REASON}))
def test_stiffness_mesh_converged(bush, load, rpm):
    coarse, fine = _pair(load, rpm, bush)
    assert coarse.coefficients.k[0, 0] == pytest.approx(fine.coefficients.k[0, 0], rel=MESH_RTOL)


# 640 × 81: a reference finer than 320 × 81 where that one is not converged itself (the 8000 N
# point: 320 × 81 is +0.6 % above it in k_ξξ, 160 × 81 −0.35 % below).
REFERENCE_640 = Grid(640, 81)


@pytest.mark.slow
def test_heavy_point_within_1pct_of_the_finest_grid():
    """8000 N, 100 r/min on 160 × 41 against 640 × 81: film force and k_ξξ within 1 % (measured
    −0.70 % and −0.82 %; the 320 × 81 comparison above is a strict xfail at −1.43 %)."""
    coarse, ref = _point(COARSE, *POINTS[3]), _point(REFERENCE_640, *POINTS[3])
    assert np.linalg.norm(coarse.equilibrium.film.film_force) == pytest.approx(
        np.linalg.norm(ref.equilibrium.film.film_force), rel=MESH_RTOL)
    assert coarse.coefficients.k[0, 0] == pytest.approx(ref.coefficients.k[0, 0], rel=MESH_RTOL)


def test_face_weights_follow_the_groove_edge():
    """The edge weight is the edge's position between the nodes, on both grids (geometry)."""
    from solver.geometry import make_grid

    b = Bearing(grid=COARSE, bush=BUSH)
    g = make_grid(b)
    # default grooves: first centre 22.5°, width 10.5° → edges at 17.25° and 27.75°
    dth = 360.0 / COARSE.n_theta
    for edge in (17.25, 27.75):
        i = int(np.floor(edge / dth))
        assert g.face_weight[i] == pytest.approx(edge / dth - i, abs=1e-12)
    assert np.count_nonzero(g.face_weight != 0.5) == 2 * b.grooves.count
    plain = make_grid(Bearing(grid=COARSE, grooves=Grooves(count=0)))
    assert np.all(plain.face_weight == 0.5)


def test_groove_width_below_a_cell_is_resolved():
    """Groove widths a third of a cell apart give distinct, ordered stiffnesses on 160 × 41.

    Reference: a wider groove leaves less land to carry the film, so k_ξξ falls with the width
    (measured 1.131, 1.104, 1.060 · 10⁹ N/m at 10.5, 12, 13°). With the edges snapped to the
    mid-face the three widths gave the same result to the last digit.
    """
    import math

    k = []
    for width_deg in (10.5, 11.25, 12.0):  # steps of 0.75° = 1/3 of the 2.25° cell
        b = Bearing(grid=COARSE, grooves=Grooves(width=math.radians(width_deg)), bush=BUSH)
        k.append(solve_point(b, OperatingPoint.from_rpm(4050.0, 400.0)).coefficients.k[0, 0])
    assert k[0] > k[1] > k[2], k
    assert min(k[0] - k[1], k[1] - k[2]) > WIDTH_STEP_MIN * k[0], k


@pytest.mark.slow
def test_bonded_layer_heavy_point_fine_grids_agree():
    """8000 N, 100 r/min with the bonded layer: 320 × 81 against 640 × 81, film force and k_ξξ
    within 1 % (measured 5200.4 / 5204.3 N and 7.244 / 7.263 · 10⁸ N/m; 800 × 81: 5202.9 N,
    7.257 · 10⁸ N/m). Before the bush's loads took their cells' widths (FilmProblem.nonlocal_deformation)
    k_ξξ was 7.415 / 7.139 · 10⁸ N/m there (3.9 % apart), and 320 … 960 × 81 scattered ±2.8 %."""
    fine, ref = _point(FINE, *POINTS[3], IFM_BUSH), _point(REFERENCE_640, *POINTS[3], IFM_BUSH)
    assert np.linalg.norm(fine.equilibrium.film.film_force) == pytest.approx(
        np.linalg.norm(ref.equilibrium.film.film_force), rel=MESH_RTOL)
    assert fine.coefficients.k[0, 0] == pytest.approx(ref.coefficients.k[0, 0], rel=MESH_RTOL)


# The crossings of docs/validation.md §3 were first measured with Eq. 31's bush row; what they
# probe is the film's mesh (rupture boundary, end cells). The default passive row's critical
# speeds are checked as well (below): there the instability is weak (λ_max < 5 1/s).
SCAN_DYNAMICS = Dynamics(bush_coupling="eq31")


@functools.cache
def _scan(grid: Grid, load: float, dynamics: Dynamics = SCAN_DYNAMICS, bush: Bush = BUSH):
    task = SpeedScanTask(Bearing(grid=grid, bush=bush, dynamics=dynamics), load,
                         tuple(omega(n) for n in SCAN_RPM), SCAN_MU)
    s = scan_speed(task)
    assert all(c.converged for c in (*s.critical, *s.liftoff))
    return s


def _crossing(grid: Grid, load: float, kind: str, dynamics: Dynamics = SCAN_DYNAMICS,
              bush: Bush = BUSH) -> float:
    found = getattr(_scan(grid, load, dynamics, bush), kind)
    assert len(found) == 1, (grid, load, kind, found)
    return found[0].speed


CRIT_2025_REASON = (
    "critical speed at 2025 N (Eq. 31's row): 18.1 r/min on 160 x 41, 15.1 on 320 x 81, 18.1 on "
    "160 x 161 (17.1 on 640 x 81, measured before the sub-cell contact integrals): 320 x 81 is not "
    "converged there itself (rupture boundary of the linearised film, docs/validation.md §3)"
)
# The lift-offs were off by +8 % at 4050 N (1034 against 958 r/min) while the contact followed a
# straight film across the end cells; with the axial-flux profile inside the interval
# (FilmProblem._profile_weight) they are 457.2 / 457.4 and 874.9 / 883.1 r/min on 160 x 41 /
# 320 x 81 (456.7 at 2025 N on 160 x 161).


@pytest.mark.slow
@pytest.mark.parametrize(("load", "kind"), [
    pytest.param(2025.0, "critical", marks=pytest.mark.xfail(strict=True, reason=CRIT_2025_REASON)),
    (2025.0, "liftoff"),
    (4050.0, "critical"),
    (4050.0, "liftoff"),
])
def test_crossing_speeds_mesh_converged(load, kind):
    assert _crossing(COARSE, load, kind) == pytest.approx(_crossing(FINE, load, kind), rel=CROSSING_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("load", [2025.0, 4050.0])
def test_default_row_critical_speed_mesh_converged(load):
    """The critical speed with the product's default (passive) bush row: 160 × 41 against 320 × 81
    (measured 81.9 / 81.0 r/min at 2025 N, 77.4 / 74.8 at 4050 N, +3.4 %; the 4050 N one was
    +5.7 % before the cells reached the true groove edges). Its lift-off is the one above (the
    bush row does not enter the equilibrium)."""
    passive = Dynamics()
    assert passive.bush_coupling == "passive"
    assert _crossing(COARSE, load, "critical", passive) == pytest.approx(
        _crossing(FINE, load, "critical", passive), rel=CROSSING_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["critical", "liftoff"])
@pytest.mark.parametrize("load", [2025.0, 4050.0])
def test_bonded_layer_crossing_speeds_mesh_converged(load, kind):
    """The product's defaults (bonded-layer bush, passive bush row): critical and lift-off speeds,
    160 × 41 against 320 × 81 (measured 84.9 / 85.4 and 457.6 / 456.8 r/min at 2025 N, 65.9 /
    66.1 and 871.8 / 876.9 at 4050 N: −0.57, +0.18, −0.34, −0.59 %)."""
    passive = Dynamics()
    assert passive.bush_coupling == "passive"
    assert Bush().deformation == "ifm"  # the product's default
    assert _crossing(COARSE, load, kind, passive, IFM_BUSH) == pytest.approx(
        _crossing(FINE, load, kind, passive, IFM_BUSH), rel=CROSSING_RTOL)


# Near the 4050 N lift-off the last contact sits in the end cells; 41 against 81 axial nodes,
# the contact fraction agrees to 0.6 % (6.01e-4 / 6.05e-4; 6.36e-4 on 161). While the film was
# taken straight across the end interval it was 1.14e-3 / 8.5e-4 / 7.3e-4: 34 % apart.
LIFTOFF_CONTACT_RTOL = 0.05


def test_contact_near_liftoff_converges_along_the_axis():
    """Contact fraction at 4050 N, 1000 r/min on 160 × 41 against 160 × 81 (mesh convergence)."""
    frac = [_point(grid, 4050.0, 1000.0).equilibrium.contact_fraction
            for grid in (COARSE, Grid(160, 81))]
    assert frac[0] == pytest.approx(frac[1], rel=LIFTOFF_CONTACT_RTOL)


# At the heavy point the film minimum sits next to a groove edge (12–13.5° against the edge at
# 17.25°), and k_ξξ follows the edge's angle steeply: −78 %/° with the bonded layer, −51 %/° with
# Winkler (320 × 81 and 640 × 81, offset ±0.05–0.1°). A mesh error there is best read as the edge
# shift that would cause it. Bound: a twentieth of a 2.25° cell (0.11°, 88 µm of arc on
# R_B = 45 mm, about ISO 2768-m's ±0.1 mm for a groove of this size). Snapped edges could be off
# by half a cell (1.1°), ten times that.
EDGE_SHIFT_BOUND_CELLS = 0.05
OFFSET_STEP_DEG = 0.1  # central difference of k_ξξ in the groove offset on the reference grid


@pytest.mark.slow
@pytest.mark.parametrize("bush", [BUSH, IFM_BUSH], ids=["winkler", "ifm"])
def test_heavy_point_mesh_error_is_a_fraction_of_a_cell_of_edge_shift(bush):
    """8000 N, 100 r/min: the default grid's k_ξξ error against 320 × 81, divided by k_ξξ's
    slope in the groove offset on 320 × 81, is an edge shift below a twentieth of a cell
    (measured 0.062° = 0.028 cells with the bonded layer, where the 1 % criterion above is a
    strict xfail at +4.8 %, and 0.027° with Winkler).

    Reference: the 320 × 81 grid for both the value and the slope (an independent finer
    discretisation); the slope by central differences over ±0.1° of the groove offset."""
    import math

    load, rpm = POINTS[3]
    centre = math.pi / Grooves().count  # the default offset: a land centred on the load line

    def k_xx(grid: Grid, shift_deg: float) -> float:
        b = Bearing(grid=grid, bush=bush, grooves=Grooves(offset=centre + math.radians(shift_deg)))
        return solve_point(b, OperatingPoint.from_rpm(load, rpm)).coefficients.k[0, 0]

    fine = _point(FINE, load, rpm, bush).coefficients.k[0, 0]
    coarse = _point(COARSE, load, rpm, bush).coefficients.k[0, 0]
    slope = (k_xx(FINE, OFFSET_STEP_DEG) - k_xx(FINE, -OFFSET_STEP_DEG)) / (2 * OFFSET_STEP_DEG)
    assert slope < 0.0  # measured: k_ξξ falls as the groove offset grows
    shift_deg = abs(coarse - fine) / abs(slope)
    cell_deg = 360.0 / COARSE.n_theta
    assert shift_deg < EDGE_SHIFT_BOUND_CELLS * cell_deg, (shift_deg, coarse, fine, slope)
