"""``wlbfmu eig``: eigen-analysis of the 3-DOF model from given coefficients (docs/model.md §7)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from ._common import bearing_from, print_json


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "eig", parents=parents, help="complex eigenvalues from given film coefficients and k_c",
        description="Eigen-analysis of M, C, K (Eq. 31; the bush row as dynamics.bush_coupling) "
                    "from coefficients in the layout of `wlbfmu point "
                    "--json` (keys k [N/m], b [N*s/m], k_c [N/m], attitude_deg), so Table 3 can "
                    "be checked by hand. Masses, k_s and the damping ratio come from the "
                    "configuration (--preset/--config/--set).",
    )
    p.add_argument("--coeffs", required=True, metavar="FILE.json",
                   help="JSON object with k and b (2x2, rows/cols xi, kappa), k_c and attitude_deg")
    p.add_argument("--mu", type=float, metavar="MU",
                   help="μ_c (default: the file's mu, else the configuration's friction.mu)")
    p.add_argument("--phi-deg", type=float, metavar="DEG",
                   help="attitude angle φ [deg] (default: the file's attitude_deg)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.set_defaults(run=run)


#: Largest film coefficient accepted [N/m, N·s/m]: the bound of k_c in
#: solver.stability.system_matrices. 1e308 overflowed M⁻¹K to inf and came out "stable".
MATRIX_BOUND = 1e15


def _matrix(d: dict[str, Any], key: str, source: str):
    import numpy as np

    from wlbfmu.errors import InputError

    if key not in d:
        raise InputError(f"{source}: {key}", None, f"a 2x2 matrix under key {key!r}")
    expected = f"a 2x2 matrix of numbers of magnitude ≤ {MATRIX_BOUND:g}"
    rows = d[key]
    # JSON true/false would pass as 1.0/0.0 through NumPy's conversion, and strings ("3.8e8") as
    # their numbers: the file holds numbers, as `point --json` writes them.
    if not (isinstance(rows, list) and all(isinstance(r, list) for r in rows)) or any(
            isinstance(x, bool) or not isinstance(x, int | float) for r in rows for x in r):
        raise InputError(f"{source}: {key}", rows, expected)
    try:
        m = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{source}: {key}", rows, expected) from None
    if m.shape != (2, 2) or not np.isfinite(m).all() or np.abs(m).max() > MATRIX_BOUND:
        raise InputError(f"{source}: {key}", rows, expected)
    return m


def _number(d: dict[str, Any], key: str, source: str, given: float | None) -> float:
    from wlbfmu.errors import InputError

    if given is not None:
        return given
    if key not in d or isinstance(d[key], bool) or not isinstance(d[key], int | float):
        raise InputError(f"{source}: {key}", d.get(key), "a number")
    return float(d[key])


def read_coefficients(path: str) -> dict[str, Any]:
    """Read and check the coefficient file (errors name the file and the key)."""
    from wlbfmu.errors import InputError

    try:
        d = json.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError("--coeffs", path, f"a readable JSON file ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise InputError("--coeffs", path, f"valid JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(d, dict):
        raise InputError("--coeffs", path, "a JSON object with keys k, b, k_c, attitude_deg")
    return d


def run(args: argparse.Namespace) -> int:
    """Compute and print the modes."""
    from solver.constants import FRICTION_RANGE
    from solver.errors import check_finite
    from solver.stability import modes, system_matrices
    from wlbfmu.point import modes_to_dict

    bearing = bearing_from(args)
    d = read_coefficients(args.coeffs)
    k, b = _matrix(d, "k", args.coeffs), _matrix(d, "b", args.coeffs)
    kc = check_finite(f"{args.coeffs}: k_c", _number(d, "k_c", args.coeffs, None), 0.0, MATRIX_BOUND,
                      unit="N/m")
    phi_deg = _number(d, "attitude_deg", args.coeffs, args.phi_deg)
    # Checked in the unit it was given in (the solver's check names radians).
    check_finite(f"{args.coeffs}: attitude_deg" if args.phi_deg is None else "--phi-deg", phi_deg,
                 -180.0, 180.0, unit="deg")
    # The file's mu when it has one, 0 included (`0.0 or ...` took the configuration's 0.2, and
    # the verdict of a point solved at μ_c = 0 came out the other way).
    if args.mu is not None:
        mu = check_finite("--mu", args.mu, *FRICTION_RANGE)
    elif d.get("mu") is not None:
        mu = check_finite(f"{args.coeffs}: mu", _number(d, "mu", args.coeffs, None), *FRICTION_RANGE)
    else:
        mu = bearing.dynamics.friction
    m = modes(*system_matrices(k, b, kc, math.radians(phi_deg), bearing.dynamics, mu))
    out = {"attitude_deg": phi_deg, "k_c": kc, "bush_coupling": bearing.dynamics.bush_coupling,
           **modes_to_dict(m, mu),
           "damping_ratios": [float(z) for z in m.damping_ratios],
           "frequencies_hz": [float(f) for f in m.frequencies],
           "units": {"attitude_deg": "deg", "k_c": "N/m", "mu": "-", "eigenvalues": "1/s",
                     "lambda_max": "1/s", "frequency_hz": "Hz", "frequencies_hz": "Hz"}}
    if args.json:
        print_json(out)
        return 0
    from .point import modes_rows

    rows = [("attitude", f"{phi_deg:g}", "deg"), ("k_c", f"{kc:.3e}", "N/m"), *modes_rows(out)]
    width = max(len(r[0]) for r in rows)
    print(f"eigen-analysis of {args.coeffs} (bush row {bearing.dynamics.bush_coupling}, "
          f"m_j = {bearing.dynamics.journal_mass:g} kg, "
          f"m_b = {bearing.dynamics.bush_mass:g} kg, k_s = {bearing.dynamics.support_stiffness:.3g} N/m)")
    for label, value, unit in rows:
        print(f"  {label:<{width}}  {value:<24} {unit}".rstrip())
    return 0
