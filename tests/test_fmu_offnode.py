"""λ_max of the FMU between table nodes against the solver at 50 seeded off-node points.

The FMU interpolates the smooth steady fields (film coefficients, k_c, attitude) by PCHIP in
(W, ln n) and recomputes the eigenvalues of Eq. 31 at every operating point; the reference is the
solver's own steady point and modes at the same (W, n) and configuration (an independent solve,
not an interpolation). Table: the session test build (8 loads × 10 speeds, 1-8 kN × 20-2000 r/min).
"""

from __future__ import annotations

import math

import numpy as np
from fmpy import extract

from solver import OperatingPoint, solve_point
from solver.stability import point_modes
from wlbfmu.fmu.table import table_nodes

from .conftest import FMU_LOADS, FMU_SPEEDS
from .test_fmu import Slave

POINTS = 50
SEED = 20261215
#: Typical agreement, 1 1/s + 5 % (the interpolation error of the coefficients on this coarse table
#: away from the steep high-load region): measured 49 of 50 points; required of at least 95 % (the
#: one outside is the worst point below).
TYPICAL_ATOL, TYPICAL_RTOL, TYPICAL_SHARE = 1.0, 0.05, 0.95  # 1/s, -, -
#: Worst agreement, against how much λ_max varies over the point's table cell: interpolation can
#: only miss a fraction of the spread (max − min) of λ_max over the cell's four corner nodes.
#: Measured: one point beyond 2 1/s (twice the typical tolerance), 3.5 1/s at λ = −6.3 1/s
#: (6525 N, 483 r/min), 0.035 of its cell's spread: the 1000 N × 1.67× speed cell's corners span
#: −74 to +25 1/s while the least-stable mode changes across it (a real root at three corners, the
#: 1.2 kHz bush mode at the fourth). The coefficients are interpolated to ~5 % there; with the
#: solver's substituted, λ_max is the solver's. Bound: 2 1/s + 0.2 × the spread (a solver whose
#: fields are steeper than this coarse table resolves fails it as an interpolation problem).
WORST_ATOL, WORST_SPREAD = 2.0, 0.2  # 1/s, -
#: Signs must agree wherever the solver's |λ_max| exceeds this [1/s]: the typical interpolation
#: error, inside which λ_max near 0 may legitimately land on either side (measured: the signs agree
#: at all 50 points, the smallest |λ_max| among them 0.47 1/s).
SIGN_BAND = TYPICAL_ATOL


def _points():
    rng = np.random.default_rng(SEED)
    lo, hi = FMU_LOADS[:2]
    slo, shi = FMU_SPEEDS[:2]
    return [(float(rng.uniform(lo, hi)), math.exp(rng.uniform(math.log(slo), math.log(shi))))
            for _ in range(POINTS)]


def test_lambda_max_between_nodes_follows_the_solver(bearing_fmu, fmu_bearing, tmp_path):
    s = Slave(bearing_fmu, extract(str(bearing_fmu), str(tmp_path / "unzip")), "offnode").start(
        excitation_on=False)
    loads, speeds = table_nodes(FMU_LOADS, FMU_SPEEDS)
    rpms = speeds * 30 / math.pi

    def fmu_lambda(load, rpm):
        s.set(W=load, n=rpm)
        return s.get("lambda_max")  # calculated at the inputs just set (no step needed)

    rows = []
    try:
        for load, rpm in _points():
            i = min(max(int(np.searchsorted(loads, load)), 1), loads.size - 1)  # cell (i−1, i)
            j = min(max(int(np.searchsorted(rpms, rpm)), 1), rpms.size - 1)
            corners = [fmu_lambda(loads[a], rpms[c]) for a in (i - 1, i) for c in (j - 1, j)]
            got = fmu_lambda(load, rpm)
            ref = point_modes(solve_point(fmu_bearing, OperatingPoint.from_rpm(load, rpm)),
                              fmu_bearing.dynamics).lambda_max
            rows.append((load, rpm, got, ref, max(corners) - min(corners)))
    finally:
        s.close()
    typical = [abs(g - r) <= TYPICAL_ATOL + TYPICAL_RTOL * abs(r) for _, _, g, r, _ in rows]
    assert sum(typical) >= TYPICAL_SHARE * len(rows), rows
    for load, rpm, got, ref, spread in rows:
        where = (f"W = {load:.0f} N, n = {rpm:.1f} r/min: FMU {got:.4g}, solver {ref:.4g} 1/s "
                 f"(cell spread {spread:.3g} 1/s)")
        assert abs(got - ref) <= WORST_ATOL + WORST_SPREAD * spread, where
        if abs(ref) > SIGN_BAND:
            assert (got > 0) == (ref > 0), where
