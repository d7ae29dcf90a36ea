"""The bearing FMU under fmpy: real-time factor, µs per doStep against a trivial FMU, build time.

1. Build the FMU as ``wlbfmu build`` does (default bearing; table 500–8000 N × 10–2000 r/min,
   16 × 24 nodes, 2 workers): the table build time. ``--fmu PATH`` reuses a built FMU.
2. ``fmpy.simulate_fmu`` of 10 s at a 1 ms communication step, excitation on, W = 2500 N,
   n = 400 r/min: median wall time of 3 runs and the real-time factor, recording a co-simulation's
   typical selection (ξ, v_ξ, a_ξ, λ_max: ``realtime_factor``) and recording all 36 outputs
   (``realtime_factor_all_outputs``, where fmpy's own recorder takes most of the time).
3. The overhead floor, measured in the same run: a trivial pythonfmu FMU (one input, one output,
   y = 2x) built here, stepped the same way; and µs per doStep (set inputs, doStep, get outputs)
   of both through ``FMU2Slave``.

Run from the repository root::

    python benchmarks/bench_fmu.py [--fmu fmus/build/WlbfmuBearing.fmu]

The last line is one JSON object with ``realtime_factor`` and the other figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STOP_S, STEP_S = 10.0, 1e-3
TARGET_RTF = 50.0
TRIVIAL = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real
from pythonfmu.enums import Fmi2Initial


class BenchTrivial(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.y = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))

    def do_step(self, current_time, step_size):
        self.y = 2.0 * self.x
        return True
'''


def _simulate(fmu: Path, start: dict, output: list[str] | None = None) -> float:
    from fmpy import simulate_fmu

    t = time.perf_counter()
    simulate_fmu(str(fmu), stop_time=STOP_S, step_size=STEP_S, output_interval=STEP_S, start_values=start,
                 output=output)
    return time.perf_counter() - t


def _us_per_step(fmu: Path, inputs: dict, outputs: list[str], steps: int = 5000) -> float:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    ivr, ival, ovr = [vr[k] for k in inputs], list(inputs.values()), [vr[k] for k in outputs]
    t0 = time.perf_counter()
    for i in range(steps):
        s.setReal(ivr, ival)
        s.doStep(currentCommunicationPoint=i * STEP_S, communicationStepSize=STEP_S)
        s.getReal(ovr)
    us = (time.perf_counter() - t0) / steps * 1e6
    s.terminate()
    s.freeInstance()
    return us


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", type=Path, help="reuse this built FMU (skips the table build)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="bench_fmu_"))
    build_s = None
    fmu = args.fmu
    if fmu is None:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "wlbfmu", "build", "--out", str(tmp), "--workers",
                        str(args.workers)], check=True)
        build_s = time.perf_counter() - t
        fmu = tmp / "WlbfmuBearing.fmu"
        print(f"build (16 x 24 table, {args.workers} workers, incl. packing): {build_s:.1f} s")
    script = tmp / "bench_trivial.py"
    script.write_text(TRIVIAL)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp)],
                   check=True, capture_output=True)
    trivial = tmp / "BenchTrivial.fmu"

    start = {"W": 2500.0, "n": 400.0, "excitation_on": True}
    selection = ["xi", "v_xi", "a_xi", "lambda_max"]
    _simulate(fmu, start, selection)  # first run: extraction and imports
    wall = statistics.median(_simulate(fmu, start, selection) for _ in range(3))
    wall_all = statistics.median(_simulate(fmu, start) for _ in range(3))
    trivial_wall = statistics.median(_simulate(trivial, {"x": 1.0}) for _ in range(3))
    rtf, rtf_all, trivial_rtf = STOP_S / wall, STOP_S / wall_all, STOP_S / trivial_wall
    outputs = ["xi", "kappa", "zeta", "v_xi", "v_kappa", "v_zeta", "a_xi", "a_kappa", "a_zeta",
               "lambda_max", "frequency", "eccentricity", "h_min", "contact_load", "k_c", "friction_torque"]
    us = _us_per_step(fmu, {"W": 2500.0, "n": 400.0}, outputs)
    trivial_us = _us_per_step(trivial, {"x": 1.0}, ["y"])
    verdict = "met" if rtf >= TARGET_RTF else "NOT met"
    print(f"simulate_fmu {STOP_S:g} s at {STEP_S * 1e3:g} ms, excitation on, "
          f"recording {len(selection)} outputs: median {wall:.3f} s of 3 -> {rtf:.0f}x real time "
          f"(target >= {TARGET_RTF:g}x: {verdict})")
    print(f"  recording all outputs: median {wall_all:.3f} s -> {rtf_all:.0f}x real time")
    print(f"trivial pythonfmu FMU, same run: {trivial_wall:.3f} s -> {trivial_rtf:.0f}x real time")
    print(f"FMU2Slave set+doStep+get: bearing {us:.1f} us/step (16 outputs), "
          f"trivial {trivial_us:.1f} us/step (1 output); ratio {us / trivial_us:.2f}")
    print(json.dumps({"realtime_factor": round(rtf, 1), "wall_s": round(wall, 4), "target_rtf": TARGET_RTF,
                      "recorded": selection, "realtime_factor_all_outputs": round(rtf_all, 1),
                      "trivial_realtime_factor": round(trivial_rtf, 1), "us_per_step": round(us, 2),
                      "trivial_us_per_step": round(trivial_us, 2), "build_s": build_s}))


if __name__ == "__main__":
    main()
