"""``wlbfmu point``: solve one steady operating point."""

from __future__ import annotations

import argparse
from typing import Any

from solver.constants import DEFAULT_LOAD_N, DEFAULT_SPEED_RPM

from ._common import bearing_from, fmt, print_json


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "point", parents=parents, help="equilibrium, film stiffness/damping and contact at one point",
        description="Solve one steady operating point: journal equilibrium, lubrication regime, "
                    "water-film stiffness and damping, asperity contact stiffness.",
    )
    p.add_argument("--load", type=float, default=DEFAULT_LOAD_N, metavar="N",
                   help=f"external radial load W [N] (default {DEFAULT_LOAD_N:g})")
    p.add_argument("--speed", type=float, default=DEFAULT_SPEED_RPM, metavar="RPM",
                   help=f"journal speed n [r/min] (default {DEFAULT_SPEED_RPM:g})")
    p.add_argument("--mu", type=float, metavar="MU",
                   help="boundary friction coefficient μ_c for the eigen-analysis "
                        "(default: the configuration's friction.mu, 0.2 [A])")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Solve and print the point."""
    from wlbfmu.point import operating_point, operating_point_modes, point_to_dict

    bearing = bearing_from(args)
    result = operating_point(args.load, args.speed, bearing)
    mu = bearing.dynamics.friction if args.mu is None else args.mu
    d = point_to_dict(result, operating_point_modes(result, bearing, mu), mu)
    if args.json:
        print_json(d)
    else:
        print(summary(d))
    return 0


def _matrix_rows(name: str, m: list[list[float | None]], unit: str) -> list[tuple[str, str, str]]:
    cols = "  ".join(f"{c:>10}" for c in ("xi", "kappa"))
    rows = [(f"{name} [{unit}]", cols, "")]
    for label, row in zip(("xi", "kappa"), m, strict=True):
        rows.append((f"  {label}", "  ".join(f"{fmt(v, '.2e'):>10}" for v in row), ""))
    return rows


def modes_rows(d: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Rows for μ_c, λ_max, the verdict and the eigenvalues (upper half-plane and real roots)."""
    if "lambda_max" not in d:
        return []
    verdict = "stable" if d["stable"] else "UNSTABLE (friction-induced vibration risk)"
    rows = [
        ("mu_c", fmt(d["mu"], ".3g"), "-"),
        ("lambda_max", fmt(d["lambda_max"], ".4g"), f"1/s  {verdict}"),
        ("frequency", fmt(d["frequency_hz"], ".4g"), "Hz (least-stable mode)"),
    ]
    shown = [(re, im) for re, im in d["eigenvalues"] if im is None or im >= 0]
    for i, (re, im) in enumerate(shown):
        value = fmt(re, ".6g") + ("" if not im else f" ± {fmt(im, '.6g')}j")
        rows.append(("eigenvalues" if i == 0 else "", value, "1/s" if i == 0 else ""))
    return rows


def summary(d: dict[str, Any]) -> str:
    """Aligned, human-readable summary of :func:`wlbfmu.point.point_to_dict` output."""
    frac = d["contact_fraction"]
    h_min = None if d["h_min"] is None else d["h_min"] * 1e6
    force = "  ".join(fmt(v, ".4g") for v in d["film_force"])
    rows: list[tuple[str, str, str]] = [
        ("eccentricity", fmt(d["eccentricity"]), "-"),
        ("attitude", fmt(d["attitude_deg"], ".2f"), "deg"),
        ("h_min", fmt(h_min, ".3f"), "um"),
        ("contact load", fmt(d["contact_load"]), "N" + ("" if frac is None else f"  ({frac:.1%} of W)")),
        ("max contact pressure", fmt(d["max_contact_pressure"], ".3e"), "Pa"),
        ("max film pressure", fmt(d["max_film_pressure"], ".3e"), "Pa"),
        ("film force (xi, kappa)", force, "N"),
        ("regime", d["regime"], ""),
        *_matrix_rows("k", d["k"], "N/m"),
        *_matrix_rows("b", d["b"], "N*s/m"),
        ("k_c", fmt(d["k_c"], ".2e"), "N/m"),
        *modes_rows(d),
        ("converged", "yes" if d["converged"] else "NO", ""),
        ("iterations", f"{d['iterations']} (Reynolds {d['reynolds_iterations']})", ""),
        ("residual", fmt(d["residual"], ".2e"), "-"),
        ("time", fmt(d["seconds"], ".2f"), "s"),
    ]
    width = max(len(label) for label, _, _ in rows)
    head = f"operating point: W = {fmt(d['load'])} N, n = {fmt(d['speed_rpm'])} r/min"
    body = [f"  {label:<{width}}  {value:<22} {unit}".rstrip() for label, value, unit in rows]
    notes = [f"  NOTE: {note}" for note in d.get("notes", ())]
    return "\n".join([head, *body, *notes])
