"""The bearing FMU under fmpy: time per step against the pythonfmu floor, per-instance cost, build.

1. Build the FMU as ``wlbfmu build`` does (default bearing; table 500–8000 N × 10–2000 r/min,
   16 × 24 nodes, 2 workers): the table build time. ``--fmu PATH`` reuses a built FMU.
2. ``fmpy.simulate_fmu`` of 10 s at a 1 ms communication step, excitation on, W = 2500 N,
   n = 400 r/min: median wall time of 3 runs recording ξ (``floor_ratio`` = this over the floor)
   and recording every output (``floor_ratio_all``; fmpy's recorder then reads 35 variables a step).
3. The floor, measured in the same run: a trivial pythonfmu FMU (one input, one output, y = 2x)
   built here, simulated the same way (it records its one output); µs per doStep (set inputs,
   doStep, get outputs) of both through ``FMU2Slave``; and the per-instance cost, time and Python
   memory kept per instantiate/free cycle over 1000 cycles, of both. For recording every output, a
   second floor: an identity FMU with the bearing's outputs, all recorded
   (``floor_ratio_all_same_outputs``), which gives fmpy's recorder the same work.

Targets (the issue's): ``floor_ratio`` ≤ 2, ``floor_ratio_all`` ≤ 3. ``--baseline OTHER.fmu`` also
times another build of the bearing (an earlier version, under another model name) interleaved in
the same run (8 rounds, the two in alternating order), giving ``baseline_floor_ratio`` and
``baseline_floor_ratio_all`` against the same floor and ``over_baseline``, the median over the
rounds of this FMU's time over the baseline's (recording ξ; steadier than the ratios on a busy
machine). Run from the repository root::

    python benchmarks/bench_fmu.py [--fmu fmus/build/WlbfmuBearing.fmu] [--baseline OTHER.fmu]

The last line is one JSON object with ``floor_ratio``, ``floor_ratio_all`` and the other figures.
"""

from __future__ import annotations

import argparse
import atexit
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# The floor slave, its build and the instantiate/free probe are the per-instance test's.
from _options import existing_file, positive_int  # noqa: E402 - beside this script (run as a file)

from tests.test_fmu_instances import CYCLES, TRIVIAL, build_slave, cycles  # noqa: E402

