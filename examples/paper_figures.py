"""Regenerate analogues of the paper's Figs. 8, 9, 11, 12, 14 and 16 into a folder.

Run from anywhere (the package installed)::

    python examples/paper_figures.py --out figures            # full resolution (2-3 min, 2 cores)
    python examples/paper_figures.py --out figures --quick    # coarse grid, few points (CI, ~30 s)

Our reading of the figures (docs/model.md §11 lists the findings they carry):

* Fig. 8: time response (velocity, acceleration of ξ, κ, ζ) to q(t), stable and unstable μ_c;
* Fig. 9: λ_max over load × μ_c at four speeds;
* Fig. 11, 12, 14: λ_max over load × roughness σ, × clearance C, × groove width θ_gro;
* Fig. 16: λ_max, contact load and k_c vs speed at 2025 and 4050 N, critical and lift-off speeds.

Each figure is a PNG (and its CSV); ``summary.json`` lists them with the numbers that
docs/validation.md quotes. Nothing here is tuned: the defaults are Table 1's (``table1`` preset).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

QUICK_GRID = ("grid.n_theta=64", "grid.n_axial=15")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="paper_figures", help="output folder")
    ap.add_argument("--quick", action="store_true", help="coarse grid and few points (CI)")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers {args.workers}: expected an integer ≥ 1")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        ap.error(f"--out {args.out}: a file of that name exists")

    from wlbfmu import load_config
    from wlbfmu.response import plot_response, point_response, response_to_csv
    from wlbfmu.sweep import (
        Axis,
        MapSpec,
        executor,
        map_to_csv,
        plot_map,
        plot_speed_sweep,
        run_map,
        speed_sweep,
        speed_sweep_to_csv,
        speed_sweep_to_dict,
    )

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    grid = QUICK_GRID if args.quick else ()
    n_load = 5 if args.quick else 16
    loads = tuple(np.linspace(500.0, 8000.0, n_load))
    summary: dict = {"quick": args.quick, "grid": list(grid) or "default (160 x 41)", "figures": {}}
    t_start = time.perf_counter()

    def panel(name: str, spec: MapSpec, pool) -> None:
        folder = out / name
        folder.mkdir(exist_ok=True)
        m = run_map(spec, pool)
        map_to_csv(m, folder / "map.csv")
        pngs = plot_map(m, folder)
        summary["figures"][name] = {
            "png": [str(p) for p in pngs], "points": int(m.lambda_max.size),
            "unstable": int((m.lambda_max > 0).sum()), "failed": m.failed,
            "axes": {a.key: list(a.values) for a in spec.axes},
            "lambda_max": np.where(np.isfinite(m.lambda_max), m.lambda_max, np.nan).round(2).tolist(),
        }
        print(f"{name}: {m.lambda_max.size} points, {summary['figures'][name]['unstable']} unstable, "
              f"{m.failed} failed -> {folder}", flush=True)

    with executor(args.workers) as pool:
        mus = tuple(np.linspace(0.0, 0.4, 5 if args.quick else 17))
        speeds = (100.0, 400.0) if args.quick else (100.0, 200.0, 400.0, 1000.0)
        panel("fig09_load_mu", MapSpec((Axis("speed", speeds), Axis("mu", mus), Axis("load", loads)),
                                       overrides=grid, mu=0.2), pool)
        sweeps = {
            "fig11_roughness": ("surface.roughness", (0.6e-6, 0.8e-6, 1.0e-6, 1.2e-6, 1.4e-6)),
            "fig12_clearance": ("geometry.clearance", (0.06e-3, 0.08e-3, 0.10e-3, 0.12e-3, 0.14e-3)),
            "fig14_groove_width": ("grooves.width_deg", (4.5, 7.5, 10.5, 13.5, 16.5)),
        }
        for name, (key, values) in sweeps.items():
            vals = values[1:4] if args.quick else values
            panel(name, MapSpec((Axis(key, vals), Axis("load", loads)), overrides=grid, speed=400.0, mu=0.2),
                  pool)
        bearing = load_config(overrides=list(grid))
        rpm = np.geomspace(10.0, 2000.0, 8 if args.quick else 20)
        scans = speed_sweep(bearing, (2025.0, 4050.0), rpm, 0.2, pool)
    folder = out / "fig16_speed"
    folder.mkdir(exist_ok=True)
    speed_sweep_to_csv(scans, folder / "speed_sweep.csv")
    png = plot_speed_sweep(scans, folder / "speed_sweep.png")
    d = speed_sweep_to_dict(scans)
    summary["figures"]["fig16_speed"] = {"png": [str(png)], "critical_speed_rpm": d["critical_speed_rpm"],
                                         "liftoff_speed_rpm": d["liftoff_speed_rpm"]}
    print(f"fig16_speed: critical {d['critical_speed_rpm']} r/min, lift-off {d['liftoff_speed_rpm']} r/min",
          flush=True)

    duration = 0.2 if args.quick else 2.0
    # The paper's pair is stable at 2.5 kN, μ_c = 0.05 and unstable at 7 kN, μ_c = 0.3; with the
    # bonded-layer bush (the default) our 7 kN point stays stable (λ_max = −16.8 1/s at 0.3,
    # docs/validation.md §10), so the unstable case is taken at 8 kN, where ours is unstable.
    for tag, mu, load in (("stable", 0.05, 2500.0), ("unstable", 0.3, 8000.0)):
        folder = out / f"fig08_response_{tag}"
        folder.mkdir(exist_ok=True)
        pr = point_response(load, 400.0, bearing, mu, duration=duration)
        response_to_csv(pr, folder / "response.csv")
        png = plot_response(pr, folder / "response.png")
        r = pr.response
        as_labelled = (r.lambda_max > 0) == (tag == "unstable")
        summary["figures"][f"fig08_response_{tag}"] = {
            "png": [str(png)], "load": load, "mu": mu, "lambda_max": r.lambda_max, "as_labelled": as_labelled,
            "rms_velocity": np.sqrt(np.mean(r.velocity**2, axis=0)).tolist(), "q_rms": pr.excitation.rms,
        }
        print(f"fig08_response_{tag}: W = {load:g} N, mu_c = {mu}, lambda_max = {r.lambda_max:.3g} 1/s"
              + ("" if as_labelled else f"  WARNING: not {tag} on this bearing"), flush=True)
    summary["seconds"] = time.perf_counter() - t_start
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(f"done in {summary['seconds']:.0f} s -> {out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
