"""Compare the default bearing at W = 2,500 N, n = 400 r/min with the paper's Table 3.

Run: ``python examples/table3_comparison.py`` (prints a Markdown table: ours, paper, ratio).
Table 3 of Xiang et al., Friction 14(6): 9441206 (2026), as transcribed in docs/model.md §7.
"""

from __future__ import annotations

import argparse
import math

from wlbfmu import load_config, operating_point

# (label, unit, paper value) — docs/model.md §7, Table 3 of the paper
PAPER = {
    "k_ξξ": ("N/m", 0.18e10), "k_ξκ": ("N/m", 0.561e9), "k_κξ": ("N/m", 0.64e8),
    "k_κκ": ("N/m", 0.459e8), "b_ξξ": ("N·s/m", 0.268e8), "b_ξκ": ("N·s/m", 0.163e7),
    "b_κξ": ("N·s/m", 0.163e7), "b_κκ": ("N·s/m", 0.232e6), "k_c": ("N/m", 0.481e9),
}


def main(argv: list[str] | None = None) -> None:
    # no options: argparse still gives --help, and refuses unknown ones (they were ignored)
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    r = operating_point(2500.0, 400.0, load_config("table1"))
    k, b = r.coefficients.k, r.coefficients.b
    ours = {"k_ξξ": k[0, 0], "k_ξκ": k[0, 1], "k_κξ": k[1, 0], "k_κκ": k[1, 1],
            "b_ξξ": b[0, 0], "b_ξκ": b[0, 1], "b_κξ": b[1, 0], "b_κκ": b[1, 1],
            "k_c": r.contact_stiffness}
    e = r.equilibrium
    print(f"W = 2500 N, n = 400 r/min: ε = {e.eccentricity:.4f}, φ = {math.degrees(e.attitude):.2f}°, "
          f"h_min = {e.h_min * 1e6:.3f} µm, contact load = {e.contact_load:.1f} N "
          f"({100 * e.contact_fraction:.2f} % of W), regime {e.regime}\n")
    print("| quantity | unit | ours | paper (Table 3) | ours / paper |")
    print("|---|---|---:|---:|---:|")
    for name, (unit, paper) in PAPER.items():
        print(f"| {name} | {unit} | {ours[name]:.3e} | {paper:.3e} | {ours[name] / paper:.2f} |")


if __name__ == "__main__":
    main()