STOP_S, STEP_S = 10.0, 1e-3
TARGET_FLOOR_RATIO, TARGET_FLOOR_RATIO_ALL = 2.0, 3.0
#: The floor for recording every output: an identity FMU with the bearing's outputs (same names and
#: types, from the variable table), so that fmpy's recorder has the same work.
WIDE = '''
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial

OUTPUTS = {outputs!r}


class BenchWide(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        for name, kind in OUTPUTS:
            setattr(self, name, {{"Real": 0.0, "Integer": 0, "Boolean": False}}[kind])
            extra = {{}} if kind == "Real" else {{"variability": Fmi2Variability.discrete}}
            self.register_variable({{"Real": Real, "Integer": Integer, "Boolean": Boolean}}[kind](
                name, causality=Fmi2Causality.output, initial=Fmi2Initial.exact, **extra))

    def do_step(self, current_time, step_size):
        self.xi = 2.0 * self.x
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
    ap.add_argument("--fmu", type=existing_file, help="reuse this built FMU (skips the table build)")
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--baseline", type=Path, help="another bearing FMU timed in the same run")
    args = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="bench_fmu_"))
    atexit.register(shutil.rmtree, tmp, True)  # the FMUs built here
    build_s = None
    fmu = args.fmu
    if fmu is None:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "wlbfmu", "build", "--out", str(tmp), "--workers",
                        str(args.workers)], check=True)
        build_s = time.perf_counter() - t
        fmu = tmp / "WlbfmuBearing.fmu"
        print(f"build (16 x 24 table, {args.workers} workers, incl. packing): {build_s:.1f} s")
    trivial = build_slave(TRIVIAL, "Trivial", tmp)
    from wlbfmu.fmu.interface import VARIABLES

    wide_outputs = [(v.name, v.type) for v in VARIABLES if v.causality == "output"]
    wide = build_slave(WIDE.format(outputs=wide_outputs), "BenchWide", tmp)

    start = {"W": 2500.0, "n": 400.0, "excitation_on": True}
    _simulate(fmu, start, ["xi"])  # first runs: extraction and imports
    _simulate(trivial, {"x": 1.0})
    _simulate(wide, {"x": 1.0})
    if args.baseline:
        _simulate(args.baseline, start, ["xi"])
    walls, walls_all, floors, floors_wide, base, base_all = [], [], [], [], [], []
    # interleaved, so that a change of machine load hits all alike; with a baseline, 8 rounds with
    # the two bearings in alternating order (the one run first in a round measured faster)
    for k in range(8 if args.baseline else 3):
        if args.baseline and k % 2:
            base.append(_simulate(args.baseline, start, ["xi"]))
            base_all.append(_simulate(args.baseline, start))
        walls.append(_simulate(fmu, start, ["xi"]))
        walls_all.append(_simulate(fmu, start))
        floors.append(_simulate(trivial, {"x": 1.0}))
        floors_wide.append(_simulate(wide, {"x": 1.0}))
        if args.baseline and not k % 2:
            base.append(_simulate(args.baseline, start, ["xi"]))
            base_all.append(_simulate(args.baseline, start))
    wall, wall_all, floor, floor_wide = map(statistics.median, (walls, walls_all, floors, floors_wide))
    baseline = {}
    if args.baseline:
        paired = statistics.median(w / b for w, b in zip(walls, base, strict=True))
        baseline = {"baseline_floor_ratio": round(statistics.median(base) / floor, 2),
                    "baseline_floor_ratio_all": round(statistics.median(base_all) / floor, 2),
                    "over_baseline": round(paired, 3)}
        print(f"baseline {args.baseline.name}, same run: recording xi "
              f"{baseline['baseline_floor_ratio']:.2f} x the floor, all outputs "
              f"{baseline['baseline_floor_ratio_all']:.2f} x; this FMU over it, recording xi, median "
              f"of the rounds: {paired:.3f}")
    ratio, ratio_all, ratio_wide = wall / floor, wall_all / floor, wall_all / floor_wide
    outputs = ["xi", "kappa", "zeta", "v_xi", "v_kappa", "v_zeta", "a_xi", "a_kappa", "a_zeta",
               "lambda_max", "frequency", "eccentricity", "h_min", "contact_load", "k_c", "friction_torque"]
    us = _us_per_step(fmu, {"W": 2500.0, "n": 400.0}, outputs)
    trivial_us = _us_per_step(trivial, {"x": 1.0}, ["y"])
    inst, trivial_inst = cycles(fmu), cycles(trivial)
    met = "met" if ratio <= TARGET_FLOOR_RATIO else "NOT met"
    met_all = "met" if ratio_all <= TARGET_FLOOR_RATIO_ALL else "NOT met"
    print(f"simulate_fmu {STOP_S:g} s at {STEP_S * 1e3:g} ms, excitation on, median of {len(walls)}: "
          f"recording xi {wall:.3f} s = {ratio:.2f} x the floor (target <= {TARGET_FLOOR_RATIO:g}: {met}); "
          f"recording all outputs {wall_all:.3f} s = {ratio_all:.2f} x (target <= "
          f"{TARGET_FLOOR_RATIO_ALL:g}: {met_all})")
    print(f"floor, same run: trivial pythonfmu FMU {floor:.3f} s ({STOP_S / floor:.0f} x real time); "
          f"bearing recording xi {STOP_S / wall:.0f} x real time")
    print(f"identity FMU with the bearing's {len(wide_outputs)} outputs, all recorded: {floor_wide:.3f} s "
          f"= {floor_wide / floor:.2f} x the floor (fmpy's recorder); bearing all outputs = "
          f"{ratio_wide:.2f} x it")
    print(f"FMU2Slave set+doStep+get: bearing {us:.1f} us/step (16 outputs), "
          f"trivial {trivial_us:.1f} us/step (1 output); ratio {us / trivial_us:.2f}")
    print(f"instantiate+free, {CYCLES} cycles: bearing {inst['seconds'] * 1e3:.2f} ms and "
          f"{inst['bytes_per_cycle'] / 1e3:.1f} kB kept per cycle, trivial "
          f"{trivial_inst['seconds'] * 1e3:.2f} ms and {trivial_inst['bytes_per_cycle'] / 1e3:.1f} kB")
    print(json.dumps({"floor_ratio": round(ratio, 2), "floor_ratio_all": round(ratio_all, 2),
                      "floor_ratio_all_same_outputs": round(ratio_wide, 2),
                      "floor_wide_s": round(floor_wide, 4),
                      "target_floor_ratio": TARGET_FLOOR_RATIO,
                      "target_floor_ratio_all": TARGET_FLOOR_RATIO_ALL,
                      "wall_s": round(wall, 4), "wall_all_s": round(wall_all, 4), "floor_s": round(floor, 4),
                      "realtime_factor": round(STOP_S / wall, 1), "us_per_step": round(us, 2),
                      "trivial_us_per_step": round(trivial_us, 2),
                      "instance_ms": round(inst["seconds"] * 1e3, 3),
                      "instance_kept_bytes": round(inst["bytes_per_cycle"]),
                      "trivial_instance_ms": round(trivial_inst["seconds"] * 1e3, 3),
                      "trivial_instance_kept_bytes": round(trivial_inst["bytes_per_cycle"]),
                      "build_s": build_s, **baseline}))


if __name__ == "__main__":
    main()
