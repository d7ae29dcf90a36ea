"""Mesh convergence on the default bearing (issue 2, test 2).

160 × 41 (the paper's grid) against 320 × 81. Measured at the Table 3 point: film force 0.21 %,
k_ξξ 0.26 %. At lighter, purely hydrodynamic points k_ξξ differs by 3.5–3.8 % (1000 N at
1000 r/min, 500 N at 2000 r/min): the groove edges are sampled to half a cell of 2.25°, and
the minimum film sits next to a groove there. That is a known limit, reported in
docs/validation.md, not hidden by a looser tolerance here.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver import Bearing, Grid, OperatingPoint, solve_point

from .helpers import TABLE3_LOAD, TABLE3_RPM

MESH_RTOL = 0.01  # issue 2 test 2: within 1 %


@pytest.mark.slow
def test_table3_point_mesh_converged():
    op = OperatingPoint.from_rpm(TABLE3_LOAD, TABLE3_RPM)
    coarse = solve_point(Bearing(grid=Grid(160, 41)), op)
    fine = solve_point(Bearing(grid=Grid(320, 81)), op)
    fc = np.linalg.norm(coarse.equilibrium.film.film_force)
    ff = np.linalg.norm(fine.equilibrium.film.film_force)
    assert fc == pytest.approx(ff, rel=MESH_RTOL)
    assert coarse.coefficients.k[0, 0] == pytest.approx(fine.coefficients.k[0, 0], rel=MESH_RTOL)
